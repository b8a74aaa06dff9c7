"""Where a thruster is: its kinematics in base_link, as the URDF reader finds them for the parameter reader.

:class:`ThrusterFrames` is what the Gazebo parameter reader (:mod:`usv_mujoco.description.gazebo`) asks the
URDF's kinematics (:mod:`usv_mujoco.description.mjcf`) about each thruster it finds, through a
:data:`FrameLookup`; body FLU axes, metres, at zero joint angles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from usv_mujoco.errors import DescriptionError

__all__ = ["FrameLookup", "ThrusterFrames", "unit"]


@dataclass(frozen=True)
class ThrusterFrames:
    """Kinematics of one thruster in base_link at zero joint angles."""

    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    pivot: tuple[float, float, float]
    link: str


#: (propeller link name or None, propeller joint name or None, engine joint name or None) → frames
FrameLookup = Callable[[str | None, str | None, str | None], ThrusterFrames]


def unit(v) -> tuple[float, float, float]:
    """The unit vector of ``v`` (a 3-vector; DescriptionError for zero length)."""
    n = float(np.linalg.norm(v))
    if n == 0:
        raise DescriptionError("thruster direction has zero length")
    return tuple(float(c) for c in v / n)  # type: ignore[return-value]
