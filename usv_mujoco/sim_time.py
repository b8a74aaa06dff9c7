"""Comparing simulation times.

A simulation time is accumulated by adding the step ``dt`` [s], so it drifts from its nominal value by
rounding: 5000 steps of 4 ms end at 20.000000000000004 s. Two times closer than :data:`TIME_SLACK` are
the same instant: the step ending at 20.000000000000004 s ends exactly at 20 s (a state boundary, a
command step, a sensor's sample time).
"""

from __future__ import annotations

__all__ = ["TIME_SLACK"]

#: two simulation times closer than this are the same instant [s] (far below any step, far above rounding)
TIME_SLACK = 1e-9
