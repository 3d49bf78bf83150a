"""Message buses: how messages travel between agents.

Agents talk only through a :class:`Bus`: ``send`` posts a message, ``deliver`` hands posted
messages to their receivers. :class:`LocalBus` does this synchronously in the calling
thread, in first-in first-out order: the default, deterministic to the last message.
:class:`ThreadedBus` gives every agent its own thread, so a supervisor can stop waiting for
an agent that hangs; the agents run unchanged on either.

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


class Bus(Protocol):
    """The interface agents and the supervisor see."""

    errors: dict[str, str]

    def register(self, name: str, handler: Handler) -> None:
        """Deliver messages addressed to ``name`` to ``handler``."""
        ...

    def send(self, message: Message) -> None:
        """Post ``message`` to its receiver."""
        ...

    def deliver(self) -> None:
        """Deliver what has been posted (a threaded bus delivers all the time)."""
        ...


class _Recorder:
    def __init__(self, record: bool) -> None:
        self.record = record
        self.trace: list[Message] = []
        self.counts: Counter[str] = Counter({p: 0 for p in Performative})
        self.errors: dict[str, str] = {}
        self._handlers: dict[str, Handler] = {}

    def register(self, name: str, handler: Handler) -> None:
        """Deliver messages addressed to ``name`` to ``handler``."""
        self._handlers[name] = handler

    def _note(self, message: Message) -> None:
        self.counts[message.performative] += 1
        if self.record:
            self.trace.append(message)

    def _handle(self, message: Message) -> None:
        try:
            self._handlers[message.receiver](message)
        except Exception as exc:  # an agent's failure must not take the others down
            self._failed(message, exc)

    def _failed(self, message: Message, exc: Exception) -> None:
        if message.receiver not in self._handlers:
            self.errors[message.receiver] = "no such agent on the bus"
        else:
            self.errors[message.receiver] = f"{type(exc).__name__}: {exc}"


class LocalBus(_Recorder):
    """In-process, synchronous delivery in first-in, first-out order.

    Args:
        record: keep every message, in the order sent, in :attr:`trace`.
    """

    def __init__(self, record: bool = False) -> None:
        super().__init__(record)
        self._queue: deque[Message] = deque()

    def send(self, message: Message) -> None:
        """Count (and record) ``message`` and queue it for delivery."""
        self.counts[message.performative] += 1
        if self.record:
            self.trace.append(message)
        self._queue.append(message)

    def deliver(self) -> None:
        """Hand queued messages to their receivers until the queue is empty."""
        queue_, handlers = self._queue, self._handlers
        while queue_:
            message = queue_.popleft()
            try:
                handlers[message.receiver](message)
            except Exception as exc:  # an agent's failure must not take the others down
                self._failed(message, exc)


class ThreadedBus(_Recorder):
    """One thread per receiver: a hanging agent blocks only itself.

    Messages to one receiver keep their order; across receivers the trace's order may vary
    from run to run (the supervisor orders replies itself, so results do not).
    """

    def __init__(self, record: bool = False) -> None:
        super().__init__(record)
        self._queues: dict[str, queue.SimpleQueue[Message | None]] = {}
        self._lock = threading.Lock()

    def register(self, name: str, handler: Handler) -> None:
        """Deliver messages addressed to ``name`` to ``handler``, on a thread of its own."""
        super().register(name, handler)
        if name not in self._queues:
            inbox: queue.SimpleQueue[Message | None] = queue.SimpleQueue()
            self._queues[name] = inbox
            threading.Thread(
                target=self._serve, args=(inbox,), daemon=True, name=f"bus-{name}"
            ).start()

    def _serve(self, inbox: queue.SimpleQueue[Message | None]) -> None:
        while (message := inbox.get()) is not None:
            self._handle(message)

    def send(self, message: Message) -> None:
        """Count (and record) ``message`` and hand it to its receiver's thread."""
        with self._lock:
            self._note(message)
        target = self._queues.get(message.receiver)
        if target is None:
            self.errors[message.receiver] = "no such agent on the bus"
        else:
            target.put(message)

    def deliver(self) -> None:
        """Nothing to do: the receivers' threads deliver as messages arrive."""

    def close(self) -> None:
        """Stop the receivers' threads once they finish what they hold."""
        for inbox in self._queues.values():
            inbox.put(None)
