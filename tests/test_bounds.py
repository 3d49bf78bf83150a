"""Bounded reads, no tracebacks on hostile input files, and output files that keep to their
place (issue 30, items 6, 14 and 17).

Every command runs in a real subprocess under a 3 GB address-space limit and a timeout: a
read without bound fails the test (out of memory or out of time) rather than the machine.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import threading
from pathlib import Path

import pytest

from mmagents.foundation.errors import InvalidInput
from mmagents.foundation.files import (
    MAX_PASSWORD_BYTES,
    Unreadable,
    atomic_write,
    check_apart,
    open_bounded,
    read_bounded,
    read_password,
)
from mmagents.robots import bundled_path
from mmagents.solving.trace import MAX_TRACE_BYTES
from tests.conftest import run_cli

PASSWORD_VARIABLE = "MMAGENTS_XMPP_PASSWORD"

#: The most memory a command under test may map [bytes].
CHAR_DEVICE = "it is a character device, not a regular file"


def run(
    *args: str, cwd: Path | None = None, timeout: float = 120, umask: int | None = None
) -> subprocess.CompletedProcess[str]:
    """``python -m mmagents ARGS`` in a subprocess, its memory and time bounded."""
    environment = {k: v for k, v in os.environ.items() if k != PASSWORD_VARIABLE}
    return run_cli(*args, timeout=timeout, cwd=cwd, env=environment, bounded=True, umask=umask)


def one_error(done: subprocess.CompletedProcess[str]) -> str:
    """The one line a refused command prints (exit 2, no traceback), without ``error: ``."""
    assert done.returncode == 2, done.stderr[-2000:]
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr[-2000:]
    return lines[0].removeprefix("error: ")


def _trace(tmp_path: Path, records: list[object], name: str = "trace.jsonl") -> Path:
    path = tmp_path / name
    path.write_text("".join(json.dumps(r) + "\n" for r in records))
    return path


INFORM = {
    "seq": 1,
    "performative": "INFORM",
    "sender": "supervisor",
    "receiver": "ulm_joint1",
    "conversation_id": "cnp-1",
    "round": 1,
    "content": {"f_obj_mm": 12.5},
}


# --- item 6: every file read is a regular file within a stated size -------------------------


def test_the_reading_helper_refuses_devices_folders_fifos_and_oversized_files(
    tmp_path: Path,
) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)  # no writer: opening it to read would wait for ever
    link = tmp_path / "zero"
    link.symlink_to("/dev/zero")
    big = tmp_path / "big"
    big.write_bytes(b"x" * 11)
    reasons = {}
    for path in ("/dev/zero", link, tmp_path, fifo, tmp_path / "none", big):
        with pytest.raises(Unreadable) as caught:
            read_bounded(path, 10)
        reasons[str(path)] = caught.value.strerror
    assert list(reasons.values()) == [
        CHAR_DEVICE,
        CHAR_DEVICE,
        "it is a folder, not a regular file",
        "it is a FIFO, not a regular file",
        "no such file",
        "it has 11 bytes, more than the 10 allowed",
    ]
    assert read_bounded(big, 11) == b"x" * 11


def test_a_file_that_grows_while_read_is_read_no_further_than_its_bound(tmp_path: Path) -> None:
    path = tmp_path / "growing"
    path.write_bytes(b"a" * 100)
    with open_bounded(path, 1000) as stream:  # checked at 100 bytes, then it grows
        with open(path, "ab") as writer:
            writer.write(b"b" * 5000)
        with pytest.raises(Unreadable, match="more than the 1000 bytes allowed"):
            stream.read()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ["trace-diagram", "/dev/zero"],
            f"invalid trace file: '/dev/zero'; expected a regular file of at most "
            f"{MAX_TRACE_BYTES} bytes ({CHAR_DEVICE})",
        ),
        (
            ["study", "--config", "/dev/zero", "--out", "out"],
            "invalid study file: '/dev/zero'; expected a regular TOML file of at most "
            f"1000000 bytes ({CHAR_DEVICE})",
        ),
        (
            ["agents", "server", "--port", "5999", "--password-file", "/dev/zero"],
            "invalid --password-file: '/dev/zero'; expected a regular file of at most "
            f"{MAX_PASSWORD_BYTES} bytes ({CHAR_DEVICE})",
        ),
        (
            ["agents", "serve", "--xmpp", "127.0.0.1:9", "--password-file", "/dev/zero"],
            "invalid --password-file: '/dev/zero'; expected a regular file of at most "
            f"{MAX_PASSWORD_BYTES} bytes ({CHAR_DEVICE})",
        ),
    ],
    ids=["trace-diagram", "study-config", "agents-server", "agents-serve"],
)
def test_dev_zero_is_refused_unread(tmp_path: Path, args: list[str], expected: str) -> None:
    done = run(*args, cwd=tmp_path, timeout=90)
    assert one_error(done) == expected
    assert not (tmp_path / "out").exists()


def test_a_fifo_as_a_study_file_is_refused_without_waiting(tmp_path: Path) -> None:
    fifo = tmp_path / "study.toml"
    os.mkfifo(fifo)
    done = run("study", "--config", str(fifo), "--out", str(tmp_path / "out"), timeout=60)
    assert one_error(done) == (
        f"invalid study file: '{fifo}'; expected a regular TOML file of at most 1000000 "
        "bytes (it is a FIFO, not a regular file)"
    )


def test_resume_with_results_linked_to_dev_zero_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").symlink_to("/dev/zero")
    args = ["--footsteps", "10", "--tasks", "1", "--cases", "none", "--workers", "1"]
    done = run("study", "--resume", "--out", str(out), *args, timeout=90)
    assert one_error(done) == (
        f"invalid results file: '{out / 'results.csv'}'; expected a regular file of at most "
        f"100000000 bytes ({CHAR_DEVICE})"
    )


def test_a_password_file_over_its_bound_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "password"
    path.write_text("secret\n" + "#" * MAX_PASSWORD_BYTES)
    with pytest.raises(InvalidInput) as caught:
        read_password(path)
    assert caught.value.expected == (
        f"a regular file of at most {MAX_PASSWORD_BYTES} bytes (it has "
        f"{MAX_PASSWORD_BYTES + 7} bytes, more than the {MAX_PASSWORD_BYTES} allowed)"
    )
    path.write_text("  secret  \nsecond line\n")
    assert read_password(path) == "secret"


# --- item 14: no traceback ------------------------------------------------------------------


def test_trace_diagram_refuses_negative_rounds(tmp_path: Path) -> None:
    trace = _trace(tmp_path, [INFORM])
    done = run("trace-diagram", "--rounds", "-1", str(trace))
    assert one_error(done) == "invalid --rounds: -1; expected a whole number >= 0 (0 draws all)"


@pytest.mark.parametrize(
    ("records", "problem"),
    [
        ([INFORM, {**INFORM, "round": "x"}], "line 2: 'round' is not a whole number >= 0"),
        ([[1, 2]], "line 1: not a JSON object"),
        ([{**INFORM, "sender": 5}], "line 1: 'sender' is not a name"),
        ([{k: v for k, v in INFORM.items() if k != "performative"}], None),
        ([{**INFORM, "content": {"f_obj_mm": "big"}}], None),
        ([{**INFORM, "content": []}], "line 1: 'content' is not a JSON object"),
        (
            [{**INFORM, "performative": "ACK", "content": {}}],
            "line 1: a ACK's 'move' is not a text",
        ),
        ([{**INFORM, "round": True}], "line 1: 'round' is not a whole number >= 0"),
    ],
    ids=["round-text", "array", "sender", "no-performative", "f-obj", "content", "ack", "bool"],
)
def test_tampered_trace_records_are_one_line(
    tmp_path: Path, records: list[object], problem: str | None
) -> None:
    trace = _trace(tmp_path, records)
    line = one_error(run("trace-diagram", str(trace)))
    assert line.startswith(
        f"invalid trace file: '{trace}'; expected a JSON-lines trace as solve-target --trace "
        "writes (line "
    )
    if problem is not None:
        assert line.endswith(f"({problem})")


def test_a_trace_that_is_not_json_or_utf8_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "trace.jsonl"
    path.write_bytes(json.dumps(INFORM).encode() + b"\n\xff\xfe{\n")
    assert "(line 2: " in one_error(run("trace-diagram", str(path)))
    path.write_text("[" * 100_000 + "\n")
    assert "(line 1: " in one_error(run("trace-diagram", str(path)))


def test_names_in_a_trace_are_labels_not_diagram_syntax(tmp_path: Path) -> None:
    forged = "a\nsupervisor->>evil: FORGED <img src=x onerror=alert(1)>"
    trace = _trace(tmp_path, [{**INFORM, "receiver": forged}])
    done = run("trace-diagram", str(trace))
    assert done.returncode == 0, done.stderr
    label = "".join(c if c.isalnum() or c in " _.,=()[]{}/+-" else f"#{ord(c)};" for c in forged)
    assert label.startswith("a#10;supervisor-#62;#62;evil#58; FORGED #60;img")
    assert done.stdout.splitlines() == [
        "sequenceDiagram",
        "    participant supervisor",
        f"    participant p2 as {label}",
        "    Note over supervisor: round 1",
        "    supervisor->>p2: INFORM (f_Obj = 12.500 mm)",
    ]


def test_a_png_of_too_many_messages_is_refused_before_anything_is_printed(tmp_path: Path) -> None:
    records = [{**INFORM, "seq": i, "round": 1 + i // 10} for i in range(1500)]
    trace = _trace(tmp_path, records)
    done = run("trace-diagram", str(trace), "--rounds", "0", "--png", str(tmp_path / "t.png"))
    assert one_error(done) == (
        "invalid --rounds: 0; expected few enough rounds for a picture of at most 1000 "
        "messages (rounds 1-150 have 1500)"
    )
    assert done.stdout == "" and not (tmp_path / "t.png").exists()


def test_study_out_a_dangling_link_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.symlink_to(tmp_path / "nowhere")
    for where in (out, out / "sub"):
        done = run("study", "--out", str(where), "--footsteps", "10", "--tasks", "1")
        assert one_error(done) == (
            f"invalid --out: '{where}'; expected a folder ({out} is a link to "
            f"{tmp_path / 'nowhere'}, which leads nowhere)"
        )


def test_a_scheduler_that_is_no_address_is_refused_before_the_study(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = run("study", "--scheduler", "not a url", "--out", str(out), "--footsteps", "10")
    assert one_error(done) == (
        "invalid --scheduler: 'not a url'; expected a Dask scheduler's address, "
        "[tcp://]HOST:PORT (e.g. tcp://127.0.0.1:8786)"
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"\xff\xfe\x00binary", "UTF-8 text (its byte at offset 0 is not)"),
        (
            b"pass\x00word\n",
            "a text file whose first line is the password (no control characters)",
        ),
        (b"\n\nsecret\n", "a file whose first line is the password"),
    ],
    ids=["not-utf8", "nul", "empty-first-line"],
)
def test_a_binary_password_file_is_one_line(tmp_path: Path, content: bytes, expected: str) -> None:
    path = tmp_path / "password"
    path.write_bytes(content)
    for command in (
        ["agents", "serve", "--xmpp", "127.0.0.1:9"],
        ["solve-target", "--task", "1", "--runtime", "spade", "--xmpp", "127.0.0.1:9"],
    ):
        done = run(*command, "--password-file", str(path))
        assert one_error(done) == f"invalid --password-file: '{path}'; expected {expected}"


# --- item 17: output files keep their mode, follow the umask, and are never an input -------


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_an_existing_file_keeps_its_mode_and_a_new_one_follows_the_umask(tmp_path: Path) -> None:
    kept = tmp_path / "kept.jsonl"
    kept.write_text("old\n")
    kept.chmod(0o600)
    linked = tmp_path / "linked.jsonl"
    linked.symlink_to(kept)
    for path, umask in ((kept, None), (linked, None), (tmp_path / "new077.jsonl", 0o077)):
        done = run("solve-target", "--task", "1", "--trace", str(path), umask=umask)
        assert done.returncode == 0, done.stderr
    assert _mode(kept) == 0o600 and linked.is_symlink()
    assert _mode(tmp_path / "new077.jsonl") == 0o600
    done = run("solve-target", "--task", "1", "--trace", str(tmp_path / "new027"), umask=0o027)
    assert done.returncode == 0, done.stderr
    assert _mode(tmp_path / "new027") == 0o640
    assert json.loads(kept.read_text().splitlines()[0])["performative"] == "INFORM"


def test_atomic_write_keeps_a_mode_with_execute_and_group_bits(tmp_path: Path) -> None:
    path = tmp_path / "script"
    path.write_text("old")
    path.chmod(0o750)
    with atomic_write(path) as stream:
        stream.write("new")
    assert path.read_text() == "new" and _mode(path) == 0o750


def test_a_set_user_id_bit_is_not_kept_over_new_contents(tmp_path: Path) -> None:
    path = tmp_path / "tool"
    path.write_text("old")
    path.chmod(0o4755)
    with atomic_write(path) as stream:
        stream.write("new")
    assert _mode(path) == 0o755


def test_the_umask_is_read_without_being_changed_under_threads(tmp_path: Path) -> None:
    """Many threads writing new files at once: each gets the umask's mode, the umask stays."""
    previous = os.umask(0o027)
    try:

        def write(index: int) -> None:
            with atomic_write(tmp_path / f"f{index}") as stream:
                stream.write("x")

        threads = [threading.Thread(target=write, args=(i,)) for i in range(16)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        assert os.umask(0o027) == 0o027
    finally:
        os.umask(previous)
    assert {_mode(tmp_path / f"f{i}") for i in range(16)} == {0o640}


def test_an_output_over_the_scene_is_refused_before_any_work(tmp_path: Path) -> None:
    room = tmp_path / "room.toml"
    text = '[[box]]\nname = "wall"\nsize = [100, 100, 100]\nposition = [3000, 3000, 0]\n'
    room.write_text(text)
    done = run("solve-target", "--task", "1", "--trace", str(room), "--scene", str(room))
    assert one_error(done) == (
        f"invalid --trace: '{room}'; expected a file other than the --scene input "
        "(it would be overwritten)"
    )
    assert room.read_text() == text


def test_html_over_the_urdf_is_refused_through_a_link_or_a_hard_link(tmp_path: Path) -> None:
    bundled = bundled_path("robuter_ulm")
    assert bundled is not None
    urdf = tmp_path / "robot.urdf"
    urdf.write_bytes(bundled.read_bytes())
    (tmp_path / "link.urdf").symlink_to(urdf)
    os.link(urdf, tmp_path / "hard.urdf")
    for output in ("robot.urdf", "link.urdf", "hard.urdf"):
        path = tmp_path / output
        done = run("solve-target", "--robot", str(urdf), "--task", "1", "--html", str(path))
        assert one_error(done) == (
            f"invalid --html: '{path}'; expected a file other than the robot's URDF input "
            "(it would be overwritten)"
        )
    assert urdf.read_bytes() == bundled.read_bytes()


def test_two_outputs_of_one_file_are_refused(tmp_path: Path) -> None:
    out = tmp_path / "x.out"
    done = run("solve-target", "--task", "1", "--trace", str(out), "--html", str(out))
    assert one_error(done) == (
        f"invalid --html: '{out}'; expected a file other than the --trace output"
    )
    assert not out.exists()
    trace = _trace(tmp_path, [INFORM])
    before = trace.read_text()
    done = run("trace-diagram", str(trace), "--png", str(trace))
    assert one_error(done) == (
        f"invalid --png: '{trace}'; expected a file other than the trace file input "
        "(it would be overwritten)"
    )
    assert trace.read_text() == before


def test_devices_and_stdout_may_be_named_twice(tmp_path: Path) -> None:
    check_apart({"--trace": "/dev/null", "--html": "/dev/null"}, {"--scene": None})
    check_apart({"--trace": "-", "--html": "-"}, {})
    with pytest.raises(InvalidInput, match="other than the --trace output"):
        check_apart({"--trace": tmp_path / "a", "--html": tmp_path / "." / "a"}, {})


def test_view_html_over_its_urdf_or_scene_is_refused(tmp_path: Path) -> None:
    bundled = bundled_path("robuter_ulm")
    assert bundled is not None
    urdf = tmp_path / "robot.urdf"
    urdf.write_bytes(bundled.read_bytes())
    room = tmp_path / "room.toml"
    room.write_text('[[box]]\nname = "wall"\nsize = [100, 100, 100]\nposition = [3000, 3000, 0]\n')
    done = run("view", str(urdf), "--html", str(urdf))
    assert one_error(done) == (
        f"invalid --html: '{urdf}'; expected a file other than the robot's URDF input "
        "(it would be overwritten)"
    )
    done = run("view", "robuter_ulm", "--scene", str(room), "--html", str(room))
    assert one_error(done) == (
        f"invalid --html: '{room}'; expected a file other than the --scene input "
        "(it would be overwritten)"
    )
    assert urdf.read_bytes() == bundled.read_bytes() and room.read_text().startswith("[[box]]")


def test_a_study_file_inside_out_that_the_study_would_overwrite_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    config = out / "tables.md"
    config.write_text("footsteps = [10]\n")
    done = run("study", "--config", str(config), "--out", str(out))
    assert one_error(done) == (
        f"invalid --out's tables.md: '{config}'; expected a file other than the --config input "
        "(it would be overwritten)"
    )
    assert config.read_text() == "footsteps = [10]\n" and sorted(out.iterdir()) == [config]


def test_a_name_with_mathtext_draws_in_a_png(tmp_path: Path) -> None:
    """'$' in an agent's name starts no mathtext (an unclosed one could not be drawn)."""
    trace = _trace(tmp_path, [{**INFORM, "receiver": "$\\frac{x$"}])
    png = tmp_path / "t.png"
    done = run("trace-diagram", str(trace), "--png", str(png))
    assert done.returncode == 0, done.stderr[-2000:]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dev_stdout_on_a_pipe_is_written_directly() -> None:
    """/dev/stdout on a pipe is a link to no path (pipe:[N]): written where it is."""
    done = run("solve-target", "--task", "3", "--footsteps", "exact", "--trace", "/dev/stdout")
    assert done.returncode == 0, done.stderr[-2000:]
    records = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert records and records[0]["performative"] == "INFORM"
    assert "target reached" in done.stdout
