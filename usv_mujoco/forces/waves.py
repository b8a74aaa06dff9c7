"""Pierson–Moskowitz three-component waves (PHYSICS.md §7, VRX wave model).

    ω_p = 2π/T_p,  ω_i = ω_p s^(i-1)  (i = 0, 1, 2; s the scale)
    S(ω) = α g²/ω⁵ exp(-5/4 (ω_p/ω)⁴),  α = 0.0081
    A_i = γ √(2 S(ω_i) Δ_i),  Δ_0 = ω_p(1 - 1/s), Δ_1 = ω_p(s - 1/s)/2, Δ_2 = ω_p(s - 1)
    k_i = ω_i²/g (deep water),  d_i = mean direction rotated by (i - 1)·angle
    η(x, y, t) = (1 - e^(-(t - t_0)/τ)) Σ A_i cos(k_i d_i·(x, y) - ω_i t + φ_i)

η is the water height above the calm level [m] at world point (x, y) [m] and
time t [s]; t_0 is when the waves were switched on (0 for a run that starts
with them). The phases φ_i are drawn from the injected generator (VRX uses
zero phases; ``random_phases=False`` reproduces that). The same
:meth:`WaveField.elevation` drives buoyancy and the viewer's water surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_mujoco.errors import UsvError

PM_ALPHA = 0.0081
WAVE_GRAVITY = 9.81


@dataclass(frozen=True)
class WaveParams:
    """Wave field settings.

    Attributes:
        period: peak period T_p [s] (> 0).
        gain: amplitude gain γ [-] (>= 0).
        direction: mean direction the waves travel towards [rad], ENU from +x.
        scale: frequency spread s between components [-] (> 1).
        angle: direction spread between components [rad].
        ramp_time: start-up ramp time constant τ [s] (>= 0, 0 = no ramp).
    """

    period: float = 5.0
    gain: float = 0.1
    direction: float = 0.0
    scale: float = 2.5
    angle: float = 0.4
    ramp_time: float = 2.0
    random_phases: bool = True

    def __post_init__(self) -> None:
        for name in ("period", "gain", "direction", "scale", "angle", "ramp_time"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise UsvError(f"waves.{name} must be a finite number, got {v!r}")
        if not 0.1 <= self.period <= 60:
            raise UsvError(f"waves.period must be in [0.1, 60] s, got {self.period}")
        if not 0 <= self.gain <= 20:
            raise UsvError(f"waves.gain must be in [0, 20], got {self.gain}")
        if self.scale <= 1:
            raise UsvError(f"waves.scale must be > 1, got {self.scale}")
        if self.ramp_time < 0:
            raise UsvError(f"waves.ramp_time must be >= 0, got {self.ramp_time}")


class WaveField:
    """Evaluates η(x, y, t) for given parameters and phases."""

    def __init__(self, params: WaveParams, rng: np.random.Generator | None = None, start_time: float = 0.0) -> None:
        """Args: params; rng: draws the phases; start_time: when the ramp starts [s] (waves switched on then)."""
        self.params = params
        self.start_time = float(start_time)
        wp = 2 * math.pi / params.period
        s = params.scale
        omegas = np.array([wp / s, wp, wp * s])
        widths = np.array([wp * (1 - 1 / s), wp * (s - 1 / s) / 2, wp * (s - 1)])
        spectrum = PM_ALPHA * WAVE_GRAVITY**2 / omegas**5 * np.exp(-1.25 * (wp / omegas) ** 4)
        self.amplitudes = params.gain * np.sqrt(2 * spectrum * widths)
        self.omegas = omegas
        self.wavenumbers = omegas**2 / WAVE_GRAVITY
        dirs = params.direction + (np.arange(3) - 1) * params.angle
        self.kx = self.wavenumbers * np.cos(dirs)
        self.ky = self.wavenumbers * np.sin(dirs)
        if params.random_phases and rng is not None:
            self.phases = rng.uniform(0.0, 2 * math.pi, 3)
        else:
            self.phases = np.zeros(3)
        # scalar copies for the hot path
        self._terms = tuple(
            (float(a), float(kx), float(ky), float(w), float(p))
            for a, kx, ky, w, p in zip(self.amplitudes, self.kx, self.ky, self.omegas, self.phases)
        )

    def ramp(self, t: float) -> float:
        """Start-up factor 1 - e^(-(t - t_start)/τ) (0 before the start) [-]."""
        tau = self.params.ramp_time
        if tau <= 0:
            return 1.0
        age = t - self.start_time
        return 1.0 - math.exp(-age / tau) if age > 0 else 0.0

    def elevation(self, x, y, t: float):
        """Water height η [m] at world (x, y) [m], time t [s]; x, y scalars or arrays."""
        if np.ndim(x) == 0 and np.ndim(y) == 0:
            total = 0.0
            for a, kx, ky, w, p in self._terms:
                total += a * math.cos(kx * x + ky * y - w * t + p)
            return self.ramp(t) * total
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        total = np.zeros(np.broadcast(x, y).shape)
        for a, kx, ky, w, p in self._terms:
            total += a * np.cos(kx * x + ky * y - w * t + p)
        return self.ramp(t) * total

    @property
    def variance(self) -> float:
        """Stationary elevation variance Σ A_i²/2 [m²] (after the ramp)."""
        return float(np.sum(self.amplitudes**2) / 2)


def calm_elevation(x, y, t: float):
    """Flat water (η = 0)."""
    if np.ndim(x) == 0 and np.ndim(y) == 0:
        return 0.0
    return np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)
