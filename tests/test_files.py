"""Output files: written atomically, through links, into FIFOs and devices, never replaced."""

from __future__ import annotations

import json
import os
import stat
import threading
from pathlib import Path

import pytest

from mmagents.foundation.errors import OutputError
from mmagents.foundation.files import atomic_write, unwritable
from tests.conftest import run_cli


def test_a_link_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    target, link = tmp_path / "real.txt", tmp_path / "link.txt"
    target.write_text("old")
    link.symlink_to(target)
    with atomic_write(link) as stream:
        stream.write("new")
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert target.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.txt", "real.txt"]


def test_a_dangling_link_writes_its_target(tmp_path: Path) -> None:
    link = tmp_path / "link.txt"
    link.symlink_to(tmp_path / "missing.txt")
    with atomic_write(link) as stream:
        stream.write("made")
    assert link.is_symlink() and (tmp_path / "missing.txt").read_text() == "made"


def test_a_fifo_is_written_where_it_is(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()))
    reader.start()
    with atomic_write(fifo) as stream:
        stream.write("through the pipe")
    reader.join(timeout=10)
    assert got == ["through the pipe"]
    assert stat.S_ISFIFO(fifo.stat().st_mode)


def test_a_full_device_is_one_error_and_stays_a_device() -> None:
    full = Path("/dev/full")
    if not full.exists():
        pytest.skip("no /dev/full on this system")
    with pytest.raises(OutputError, match="cannot write /dev/full: No space left on device"):
        with atomic_write(full) as stream:
            stream.write("x" * 100_000)
    assert stat.S_ISCHR(full.stat().st_mode)


def test_a_failed_write_leaves_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "kept.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(path) as stream:
        stream.write("half")
        raise RuntimeError("stopped")
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["kept.txt"]


def test_what_cannot_be_written_is_named_early(tmp_path: Path) -> None:
    assert unwritable(tmp_path) == "a file name, not a folder"
    assert unwritable(tmp_path / "no" / "file").startswith("a file in an existing folder")
    assert unwritable(tmp_path / ("a" * 300)).startswith("a path that can be written")
    assert unwritable("-") == unwritable(tmp_path / "new.txt") == ""


def test_the_cli_writes_a_trace_through_a_link_and_to_stdout(tmp_path: Path) -> None:
    real, link = tmp_path / "trace.jsonl", tmp_path / "link.jsonl"
    link.symlink_to(real)
    result = run_cli("solve-target", "--task", "1", "--max-iterations", "2", "--trace", str(link))
    assert result.returncode == 0, result.stderr
    assert link.is_symlink() and len(real.read_text().splitlines()) > 10
    out = run_cli("solve-target", "--task", "1", "--max-iterations", "1", "--trace", "-", "--json")
    lines = out.stdout.splitlines()
    records, summary = [json.loads(line) for line in lines[:-1]], json.loads(lines[-1])
    assert records[0]["performative"] == "INFORM" and summary["iterations"] == 1


def test_the_cli_says_a_full_device_in_one_line() -> None:
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full on this system")
    result = run_cli("solve-target", "--task", "1", "--max-iterations", "2", "--trace", "/dev/full")
    assert result.returncode == 2
    assert result.stderr == "error: cannot write /dev/full: No space left on device\n"
    assert "written" not in result.stdout
