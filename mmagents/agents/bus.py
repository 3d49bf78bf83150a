"""Message buses: how messages travel between agents.

Agents talk only through a :class:`Bus`: ``send`` posts a message, ``deliver`` hands posted
messages to their receivers. :class:`LocalBus` does this synchronously in the calling
thread, in first-in first-out order: the default, deterministic to the last message.
:class:`ThreadedBus` gives every agent its own thread, so a supervisor can stop waiting for
an agent that hangs; the agents run unchanged on either.

A receiver registered as a ``mailbox`` (the supervisor's inbox) only stores what it gets:
a bus may hand it its messages at once, in the order sent, instead of queueing them.

A message addressed to a tuple of receivers is handed to each in turn, and counted and
recorded once per receiver (in :attr:`counts` and :attr:`trace`), as a FIPA message with
several receivers is.

A bus never lets an agent's exception escape into another agent: it records it in
``errors`` (receiver -> description) and carries on, as a network would lose the reply.
"""

from __future__ import annotations

import queue
import threading
from collections import Counter, deque
from collections.abc import Callable
from typing import Protocol

from mmagents.agents.protocol import Message, Performative

Handler = Callable[[Message], None]
#: The conversation id of a solve's messages on an in-process bus.
CONVERSATION = "cnp-1"


class Bus(Protocol):
    """The interface agents and the supervisor's runtime see.

    Attributes:
        errors: receivers whose handler raised (or that do not exist), with a description.
        conversation: the conversation id of this solve's messages.
        trace: every message sent (and, over a network, received), when recording.
        counts: messages by performative, each receiver of a message counted once.
        dropped: messages that reached the supervisor but were not of this solve, each as
            ``{"sender", "performative", "conversation_id", "reason"}``.
    """

    errors: dict[str, str]
    conversation: str
    trace: list[Message]
    counts: Counter[str]
    dropped: list[dict[str, str]]

    def register(self, name: str, handler: Handler, mailbox: bool = False) -> None:
        """Deliver messages addressed to ``name`` to ``handler``.

        ``mailbox``: the handler only stores messages (thread-safely), so they may be handed
        to it as soon as they are sent.
        """
        ...

    def send(self, message: Message) -> None:
        """Post ``message`` to its receiver."""
        ...

    def deliver(self) -> None:
        """Deliver what has been posted (a threaded bus delivers all the time)."""
        ...

    def reset(self) -> None:
        """Forget the counts, the trace and the errors, for a new solve."""
        ...

    def close(self) -> None:
        """Let go of the receivers (and stop any threads serving them)."""
        ...


class Recorder:
    """What every bus keeps: its receivers, the counts, the trace and the errors.

    Args:
        record: keep every message, in the order sent, in :attr:`trace`.
    """

    def __init__(self, record: bool) -> None:
        self.record = record
        self.conversation = CONVERSATION
        self.trace: list[Message] = []
        self.counts: Counter[str] = Counter({p: 0 for p in Performative})
        self.errors: dict[str, str] = {}
        self.dropped: list[dict[str, str]] = []
        self._handlers: dict[str, Handler] = {}
        self._mailboxes: dict[str, Handler] = {}

    def register(self, name: str, handler: Handler, mailbox: bool = False) -> None:
        """Deliver messages addressed to ``name`` to ``handler`` (see :meth:`Bus.register`)."""
        self._handlers[name] = handler
        if mailbox:
            self._mailboxes[name] = handler
        else:
            self._mailboxes.pop(name, None)

    def reset(self) -> None:
        """Forget the counts, the trace and the errors, for a new solve."""
        self.trace.clear()
        self.counts = Counter({p: 0 for p in Performative})
        self.errors.clear()
        self.dropped.clear()

    def _note(self, message: Message) -> None:
        receiver = message.receiver
        if receiver.__class__ is str:
            self.counts[message.performative] += 1
            if self.record:
                self.trace.append(message)
            return
        self.counts[message.performative] += len(receiver)
        if self.record:
            self.trace.extend(message._replace(receiver=name) for name in receiver)

    def _handle(self, receiver: str, message: Message) -> None:
        try:
            self._handlers[receiver](message)
        except Exception as exc:  # an agent's failure must not take the others down
            self._failed(receiver, exc)

    def _failed(self, receiver: str, exc: Exception) -> None:
        if receiver not in self._handlers:
            self.errors[receiver] = "no such agent on the bus"
        else:
            self.errors[receiver] = f"{type(exc).__name__}: {exc}"


class LocalBus(Recorder):
    """In-process, synchronous delivery in first-in, first-out order.

    Args:
        record: keep every message, in the order sent, in :attr:`trace`.
    """

    def __init__(self, record: bool = False) -> None:
        super().__init__(record)
        self._queue: deque[Message] = deque()

    def send(self, message: Message) -> None:
        """Count (and record) ``message`` and queue it for delivery (a mailbox's: at once)."""
        receiver = message.receiver
        if self.record or receiver.__class__ is not str:
            self._note(message)
        else:  # the common case, inline: one receiver, no trace
            self.counts[message.performative] += 1
        mailbox = self._mailboxes.get(receiver) if receiver.__class__ is str else None
        if mailbox is None:
            self._queue.append(message)
        else:
            mailbox(message)

    def deliver(self) -> None:
        """Hand queued messages to their receivers until the queue is empty."""
        queue_, handlers = self._queue, self._handlers
        while queue_:
            message = queue_.popleft()
            receiver = message.receiver
            for name in (receiver,) if receiver.__class__ is str else receiver:
                try:
                    handlers[name](message)
                except Exception as exc:  # an agent's failure must not take the others down
                    self._failed(name, exc)

    def reset(self) -> None:
        """Drop anything undelivered and forget the counts, the trace and the errors."""
        super().reset()
        self._queue.clear()

    def close(self) -> None:
        """Let go of the receivers (it holds them, and they it)."""
        self._queue.clear()
        self._handlers.clear()


class ThreadedBus(Recorder):
    """One thread per receiver: a hanging agent blocks only itself.

    Messages to one receiver keep their order; across receivers the trace's order may vary
    from run to run (the supervisor orders replies itself, so results do not).
    """

    def __init__(self, record: bool = False) -> None:
        super().__init__(record)
        self._queues: dict[str, queue.SimpleQueue[Message | None]] = {}
        self._lock = threading.Lock()

    def register(self, name: str, handler: Handler, mailbox: bool = False) -> None:
        """Deliver messages addressed to ``name`` to ``handler``, on a thread of its own.

        A mailbox gets its messages at once, from the sender's thread.
        """
        super().register(name, handler, mailbox)
        if mailbox:
            return
        if name not in self._queues:
            inbox: queue.SimpleQueue[Message | None] = queue.SimpleQueue()
            self._queues[name] = inbox
            threading.Thread(
                target=self._serve, args=(name, inbox), daemon=True, name=f"bus-{name}"
            ).start()

    def _serve(self, name: str, inbox: queue.SimpleQueue[Message | None]) -> None:
        while (message := inbox.get()) is not None:
            self._handle(name, message)

    def send(self, message: Message) -> None:
        """Count (and record) ``message`` and hand it to each receiver's thread."""
        with self._lock:
            self._note(message)
        receiver = message.receiver
        for name in (receiver,) if isinstance(receiver, str) else receiver:
            mailbox = self._mailboxes.get(name)
            target = self._queues.get(name)
            if mailbox is not None:
                mailbox(message)
            elif target is None:
                self.errors[name] = "no such agent on the bus"
            else:
                target.put(message)

    def deliver(self) -> None:
        """Nothing to do: the receivers' threads deliver as messages arrive."""

    def close(self) -> None:
        """Stop the receivers' threads once they finish what they hold."""
        for inbox in self._queues.values():
            inbox.put(None)
        self._queues.clear()
