"""An XMPP server for a solve: the embedded one (pyjabber) on a free 127.0.0.1 port.

    with EmbeddedServer() as server:
        server.address, server.password   # "127.0.0.1:PORT", a random password

The server runs in a process of its own (``python -P -m mmagents.xmpp._server``), listening
on 127.0.0.1 only, with an in-memory database and certificates made for the run in a
temporary folder; the accounts' password is random per run. :func:`parse_address` and
:func:`check_reachable` serve servers given as ``HOST:PORT``.
"""

from __future__ import annotations

import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mmagents.errors import PlatformUnreachable

#: How long the embedded server may take to start [s].
START_TIMEOUT_S = 30.0
#: The module the server process runs.
SERVER_MODULE = "mmagents.xmpp._server"


def parse_address(address: str) -> tuple[str, int]:
    """``HOST:PORT`` as (host, port).

    Raises:
        InvalidInput: not of that form.
    """
    from mmagents.errors import InvalidInput

    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InvalidInput("xmpp", address, "HOST:PORT, e.g. 127.0.0.1:5222")
    return host, int(port)


def check_reachable(address: str, timeout: float = 3.0) -> None:
    """Raise :class:`PlatformUnreachable` unless something accepts connections there."""
    host, port = parse_address(address)
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        raise PlatformUnreachable(address, exc.strerror or str(exc)) from None


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


class EmbeddedServer:
    """pyjabber on 127.0.0.1, for the life of the ``with`` block (or until :meth:`stop`)."""

    def __init__(self) -> None:
        self.port = free_port()
        self.server_port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.password = secrets.token_urlsafe(24)
        self._certs = Path(tempfile.mkdtemp(prefix="mmagents-xmpp-"))
        self._stderr = tempfile.TemporaryFile()
        command = [sys.executable, "-P", "-m", SERVER_MODULE, "--port", str(self.port)]
        command += ["--server-port", str(self.server_port), "--certs", str(self._certs)]
        self.process = subprocess.Popen(
            command, stdout=subprocess.DEVNULL, stderr=self._stderr, stdin=subprocess.DEVNULL
        )
        try:
            self._wait()
        except BaseException:
            self.stop()
            raise

    def _wait(self) -> None:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                self._stderr.seek(0)
                last = self._stderr.read().decode(errors="replace").strip().splitlines()
                why = last[-1] if last else f"exit code {self.process.returncode}"
                raise PlatformUnreachable(self.address, f"the embedded server stopped: {why}")
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise PlatformUnreachable(self.address, f"not listening after {START_TIMEOUT_S:g} s")

    def stop(self) -> None:
        """Stop the server and remove its certificates."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._stderr.close()
        shutil.rmtree(self._certs, ignore_errors=True)

    def __enter__(self) -> EmbeddedServer:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()
