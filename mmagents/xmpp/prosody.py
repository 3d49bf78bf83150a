"""Debian's Prosody as the platform's XMPP server, configured for one run.

    with ProsodyServer(password=secret) as server:
        server.address          # "127.0.0.1:PORT"

``apt-get install prosody`` (``make test`` installs it). The server runs from a run folder of
its own: its configuration, data (accounts) and certificate folder, a TLS key and
certificate made for the run (signed by a certificate authority of the run's, ``certs/ca.crt``,
what clients check it with), and a small module that lets only the platform's password
create an account (in-band registration, XEP-0077: anything else is refused, not-allowed).
It listens on 127.0.0.1 unless another address is asked for, with client-to-server TLS
required, no server-to-server, HTTP or components. It runs under
:func:`mmagents.foundation.children.guarded`, so it stops, and its folder goes, with the
command that
started it however that ends. :class:`ProsodyServer` has
:class:`~mmagents.xmpp.server.EmbeddedServer`'s face.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterable
from pathlib import Path

from mmagents.foundation.children import Child, guarded
from mmagents.foundation.errors import PlatformUnreachable
from mmagents.xmpp.server import RunServer, free_port
from mmagents.xmpp.tls import write_certificates

#: The Prosody program (Debian's package).
PROSODY = "prosody"
#: Lets only the platform's password create an account.
GATE_MODULE = """\
-- mmagents: in-band registration with the platform's password only.
local secret = module:get_option_string("mmagents_platform_password");
module:hook("user-registering", function (user)
\tif secret == nil or user.password ~= secret then
\t\tuser.allowed = false;
\t\tuser.error_type, user.error_condition = "cancel", "not-allowed";
\t\tuser.reason = "registration needs the platform's password";
\tend
end);
"""


def _lua(text: str) -> str:
    """``text`` as a Lua string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def configuration(folder: Path, host: str, port: int, password: str) -> str:
    """prosody.cfg.lua for a run in ``folder``: one virtual host, one client port."""
    certs = folder / "certs"
    certificate = _lua(str(certs / "server.crt"))
    return f"""\
-- Made by mmagents for one run; removed with it.
pidfile = {_lua(str(folder / "prosody.pid"))}
data_path = {_lua(str(folder / "data"))}
plugin_paths = {{ {_lua(str(folder / "plugins"))} }}
run_as_root = true
log = {{ warn = "*console" }}
interfaces = {{ {_lua(host)} }}
c2s_ports = {{ {port} }}
c2s_direct_tls_ports = {{ }}
s2s_ports = {{ }}
component_ports = {{ }}
http_ports = {{ }}
https_ports = {{ }}
modules_enabled = {{ "roster", "saslauth", "tls", "disco", "ping", "register", "mmagents_gate" }}
modules_disabled = {{ "s2s", "offline" }}
allow_registration = true
c2s_require_encryption = true
authentication = "internal_hashed"
storage = "internal"
-- Stanzas leave at once: with Nagle's algorithm on, a burst of small TLS records waits for
-- the peer's delayed ACK (measured: 66 ms a round of Task 3 with it, 25 ms without).
network_settings = {{ nagle = false; shutdown_deadline = 1 }}
mmagents_platform_password = {_lua(password)}
VirtualHost {_lua(host)}
    ssl = {{ key = {_lua(str(certs / "server.key"))}, certificate = {certificate} }}
"""


class ProsodyServer(RunServer):
    """Prosody for the life of the ``with`` block (or until its ``stop()``).

    Args:
        port: its client port; default a free one.
        host: the one address it listens on, and its XMPP domain.
        password: the platform's password (the only one that creates an account); default
            a random one.
        accounts: JIDs' local parts to create up front with the platform's password.

    Raises:
        PlatformUnreachable: Prosody is not installed, or did not start.
    """

    label = "Prosody"

    def __init__(
        self,
        port: int | None = None,
        host: str = "127.0.0.1",
        password: str | None = None,
        accounts: Iterable[str] = (),
    ) -> None:
        port = port or free_port()
        program = shutil.which(PROSODY)
        if program is None:
            raise PlatformUnreachable(
                f"{host}:{port}", "Prosody is not installed (apt-get install prosody)"
            )
        super().__init__(port, host, password)
        self._accounts = list(accounts)
        self._start(
            Child(
                guarded("{folder}", program, "--config", "{folder}/prosody.cfg.lua", "-F"),
                prefix="mmagents-prosody-",
                stdout=self._stderr,
                stderr=self._stderr,
                prepare=self._prepare,
            )
        )

    def _prepare(self, folder: Path) -> None:
        (folder / "data").mkdir()
        (folder / "plugins").mkdir()
        (folder / "plugins" / "mod_mmagents_gate.lua").write_text(GATE_MODULE)
        write_certificates(folder / "certs", self.host, "server.key", "server.crt")
        config = folder / "prosody.cfg.lua"
        config.touch(mode=0o600)
        config.write_text(configuration(folder, self.host, self.port, self.password))
        for account in self._accounts:
            subprocess.run(
                ["prosodyctl", "--config", str(config), "register", account, self.host],
                input=f"{self.password}\n{self.password}\n",
                text=True,
                capture_output=True,
                check=True,
                timeout=60,
            )


__all__ = ["GATE_MODULE", "ProsodyServer", "configuration"]
