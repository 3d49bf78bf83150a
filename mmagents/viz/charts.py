"""Small SVG charts drawn beside a solve: the clearance along its path.

Plain SVG text, no plotting library: the app's page and the exported animation embed the
same chart.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape
from typing import TYPE_CHECKING

from mmagents.foundation.units import length_from_si

if TYPE_CHECKING:
    from mmagents.robot.joints import State
    from mmagents.scene.collisions import World

#: The chart's size [px] and its margins (left, right, top, bottom).
WIDTH, HEIGHT = 420, 170
LEFT, RIGHT, TOP, BOTTOM = 56, 12, 12, 36


def path_clearance(world: World, states: Sequence[State]) -> tuple[list[float], str]:
    """The clearance to the scene of each state of a path [mm], and its chart (SVG text)."""
    found = [length_from_si(world.clearance(world.robot.q(s))[0]) for s in states]
    return found, clearance_svg(found, length_from_si(world.margin))


def clearance_svg(clearance_mm: Sequence[float], margin_mm: float, title: str = "") -> str:
    """The clearance of each state of a path [mm] against the iterations, the margin dashed.

    Args:
        clearance_mm: the least distance from the robot to the scene at the start and after
            each accepted move [mm].
        margin_mm: the margin the agents keep [mm]: a line the curve never goes under.
        title: the chart's accessible name (default: what it shows, and its least value).
    """
    values = [float(v) for v in clearance_mm] or [margin_mm]
    least = min(values)
    low = min(0.0, least)
    high = max(max(values), margin_mm) * 1.05 or 1.0
    last = max(len(values) - 1, 1)

    def x(i: float) -> float:
        return LEFT + i / last * (WIDTH - LEFT - RIGHT)

    def y(v: float) -> float:
        return TOP + (high - v) / (high - low) * (HEIGHT - TOP - BOTTOM)

    step = max(1, len(values) // 1000)
    picked = list(range(0, len(values), step))
    if picked[-1] != len(values) - 1:
        picked.append(len(values) - 1)
    points = " ".join(f"{x(i):.1f},{y(values[i]):.1f}" for i in picked)
    ticks = [low, margin_mm, high / 1.05]
    labels = "".join(
        f'<text x="{LEFT - 6}" y="{y(v) + 4:.1f}" text-anchor="end" font-size="11">{v:.0f}</text>'
        for v in sorted(set(ticks))
    )
    name = title or (
        f"clearance to the scene over the iterations: least {least:.1f} mm, margin {margin_mm:g} mm"
    )
    return (
        f'<svg class="clearance" viewBox="0 0 {WIDTH} {HEIGHT}" width="{WIDTH}" '
        f'height="{HEIGHT}" role="img" aria-label="{escape(name)}" '
        'xmlns="http://www.w3.org/2000/svg" font-family="sans-serif">'
        f'<rect x="0" y="0" width="{WIDTH}" height="{HEIGHT}" fill="white" opacity="0.85"/>'
        f'<line x1="{LEFT}" x2="{WIDTH - RIGHT}" y1="{y(margin_mm):.1f}" y2="{y(margin_mm):.1f}" '
        'stroke="#d93025" stroke-dasharray="5 4"/>'
        f'<text x="{WIDTH - RIGHT}" y="{y(margin_mm) - 4:.1f}" text-anchor="end" font-size="11" '
        f'fill="#d93025">margin {margin_mm:g} mm</text>'
        f'<polyline points="{points}" fill="none" stroke="#1060ff" stroke-width="2"/>'
        f"{labels}"
        f'<text x="{(LEFT + WIDTH - RIGHT) / 2}" y="{HEIGHT - 8}" text-anchor="middle" '
        f'font-size="12">iteration (0: the start) · least {least:.1f} mm</text>'
        f'<text transform="translate(14 {(TOP + HEIGHT - BOTTOM) / 2}) rotate(-90)" '
        'text-anchor="middle" font-size="12">clearance [mm]</text>'
        "</svg>"
    )
