"""Wind force (PHYSICS.md §4, seed §1.4.3, VRX wind plugin) and OU gusts.

Wind velocity in world ENU: V = (V̄ + v_g)(cos θ, sin θ, 0), θ the direction
the air moves towards. The gust v_g is an Ornstein–Uhlenbeck process with
standard deviation K [m/s] and correlation time τ [s], advanced once per
step of Δt:  v_g ← v_g + (Δt/τ)(-v_g + K √(2τ/Δt) n),  n ~ N(0, 1), drawn
from an injected ``numpy.random.Generator``.

Models (coefficients C_x, C_y, C_n from the description):
* ``body`` (VRX 1 / seed): V_R = Rᵀ V (boat velocity ignored), body axes:
  τ = [C_x V_Rx|V_Rx|, C_y V_Ry|V_Ry|, 0, 0, 0, -2 C_n V_Rx V_Ry].
* ``apparent`` (VRX 2): w = V - v_origin (world, horizontal); force
  (C_x w_x|w_x|, C_y w_y|w_y|, 0) and yaw moment -2 C_n w_x w_y in world axes,
  returned rotated into body axes.
Both act at the CoM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.params import WindCoefficients


@dataclass(frozen=True)
class WindParams:
    """Mean wind and gusts.

    Attributes:
        speed: mean speed V̄ [m/s] (0 to 60).
        direction: direction the wind blows towards [rad], ENU from +x.
        gust_gain: OU standard deviation K [m/s] (>= 0).
        gust_tau: OU correlation time τ [s] (> 0).
    """

    speed: float = 0.0
    direction: float = 0.0
    gust_gain: float = 0.0
    gust_tau: float = 2.0

    def __post_init__(self) -> None:
        for name in ("speed", "direction", "gust_gain", "gust_tau"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise UsvError(f"wind.{name} must be a finite number, got {v!r}")
        if not 0 <= self.speed <= 60:
            raise UsvError(f"wind speed must be in [0, 60] m/s, got {self.speed}")
        if not 0 <= self.gust_gain <= 30:
            raise UsvError(f"wind gust gain must be in [0, 30] m/s, got {self.gust_gain}")
        if self.gust_tau <= 0:
            raise UsvError(f"wind gust time constant must be > 0 s, got {self.gust_tau}")


class GustProcess:
    """Ornstein–Uhlenbeck gust speed [m/s]; deterministic for a seeded generator."""

    def __init__(self, gain: float, tau: float, rng: np.random.Generator) -> None:
        self.gain = gain
        self.tau = tau
        self.rng = rng
        self.value = 0.0

    def step(self, dt: float) -> float:
        if self.gain > 0.0:
            n = self.rng.standard_normal()
            self.value += (dt / self.tau) * (-self.value + self.gain * math.sqrt(2 * self.tau / dt) * n)
        return self.value


def wind_velocity(params: WindParams, gust: float) -> np.ndarray:
    """World wind velocity [m/s] for the mean plus ``gust`` [m/s]."""
    s = params.speed + gust
    return np.array([s * math.cos(params.direction), s * math.sin(params.direction), 0.0])


def wind_wrench(
    coeffs: WindCoefficients,
    wind_world: np.ndarray,
    rotation: np.ndarray,
    origin_velocity_world: np.ndarray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Wind wrench [N, N m], body axes about the CoM (see module docstring)."""
    w = np.zeros(6) if out is None else out
    if coeffs.model == "body":
        vr = rotation.T @ wind_world
        vx, vy = vr[0], vr[1]
        w[:] = 0.0
        w[0] = coeffs.cx * vx * abs(vx)
        w[1] = coeffs.cy * vy * abs(vy)
        w[5] = -2.0 * coeffs.cn * vx * vy
        return w
    wx = wind_world[0] - origin_velocity_world[0]
    wy = wind_world[1] - origin_velocity_world[1]
    f_world = np.array([coeffs.cx * wx * abs(wx), coeffs.cy * wy * abs(wy), 0.0])
    m_world = np.array([0.0, 0.0, -2.0 * coeffs.cn * wx * wy])
    w[0:3] = rotation.T @ f_world
    w[3:6] = rotation.T @ m_world
    return w
