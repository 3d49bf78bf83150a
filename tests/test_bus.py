"""The message buses: delivery order, recording, and an agent's exception kept to itself."""

from __future__ import annotations

from mmagents.agents.bus import LocalBus, ThreadedBus
from mmagents.agents.protocol import Message, Performative


def _message(receiver: str, number: int) -> Message:
    return Message(Performative.INFORM, "supervisor", receiver, "c", number)


def test_local_bus_delivers_in_order_and_records() -> None:
    bus = LocalBus(record=True)
    got: list[tuple[str, int]] = []
    bus.register("a", lambda m: got.append(("a", m.round)))
    bus.register("b", lambda m: got.append(("b", m.round)))
    for number, receiver in enumerate(["a", "b", "a"], start=1):
        bus.send(_message(receiver, number))
    assert got == []  # nothing moves before deliver()
    bus.deliver()
    assert got == [("a", 1), ("b", 2), ("a", 3)]
    assert [m.round for m in bus.trace] == [1, 2, 3]
    assert bus.counts[Performative.INFORM] == 3


def test_an_agents_exception_is_recorded_not_raised() -> None:
    for bus in (LocalBus(), ThreadedBus()):

        def boom(message: Message) -> None:
            raise ValueError("bad")

        bus.register("a", boom)
        bus.send(_message("a", 1))
        bus.send(_message("nobody", 1))
        bus.deliver()
        if isinstance(bus, ThreadedBus):
            bus.close()
            import time

            deadline = time.monotonic() + 5
            while "a" not in bus.errors and time.monotonic() < deadline:
                time.sleep(0.01)
        assert bus.errors["a"] == "ValueError: bad"
        assert bus.errors["nobody"] == "no such agent on the bus"
