"""One SPADE agent as mmagents uses it: a mailroom, an outbox, and a clean logout.

SPADE agents are asyncio coroutines; the supervisor's round loop is not. One event loop per
process, on a thread of its own (:func:`loop`), runs every SPADE agent of the process;
:func:`run` runs a coroutine on it from any other thread.

A :class:`Peer` hands each message it receives to a callback and sends what it is posted:
messages to agents of this process through SPADE's container, in order; messages to other
processes as raw stanzas, a batch in one write. Its :meth:`Peer.stop` lets go of everything
a logged-out SPADE agent and its slixmpp client keep otherwise (measured: ~1.8 MB a solve
when a solve's supervisor logged in and out): the container's entry, the ping keepalive's
timer, the outgoing filter task, and the login's stream-feature handlers that never finish.

A Peer gives its password only to a server it trusts (:class:`~mmagents.xmpp.tls.Trust`):
the TLS handshake checks the server's certificate and name against the system's trust store
and the CA file given (SPADE would accept any), and nothing but the STARTTLS request leaves
before TLS is up (a server that offers no TLS gets no registration, no SASL).
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import ctypes.util
import itertools
import logging
import threading
from collections.abc import Callable
from typing import Any
from xml.sax.saxutils import escape, quoteattr

from mmagents.xmpp import load_spade
from mmagents.xmpp.server import PlatformUnreachable
from mmagents.xmpp.tls import Trust, untrusted_reason

load_spade()

from slixmpp.features.feature_starttls.stanza import STARTTLS  # noqa: E402
from spade.agent import Agent  # noqa: E402
from spade.behaviour import CyclicBehaviour  # noqa: E402
from spade.message import Message as SpadeMessage  # noqa: E402

#: How long one attempt to connect and log in may take [s], and how many are made. A login
#: takes about 0.1 s; now and then pyjabber loses the stream header a client sends right
#: after its TLS handshake (its parser is reset after the data arrived) and never answers:
#: a new attempt gets through.
ATTEMPT_TIMEOUT_S = 3.0
CONNECT_ATTEMPTS = 8
#: The pause before a new attempt, times the attempts so far [s].
RETRY_PAUSE_S = 0.2
#: How long starting an agent may take in all [s].
CONNECT_TIMEOUT_S = ATTEMPT_TIMEOUT_S * CONNECT_ATTEMPTS + RETRY_PAUSE_S * 28 + 10.0
#: How long an agent's mailroom waits for a message before it looks again [s]: a logged-out
#: agent's mailroom task ends within this (with 3600 s it waited an hour).
MAILROOM_WAIT_S = 1.0

#: The resource every session binds: a new login of an account takes over its older session
#: (the server drops that one: RFC 6120's resource conflict), so an agent restarted while its
#: old process lingers (frozen, or cut off) is the one that gets its messages.
RESOURCE = "mmagents"

Letter = tuple[str, dict[str, str], str]


class _Redact(logging.Filter):
    """Keeps passwords out of slixmpp's debug log (it logs every stanza, registration too)."""

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        if "<password>" in text or "<auth " in text:
            record.msg, record.args = "(a stanza with credentials, not logged)", ()
        return True


class _Reported(logging.Filter):
    """Drops slixmpp's own line for a refused certificate: the login's error says why."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("CERT: Invalid certificate")


logging.getLogger("slixmpp.xmlstream.xmlstream").addFilter(_Redact())
logging.getLogger("slixmpp.xmlstream.xmlstream").addFilter(_Reported())

_LOOP: asyncio.AbstractEventLoop | None = None
_LOOP_LOCK = threading.Lock()


def loop() -> asyncio.AbstractEventLoop:
    """This process's event loop for SPADE agents, running on a daemon thread."""
    global _LOOP
    with _LOOP_LOCK:
        if _LOOP is None:
            fresh = asyncio.new_event_loop()
            threading.Thread(target=fresh.run_forever, daemon=True, name="spade-loop").start()
            _LOOP = fresh
        return _LOOP


def run(coroutine: Any, timeout: float = CONNECT_TIMEOUT_S) -> Any:
    """Run ``coroutine`` on the SPADE loop from another thread; its result."""
    return asyncio.run_coroutine_threadsafe(coroutine, loop()).result(timeout)


def give_back_memory() -> None:
    """Return the C heap's free memory to the system (glibc only; ~4 ms).

    An agent host makes a new agent a solve and drops the oldest; glibc keeps much of what
    they freed, so a process serving agents grew ~0.05 MB a solve with nothing leaked
    (measured: 242 MB after 450 solves, 185 MB once trimmed). It is called from the
    serving process's main thread (the C call releases the GIL: the agents go on).
    """
    if _LIBC is not None:
        _LIBC.malloc_trim(0)


def _libc() -> Any:
    """The C library, if it is glibc (it has ``malloc_trim``)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return None
    return libc if hasattr(libc, "malloc_trim") else None


_LIBC = _libc()
_STANZAS = itertools.count()


def stanza(to: str, meta: dict[str, str], body: str) -> str:
    """One message stanza as SPADE writes it: a chat message, its metadata in a data form.

    Written out as text, for what SPADE's own building and serialising take (~0.17 ms a
    message, measured): a round's messages to other processes leave in one TLS write.
    """
    fields = "".join(
        f'<field var={quoteattr(key)} type="text-single"><value>{escape(value)}</value></field>'
        for key, value in meta.items()
    )
    return (
        f'<message to={quoteattr(to)} type="chat" id="mm{next(_STANZAS)}">'
        f"<body>{escape(body)}</body>"
        f'<x xmlns="jabber:x:data" type="form">{fields}<title>spade:x:metadata</title></x>'
        "</message>"
    )


class _Mailroom(CyclicBehaviour):
    """Hands each message the agent receives to its callback."""

    def __init__(self, on_message: Callable[[Any], None]) -> None:
        super().__init__()
        self.on_message = on_message

    async def run(self) -> None:
        message = await self.receive(timeout=MAILROOM_WAIT_S)
        if message is not None:
            self.on_message(message)


class Peer(Agent):
    """A SPADE agent that hands each message to ``on_message`` and sends what it is posted."""

    def __init__(
        self,
        jid: str,
        password: str,
        port: int,
        on_message: Callable[[Any], None],
        trust: Trust | None = None,
    ):
        super().__init__(jid, password, port=port, verify_security=True)
        self.trust = trust or Trust()
        #: Why the login was refused on this side (an untrusted server), or "".
        self.refused = ""
        self.mailroom = _Mailroom(on_message)
        self.outbox: asyncio.Queue[SpadeMessage] = asyncio.Queue()
        self.sender: asyncio.Future[None] | None = None

    async def _async_connect(self) -> None:
        """SPADE's connection, the server's certificate checked, nothing sent in clear."""
        client = self.client
        client.requested_jid.resource = RESOURCE  # a restarted agent takes its old session over
        client.ssl_context = self.trust.context()
        client.add_event_handler("ssl_invalid_chain", self._untrusted)
        client.add_filter("out", self._in_clear)
        await super()._async_connect()

    def _untrusted(self, error: Exception) -> None:
        """The TLS handshake refused the server's certificate: drop the connection."""
        self.refused = f"its certificate is not trusted ({untrusted_reason(error)})"
        self.client.abort()

    def _in_clear(self, stanza: Any) -> Any:
        """Anything but the STARTTLS request waits for TLS; before it, the login ends."""
        transport = self.client.transport
        if transport is not None and transport.get_extra_info("ssl_object") is not None:
            return stanza
        if isinstance(stanza, STARTTLS):
            return stanza
        self.refused = "it offers no TLS (STARTTLS): the password is not sent in clear"
        self.client.abort()
        return None

    async def setup(self) -> None:
        """SPADE's start: the mailroom, and the sender of messages within this process."""
        self.add_behaviour(self.mailroom)
        self.sender = asyncio.ensure_future(self._send_all())

    async def _send_all(self) -> None:  # one sender: messages leave in order
        while True:
            message = await self.outbox.get()
            await self.mailroom.send(message)

    async def stop(self) -> None:
        """Log out, and let go of what SPADE and slixmpp would keep of this agent."""
        if self.sender is not None:
            self.sender.cancel()
        await super().stop()
        if self.mailroom.queue is not None:  # (none if the login failed)
            self.mailroom.queue.put_nowait(None)  # wakes the killed mailroom: it ends at once
            with contextlib.suppress(TimeoutError):
                await self.mailroom.join(MAILROOM_WAIT_S)
        self.container.unregister(self.jid)
        client = self.client
        for name in list(client.scheduled_events):  # the ping keepalive, ...
            client.cancel_schedule(name)
        for task in asyncio.all_tasks():
            if _serves(task, client):
                task.cancel()

    def post(self, to: str, meta: dict[str, str], body: str) -> None:
        """Send one message (on the SPADE loop)."""
        self.post_all([(to, meta, body)])

    def post_all(self, letters: list[Letter]) -> None:
        """Send each (to, metadata, body): those to other processes in one write.

        An agent of this process gets its letters through SPADE's container, in order.
        """
        away = []
        for to, meta, body in letters:
            if self.container.has_agent(to):
                self.outbox.put_nowait(SpadeMessage(to=to, body=body, metadata=meta))
            else:
                away.append(stanza(to, meta, body))
        if away:
            self.client.send_raw("".join(away))


def _serves(task: asyncio.Task[Any], client: Any) -> bool:
    """Whether ``task`` is ``client``'s: its outgoing filters, or one of its handlers.

    slixmpp cancels its filter task only when the client is deleted, which the task itself
    prevents; a stream-feature handler of the login (in-band registration) may wait for
    ever for an answer the server never sends, and a plugin's task (the ping keepalive)
    for one that will not come after the logout.
    """
    coroutine = task.get_coro()
    frame = getattr(coroutine, "cr_frame", None)
    if frame is None:
        return False
    owner = frame.f_locals.get("self")
    if owner is client and getattr(coroutine, "__name__", "") == "run_filters":
        return True
    if owner is not None and getattr(owner, "xmpp", None) is client:
        return True  # a plugin's own task (the ping keepalive waiting for its answer)
    pointer = frame.f_locals.get("pointer")
    return getattr(pointer, "__self__", None) is client


async def start_peer(
    jid: str,
    password: str,
    port: int,
    on_message: Callable[[Any], None],
    trust: Trust | None = None,
) -> Peer:
    """A logged-in :class:`Peer`, registered if new; a few attempts on a busy server.

    ``trust`` says how the server's certificate is checked (default: against the system's
    trust store alone).

    Raises:
        PlatformUnreachable: no session after every attempt, the password refused, or the
            server not trusted (its certificate, or no TLS): then at once, nothing sent.
    """
    reasons: dict[str, int] = {}  # each failed attempt's reason, as first seen: how often
    for attempt in range(CONNECT_ATTEMPTS):
        if attempt:  # a server busy with many logins at once: the next try a little later
            await asyncio.sleep(RETRY_PAUSE_S * attempt)
        peer = Peer(jid, password, port, on_message, trust)
        try:
            await asyncio.wait_for(peer.start(auto_register=True), ATTEMPT_TIMEOUT_S)
            return peer
        except TimeoutError:  # the lost stream header (see ATTEMPT_TIMEOUT_S)
            why = f"no session within {ATTEMPT_TIMEOUT_S:g} s"
        except Exception as exc:
            why = str(exc) or type(exc).__name__
            if "authenticate" in why:
                why = "the server refused its password"
        reasons[why] = reasons.get(why, 0) + 1
        await peer.stop()
        if peer.refused:  # not a server to try again: nothing of the password was sent
            raise PlatformUnreachable(f"{jid.partition('@')[2]}:{port}", _untrusted(peer))
        if "password" in why:
            break
    told = "; ".join(f"{why}, {n} times" if n > 1 else why for why, n in reasons.items())
    raise PlatformUnreachable(f"{jid.partition('@')[2]}:{port}", f"{jid}: {told}")


def _untrusted(peer: Peer) -> str:
    """Why ``peer`` refused its server, and what to do about it."""
    if "certificate" not in peer.refused:
        return peer.refused
    if peer.trust.ca is None:
        return f"{peer.refused}; give its CA certificate with --ca FILE (or --insecure)"
    return f"{peer.refused}; checked with the system's CAs and {peer.trust.ca}"
