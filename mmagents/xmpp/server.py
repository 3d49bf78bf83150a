"""An XMPP server for a solve: the embedded one (pyjabber) on a free 127.0.0.1 port.

    with EmbeddedServer() as server:
        server.address, server.password   # "127.0.0.1:PORT", a random password

The server runs in a process of its own (``python -P -m mmagents.xmpp._server``), listening
on 127.0.0.1 only (or the one address asked for), its accounts in a file of its run folder,
and certificates made for the run there; the accounts' password is random per run
unless given, and only it can create an account. The process and its folder go when the
server stops, and with the command that started it, however that ends
(:mod:`mmagents.foundation.children`). :func:`parse_address` and :func:`check_reachable`
serve servers
given as ``HOST:PORT``.
"""

from __future__ import annotations

import secrets
import socket
import sys
import tempfile
import time
from contextlib import AbstractContextManager

from mmagents.foundation.children import Child
from mmagents.foundation.errors import PlatformUnreachable
from mmagents.xmpp.tls import CA_CERTIFICATE

#: How long the embedded server may take to start [s].
START_TIMEOUT_S = 30.0
#: The module the server process runs.
SERVER_MODULE = "mmagents.xmpp._server"
#: The environment variable holding the accounts' password (the platform's), on every side.
PASSWORD_VARIABLE = "MMAGENTS_XMPP_PASSWORD"


def parse_address(address: str) -> tuple[str, int]:
    """``HOST:PORT`` as (host, port).

    Raises:
        InvalidInput: not of that form.
    """
    from mmagents.foundation.errors import InvalidInput

    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise InvalidInput("xmpp", address, "HOST:PORT, e.g. 127.0.0.1:5222")
    if ":" in host:  # an IPv6 address: an XMPP domain cannot be one
        raise InvalidInput(
            "xmpp", address, "HOST:PORT with a host name or an IPv4 address (not IPv6)"
        )
    return host, int(port)


def check_reachable(address: str, timeout: float = 3.0) -> None:
    """Raise :class:`~mmagents.foundation.errors.PlatformUnreachable` unless it listens."""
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


def check_can_listen(host: str, port: int) -> None:
    """Check that a server can listen on ``host``:``port`` now (nothing else listens there).

    Raises:
        InvalidInput: the port is taken (another program listens there), or ``host`` is no
            address of this machine.
    """
    import errno

    from mmagents.foundation.errors import InvalidInput

    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0][0]
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            # As servers bind: a port whose old connections wait out TIME_WAIT is free.
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            probe.bind((host, port))
    except OSError as exc:
        why = exc.strerror or str(exc)
        if exc.errno == errno.EADDRINUSE:
            raise InvalidInput(
                "port", port, f"a free port: another program listens on {host}:{port} ({why})"
            ) from None
        expected = f"an address of this machine to listen on ({why})"
        raise InvalidInput("host", host, expected) from None


class RunServer(AbstractContextManager["RunServer"]):
    """An XMPP server process of one run, stopped with its run folder; a ``with`` block.

    Subclasses start their :class:`~mmagents.foundation.children.Child` with ``_start()``, which
    waits until it listens. Its certificate is signed by an authority made for the run,
    whose certificate ``ca_file`` is what clients check the server with (``--ca``).

    Args:
        port: its client port; default a free one.
        host: the one address it listens on.
        password: the platform's password (the only one that can create an account);
            default a random one.
    """

    #: How the server is named when it stops before it listens.
    label = "the server"

    def __init__(
        self, port: int | None = None, host: str = "127.0.0.1", password: str | None = None
    ) -> None:
        self.port = port or free_port()
        self.host = host
        self.address = f"{host}:{self.port}"
        check_can_listen(host, self.port)  # else it would fail (pyjabber) or run deaf (Prosody)
        self.password = password or secrets.token_urlsafe(24)
        self._stderr = tempfile.TemporaryFile()

    def _start(self, child: Child) -> None:
        """Keep ``child`` and wait until it listens; stop it if it does not."""
        self._child = child
        self.process = child.process
        self.folder = child.folder
        #: The run's CA certificate (written before the server listens, gone when it stops).
        self.ca_file = self.folder / "certs" / CA_CERTIFICATE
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
                raise PlatformUnreachable(self.address, f"{self.label} stopped: {why}")
            try:
                socket.create_connection((self.host, self.port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise PlatformUnreachable(self.address, f"not listening after {START_TIMEOUT_S:g} s")

    def wait(self) -> int:
        """Wait for the server to stop on its own; its exit code."""
        return self.process.wait()

    def stop(self) -> None:
        """Stop the server and remove its run folder."""
        self._child.stop()
        self._stderr.close()

    def __exit__(self, *_exc: object) -> None:
        self.stop()


class EmbeddedServer(RunServer):
    """pyjabber for the life of the ``with`` block (or until its ``stop()``).

    Its arguments are :class:`RunServer`'s.
    """

    label = "the embedded server"

    def __init__(
        self, port: int | None = None, host: str = "127.0.0.1", password: str | None = None
    ) -> None:
        super().__init__(port, host, password)
        self.server_port = free_port()
        command = [sys.executable, "-P", "-m", SERVER_MODULE, "--port", str(self.port)]
        command += ["--server-port", str(self.server_port), "--host", host]
        self._start(
            Child(
                [*command, "--folder", "{folder}"],
                prefix="mmagents-xmpp-",
                env={PASSWORD_VARIABLE: self.password},
                stderr=self._stderr,
            )
        )
