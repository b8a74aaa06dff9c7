"""Sensor noise exactly as gz-sensors' Gaussian noise model (the VRX 2 sensors' noise).

A noise block (SDF ``<noise type="gaussian">``) has a white-noise ``mean`` and
``stddev``, a bias drawn once at load (``bias_mean``, ``bias_stddev``, its
sign flipped with probability 1/2) that then evolves, when a dynamic bias is
set, as a first-order Gauss–Markov process (``dynamic_bias_stddev`` σ_b,
``dynamic_bias_correlation_time`` τ: the drawn value decays over τ while the
drift builds up), and a ``precision`` the output is rounded to. Per sample,
``dt`` seconds after the previous one::

    b ← e^(−dt/τ) b + N(0, σ_d),   σ_d = sqrt(−σ_b² τ/2 · expm1(−2 dt/τ))   (when σ_b > 0 and τ > 0)
    y = x + b + N(mean, stddev)
    y ← precision · round(y / precision)                                     (when precision > 0)

so the bias is an Ornstein–Uhlenbeck process sampled exactly: its drift has the stationary variance
σ_b² τ / 2 (σ_b is the intensity of the driving noise, per √s) and the autocorrelation e^(−|lag|/τ),
whatever the sample rate. Every draw comes from the generator given (a run's seeded
generator: the same seed, the same noise). Units are those of the measured quantity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.jit import compiled

__all__ = ["NOISE_WIDTH", "GaussianNoise", "NoiseParams", "apply_noise"]

#: one noise block's parameters: mean, stddev, dynamic-bias σ_b [per √s], its τ [s], precision
NOISE_WIDTH = 5
N_MEAN, N_STDDEV, N_SIGMA_B, N_TAU, N_PRECISION = range(NOISE_WIDTH)


@compiled
def apply_noise(noise, bias, channels, values, start, dt, normals, cursor):
    """gz-sensors' Gaussian noise (module docstring) on ``values[start : start + channels]``, compiled.

    ``noise``: the group's :data:`NOISE_WIDTH` parameters; ``bias`` (channels,): its biases, updated;
    ``dt`` [s] since the sensor's previous sample; the deviates are ``normals[cursor], …`` in order (the drift's
    of every channel first, then the white noise's). Returns the cursor after the deviates used.
    """
    sigma_b, tau = noise[N_SIGMA_B], noise[N_TAU]
    if sigma_b > 0.0 and tau > 0.0:
        sigma = math.sqrt(-(sigma_b**2) * tau / 2.0 * math.expm1(-2.0 * dt / tau))
        decay = math.exp(-dt / tau)
        for c in range(channels):
            bias[c] = decay * bias[c] + normals[cursor] * sigma
            cursor += 1
    mean, stddev, precision = noise[N_MEAN], noise[N_STDDEV], noise[N_PRECISION]
    for c in range(channels):
        values[start + c] = values[start + c] + bias[c]
    for c in range(channels):
        if stddev > 0.0:
            values[start + c] = values[start + c] + (mean + stddev * normals[cursor])
            cursor += 1
        else:
            values[start + c] = values[start + c] + mean
    if precision > 0.0:
        for c in range(channels):
            values[start + c] = np.rint(values[start + c] / precision) * precision
    return cursor


@dataclass(frozen=True)
class NoiseParams:
    """One gz-sensors Gaussian noise block (module docstring); all zero: no noise.

    Attributes:
        mean, stddev: white noise N(mean, stddev) added to every sample.
        bias_mean, bias_stddev: the constant bias b₀ ~ N(bias_mean, bias_stddev), sign flipped with p = 1/2.
        dynamic_bias_stddev: σ_b of the bias's Gauss–Markov drift (>= 0; per √s: stationary std σ_b √(τ/2)).
        dynamic_bias_correlation_time: τ of that drift [s] (> 0 when σ_b > 0).
        precision: the output's resolution (>= 0; 0: not rounded).
    """

    mean: float = 0.0
    stddev: float = 0.0
    bias_mean: float = 0.0
    bias_stddev: float = 0.0
    dynamic_bias_stddev: float = 0.0
    dynamic_bias_correlation_time: float = 0.0
    precision: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise UsvError(f"noise {f.name} must be a finite number, got {v!r}")
            if f.name not in {"mean", "bias_mean"} and v < 0:
                raise UsvError(f"noise {f.name} must be >= 0, got {v!r}")
        if self.dynamic_bias_stddev > 0 and self.dynamic_bias_correlation_time <= 0:
            raise UsvError("noise dynamic_bias_correlation_time must be > 0 s when dynamic_bias_stddev > 0")

    @property
    def dynamic(self) -> bool:
        return self.dynamic_bias_stddev > 0 and self.dynamic_bias_correlation_time > 0

    def as_array(self) -> np.ndarray:
        """The block as the compiled law takes it (:data:`NOISE_WIDTH` values: mean,
        stddev, dynamic-bias σ_b, its τ, precision)."""
        return np.array([self.mean, self.stddev, self.dynamic_bias_stddev, self.dynamic_bias_correlation_time,
                         self.precision])  # fmt: skip


class GaussianNoise:
    """The noise of one channel, or of ``shape`` independent channels (x, y, z of an IMU: each its own bias).

    Attributes:
        bias: the current bias, ``shape``: drawn at load, then following the recursion of the module docstring.
    """

    def __init__(self, params: NoiseParams, rng: np.random.Generator, shape: tuple[int, ...] = ()) -> None:
        self.params = params
        self.rng = rng
        self.shape = shape
        bias = rng.normal(params.bias_mean, params.bias_stddev, shape) if params.bias_stddev > 0 else np.full(
            shape, float(params.bias_mean))  # fmt: skip
        flip = rng.random(shape) < 0.5
        self.bias = np.where(flip, -bias, bias)

    def apply(self, value, dt: float):
        """The measured value of ``value`` (``shape``), ``dt`` [s] after the previous sample (>= 0): the one
        definition of the recursion, :func:`apply_noise`, with its deviates drawn now."""
        p = self.params
        out = np.array(np.broadcast_to(np.asarray(value, dtype=float), self.shape), dtype=float).reshape(-1)
        bias = np.array(self.bias, dtype=float).reshape(-1)
        draws = out.size * (int(p.dynamic) + int(p.stddev > 0))
        apply_noise(p.as_array(), bias, out.size, out, 0, float(dt), self.rng.standard_normal(draws), 0)
        self.bias = bias.reshape(self.shape)
        return out.reshape(self.shape)
