"""The platform's password goes only to an XMPP server whose certificate is trusted.

A fake XMPP server on 127.0.0.1 (a thread of this process) speaks just enough of RFC 6120
to be logged into: STARTTLS, in-band registration (XEP-0077), SASL PLAIN, resource binding.
It records every byte it receives, and apart those received after the TLS handshake. With a
certificate the client does not trust (self-signed, or for another name), or with no TLS at
all, the client must send nothing after the handshake, never the password, and fail with one
line (exit 2 in the CLI); with the right CA file it logs in. The real servers (embedded,
Prosody) run with verification on in tests/test_spade.py and tests/test_prosody.py.
"""

from __future__ import annotations

import datetime
import ipaddress
import os
import signal
import socket
import ssl
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
from collections import deque
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.conftest import need_spade, run_cli

need_spade()

from mmagents import Robot, paper_task, solve  # noqa: E402
from mmagents.foundation.errors import InvalidInput, PlatformUnreachable  # noqa: E402
from mmagents.xmpp import peer as peers  # noqa: E402
from mmagents.xmpp.server import PASSWORD_VARIABLE, EmbeddedServer  # noqa: E402
from mmagents.xmpp.tls import CA_FILE_LIMIT, Trust  # noqa: E402

PASSWORD = "the-platforms-secret-8f3a1c"
STREAM = "http://etherx.jabber.org/streams"
TLS_NS = "urn:ietf:params:xml:ns:xmpp-tls"
SASL_NS = "urn:ietf:params:xml:ns:xmpp-sasl"
HEADER = (
    "<?xml version='1.0'?><stream:stream xmlns='jabber:client' "
    f"xmlns:stream='{STREAM}' id='fake{{n}}' from='127.0.0.1' version='1.0'>"
)
LOGIN_FEATURES = (
    "<stream:features><mechanisms xmlns='urn:ietf:params:xml:ns:xmpp-sasl'>"
    "<mechanism>PLAIN</mechanism></mechanisms>"
    "<register xmlns='http://jabber.org/features/iq-register'/></stream:features>"
)


# --- certificates ------------------------------------------------------------------------


def _key():
    from cryptography.hazmat.primitives.asymmetric import ec

    return ec.generate_private_key(ec.SECP256R1())


def _certificate(subject_key, name: str, issuer_key=None, issuer: str | None = None, ca=False):
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.x509.oid import NameOID

    now = datetime.datetime.now(datetime.UTC)
    try:
        alternative: x509.GeneralName = x509.IPAddress(ipaddress.ip_address(name))
    except ValueError:
        alternative = x509.DNSName(name)
    builder = (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
        .issuer_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, issuer or name)]))
        .public_key(subject_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - datetime.timedelta(minutes=5))
        .not_valid_after(now + datetime.timedelta(days=1))
        .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True)
    )
    if not ca:
        builder = builder.add_extension(x509.SubjectAlternativeName([alternative]), critical=False)
    return builder.sign(issuer_key or subject_key, hashes.SHA256())


def _write(folder: Path, stem: str, key, certificate) -> tuple[Path, Path]:
    from cryptography.hazmat.primitives import serialization

    key_file, certificate_file = folder / f"{stem}.key", folder / f"{stem}.crt"
    key_file.write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    certificate_file.write_bytes(certificate.public_bytes(serialization.Encoding.PEM))
    return key_file, certificate_file


@pytest.fixture(scope="module")
def certificates(tmp_path_factory) -> dict[str, Path]:
    """A test CA; servers' keys and certificates: signed by it for 127.0.0.1 and for
    another name, and one self-signed for another name."""
    folder = tmp_path_factory.mktemp("certs")
    ca_key = _key()
    _, ca = _write(folder, "ca", ca_key, _certificate(ca_key, "test CA", ca=True))
    made = {"ca": ca}
    for stem, name, signed in (
        ("right", "127.0.0.1", True),
        ("wrong_name", "other.example", True),
        ("self_signed", "other.example", False),
    ):
        key = _key()
        issued = _certificate(key, name, ca_key if signed else None, "test CA" if signed else None)
        made[f"{stem}.key"], made[f"{stem}.crt"] = _write(folder, stem, key, issued)
    password_file = folder / "password"
    password_file.write_text(PASSWORD + "\n")
    made["password"] = password_file
    return made


# --- the fake server ---------------------------------------------------------------------


class _Stream:
    """Top-level elements of an XML stream read from a socket, every byte recorded as it
    arrives in each of ``records``."""

    def __init__(self, connection: socket.socket, *records: bytearray) -> None:
        self.connection, self.records = connection, records
        self.restart()

    def restart(self) -> None:
        self.parser = ET.XMLPullParser(("start", "end"))
        self.depth = 0
        self.pending: deque[tuple[str, ET.Element]] = deque()

    def next(self) -> tuple[str, ET.Element]:
        while not self.pending:
            data = self.connection.recv(65536)
            if not data:
                raise EOFError
            for record in self.records:
                record.extend(data)
            self.parser.feed(data)
            for event, element in self.parser.read_events():
                if event == "start":
                    self.depth += 1
                    if self.depth == 1:
                        self.pending.append(("header", element))
                else:
                    self.depth -= 1
                    if self.depth == 1:
                        self.pending.append(("stanza", element))
        return self.pending.popleft()

    def send(self, text: str) -> None:
        self.connection.sendall(text.encode())


class FakeServer:
    """A fake XMPP server: STARTTLS with the given certificate (or no TLS at all).

    Attributes:
        received: every byte received, on every connection.
        after_tls: the bytes received after a TLS handshake completed.
        handshakes: how many TLS handshakes completed; failures: why the others failed.
        logged_in: how many clients bound a resource (a session).
    """

    def __init__(self, key: Path | None, certificate: Path | None) -> None:
        self.context: ssl.SSLContext | None = None
        if key is not None and certificate is not None:
            self.context = ssl.SSLContext(ssl.PROTOCOL_TLS_SERVER)
            self.context.load_cert_chain(certificate, key)
        self.listener = socket.create_server(("127.0.0.1", 0))
        self.port = self.listener.getsockname()[1]
        self.address = f"127.0.0.1:{self.port}"
        self.received, self.after_tls = bytearray(), bytearray()
        self.handshakes, self.logged_in, self.failures = 0, 0, []
        self._connections: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def close(self) -> None:
        self.listener.close()
        for connection in self._connections:
            try:
                connection.close()
            except OSError:
                pass

    def _accept(self) -> None:
        while True:
            try:
                connection, _ = self.listener.accept()
            except OSError:
                return
            self._connections.append(connection)
            threading.Thread(target=self._serve, args=(connection,), daemon=True).start()

    def _serve(self, connection: socket.socket) -> None:
        connection.settimeout(60)
        try:
            self._talk(connection)
        except (EOFError, OSError, ET.ParseError):
            pass

    def _talk(self, connection: socket.socket) -> None:
        stream = _Stream(connection, self.received)
        stream.next()  # the client's stream header
        stream.send(HEADER.format(n=1))
        if self.context is None:  # no TLS offered: straight to registration and SASL
            stream.send(LOGIN_FEATURES)
        else:
            stream.send(
                f"<stream:features><starttls xmlns='{TLS_NS}'><required/></starttls>"
                "</stream:features>"
            )
            _, element = stream.next()
            assert element.tag == f"{{{TLS_NS}}}starttls", element.tag
            stream.send(f"<proceed xmlns='{TLS_NS}'/>")
            try:
                secure = self.context.wrap_socket(connection, server_side=True)
            except (ssl.SSLError, OSError) as exc:
                self.failures.append(str(exc))
                return
            self.handshakes += 1
            self._log_in(_Stream(secure, self.received, self.after_tls))
            return
        self._log_in(stream, headed=True)

    def _log_in(self, stream: _Stream, headed: bool = False) -> None:
        """Registration, SASL PLAIN, binding: whatever the client asks, in any order."""
        if not headed:
            stream.next()  # the new stream header after TLS
            stream.send(HEADER.format(n=2) + LOGIN_FEATURES)
        while True:
            kind, element = stream.next()
            if kind == "header":
                stream.send(
                    HEADER.format(n=3) + "<stream:features><bind "
                    "xmlns='urn:ietf:params:xml:ns:xmpp-bind'/></stream:features>"
                )
                continue
            tag, ident = element.tag, element.get("id", "")
            if tag == f"{{{SASL_NS}}}auth":
                stream.send(f"<success xmlns='{SASL_NS}'/>")
                stream.restart()
            elif tag == "{jabber:client}iq" and element.get("type") == "get":
                query = element.find("{jabber:iq:register}query")
                inner = "<username/><password/>" if query is not None else ""
                stream.send(
                    f"<iq type='result' id='{ident}'><query xmlns='jabber:iq:register'>"
                    f"{inner}</query></iq>"
                    if query is not None
                    else f"<iq type='result' id='{ident}'/>"
                )
            elif tag == "{jabber:client}iq" and element.get("type") == "set":
                bind = element.find("{urn:ietf:params:xml:ns:xmpp-bind}bind")
                if bind is None:
                    stream.send(f"<iq type='result' id='{ident}'/>")
                else:
                    stream.send(
                        f"<iq type='result' id='{ident}'><bind "
                        "xmlns='urn:ietf:params:xml:ns:xmpp-bind'>"
                        "<jid>robuter_ulm.base@127.0.0.1/fake</jid></bind></iq>"
                    )
                    self.logged_in += 1


@pytest.fixture
def fake(request, certificates) -> Iterator[FakeServer]:
    kind = request.param
    if kind == "no_tls":
        server = FakeServer(None, None)
    else:
        server = FakeServer(certificates[f"{kind}.key"], certificates[f"{kind}.crt"])
    try:
        yield server
    finally:
        server.close()


def _no_password_reached(server: FakeServer) -> None:
    received = bytes(server.received)
    assert PASSWORD.encode() not in received
    assert b"jabber:iq:register" not in received and b"<auth" not in received
    assert bytes(server.after_tls) == b""  # the client sent nothing once TLS was up


def _serve(server: FakeServer, certificates, *options: str) -> subprocess.Popen[str]:
    command = [sys.executable, "-m", "mmagents", "agents", "serve", "--xmpp", server.address]
    command += ["--agent", "base", "--password-file", str(certificates["password"]), *options]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


# --- an untrusted server gets nothing ----------------------------------------------------

UNTRUSTED = "its certificate is not trusted"


@pytest.mark.parametrize("fake", ["self_signed"], indirect=True)
def test_agents_serve_gives_a_self_signed_server_no_password(fake, certificates) -> None:
    done = run_cli(
        "agents", "serve", "--xmpp", fake.address, "--agent", "base",
        "--password-file", str(certificates["password"]), timeout=120,
    )  # fmt: skip
    _no_password_reached(fake)  # first: what matters is what the server got
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.splitlines() == [
        f"error: cannot reach the XMPP server at {fake.address}: {UNTRUSTED} (self-signed "
        "certificate); give its CA certificate with --ca FILE (or --insecure)"
    ]
    assert fake.failures and fake.handshakes == 0


@pytest.mark.parametrize("fake", ["self_signed"], indirect=True)
@pytest.mark.parametrize("remote", [False, True])
def test_solve_target_gives_a_self_signed_server_no_password(fake, certificates, remote) -> None:
    args = ["solve-target", "--task", "3", "--runtime", "spade", "--xmpp", fake.address]
    args += ["--password-file", str(certificates["password"])]
    done = run_cli(*args, *(["--remote-agents"] if remote else []), timeout=120)
    _no_password_reached(fake)  # first: what matters is what the server got
    assert done.returncode == 2, done.stdout + done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"error: cannot reach the XMPP server at {fake.address}: {UNTRUSTED}")


@pytest.mark.parametrize("fake", ["wrong_name"], indirect=True)
def test_a_trusted_ca_does_not_vouch_for_another_name(fake, certificates) -> None:
    """The chain is the CA's, the certificate names other.example, not 127.0.0.1."""
    ca = certificates["ca"]
    done = run_cli(
        "agents", "serve", "--xmpp", fake.address, "--agent", "base", "--ca", str(ca),
        "--password-file", str(certificates["password"]), timeout=120,
    )  # fmt: skip
    _no_password_reached(fake)  # first: what matters is what the server got
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.splitlines() == [
        f"error: cannot reach the XMPP server at {fake.address}: {UNTRUSTED} (IP address "
        f"mismatch, certificate is not valid for '127.0.0.1'); checked with the system's CAs "
        f"and {ca}"
    ]


@pytest.mark.parametrize("fake", ["no_tls"], indirect=True)
def test_a_server_that_offers_no_tls_gets_no_password(fake, certificates) -> None:
    done = run_cli(
        "agents", "serve", "--xmpp", fake.address, "--agent", "base",
        "--password-file", str(certificates["password"]), timeout=120,
    )  # fmt: skip
    _no_password_reached(fake)  # first: what matters is what the server got
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.splitlines() == [
        f"error: cannot reach the XMPP server at {fake.address}: it offers no TLS (STARTTLS): "
        "the password is not sent in clear"
    ]


@pytest.mark.parametrize("fake", ["self_signed"], indirect=True)
def test_the_python_api_refuses_an_untrusted_server(fake, certificates, robuter: Robot) -> None:
    task = paper_task(3)
    with pytest.raises(PlatformUnreachable, match=UNTRUSTED):
        solve(robuter, task.target, runtime="spade", xmpp=fake.address, password=PASSWORD)
    with pytest.raises(
        PlatformUnreachable, match=f"{UNTRUSTED} .self-signed certificate.; checked"
    ):
        solve(
            robuter, task.target, runtime="spade", xmpp=fake.address, password=PASSWORD,
            ca=certificates["ca"], remote_agents=True,
        )  # fmt: skip
    _no_password_reached(fake)


# --- the right CA: it logs in ------------------------------------------------------------


@pytest.mark.parametrize("fake", ["right"], indirect=True)
def test_with_the_right_ca_the_client_logs_in(fake, certificates) -> None:
    served = _serve(fake, certificates, "--ca", str(certificates["ca"]))
    try:
        assert served.stdout is not None
        line = served.stdout.readline()
        assert line.startswith("serving 1 agents on"), line + served.stderr.read()  # type: ignore[union-attr]
    finally:
        served.send_signal(signal.SIGTERM)
        served.wait(timeout=30)
    assert fake.handshakes == 1 and fake.logged_in == 1 and not fake.failures
    assert PASSWORD.encode() in bytes(fake.after_tls)  # the trusted server got it, over TLS
    peer = peers.run(
        peers.start_peer(
            "robuter_ulm.base@127.0.0.1", PASSWORD, fake.port, print, Trust.of(certificates["ca"])
        )
    )
    peers.run(peer.stop())
    assert fake.logged_in == 2


@pytest.mark.parametrize("fake", ["self_signed"], indirect=True)
def test_insecure_is_an_explicit_warned_opt_out(fake, certificates) -> None:
    served = _serve(fake, certificates, "--insecure")
    try:
        assert served.stdout is not None and served.stderr is not None
        line = served.stdout.readline()
        assert line.startswith("serving 1 agents on"), line
    finally:
        served.send_signal(signal.SIGTERM)
        served.wait(timeout=30)
    warning = served.stderr.read().splitlines()
    assert warning[0] == (
        "warning: insecure: the XMPP server's certificate is not checked; the platform's "
        "password goes to whatever server answers at that address"
    )
    assert fake.handshakes == 1 and PASSWORD.encode() in bytes(fake.after_tls)


# --- the real servers: the CA agents server writes --------------------------------------


def test_agents_server_writes_its_ca_and_clients_use_it(tmp_path: Path, certificates) -> None:
    from mmagents.xmpp.server import free_port

    port, ca = free_port(), tmp_path / "ca.pem"
    env = {**os.environ, PASSWORD_VARIABLE: PASSWORD}
    command = [sys.executable, "-m", "mmagents", "agents", "server", "--port", str(port)]
    server = subprocess.Popen(
        [*command, "--ca-out", str(ca)], stdout=subprocess.PIPE, text=True, env=env
    )
    try:
        assert server.stdout is not None
        assert server.stdout.readline() == f"XMPP server on 127.0.0.1:{port} (Ctrl-C stops)\n"
        assert server.stdout.readline() == f"its CA certificate: {ca} (clients: --ca {ca})\n"
        assert ca.read_text().startswith("-----BEGIN CERTIFICATE-----")
        address = f"127.0.0.1:{port}"
        refused = run_cli(
            "agents", "serve", "--xmpp", address, "--agent", "base",
            "--password-file", str(certificates["password"]), timeout=120,
        )  # fmt: skip
        assert refused.returncode == 2
        assert refused.stderr.splitlines() == [
            f"error: cannot reach the XMPP server at {address}: {UNTRUSTED} (unable to get "
            "local issuer certificate); give its CA certificate with --ca FILE (or --insecure)"
        ]
        done = run_cli(
            "solve-target", "--task", "3", "--footsteps", "exact", "--runtime", "spade",
            "--xmpp", address, "--ca", str(ca), "--password-file", str(certificates["password"]),
            timeout=300,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert done.stdout.startswith("robuter_ulm: target reached\n")
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=30)


def test_the_default_ca_path_is_printed_and_removed_with_the_run(tmp_path: Path) -> None:
    from mmagents.xmpp.server import free_port

    port = free_port()
    env = {**os.environ, PASSWORD_VARIABLE: PASSWORD, "TMPDIR": str(tmp_path)}
    command = [sys.executable, "-m", "mmagents", "agents", "server", "--port", str(port)]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert server.stdout is not None
        server.stdout.readline()
        line = server.stdout.readline()
        path = Path(line.split(": ", 1)[1].split(" (")[0])
        assert path.parent.parent.parent == tmp_path and path.name == "ca.crt", line
        assert path.read_text().startswith("-----BEGIN CERTIFICATE-----")
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=30)
    assert not path.exists()


def test_an_embedded_server_per_solve_is_checked_with_its_own_ca() -> None:
    with EmbeddedServer() as server:
        trust = Trust.of(server.ca_file)
        peer = peers.run(
            peers.start_peer("own@127.0.0.1", server.password, server.port, print, trust)
        )
        peers.run(peer.stop())
        with pytest.raises(PlatformUnreachable, match=UNTRUSTED):  # the system's store alone
            peers.run(peers.start_peer("own@127.0.0.1", server.password, server.port, print))


# --- bad TLS options ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        (["--ca", "/dev/zero"], "invalid --ca: '/dev/zero'; expected a regular PEM file of at most 1048576 bytes (it is a character device, not a regular file)"),
        (["--ca", "/nonexistent.pem"], "invalid --ca: '/nonexistent.pem'; expected a regular PEM file of at most 1048576 bytes (no such file)"),
        (["--ca", "{password}"], "invalid --ca: '{password}'; expected a PEM file of CA certificates (none in it)"),
        (["--ca", "{big}"], "invalid --ca: '{big}'; expected a regular PEM file of at most 1048576 bytes (it has 1048577 bytes, more than the 1048576 allowed)"),
        (["--ca", "{ca}", "--insecure"], "invalid --ca: '{ca}'; expected a CA file or insecure, not both"),
    ],
)  # fmt: skip
def test_bad_tls_options_are_one_line_and_exit_2(certificates, options, expected) -> None:
    big = certificates["ca"].parent / "big.pem"
    big.write_bytes(certificates["ca"].read_bytes().ljust(CA_FILE_LIMIT + 1, b"\n"))
    values = {"password": str(certificates["password"]), "ca": str(certificates["ca"])}
    values["big"] = str(big)
    options = [option.format(**values) for option in options]
    for command in (
        ["agents", "serve", "--xmpp", "127.0.0.1:9"],
        ["solve-target", "--task", "3", "--runtime", "spade", "--xmpp", "127.0.0.1:9"],
    ):
        done = run_cli(*command, *options, "--password-file", values["password"], timeout=120)
        assert done.returncode == 2, done.stderr
        assert done.stderr.splitlines() == [f"error: {expected.format(**values)}"]


def test_a_ca_without_a_server_to_check_is_refused(certificates, robuter: Robot) -> None:
    ca = str(certificates["ca"])
    for runtime in ("local", "spade"):
        done = run_cli("solve-target", "--task", "3", "--runtime", runtime, "--ca", ca)
        assert done.returncode == 2
        (line,) = done.stderr.splitlines()
        assert line.startswith(f"error: invalid --ca: '{ca}'; expected "), line
    with pytest.raises(InvalidInput, match="insecure"):
        solve(robuter, paper_task(3).target, insecure=True)


def test_a_login_that_fails_every_attempt_says_each_reason_and_how_often(monkeypatch) -> None:
    """Every attempt's reason is in the error, once each with its count, in the order
    first seen: not only the last attempt's."""
    outcomes = iter(
        [TimeoutError(), TimeoutError(), ConnectionError("Error during the connection")] * 3
    )

    class Failing:
        refused = False

        def __init__(self, *_: object) -> None:
            pass

        async def start(self, auto_register: bool) -> None:
            raise next(outcomes)

        async def stop(self) -> None:
            pass

    monkeypatch.setattr(peers, "Peer", Failing)
    monkeypatch.setattr(peers, "RETRY_PAUSE_S", 0.0)
    monkeypatch.setattr(peers, "CONNECT_ATTEMPTS", 5)
    with pytest.raises(PlatformUnreachable) as raised:
        peers.run(peers.start_peer("a@127.0.0.1", PASSWORD, 5222, print))
    told = "a@127.0.0.1: no session within 3 s, 4 times; Error during the connection"
    assert str(raised.value) == f"cannot reach the XMPP server at 127.0.0.1:5222: {told}"


def test_a_stream_header_parsed_during_the_tls_upgrade_is_kept(monkeypatch) -> None:
    """The new stream header a client sends with its last handshake record is parsed while
    the server still upgrades: after the upgrade the parser holds it, through pyjabber's
    own reset and through its element queue's, which its upgrade's RESET asks for (the
    header was forgotten, and the client's next request dropped its connection)."""
    import asyncio

    from pyjabber.stream.negotiators.StreamNegotiator import StreamNegotiator
    from pyjabber.stream.QueueBridge import QueueBridge
    from pyjabber.stream.utils.Enums import Signal

    from mmagents.xmpp import _server

    class Parser:
        def __init__(self) -> None:
            self._stack = ["the stream before TLS"]

        def reset_stack(self) -> None:
            self._stack.clear()

    async def upgrade(negotiator, element) -> object:  # as pyjabber's: the header, its reset
        negotiator._parser._stack.append("the stream after TLS")
        negotiator._parser.reset_stack()
        return Signal.RESET

    class Negotiator:
        def __init__(self, transport, protocol, parser, bridge) -> None:
            self._parser = parser

        async def handle_open_stream(self, element) -> object:
            return await StreamNegotiator._handle_tls(self, element)  # type: ignore[arg-type]

    monkeypatch.setattr(StreamNegotiator, "_handle_tls", upgrade)
    _server._keep_the_stream_header()  # wraps it (monkeypatch puts pyjabber's back after)
    parser = Parser()

    async def feed_one() -> None:
        bridge = QueueBridge(None, None, parser, Negotiator, object)
        bridge.put("<starttls/>")
        feeding = asyncio.create_task(bridge.feed())
        for _ in range(20):
            await asyncio.sleep(0)
        feeding.cancel()

    asyncio.run(feed_one())
    assert parser._stack == ["the stream after TLS"]
