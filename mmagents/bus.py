"""Message buses: how messages travel between agents.

Agents talk only through a :class:`Bus`: ``send`` posts a message, ``deliver`` hands the
posted messages to their receivers until none is left (replies posted meanwhile included).
:class:`LocalBus` does this synchronously in the calling thread, the default; another
transport (threads, processes, a network) implements the same three methods without any
change to the agents.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable
from typing import Protocol

from mmagents.protocol import Message, Performative

Handler = Callable[[Message], None]


class Bus(Protocol):
    """The interface agents see."""

    def register(self, name: str, handler: Handler) -> None:
        """Deliver messages addressed to ``name`` to ``handler``."""
        ...

    def send(self, message: Message) -> None:
        """Post ``message`` to its receiver."""
        ...

    def deliver(self) -> None:
        """Deliver every posted message, and those posted while delivering, in order."""
        ...


class LocalBus:
    """In-process, synchronous delivery in first-in, first-out order.

    Args:
        record: keep every message, in the order sent, in :attr:`trace`.
    """

    def __init__(self, record: bool = False) -> None:
        self._handlers: dict[str, Handler] = {}
        self._queue: deque[Message] = deque()
        self.record = record
        self.trace: list[Message] = []
        self.counts: Counter[str] = Counter({p: 0 for p in Performative})

    def register(self, name: str, handler: Handler) -> None:
        """Deliver messages addressed to ``name`` to ``handler``."""
        self._handlers[name] = handler

    def send(self, message: Message) -> None:
        """Count (and record) ``message`` and queue it for delivery."""
        self.counts[message.performative] += 1
        if self.record:
            self.trace.append(message)
        self._queue.append(message)

    def deliver(self) -> None:
        """Hand queued messages to their receivers until the queue is empty."""
        queue, handlers = self._queue, self._handlers
        while queue:
            message = queue.popleft()
            handlers[message.receiver](message)
