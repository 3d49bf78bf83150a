"""The agents on SPADE: a bus over XMPP for the supervisor, hosts serving Control agents.

The SPADE agents of a process run on its one event loop (:mod:`mmagents.xmpp.peer`): the
supervisor's :class:`XmppBus` posts to it and gets its messages back through the
supervisor's mailbox, so the same :class:`~mmagents.agents.supervisor.Supervisor` runs over
XMPP unchanged (with a round timeout, as on a threaded bus). An :class:`AgentHost` serves
one Control agent of a robot: at each new conversation's CFP it makes a fresh agent with
that solve's footsteps and scene (the same factory, the same decision code and collision
checks as in process), hands it each message, and sends its answers. Agents of one process
reach each other through SPADE's container, not the server.

Agents are named on the platform ``TEAM.AGENT@HOST`` (the team is the robot's name unless
given), the supervisor ``supervisor.PROCESS.N@HOST``: one account for every solve of a
process (per server), each solve told apart by its conversation id.
"""

from __future__ import annotations

import asyncio
import atexit
import itertools
import re
import threading
import uuid
from collections import OrderedDict
from collections.abc import Callable, Collection
from types import ModuleType
from typing import TYPE_CHECKING, Any, ClassVar

from mmagents.agents.bus import Handler, Recorder
from mmagents.agents.footsteps import PAPER_FOOTSTEPS
from mmagents.agents.protocol import CallForProposal, Message, Performative
from mmagents.agents.supervisor import SUPERVISOR
from mmagents.agents.team import TeamPlan, spawn
from mmagents.foundation.errors import PlatformUnreachable
from mmagents.scene.collisions import World
from mmagents.xmpp import codec
from mmagents.xmpp.server import parse_address

if TYPE_CHECKING:
    from mmagents.agents.control import ControlAgent
    from mmagents.robot.robot import Robot
    from mmagents.xmpp.tls import Trust

#: Conversations an agent host remembers (a served team may serve several solves at once).
CONVERSATIONS_KEPT = 16
#: How often a process serving agents gives its free C heap back to the system [s].
GIVE_BACK_EVERY_S = 10.0
#: How long logging the supervisor out at exit may take [s].
LOG_OUT_TIMEOUT_S = 5.0


#: This process's name on the platform: its supervisors are ``supervisor.PROCESS.N@HOST``.
_PROCESS = uuid.uuid4().hex[:12]
_DESKS = itertools.count()


def _peers() -> ModuleType:
    """:mod:`mmagents.xmpp.peer`, imported when first used (it imports SPADE)."""
    from mmagents.xmpp import peer

    return peer


def jid_name(name: str) -> str:
    """``name`` as a JID local part: lower case, and [a-z0-9_.-] only."""
    return re.sub(r"[^a-z0-9_.-]", "-", name.lower())


def agent_jid(team: str, agent: str, host: str) -> str:
    """The platform name of a team's agent."""
    return f"{jid_name(team)}.{jid_name(agent)}@{host}"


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
        trust: how the server's certificate is checked (default: the system's trust store).
    """

    def __init__(
        self,
        address: str,
        password: str,
        conversation: str,
        jids: dict[str, str],
        record: bool = False,
        trust: Trust | None = None,
    ) -> None:
        super().__init__(record)
        self.conversation = conversation
        self._jids = dict(jids)
        self._names = {jid: name for name, jid in jids.items()}
        self._lock = threading.Lock()
        self._mailbox: Handler | None = None
        self._desk = _Desk.join(address, password, self, trust)

    @property
    def _peer(self) -> Any:
        """The SPADE agent the supervisor speaks through (its desk's)."""
        return self._desk.peer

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
            _peers().loop().call_soon_threadsafe(self._peer.post_all, letters)

    def deliver(self) -> None:
        """Nothing to do: messages travel as they are sent."""

    def reset(self) -> None:
        """A new solve: a new conversation, nothing counted, recorded or dropped yet."""
        with self._lock:
            super().reset()
            old, self.conversation = self.conversation, uuid.uuid4().hex[:16]
        self._desk.moved(old, self)

    def close(self) -> None:
        """Leave the supervisor's desk (it stays logged in for the process's next solves)."""
        self._desk.leave(self)

    def knows(self, jid: str) -> bool:
        """Whether ``jid`` is one of this solve's agents."""
        return jid in self._names

    def arrived(self, received: Any, meta: dict[str, str]) -> None:  # on the SPADE loop
        """Take an agent's message to this solve, or drop and record it."""
        sender = str(received.sender.bare)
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


class _Desk:
    """The supervisor's account of this process on one server, shared by its solves.

    Each solve's :class:`XmppBus` joins it and gets the messages of its conversation; a
    message of no conversation here goes to the buses that called its sender (they drop and
    record it). The first bus to join logs the account in; it stays logged in while the
    process lives (or until :func:`log_out`): one account and one session a process however
    many solves it runs, so neither the server nor the served agents keep a record of every
    solve's supervisor, and a solve does not wait for a login (~0.1-0.7 s). A desk whose
    connection was lost (the server stopped) is replaced at the next join.
    """

    _open: ClassVar[dict[tuple[str, str, Trust | None], _Desk]] = {}
    _lock: ClassVar[threading.Lock] = threading.Lock()

    def __init__(self, address: str, password: str, trust: Trust | None = None) -> None:
        host, port = parse_address(address)
        self.buses: dict[str, XmppBus] = {}
        jid = f"supervisor.{_PROCESS}.{next(_DESKS)}@{host}"
        peers = _peers()
        self.peer = peers.run(peers.start_peer(jid, password, port, self._arrived, trust))

    @classmethod
    def join(cls, address: str, password: str, bus: XmppBus, trust: Trust | None = None) -> _Desk:
        """The desk for ``address``, logged in if new (or its connection lost), ``bus`` at it."""
        with cls._lock:
            key = (address, password, trust)
            desk = cls._open.get(key)
            if desk is None or not desk.peer.client.is_connected():
                if desk is not None:
                    _peers().run(desk.peer.stop())
                desk = cls._open[key] = cls(address, password, trust)
            desk.buses[bus.conversation] = bus
            return desk

    @classmethod
    def log_out(cls) -> None:
        """Log every desk of this process out."""
        with cls._lock:
            desks, cls._open = list(cls._open.values()), {}
        for desk in desks:
            try:
                _peers().run(desk.peer.stop(), LOG_OUT_TIMEOUT_S)
            except Exception:  # at exit, a server already gone: nothing to do
                pass

    def moved(self, old: str, bus: XmppBus) -> None:
        """``bus`` took a new conversation."""
        with self._lock:
            if self.buses.get(old) is bus:
                del self.buses[old]
            self.buses[bus.conversation] = bus

    def leave(self, bus: XmppBus) -> None:
        """``bus`` is done: its conversations are no longer this desk's."""
        with self._lock:
            for conversation in [c for c, b in self.buses.items() if b is bus]:
                del self.buses[conversation]

    def _arrived(self, received: Any) -> None:  # on the SPADE loop
        meta = codec.read_metadata(received)
        bus = self.buses.get(meta.get("conversation-id", ""))
        if bus is not None:
            bus.arrived(received, meta)
            return
        sender = str(received.sender.bare)
        for other in list(self.buses.values()):
            if other.knows(sender):
                other.arrived(received, meta)


def log_out() -> None:
    """Log this process's supervisor accounts out (done at exit, too)."""
    _Desk.log_out()


atexit.register(log_out)


class AgentHost:
    """Serves one Control agent of ``robot`` on the platform, for any solve that calls it.

    Args:
        robot: its own robot model (its own DKM: it computes its own DKM pass each round).
        agent: the agent's name (a joint's name, or "base").
        address: the XMPP server, ``HOST:PORT``.
        password: the account's password.
        team: the team's name on the platform (default the robot's name).
        trust: how the server's certificate is checked (default: the system's trust store).
    """

    def __init__(
        self,
        robot: Robot,
        agent: str,
        address: str,
        password: str,
        team: str | None = None,
        trust: Trust | None = None,
    ) -> None:
        host, port = parse_address(address)
        self.robot, self.agent = robot, agent
        self._plan = TeamPlan.of(robot, only={agent})
        self.jid = agent_jid(team or robot.name, agent, host)
        self._agents: OrderedDict[str, tuple[ControlAgent, _HostBus]] = OrderedDict()
        self._waiting: OrderedDict[str, list[Message]] = OrderedDict()
        self.address = address
        #: Why the agent's session ended while it served (its server gone, or its account
        #: taken over by a newer login), or "" while it lasts.
        self.ended = ""
        self._closing = False
        self._on_end: Callable[[AgentHost], None] | None = None
        self._taken_over = False
        peers = _peers()
        self._peer = peers.run(peers.start_peer(self.jid, password, port, self._arrived, trust))
        peers.run(self._watch())

    async def _watch(self) -> None:  # on the SPADE loop: the session's end is noticed
        client = self._peer.client
        client.add_event_handler("stream_error", self._stream_error)
        client.add_event_handler("disconnected", self._disconnected)
        if not client.is_connected():
            self._disconnected(None)

    def _stream_error(self, error: Any) -> None:  # on the SPADE loop
        if error["condition"] == "conflict":
            self._taken_over = True

    def _disconnected(self, _reason: object) -> None:  # on the SPADE loop
        if self._closing or self.ended:
            return
        if self._taken_over:
            self.ended = (
                f"{self.jid} logged in again elsewhere (a newer 'agents serve' of this agent "
                "took its session over)"
            )
        else:
            self.ended = f"lost the connection of {self.jid} (the server stopped or is cut off)"
        if self._on_end is not None:
            self._on_end(self)

    def on_end(self, callback: Callable[[AgentHost], None]) -> None:
        """Call ``callback`` (on the SPADE loop) if the session ends while serving."""
        self._on_end = callback
        if self.ended:
            callback(self)

    def close(self) -> None:
        """Log the agent out (at once if its session has already ended)."""
        close_all([self])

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
            if content.world is not None:  # the solve's scene: built once a process
                team.reset(World.of(self.robot, content.world))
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


def close_all(hosts: Collection[AgentHost]) -> None:
    """Log the agents out together, within :data:`LOG_OUT_TIMEOUT_S` in all.

    A server that no longer answers gets no more of that time: the connections go with the
    process.
    """
    for host in hosts:
        host._closing = True

    async def stop_all() -> None:
        await asyncio.gather(*(host._peer.stop() for host in hosts), return_exceptions=True)

    try:
        _peers().run(stop_all(), LOG_OUT_TIMEOUT_S)
    except TimeoutError:
        pass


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
    trust: Trust | None = None,
) -> None:
    """Serve ``robot``'s Control agents (all, or those named) until interrupted.

    ``ready``, if given, is told the JIDs once every agent is logged in; ``trust`` says how
    the server's certificate is checked (default: the system's trust store).

    Raises:
        PlatformUnreachable: an agent's session ended: the server stopped or cannot be
            reached (noticed at once when its connection closes; within 85 s if it went
            silent: SPADE's keepalive pings it every 55 s and waits 30 s for the answer), or
            a newer login of the agent took its session over. Nothing reconnects: whoever
            runs this starts it again (a restarted agent takes its account over).
    """
    names = agents or TeamPlan.of(robot).names
    hosts = [AgentHost(robot, name, address, password, team, trust) for name in names]
    ended = threading.Event()
    try:
        for host in hosts:
            host.on_end(lambda _host: ended.set())
        if ready is not None:
            ready([host.jid for host in hosts])
        while not ended.wait(GIVE_BACK_EVERY_S):
            _peers().give_back_memory()
        why = next(host.ended for host in hosts if host.ended)
        raise PlatformUnreachable(address, f"{why}; 'agents serve' stops")
    finally:
        close_all(hosts)
