"""Successive over-relaxation on a streak of accepted moves the same way."""

from __future__ import annotations

MAX_RELAXATION = 1.9
RELAXATION_GAIN = 0.3


class Streak:
    """Counts an agent's accepted moves in a row the same way, and relaxes on that streak.

    When an agent keeps moving the same way it is crossing a long valley one short stride at
    a time, and reaching past the bottom of its own estimate of the minimum shortens the
    trip. ``relaxation`` is 1 at first, then grows by ``gain`` per move of the streak, up to
    ``cap``; a move the other way resets it.
    """

    gain = RELAXATION_GAIN
    cap = MAX_RELAXATION

    def __init__(self) -> None:
        self._last_direction = 0
        self._streak = 0
        #: How far past its estimate of the minimum the agent reaches (1 = to it).
        self.relaxation = min(self.cap, 1.0)

    def reset(self) -> None:
        """Forget the streak."""
        self._last_direction = 0
        self._streak = 0
        self.relaxation = min(self.cap, 1.0)

    def _count(self, direction: int) -> bool:
        """Note an accepted move in ``direction``; True when it continues the streak."""
        same = direction == self._last_direction
        self._streak = self._streak + 1 if same else 0
        self._last_direction = direction
        self.relaxation = min(self.cap, 1.0 + self.gain * self._streak)
        return same
