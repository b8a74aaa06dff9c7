"""Comparing simulation times.

A simulation time is accumulated by adding the step ``dt`` [s], so it drifts from its nominal value by
rounding: 5000 steps of 4 ms end at 20.000000000000004 s. Two times closer than :data:`TIME_SLACK` are
the same instant: the step ending at 20.000000000000004 s ends exactly at 20 s (a state boundary, a
command step, a sensor's sample time).
"""

from __future__ import annotations

import math

__all__ = ["TIME_SLACK", "Ticks"]

#: two simulation times closer than this are the same instant [s] (far below any step, far above rounding)
TIME_SLACK = 1e-9


class Ticks:
    """The sample times of a periodic sampler of the step loop (a lidar, a contact sensor): every ``period`` [s],
    the first one period after ``start`` [s]."""

    def __init__(self, start: float, period: float) -> None:
        self.period = period
        self.next_time = start + period

    def steps_to_next(self, t: float, dt: float) -> int:
        """Physics steps of ``dt`` [s] from time ``t`` [s] until the next tick is due (0: now)."""
        left = self.next_time - t - TIME_SLACK
        return 0 if left <= 0 else max(1, math.ceil(left / dt - 1e-9))

    def due(self, t: float) -> bool:
        """Whether a tick is due at time ``t`` [s] (the first step at or after it); if so, the next one is set
        past ``t``."""
        if t + TIME_SLACK < self.next_time:
            return False
        while self.next_time <= t + TIME_SLACK:
            self.next_time += self.period
        return True
