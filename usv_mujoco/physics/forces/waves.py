"""Pierson–Moskowitz three-component waves (PHYSICS.md §7, VRX wave model).

    ω_p = 2π/T_p,  ω_i = ω_p s^(i-1)  (i = 0, 1, 2; s the scale)
    S(ω) = α g²/ω⁵ exp(-5/4 (ω_p/ω)⁴),  α = 0.0081
    A_i = γ √(2 S(ω_i) Δ_i),  Δ_0 = ω_p(1 - 1/s), Δ_1 = ω_p(s - 1/s)/2, Δ_2 = ω_p(s - 1)
    k_i = ω_i²/g (deep water),  d_i = mean direction rotated by (i - 1)·angle
    η(x, y, t) = (1 - e^(-(t - t_0)/τ)) Σ A_i cos(k_i d_i·(x, y) - ω_i t + φ_i)

η is the water height above the calm level [m] at world point (x, y) [m] and
time t [s]; t_0 is when the waves were switched on (0 for a run that starts
with them). The phases φ_i are drawn from the injected generator (VRX uses
zero phases; ``random_phases=False`` reproduces that). The one definition of
η is :func:`wave_elevation` (compiled); it drives buoyancy, and through
:meth:`WaveField.elevation` the viewer's water surface.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.jit import buffer, compiled, record
from usv_mujoco.physics.values import Waves

PM_ALPHA = 0.0081
WAVE_GRAVITY = 9.81


#: Record of the compiled elevation law: the three components and the ramp.
WAVE_LAW = np.dtype(
    [
        ("n_components", "i8"),  # components in use: 0 (calm water) or 3
        ("amplitude", "f8", (3,)),  # A_i [m]
        ("kx", "f8", (3,)),  # k_i d_i,x [rad/m]
        ("ky", "f8", (3,)),  # k_i d_i,y [rad/m]
        ("omega", "f8", (3,)),  # ω_i [rad/s]
        ("phase", "f8", (3,)),  # φ_i [rad]
        ("ramp_time", "f8"),  # τ [s], 0 = no ramp
        ("start_time", "f8"),  # t_0 [s]
    ],
    align=True,
)


@compiled
def wave_ramp(waves, t):
    """Start-up factor 1 - e^(-(t - t_0)/τ) (0 before t_0; 1 without a ramp) [-]."""
    tau = waves.ramp_time
    if tau <= 0.0:
        return 1.0
    age = t - waves.start_time
    return 1.0 - math.exp(-age / tau) if age > 0.0 else 0.0


@compiled
def ramped_elevation(waves, ramp, x, y, t):
    """η [m] above the calm level at world (x, y) [m], time t [s], for the start-up factor ``ramp`` = wave_ramp(t).

    The ramp is an argument so that a caller evaluating many points at one time computes it once.
    """
    total = 0.0
    for i in range(waves.n_components):
        total += waves.amplitude[i] * math.cos(waves.kx[i] * x + waves.ky[i] * y - waves.omega[i] * t + waves.phase[i])
    return ramp * total


@compiled
def wave_elevation(waves, x, y, t):
    """η [m] above the calm level at world (x, y) [m], time t [s] (module docstring)."""
    return ramped_elevation(waves, wave_ramp(waves, t), x, y, t)


@compiled
def elevation_at(waves_buffer, x, y, t):
    """η [m] of a wave record passed as :func:`~usv_mujoco.physics.jit.buffer` (the entry point from Python)."""
    return wave_elevation(waves_buffer.view(WAVE_LAW)[0], x, y, t)


@compiled
def ramp_at(waves_buffer, t):
    """The start-up factor of a wave record passed as :func:`~usv_mujoco.physics.jit.buffer`."""
    return wave_ramp(waves_buffer.view(WAVE_LAW)[0], t)


@compiled
def elevation_at_points(waves_buffer, xs, ys, t, out):
    """η at every point of the flat arrays ``xs``, ``ys`` into ``out`` [m] (wave record as a buffer)."""
    waves = waves_buffer.view(WAVE_LAW)[0]
    ramp = wave_ramp(waves, t)
    for i in range(xs.shape[0]):
        out[i] = ramped_elevation(waves, ramp, xs[i], ys[i], t)


@compiled
def elevation_along(waves_buffer, xs, ys, ts, out):
    """η at each (xs[i], ys[i], ts[i]) [m, m, s] into ``out`` [m]: along a track (wave record as a buffer)."""
    waves = waves_buffer.view(WAVE_LAW)[0]
    for i in range(xs.shape[0]):
        out[i] = wave_elevation(waves, xs[i], ys[i], ts[i])


def calm_law() -> np.ndarray:
    """The wave record of flat water (no component)."""
    return record(WAVE_LAW)


class WaveField:
    """η(x, y, t) of given parameters and phases; the record the compiled laws read."""

    def __init__(self, params: Waves, rng: np.random.Generator | None = None, start_time: float = 0.0) -> None:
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
        law = record(WAVE_LAW)
        law.n_components = 3
        law.amplitude[0] = self.amplitudes
        law.kx[0] = self.kx
        law.ky[0] = self.ky
        law.omega[0] = self.omegas
        law.phase[0] = self.phases
        law.ramp_time = params.ramp_time
        law.start_time = self.start_time
        #: (1,) record of :data:`WAVE_LAW` (what the compiled buoyancy law reads)
        self.law = law
        self._buffer = buffer(law)

    def ramp(self, t: float) -> float:
        """Start-up factor 1 - e^(-(t - t_start)/τ) (0 before the start) [-]."""
        return ramp_at(self._buffer, float(t))

    def elevation(self, x, y, t):
        """Water height η [m] at world (x, y) [m], time t [s]; x, y (and t) scalars or arrays."""
        return elevation_of(self._buffer, x, y, t)

    @property
    def variance(self) -> float:
        """Stationary elevation variance Σ A_i²/2 [m²] (after the ramp)."""
        return float(np.sum(self.amplitudes**2) / 2)


def elevation_of(waves_buffer: np.ndarray, x, y, t):
    """η [m] of a wave record given as :func:`~usv_mujoco.physics.jit.buffer` at world (x, y) [m] and time t [s]:
    scalars, or arrays (x, y at one time, or x, y and t along a track)."""
    if np.ndim(t) > 0:
        xb, yb, tb = (np.ascontiguousarray(a, dtype=float).ravel() for a in np.broadcast_arrays(x, y, t))
        out = np.empty(xb.size)
        elevation_along(waves_buffer, xb, yb, tb, out)
        return out.reshape(np.broadcast(x, y, t).shape)
    if np.ndim(x) == 0 and np.ndim(y) == 0:
        return elevation_at(waves_buffer, float(x), float(y), float(t))
    xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    out = np.empty(xb.size)
    elevation_at_points(waves_buffer, np.ascontiguousarray(xb).ravel(), np.ascontiguousarray(yb).ravel(), float(t), out)
    return out.reshape(xb.shape)


_CALM = buffer(calm_law())


def calm_elevation(x, y, t):
    """Flat water (η = 0)."""
    return elevation_of(_CALM, x, y, t)
