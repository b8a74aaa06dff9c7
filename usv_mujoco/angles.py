"""Angles for people: degrees in files, on the command line and in titles; radians everywhere else.

The conversions of that edge. An angle read from a file or a flag [deg] becomes radians with
:func:`radians_from_file`; one written back for people (``scenario.toml``, ``summary.json``, a plot's title)
is :func:`degrees_for_file`: the shortest decimal whose radians are exactly the value's, so that a file read
and written again says what it said.
"""

from __future__ import annotations

import math
from typing import Any

from usv_mujoco.errors import UsvError

__all__ = ["degrees_for_file", "radians_from_file"]


def degrees_for_file(radians: float) -> float:
    """``radians`` [rad] in degrees: the shortest decimal whose radians are exactly ``radians``."""
    exact = math.degrees(radians)
    for digits in range(1, 18):
        candidate = float(f"{exact:.{digits}g}")
        if math.radians(candidate) == radians:
            return candidate
    return exact


def radians_from_file(where: str, value: Any) -> float:
    """An angle [deg] of a file or a flag, checked (a finite number; the error names ``where``), in radians."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UsvError(f"{where} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise UsvError(f"{where} must be a finite number, got {value!r}")
    return math.radians(value)
