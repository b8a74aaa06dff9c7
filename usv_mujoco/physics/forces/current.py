"""Uniform current (PHYSICS.md: damping and added mass act on the velocity relative to the water).

With V_c the water velocity in world ENU and R the body → world rotation, the
current in body axes is c_b = Rᵀ V_c, the origin's velocity relative to the
water ν_r = [v - c_b, ω], and since V_c is constant in the world its body
components change as d(c_b)/dt = -ω × c_b: the transport term ω × c_b of the
relative acceleration (:mod:`usv_mujoco.physics.forces.added_mass`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import cross, rotate_inverse
from usv_mujoco.physics.jit import compiled


@dataclass(frozen=True)
class CurrentParams:
    """Uniform current: ``speed`` [m/s] towards ``direction`` [rad] (ENU from +x)."""

    speed: float = 0.0
    direction: float = 0.0

    def __post_init__(self) -> None:
        for name in ("speed", "direction"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise UsvError(f"current.{name} must be a finite number, got {v!r}")
        if not 0 <= self.speed <= 10:
            raise UsvError(f"current speed must be in [0, 10] m/s, got {self.speed}")

    def velocity_world(self) -> np.ndarray:
        """Water velocity in world ENU [m/s] (horizontal)."""
        return np.array([self.speed * math.cos(self.direction), self.speed * math.sin(self.direction), 0.0])


@compiled
def current_in_body(rotation, current_world):
    """c_b = Rᵀ V_c (3-tuple) [m/s] of the world water velocity ``current_world`` (3-tuple)."""
    return rotate_inverse(rotation, current_world[0], current_world[1], current_world[2])


@compiled
def relative_velocity(nu, current_body):
    """ν_r = [v - c_b, ω] (6-tuple): body velocity ``nu`` (6-tuple) relative to the water."""
    return (nu[0] - current_body[0], nu[1] - current_body[1], nu[2] - current_body[2], nu[3], nu[4], nu[5])


@compiled
def current_transport(omega, current_body):
    """ω × c_b (3-tuple) [m/s²]: what d(ν_r)/dt adds to d(ν)/dt in a constant world current."""
    return cross(omega[0], omega[1], omega[2], current_body[0], current_body[1], current_body[2])
