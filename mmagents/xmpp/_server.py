"""The embedded XMPP server (pyjabber, as ``spade run`` starts it), on one address only.

    MMAGENTS_XMPP_PASSWORD=... python -P -m mmagents.xmpp._server --port P --server-port S \
        --folder DIR [--host H]

Differences from ``spade run --host H --memory``, each so that nothing reaches it but
through the one address asked for (127.0.0.1 by default): pyjabber also listens on the
host's LAN address, which is turned off here, and serves file uploads over HTTP (port 9090,
every interface), which is not started; its certificates go to ``DIR``, not into its
installed package, signed by a certificate authority made for this run (pyjabber would sign
with the one it ships, whose private key is public). The accounts are in a database file in
the run folder.
Registration is closed to strangers: an account is created (in-band, XEP-0077) only with
the platform's password, ``$MMAGENTS_XMPP_PASSWORD``; any other is refused (not-allowed).
Everything of the run lives in ``DIR`` (its certificates, and pyjabber's temporary folders,
``TMPDIR`` pointing there), which the server removes when it stops, on SIGTERM, SIGINT or
SIGHUP, or once its parent is gone (:func:`mmagents.children.guard`).
``MMAGENTS_XMPP_LOG=DEBUG`` in the environment shows its log on stderr.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from mmagents.children import guard
from mmagents.xmpp.server import PASSWORD_VARIABLE


def _make_authority(folder: Path) -> None:
    """A certificate authority for this run only: ca_key.pem and ca_cert.pem in ``folder``."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import rsa
    from cryptography.x509.oid import NameOID

    key = rsa.generate_private_key(public_exponent=65537, key_size=2048)
    name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "mmagents embedded XMPP server")])
    now = datetime.datetime.now(datetime.UTC)
    certificate = (
        x509.CertificateBuilder()
        .subject_name(name)
        .issuer_name(name)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now)
        .not_valid_after(now + datetime.timedelta(days=2))
        .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
        .sign(key, hashes.SHA256())
    )
    (folder / "ca_key.pem").write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.TraditionalOpenSSL,
            serialization.NoEncryption(),
        )
    )
    (folder / "ca_cert.pem").write_bytes(certificate.public_bytes(serialization.Encoding.PEM))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True, help="client-to-server port")
    parser.add_argument("--server-port", type=int, required=True, help="server-to-server port")
    parser.add_argument("--folder", required=True, help="the run's folder, removed at exit")
    parser.add_argument("--host", default="127.0.0.1", help="the one address to listen on")
    args = parser.parse_args()
    folder = Path(args.folder)
    guard(folder)
    certs = folder / "certs"
    certs.mkdir(exist_ok=True)
    _make_authority(certs)
    password = os.environ.pop(PASSWORD_VARIABLE, "")
    if not password:
        sys.exit(f"no platform password: set ${PASSWORD_VARIABLE}")

    import attrs
    import pyjabber.AppConfig
    import pyjabber.server
    from loguru import logger
    from pyjabber.server_parameters import Parameters

    logger.remove()
    logger.add(sys.stderr, level=os.environ.get("MMAGENTS_XMPP_LOG", "WARNING"))
    parameters = Parameters(
        host=args.host,
        client_port=args.port,
        server_port=args.server_port,
        # Accounts in a file of the run folder, not in memory: pyjabber's in-memory SQLite
        # lives in one pooled connection, and a client that logs out while its query runs
        # gets that connection invalidated, its replacement an empty database ("no such
        # table: credentials"), and every later login refused (seen after a few logins).
        database_path=str(folder / "accounts.db"),
        database_in_memory=False,
        cert_path=str(certs),
    )
    _close_registration(password)
    _keep_the_stream_header()
    server = pyjabber.server.Server(parameters)
    server._public_ip = None  # it would also listen on the LAN address: --host alone
    server._http_server = None  # and serve file uploads over HTTP on every interface
    # It hashes passwords (PBKDF2) in a pool of forked processes; a fork of this threaded
    # process now and then never answers, and every later login waits on it. Threads do the
    # same work here (hashlib releases the GIL).
    config = pyjabber.AppConfig.app_config
    config.process_pool_exe.shutdown(wait=False)
    pyjabber.AppConfig.app_config = attrs.evolve(
        config, process_pool_exe=ThreadPoolExecutor(max_workers=4)
    )
    asyncio.run(server.start())


def _close_registration(password: str) -> None:
    """In-band registration accepts the platform's password only; anything else: not-allowed."""
    import hmac
    import xml.etree.ElementTree as ET

    from pyjabber.features.SASL.SASL import SASL

    register = SASL.handle_iq

    async def handle_iq(self: SASL, element: ET.Element) -> None:
        query = element.find("{jabber:iq:register}query")
        given = None if query is None else query.find("{jabber:iq:register}password")
        if element.attrib.get("type") == "set" and not (
            given is not None
            and given.text is not None
            and hmac.compare_digest(given.text.encode(), password.encode())
        ):
            self._transport.write(_not_allowed(element.attrib.get("id", "")))
            return
        await register(self, element)

    SASL.handle_iq = handle_iq


def _keep_the_stream_header() -> None:
    """The parser is reset before the TLS upgrade, not after it.

    pyjabber resets its parser once ``start_tls`` returns; a client that sends its new
    stream header right after the handshake has it parsed first, then forgotten, and waits
    for an answer that never comes (seen as a login lost every few: ``Done TLS`` logged after
    the header's arrival). Resetting before the upgrade leaves the header's parse intact.
    """
    from pyjabber.stream.negotiators.StreamNegotiator import StreamNegotiator

    upgrade = StreamNegotiator._handle_tls

    async def handle_tls(self: StreamNegotiator, element: Any) -> Any:
        parser = self._parser
        parser.reset_stack()
        reset = parser.reset_stack
        parser.reset_stack = lambda: None
        try:
            return await upgrade(self, element)
        finally:
            parser.reset_stack = reset

    StreamNegotiator._handle_tls = handle_tls


def _not_allowed(stanza_id: str) -> bytes:
    """An IQ error: not-allowed (RFC 6120), as XEP-0077 answers a refused registration."""
    import xml.etree.ElementTree as ET

    iq = ET.Element("iq", attrib={"id": stanza_id, "type": "error"})
    error = ET.SubElement(iq, "error", attrib={"type": "cancel"})
    ET.SubElement(error, "not-allowed", attrib={"xmlns": "urn:ietf:params:xml:ns:xmpp-stanzas"})
    return ET.tostring(iq)


if __name__ == "__main__":
    main()
