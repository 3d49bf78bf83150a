"""The embedded XMPP server (pyjabber, as ``spade run`` starts it), on one address only.

    MMAGENTS_XMPP_PASSWORD=... python -P -m mmagents.xmpp._server --port P --server-port S \
        --folder DIR [--host H]

Differences from ``spade run --host H --memory``, each so that nothing reaches it but
through the one address asked for (127.0.0.1 by default): pyjabber also listens on the
host's LAN address, which is turned off here, and serves file uploads over HTTP (port 9090,
every interface), which is not started; its certificates go to ``DIR``, not into its
installed package, signed by a certificate authority made for this run (pyjabber would sign
with the one it ships, whose private key is public), the certificate naming ``H`` as an IP
address when it is one (pyjabber's names it as a DNS name, which a client checking the name
refuses); clients check it against ``DIR/certs/ca.crt``. The accounts are in a database file in
the run folder.
Registration is closed to strangers: an account is created (in-band, XEP-0077) only with
the platform's password, ``$MMAGENTS_XMPP_PASSWORD``; any other is refused (not-allowed).
Everything of the run lives in ``DIR`` (its certificates, and pyjabber's temporary folders,
``TMPDIR`` pointing there), which the server removes when it stops, on SIGTERM, SIGINT or
SIGHUP, or once its parent is gone (:func:`mmagents.foundation.children.guard`).
``MMAGENTS_XMPP_LOG=DEBUG`` in the environment shows its log on stderr.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from mmagents.foundation.children import guard
from mmagents.xmpp.server import PASSWORD_VARIABLE
from mmagents.xmpp.tls import write_certificates


def main() -> None:
    args = _arguments()
    folder = Path(args.folder)
    guard(folder)
    # The server's key and certificate for --host, signed by an authority made for this
    # run (certs/ca.crt, what clients check it with); pyjabber finds them and makes none.
    certs = folder / "certs"
    write_certificates(certs, args.host, f"{args.host}_key.pem", f"{args.host}_cert.pem")
    password = os.environ.pop(PASSWORD_VARIABLE, "")
    if not password:
        sys.exit(f"no platform password: set ${PASSWORD_VARIABLE}")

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
    _one_session_per_resource()
    _route_to_live_sessions()
    server = pyjabber.server.Server(parameters)
    server._public_ip = None  # it would also listen on the LAN address: --host alone
    server._http_server = None  # and serve file uploads over HTTP on every interface
    _hash_in_threads()
    asyncio.run(server.start())


def _arguments() -> argparse.Namespace:
    """The command line's --port, --server-port, --folder and --host."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, required=True, help="client-to-server port")
    parser.add_argument("--server-port", type=int, required=True, help="server-to-server port")
    parser.add_argument("--folder", required=True, help="the run's folder, removed at exit")
    parser.add_argument("--host", default="127.0.0.1", help="the one address to listen on")
    return parser.parse_args()


def _hash_in_threads() -> None:
    """Passwords are hashed (PBKDF2) in threads, not in pyjabber's pool of forked processes.

    A fork of this threaded process now and then never answers, and every later login waits
    on it. Threads do the same work here (hashlib releases the GIL).
    """
    import attrs
    import pyjabber.AppConfig

    config = pyjabber.AppConfig.app_config
    config.process_pool_exe.shutdown(wait=False)
    pyjabber.AppConfig.app_config = attrs.evolve(
        config, process_pool_exe=ThreadPoolExecutor(max_workers=4)
    )


#: A refused registration is answered after this long [s], one refusal at a time over all
#: connections: a stranger guessing the platform's password gets at most 1/this guesses
#: a second (it had ~1,500 over one connection), the platform's own agents no delay.
REFUSAL_DELAY_S = 0.5


def _close_registration(password: str) -> None:
    """In-band registration accepts the platform's password only; anything else: not-allowed.

    Refusals are throttled (:data:`REFUSAL_DELAY_S`, one at a time).
    """
    import hmac
    import xml.etree.ElementTree as ET

    from pyjabber.features.SASL.SASL import SASL

    register = SASL.handle_iq
    refusing = asyncio.Lock()

    async def handle_iq(self: SASL, element: ET.Element) -> None:
        query = element.find("{jabber:iq:register}query")
        given = None if query is None else query.find("{jabber:iq:register}password")
        if element.attrib.get("type") == "set" and not (
            given is not None
            and given.text is not None
            and hmac.compare_digest(given.text.encode(), password.encode())
        ):
            async with refusing:
                await asyncio.sleep(REFUSAL_DELAY_S)
                self._transport.write(_not_allowed(element.attrib.get("id", "")))
            return
        await register(self, element)

    SASL.handle_iq = handle_iq


def _keep_the_stream_header() -> None:
    """The parser is reset before the TLS upgrade, not after it.

    pyjabber resets its parser once ``start_tls`` returns, and its queue of elements resets
    it again on the ``RESET`` the upgrade answers; a client that sends its new stream header
    right after the handshake has it parsed first, then forgotten, and the next element it
    sends (its registration) finds no stream open: the server drops the connection (seen as
    logins lost now and then, sometimes every attempt of one agent: ``Done TLS`` logged after
    the header's arrival, then ``XMLParser.startElementNS`` raising). Resetting before the
    upgrade, and neither reset after it, leaves the header's parse intact.
    """
    from pyjabber.stream.negotiators.StreamNegotiator import StreamNegotiator
    from pyjabber.stream.utils.Enums import Signal

    upgrade = StreamNegotiator._handle_tls

    async def handle_tls(self: StreamNegotiator, element: Any) -> Any:
        parser = self._parser
        parser.reset_stack()
        reset = parser.reset_stack
        parser.reset_stack = lambda: None
        try:
            answer = await upgrade(self, element)
        finally:
            parser.reset_stack = reset
        return None if answer == Signal.RESET else answer  # the queue's reset: not again

    StreamNegotiator._handle_tls = handle_tls


#: The stream error an older session gets when a new login takes its resource (RFC 6120).
CONFLICT = b"<conflict xmlns='urn:ietf:params:xml:ns:xmpp-streams'/>"


def _one_session_per_resource() -> None:
    """A login binds the resource it asks for; an older session of that full JID is dropped.

    pyjabber gives every session a random resource, whatever the client asks: a restarted
    agent never takes its old session's place, and both get the messages sent to its bare
    JID while the old one lives (a frozen process, a lost link). Here, as RFC 6120 (7.7.2.2)
    allows and Prosody does by default, a login that asks for a resource already bound
    takes it over: the older session gets a ``conflict`` stream error and is closed.
    """
    import xml.etree.ElementTree as ET
    from uuid import uuid4

    from pyjabber.stanzas.IQ import IQ
    from pyjabber.stream.negotiators.StreamNegotiator import StreamNegotiator
    from pyjabber.stream.utils.Enums import Signal

    bind_ns = "urn:ietf:params:xml:ns:xmpp-bind"
    bind = StreamNegotiator._handle_resource_bind

    async def handle_resource_bind(self: StreamNegotiator, element: ET.Element) -> Any:
        request = element.find(f"{{{bind_ns}}}bind")
        asked = None if request is None else request.findtext(f"{{{bind_ns}}}resource")
        if not asked or element.attrib.get("type") != "set":
            return await bind(self, element)  # none asked for: pyjabber's random one
        manager = self._connection_manager
        jid = manager.get_jid(self._peer)
        jid.resource = asked.strip()
        for peer, client in list(manager._peerList.items()):
            if peer != self._peer and client.jid == jid:
                _drop_session(peer, client, CONFLICT)
        answer = IQ(type_=IQ.TYPE.RESULT, id_=element.get("id") or str(uuid4()))
        bound = ET.SubElement(answer, "bind", attrib={"xmlns": bind_ns})
        ET.SubElement(bound, "jid").text = str(jid)
        self._transport.write(ET.tostring(answer))
        manager.set_jid(self._peer, jid, self._transport)
        return Signal.DONE

    StreamNegotiator._handle_resource_bind = handle_resource_bind


def _drop_session(peer: Any, client: Any, condition: bytes) -> None:
    """Forget a client's session (its connection, its presence); tell it why and close it."""
    from pyjabber.features.presence.PresenceFeature import Presence
    from pyjabber.network.ConnectionManager import ConnectionManager

    ConnectionManager()._peerList.pop(peer, None)
    _forget_presence(Presence(), client.jid)
    transport = client.transport
    if transport is not None and not transport.is_closing():
        transport.write(b"<stream:error>" + condition + b"</stream:error></stream:stream>")
        transport.close()


def _forget_presence(presence: Any, jid: Any) -> None:
    """Remove a full JID's entry from pyjabber's presence list (who is online, by resource)."""
    if jid is None or jid.resource is None:
        return
    entries = presence._online_status.get(jid.bare())
    if entries is None:
        return
    entries[:] = [entry for entry in entries if entry[0] != jid.resource]
    if not entries:
        del presence._online_status[jid.bare()]


def _route_to_live_sessions() -> None:
    """A message to a bare JID goes to its sessions that are online, never to a closed one.

    pyjabber never forgets a session: a closed connection keeps its place in the connection
    list (its removal is commented out), and a logged-out resource keeps its presence entry
    (unavailable, with the priority it had). A message to a bare JID goes to the resources
    of the highest priority among all entries, dead ones included, comparing the priority's
    text with None: after an agent's clean logout (``<priority>0</priority>``) every message
    to its account went to the dead session, and the restarted agent never heard from the
    supervisor again (all seven agents failed in round 1, seen after restarting two
    ``agents serve``). Here a closed connection's session is forgotten, and the bare JID's
    messages go to the available resources of the highest priority (a number, 0 if none).
    """
    from pyjabber.features.presence.Enums import PresenceType
    from pyjabber.features.presence.PresenceFeature import Presence
    from pyjabber.network.ConnectionManager import ConnectionManager
    from pyjabber.network.protocols.XMLProtocol import XMLProtocol

    def rank(entry: tuple[Any, ...]) -> int:
        try:
            return int(entry[-1])
        except (TypeError, ValueError):
            return 0

    def most_priority(self: Presence, jid: Any) -> list[Any]:
        online = [e for e in self.priority_by_jid(jid) if e[1] == PresenceType.AVAILABLE]
        best = max((rank(e) for e in online), default=0)
        return [e for e in online if rank(e) == best]

    Presence.most_priority = most_priority
    lost = XMLProtocol.connection_lost

    def connection_lost(self: XMLProtocol, exc: Exception | None) -> None:
        peer = self._peer
        manager = ConnectionManager()
        client = None if self._server_incoming else manager._peerList.get(peer)
        lost(self, exc)
        if client is not None and manager._peerList.get(peer) is client:
            manager._peerList.pop(peer, None)
            if not any(other.jid == client.jid for other in manager._peerList.values()):
                _forget_presence(Presence(), client.jid)

    XMLProtocol.connection_lost = connection_lost


def _not_allowed(stanza_id: str) -> bytes:
    """An IQ error: not-allowed (RFC 6120), as XEP-0077 answers a refused registration."""
    import xml.etree.ElementTree as ET

    iq = ET.Element("iq", attrib={"id": stanza_id, "type": "error"})
    error = ET.SubElement(iq, "error", attrib={"type": "cancel"})
    ET.SubElement(error, "not-allowed", attrib={"xmlns": "urn:ietf:params:xml:ns:xmpp-stanzas"})
    return ET.tostring(iq)


if __name__ == "__main__":
    main()
