"""Uniform current (PHYSICS.md: damping acts on velocity relative to the water)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_mujoco.errors import UsvError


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
