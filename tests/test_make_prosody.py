"""``make prosody`` installs Debian's Prosody without starting it, and kills nothing.

The target runs for real (``make prosody``) in a sandbox: a PATH of its own where
``prosody`` is not found, ``apt-get``, ``invoke-rc.d`` and every process killer are
stand-ins that record how they were called, and the policy-rc.d path in a temporary folder
(``POLICY_RC_D``). The stand-in ``apt-get install`` asks the policy, as dpkg's maintainer
scripts do (``policy-rc.d prosody start``), whether it may start the service.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Programs the target may use, linked into the sandbox's PATH from the system's.
TOOLS = ("sh", "cat", "chmod", "rm", "id", "printf", "test", "[")
#: Stand-ins: each appends its name and arguments to the log.
STANDINS = ("pkill", "killall", "kill", "pgrep", "systemctl", "service", "invoke-rc.d")
APT_GET = """#!/bin/sh
echo "apt-get $*" >> "$LOG"
case "$*" in
  *install*)
    if [ -x "$POLICY" ]; then "$POLICY" prosody start; echo "policy says $?" >> "$LOG";
    else echo "no policy" >> "$LOG"; fi ;;
esac
exit 0
"""


@pytest.fixture
def sandbox(tmp_path: Path) -> dict[str, Path]:
    if os.geteuid() != 0:
        pytest.skip("the target installs only as root")
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    for tool in TOOLS:
        found = shutil.which(tool)
        if found is not None:
            (bin_ / tool).symlink_to(found)
    log = tmp_path / "log"
    for name in STANDINS:
        stand_in = bin_ / name
        stand_in.write_text(f'#!/bin/sh\necho "{name} $*" >> "$LOG"\nexit 0\n')
        stand_in.chmod(0o755)
    (bin_ / "apt-get").write_text(APT_GET)
    (bin_ / "apt-get").chmod(0o755)
    return {"bin": bin_, "log": log, "policy": tmp_path / "policy-rc.d"}


def _make(sandbox: dict[str, Path]) -> subprocess.CompletedProcess[str]:
    env = {
        "PATH": str(sandbox["bin"]),
        "LOG": str(sandbox["log"]),
        "POLICY": str(sandbox["policy"]),
        "HOME": os.environ.get("HOME", "/root"),
    }
    make = shutil.which("make")
    assert make is not None
    return subprocess.run(
        [make, "--no-print-directory", "-C", str(ROOT), "prosody",
         f"POLICY_RC_D={sandbox['policy']}", "SHELL=" + str(sandbox["bin"] / "sh")],
        env=env, capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip


def test_the_install_starts_no_service_and_kills_nothing(sandbox) -> None:
    done = _make(sandbox)
    assert done.returncode == 0, done.stderr
    assert sandbox["log"].read_text().splitlines() == [
        "apt-get update -qq",
        "apt-get install -y -qq prosody",
        "policy says 101",  # during the install, every service start is refused
    ]
    assert not sandbox["policy"].exists()  # and the policy is gone after it


def test_a_policy_of_the_machines_own_is_kept_and_the_service_stopped_by_name(sandbox) -> None:
    own = "#!/bin/sh\n# the machine's own policy\nexit 0\n"
    sandbox["policy"].write_text(own)
    sandbox["policy"].chmod(0o755)
    done = _make(sandbox)
    assert done.returncode == 0, done.stderr
    assert sandbox["log"].read_text().splitlines() == [
        "apt-get update -qq",
        "apt-get install -y -qq prosody",
        "policy says 0",
        "invoke-rc.d prosody stop",  # the package's own service, by its name
    ]
    assert sandbox["policy"].read_text() == own


def test_a_failed_install_leaves_no_policy_behind(sandbox) -> None:
    (sandbox["bin"] / "apt-get").write_text('#!/bin/sh\necho "apt-get $*" >> "$LOG"\nexit 100\n')
    done = _make(sandbox)
    assert done.returncode != 0
    assert not sandbox["policy"].exists()
    assert "pkill" not in sandbox["log"].read_text()
