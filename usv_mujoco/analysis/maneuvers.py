"""The comparison's maneuvers by name and their default lengths (no NumPy: the command line's help names them)."""

from __future__ import annotations

#: the open-loop maneuvers of :func:`usv_mujoco.analysis.compare.run_pair`
MANEUVERS = ("speed-step", "turning-circle", "zigzag")
#: each maneuver's default length [s]
DEFAULT_DURATION = {"speed-step": 60.0, "turning-circle": 90.0, "zigzag": 90.0}
