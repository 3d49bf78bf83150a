"""The agents on SPADE: a bus over XMPP for the supervisor, hosts serving Control agents.

SPADE agents are asyncio coroutines; the supervisor's round loop is not. One event loop per
process, on a thread of its own (:func:`_loop`), runs every SPADE agent of the process: the
supervisor's :class:`XmppBus` posts to it and gets its messages back through the
supervisor's mailbox, so the same :class:`~mmagents.agents.supervisor.Supervisor` runs over
XMPP unchanged (with a round timeout, as on a threaded bus). An :class:`AgentHost` serves
one Control agent of a robot: at each new conversation's CFP it makes a fresh agent with
that solve's footsteps (the same factory, the same decision code as in process), hands it
each message, and sends its answers. Agents of one process reach each other through SPADE's
container, not the server.

Agents are named on the platform ``TEAM.AGENT@HOST`` (the team is the robot's name unless
given), the supervisor ``supervisor.CONVERSATION@HOST``.
"""

from __future__ import annotations

import asyncio
import itertools
import logging
import re
import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable, Collection
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import escape, quoteattr

from mmagents.agents.bus import Handler, Recorder
from mmagents.agents.protocol import CallForProposal, Message, Performative
from mmagents.agents.supervisor import SUPERVISOR
from mmagents.agents.team import TeamPlan, spawn
from mmagents.paper import PAPER_FOOTSTEPS
from mmagents.xmpp import codec, load_spade
from mmagents.xmpp.server import PlatformUnreachable, parse_address

if TYPE_CHECKING:
    from mmagents.agents.control import ControlAgent
    from mmagents.robot.robot import Robot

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
#: Conversations an agent host remembers (a served team may serve several solves at once).
CONVERSATIONS_KEPT = 16


class _Redact(logging.Filter):
    """Keeps passwords out of slixmpp's debug log (it logs every stanza, registration too)."""

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        if "<password>" in text or "<auth " in text:
            record.msg, record.args = "(a stanza with credentials, not logged)", ()
        return True


logging.getLogger("slixmpp.xmlstream.xmlstream").addFilter(_Redact())

_LOOP: asyncio.AbstractEventLoop | None = None
_LOOP_LOCK = threading.Lock()


def _loop() -> asyncio.AbstractEventLoop:
    """This process's event loop for SPADE agents, running on a daemon thread."""
    global _LOOP
    with _LOOP_LOCK:
        if _LOOP is None:
            loop = asyncio.new_event_loop()
            threading.Thread(target=loop.run_forever, daemon=True, name="spade-loop").start()
            _LOOP = loop
        return _LOOP


def _run(coroutine: Any, timeout: float = CONNECT_TIMEOUT_S) -> Any:
    """Run ``coroutine`` on the SPADE loop from another thread; its result."""
    return asyncio.run_coroutine_threadsafe(coroutine, _loop()).result(timeout)


def jid_name(name: str) -> str:
    """``name`` as a JID local part: lower case, and [a-z0-9_.-] only."""
    return re.sub(r"[^a-z0-9_.-]", "-", name.lower())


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


def agent_jid(team: str, agent: str, host: str) -> str:
    """The platform name of a team's agent."""
    return f"{jid_name(team)}.{jid_name(agent)}@{host}"


async def _start_peer(jid: str, password: str, port: int, on_message: Callable[[Any], None]) -> Any:
    """A SPADE agent that hands each message to ``on_message`` and sends what it is posted."""
    load_spade()
    from spade.agent import Agent
    from spade.behaviour import CyclicBehaviour

    class Mailroom(CyclicBehaviour):
        async def run(self) -> None:
            message = await self.receive(timeout=MAILROOM_WAIT_S)
            if message is not None:
                on_message(message)

    class Peer(Agent):
        async def setup(self) -> None:
            self.mailroom = Mailroom()
            self.outbox: asyncio.Queue[Any] = asyncio.Queue()
            self.add_behaviour(self.mailroom)
            self.sender = asyncio.ensure_future(self._send_all())

        async def _send_all(self) -> None:  # one sender: messages leave in order
            while True:
                message = await self.outbox.get()
                await self.mailroom.send(message)

        async def stop(self) -> None:
            """Log out; the sender task goes too (it waited on the outbox forever)."""
            sender = getattr(self, "sender", None)
            if sender is not None:
                sender.cancel()
            await super().stop()

        def post(self, to: str, meta: dict[str, str], body: str) -> None:
            self.post_all([(to, meta, body)])

        def post_all(self, letters: list[tuple[str, dict[str, str], str]]) -> None:
            """Send each (to, metadata, body): those to other processes in one write.

            An agent of this process gets its letters through SPADE's container, in order.
            """
            from spade.message import Message as SpadeMessage

            away = []
            for to, meta, body in letters:
                if self.container.has_agent(to):
                    self.outbox.put_nowait(SpadeMessage(to=to, body=body, metadata=meta))
                else:
                    away.append(stanza(to, meta, body))
            if away:
                self.client.send_raw("".join(away))

    why = ""
    for attempt in range(CONNECT_ATTEMPTS):
        if attempt:  # a server busy with many logins at once: the next try a little later
            await asyncio.sleep(RETRY_PAUSE_S * attempt)
        peer = Peer(jid, password, port=port)
        try:
            await asyncio.wait_for(peer.start(auto_register=True), ATTEMPT_TIMEOUT_S)
            return peer
        except TimeoutError:  # the lost stream header (see ATTEMPT_TIMEOUT_S)
            why = f"no session within {ATTEMPT_TIMEOUT_S:g} s, {CONNECT_ATTEMPTS} times"
        except Exception as exc:
            why = str(exc) or type(exc).__name__
            if "authenticate" in why:
                why = "the server refused its password"
        await peer.stop()
        if "password" in why:
            break
    raise PlatformUnreachable(f"{jid.partition('@')[2]}:{port}", f"{jid}: {why}")


class XmppBus(Recorder):
    """The supervisor's bus over XMPP: what it sends goes to agents' JIDs; answers come back.

    Only messages of this conversation from the agents it calls reach the supervisor;
    anything else is dropped and recorded in :attr:`dropped`.

    Args:
        address: the XMPP server, ``HOST:PORT``.
        password: the supervisor account's password.
        conversation: this solve's conversation id.
        jids: each agent's JID, by agent name.
        record: keep every message sent and received, in order, in :attr:`trace`.
    """

    def __init__(
        self,
        address: str,
        password: str,
        conversation: str,
        jids: dict[str, str],
        record: bool = False,
    ) -> None:
        super().__init__(record)
        host, port = parse_address(address)
        self.conversation = conversation
        self._jids = dict(jids)
        self._names = {jid: name for name, jid in jids.items()}
        self._lock = threading.Lock()
        self._mailbox: Handler | None = None
        jid = f"supervisor.{jid_name(conversation)}@{host}"
        self._peer = _run(_start_peer(jid, password, port, self._arrived))

    def register(self, name: str, handler: Handler, mailbox: bool = False) -> None:
        """The supervisor's inbox: where the agents' answers go."""
        super().register(name, handler, mailbox)
        self._mailbox = handler

    def send(self, message: Message) -> None:
        """Count and record ``message`` and send it to each receiver's JID."""
        with self._lock:
            self._note(message)
        meta, body = codec.metadata(message), codec.body(message)
        receivers = (message.receiver,) if isinstance(message.receiver, str) else message.receiver
        letters = []
        for name in receivers:
            jid = self._jids.get(name)
            if jid is None:
                self.errors[name] = "no such agent on the platform"
            else:
                letters.append((jid, meta, body))
        if letters:  # one message to many receivers leaves at once
            _loop().call_soon_threadsafe(self._peer.post_all, letters)

    def deliver(self) -> None:
        """Nothing to do: messages travel as they are sent."""

    def reset(self) -> None:
        """A new solve: a new conversation, nothing counted, recorded or dropped yet."""
        with self._lock:
            super().reset()
            self.conversation = uuid.uuid4().hex[:16]

    def close(self) -> None:
        """Log the supervisor out."""
        _run(self._peer.stop())

    def _arrived(self, received: Any) -> None:  # on the SPADE loop
        sender = str(received.sender.bare)
        meta = codec.read_metadata(received)
        name = self._names.get(sender)
        why = ""
        if name is None:
            why = "not from an agent of this solve"
        elif meta.get("conversation-id") != self.conversation:
            why = f"conversation {meta.get('conversation-id')!r}, not {self.conversation!r}"
        if not why:
            try:
                message = codec.decode(meta, received.body, str(name), SUPERVISOR, None)
            except codec.Malformed as exc:
                why = str(exc)
        if why:
            with self._lock:
                self.dropped.append(
                    {
                        "sender": sender,
                        "performative": meta.get("performative", ""),
                        "conversation_id": meta.get("conversation-id", ""),
                        "reason": why,
                    }
                )
            return
        with self._lock:
            self._note(message)
        if self._mailbox is not None:
            self._mailbox(message)


class AgentHost:
    """Serves one Control agent of ``robot`` on the platform, for any solve that calls it.

    Args:
        robot: its own robot model (its own DKM: it computes its own DKM pass each round).
        agent: the agent's name (a joint's name, or "base").
        address: the XMPP server, ``HOST:PORT``.
        password: the account's password.
        team: the team's name on the platform (default the robot's name).
    """

    def __init__(
        self, robot: Robot, agent: str, address: str, password: str, team: str | None = None
    ) -> None:
        host, port = parse_address(address)
        self.robot, self.agent = robot, agent
        self._plan = TeamPlan.of(robot, only={agent})
        self.jid = agent_jid(team or robot.name, agent, host)
        self._agents: OrderedDict[str, tuple[ControlAgent, _HostBus]] = OrderedDict()
        self._waiting: OrderedDict[str, list[Message]] = OrderedDict()
        self._peer = _run(_start_peer(self.jid, password, port, self._arrived))

    def close(self) -> None:
        """Log the agent out."""
        _run(self._peer.stop())

    def _arrived(self, received: Any) -> None:  # on the SPADE loop
        meta = codec.read_metadata(received)
        try:
            message = codec.decode(meta, received.body, SUPERVISOR, self.agent, self.robot)
        except codec.Malformed:
            return  # not ours: an agent answers only its contract-net messages
        conversation = message.conversation_id
        if conversation not in self._agents:
            if message.performative is not Performative.CFP:
                self._remember(self._waiting, conversation, []).append(message)
                return
            content = message.content
            assert isinstance(content, CallForProposal)
            bus = _HostBus(self._peer, str(received.sender.bare))
            footsteps = content.footsteps or PAPER_FOOTSTEPS
            team = spawn(self.robot, self._plan, footsteps)
            if not team.agents:
                return  # not an agent of this robot's effector chain
            agent = team.agents[0]
            agent.attach(bus)
            self._remember(self._agents, conversation, (agent, bus))
            for earlier in self._waiting.pop(conversation, []):
                agent.receive(earlier)
        control, _ = self._agents[conversation]
        control.receive(message)

    @staticmethod
    def _remember(store: OrderedDict[str, Any], key: str, value: Any) -> Any:
        store[key] = value
        while len(store) > CONVERSATIONS_KEPT:
            store.popitem(last=False)
        return value


class _HostBus(Recorder):
    """A hosted agent's bus: its answers go to the supervisor that called it."""

    def __init__(self, peer: Any, supervisor: str) -> None:
        super().__init__(record=False)
        self._peer, self._supervisor = peer, supervisor

    def send(self, message: Message) -> None:
        self._peer.post(self._supervisor, codec.metadata(message), codec.body(message))

    def deliver(self) -> None:
        """Nothing to do: messages travel as they are sent."""

    def close(self) -> None:
        """Nothing to let go of."""


def serve(
    robot: Robot,
    address: str,
    password: str,
    agents: Collection[str] | None = None,
    team: str | None = None,
    ready: Callable[[list[str]], None] | None = None,
) -> None:
    """Serve ``robot``'s Control agents (all, or those named) until interrupted.

    ``ready``, if given, is told the JIDs once every agent is logged in.
    """
    names = agents or TeamPlan.of(robot).names
    hosts = [AgentHost(robot, name, address, password, team) for name in names]
    try:
        if ready is not None:
            ready([host.jid for host in hosts])
        threading.Event().wait()
    finally:
        for host in hosts:
            host.close()
