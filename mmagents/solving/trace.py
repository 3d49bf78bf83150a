"""Recorded message traces: JSON lines on disk, and the paper's Figure 4 as Mermaid text."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from mmagents.agents import schema
from mmagents.agents.protocol import Message
from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import atomic_write, open_bounded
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


#: The most a trace file may hold [bytes] (a 20,000-iteration solve writes ~300 MB).
MAX_TRACE_BYTES = 1_000_000_000
#: The most one record (one line) of a trace may hold [bytes].
MAX_RECORD_BYTES = 1_000_000


def read_jsonl(path: str | Path) -> list[dict[str, Any]]:
    """Read a trace written by :func:`write_jsonl`: every record, each checked.

    Raises:
        InvalidInput: as :func:`read_trace`.
    """
    return read_trace(path)[0]


def read_trace(path: str | Path, max_rounds: int | None = None) -> tuple[list[dict[str, Any]], int]:
    """The records of a trace's first ``max_rounds`` rounds (None: all), and how many in all.

    The file is read a line at a time (at most :data:`MAX_TRACE_BYTES`, a line at most
    :data:`MAX_RECORD_BYTES`); only the records kept are held. Every record is checked to
    be one :func:`write_jsonl` writes, as far as :func:`mermaid` and :func:`sequence_png`
    read it.

    Raises:
        InvalidInput: the file is not a regular file within its bound, or a line is not
            such a record (its number named).
    """
    kept: list[dict[str, Any]] = []
    count = 0
    number = 0
    try:
        with open_bounded(path, MAX_TRACE_BYTES) as stream:
            while line := stream.readline(MAX_RECORD_BYTES + 1):
                number += 1
                if len(line) > MAX_RECORD_BYTES:
                    raise ValueError(f"it has more than {MAX_RECORD_BYTES} bytes")
                if not line.strip():
                    continue
                record = _checked(json.loads(line))
                count += 1
                if max_rounds is None or record["round"] <= max_rounds:
                    kept.append(record)
    except OSError as exc:
        raise InvalidInput(
            "trace file",
            str(path),
            f"a regular file of at most {MAX_TRACE_BYTES} bytes ({exc.strerror or exc})",
            field="trace",
        ) from None
    except (ValueError, RecursionError) as exc:  # JSON's errors, UTF-8's, the checks'
        raise InvalidInput(
            "trace file",
            str(path),
            f"a JSON-lines trace as solve-target --trace writes (line {number}: {exc})",
            field="trace",
        ) from None
    return kept, count


def _checked(record: object) -> dict[str, Any]:
    """A trace record, checked as far as the diagrams read it (ValueError otherwise)."""
    if not isinstance(record, dict):
        raise ValueError("not a JSON object")
    for key in ("performative", "sender", "receiver"):
        if not isinstance(record.get(key), str) or not record[key]:
            raise ValueError(f"{key!r} is not a name")
    number = record.get("round")
    if type(number) is not int or number < 0:
        raise ValueError("'round' is not a whole number >= 0")
    content = record.get("content")
    if not isinstance(content, dict | None):
        raise ValueError("'content' is not a JSON object")
    performative = record["performative"]
    if performative in ("INFORM", "PROPOSE"):
        value = (content or {}).get("f_obj_mm")
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"a {performative}'s 'f_obj_mm' is not a finite number")
        if not math.isfinite(value):
            raise ValueError(f"a {performative}'s 'f_obj_mm' is not a finite number")
    if performative in ("PROPOSE", "ACK") and not isinstance((content or {}).get("move"), str):
        raise ValueError(f"a {performative}'s 'move' is not a text")
    return record


def mermaid(
    records: Sequence[dict[str, Any]], max_rounds: int | None = 2, total: int | None = None
) -> str:
    """The trace as a Mermaid sequence diagram, like the paper's Figure 4.

    Args:
        records: message records (from :func:`read_jsonl` or :func:`message_record`).
        max_rounds: draw only the first rounds; None draws all.
        total: how many records the trace has, when ``records`` are only its first
            rounds' (:func:`read_trace`); default ``len(records)``.
    """
    shown = [r for r in records if max_rounds is None or r["round"] <= max_rounds]
    participants: list[str] = []
    for record in shown:
        for name in (record["sender"], record["receiver"]):
            if name not in participants:
                participants.append(name)
    ids = {name: _mermaid_id(name, i) for i, name in enumerate(participants, 1)}
    lines = ["sequenceDiagram"]
    for name in participants:
        shown_as = "" if ids[name] == name else f" as {_mermaid_text(name)}"
        lines.append(f"    participant {ids[name]}{shown_as}")
    current = 0
    for record in shown:
        if record["round"] != current:
            current = record["round"]
            lines.append(f"    Note over {ids[participants[0]]}: round {current}")
        arrow = "->>" if record["sender"] == participants[0] else "-->>"
        sender, receiver = ids[record["sender"]], ids[record["receiver"]]
        lines.append(f"    {sender}{arrow}{receiver}: {_mermaid_text(_label(record))}")
    hidden = (len(records) if total is None else total) - len(shown)
    if hidden and participants:
        lines.append(f"    Note over {ids[participants[0]]}: {hidden} more messages not drawn")
    return "\n".join(lines) + "\n"


#: A participant's name that Mermaid reads as it is; any other is drawn under an id.
_MERMAID_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: The characters a Mermaid label shows as they are; any other goes as its entity code.
_MERMAID_PLAIN = re.compile(r"[A-Za-z0-9 _.,=()\[\]{}/+-]")


def _mermaid_id(name: str, number: int) -> str:
    """The participant's id in the diagram: its name, or ``p<number>`` for any other name."""
    return name if _MERMAID_NAME.fullmatch(name) else f"p{number}"


def _mermaid_text(text: str) -> str:
    """``text`` as Mermaid shows it: markup, arrows, colons and newlines as entity codes."""
    return "".join(c if _MERMAID_PLAIN.fullmatch(c) else f"#{ord(c)};" for c in text)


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


#: The most messages a PNG diagram draws (the paper's Figure 4, round 1, has 22).
MAX_PNG_MESSAGES = 1000


def check_drawable(records: Sequence[dict[str, Any]], max_rounds: int) -> None:
    """Refuse a PNG of more than :data:`MAX_PNG_MESSAGES` messages (checked before drawing).

    Raises:
        InvalidInput: the first ``max_rounds`` rounds hold more messages than that.
    """
    count = sum(1 for r in records if r["round"] <= max_rounds)
    if count > MAX_PNG_MESSAGES:
        raise InvalidInput(
            "rounds",
            max_rounds,
            f"few enough rounds for a picture of at most {MAX_PNG_MESSAGES} messages "
            f"(rounds 1-{max_rounds} have {count})",
        )


def sequence_png(records: Sequence[dict[str, Any]], path: str | Path, max_rounds: int = 1) -> None:
    """Draw the first rounds of a trace as a sequence diagram PNG (the paper's Figure 4).

    Raises:
        InvalidInput: more than :data:`MAX_PNG_MESSAGES` messages to draw.
    """
    check_drawable(records, max_rounds)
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
        # A name is text: '$' in it starts no mathtext (an unclosed one could not be drawn).
        axes.text(
            i, -0.4, name, ha="center", va="bottom", fontsize=9, weight="bold", parse_math=False
        )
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
            parse_math=False,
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
