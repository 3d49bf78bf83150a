"""Recorded message traces: JSON lines on disk, and the paper's Figure 4 as Mermaid text."""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from mmagents.agents import schema
from mmagents.agents.protocol import Message
from mmagents.files import atomic_write
from mmagents.robot.joints import JointInfo


def message_record(sequence: int, message: Message, joints: Sequence[JointInfo]) -> dict[str, Any]:
    """A message as a JSON-ready dict, its content in mm and deg with the units in the keys.

    Args:
        sequence: the message's place in the trace (1-based).
        message: the message.
        joints: the robot's actuated joints (their names and units label the states).
    """
    return {
        "seq": sequence,
        "performative": message.performative.value,
        "sender": message.sender,
        "receiver": message.receiver,
        "conversation_id": message.conversation_id,
        "round": message.round,
        "content": schema.to_dict(message.content, schema.paper_units(joints)),
    }


def write_jsonl(records: Iterable[dict[str, Any]], path: str | Path) -> None:
    """Write trace records as JSON lines, atomically: the file appears whole or not at all."""
    with atomic_write(path) as stream:
        for record in records:
            stream.write(json.dumps(record) + "\n")


def read_jsonl(path: str | Path) -> list[dict[str, Any]]:
    """Read a trace written by :func:`write_jsonl`."""
    with open(path, encoding="utf-8") as stream:
        return [json.loads(line) for line in stream if line.strip()]


def mermaid(records: Sequence[dict[str, Any]], max_rounds: int | None = 2) -> str:
    """The trace as a Mermaid sequence diagram, like the paper's Figure 4.

    Args:
        records: message records (from :func:`read_jsonl` or :func:`message_record`).
        max_rounds: draw only the first rounds; None draws all.
    """
    shown = [r for r in records if max_rounds is None or r["round"] <= max_rounds]
    participants: list[str] = []
    for record in shown:
        for name in (record["sender"], record["receiver"]):
            if name not in participants:
                participants.append(name)
    lines = ["sequenceDiagram"]
    lines += [f"    participant {name}" for name in participants]
    current = 0
    for record in shown:
        if record["round"] != current:
            current = record["round"]
            lines.append(f"    Note over {participants[0]}: round {current}")
        arrow = "->>" if record["sender"] == participants[0] else "-->>"
        lines.append(f"    {record['sender']}{arrow}{record['receiver']}: {_label(record)}")
    hidden = len(records) - len(shown)
    if hidden:
        lines.append(f"    Note over {participants[0]}: {hidden} more messages not drawn")
    return "\n".join(lines) + "\n"


def _label(record: dict[str, Any]) -> str:
    content = record["content"]
    performative = record["performative"]
    if performative == "INFORM":
        return f"INFORM (f_Obj = {content['f_obj_mm']:.3f} mm)"
    if performative == "PROPOSE":
        return f"PROPOSE ({content['move']}, {content['f_obj_mm']:.3f} mm)"
    if performative == "ACK":
        return f"ACK ({content['move']})"
    return str(performative)


#: Each performative's colour in the Figure 4 diagram.
COLOURS = {
    "INFORM": "tab:blue",
    "CFP": "tab:purple",
    "PROPOSE": "tab:green",
    "REFUSE": "tab:gray",
    "ACCEPT_PROPOSAL": "tab:orange",
    "REJECT_PROPOSAL": "tab:red",
    "ACK": "black",
    "FAILURE": "magenta",
}


def sequence_png(records: Sequence[dict[str, Any]], path: str | Path, max_rounds: int = 1) -> None:
    """Draw the first rounds of a trace as a sequence diagram PNG (the paper's Figure 4)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [r for r in records if r["round"] <= max_rounds]
    names: list[str] = []
    for record in shown:
        for name in (record["sender"], record["receiver"]):
            if name not in names:
                names.append(name)
    column = {name: i for i, name in enumerate(names)}
    figure, axes = plt.subplots(figsize=(1.6 * len(names) + 1, 0.22 * len(shown) + 1.2))
    for i, name in enumerate(names):
        axes.plot([i, i], [0, len(shown) + 1], color="0.75", linewidth=1, zorder=0)
        axes.text(i, -0.4, name, ha="center", va="bottom", fontsize=9, weight="bold")
    for row, record in enumerate(shown, start=1):
        start, end = column[record["sender"]], column[record["receiver"]]
        colour = COLOURS.get(record["performative"], "black")
        axes.annotate(
            "",
            xy=(end, row),
            xytext=(start, row),
            arrowprops={"arrowstyle": "->", "color": colour, "linewidth": 1.2},
        )
        axes.text(
            (start + end) / 2,
            row - 0.15,
            record["performative"],
            ha="center",
            va="bottom",
            fontsize=7,
            color=colour,
        )
    axes.set_ylim(len(shown) + 1, -1)
    axes.set_xlim(-0.7, len(names) - 0.3)
    axes.axis("off")
    rounds = "round 1" if max_rounds == 1 else f"rounds 1-{max_rounds}"
    axes.set_title(f"contract-net messages, {rounds}", fontsize=10)
    figure.tight_layout()
    with atomic_write(path, "wb") as stream:
        figure.savefig(stream, format="png", dpi=110)
    plt.close(figure)
