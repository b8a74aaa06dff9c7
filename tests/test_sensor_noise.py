"""gz-sensors' Gaussian noise model: white noise, the bias drawn once with a random sign, the Gauss–Markov
dynamic bias (independent of the sample rate), precision rounding; every branch, against its statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.sensors.noise import GaussianNoise, NoiseParams

#: the VRX 2 IMU's accelerometer block (m/s²), VRX_TASKS.md §4
ACCEL = NoiseParams(stddev=0.021, bias_mean=0.05, bias_stddev=0.0075, dynamic_bias_stddev=3.75e-4,
                    dynamic_bias_correlation_time=175.0, precision=0.005)  # fmt: skip


def test_white_noise_has_its_mean_and_standard_deviation():
    noise = GaussianNoise(NoiseParams(mean=0.01, stddev=0.021), np.random.default_rng(1))
    y = np.array([noise.apply(2.0, 0.01) for _ in range(40000)])
    assert np.std(y) == pytest.approx(0.021, rel=0.05)
    assert np.mean(y) == pytest.approx(2.01, abs=3 * 0.021 / math.sqrt(40000))


def test_a_mean_without_a_standard_deviation_is_an_offset():
    noise = GaussianNoise(NoiseParams(mean=0.01), np.random.default_rng(9), shape=(2,))
    np.testing.assert_array_equal(noise.apply([1.0, -1.0], 0.01), [1.01, -0.99])


def test_the_bias_is_drawn_once_with_a_random_sign():
    p = NoiseParams(bias_mean=0.05, bias_stddev=0.0075)
    noise = GaussianNoise(p, np.random.default_rng(2), shape=(20000,))
    b = noise.bias
    assert np.mean(b < 0) == pytest.approx(0.5, abs=0.015)
    assert np.mean(np.abs(b)) == pytest.approx(0.05, rel=0.01) and np.std(np.abs(b)) == pytest.approx(0.0075, rel=0.05)
    np.testing.assert_array_equal(noise.apply(np.zeros(20000), 0.01), b)  # no white noise, no drift: the bias
    np.testing.assert_array_equal(noise.apply(np.ones(20000), 5.0), 1.0 + b)  # constant without a dynamic part
    fixed = GaussianNoise(NoiseParams(bias_mean=0.3), np.random.default_rng(3), shape=(1000,))
    assert set(np.round(fixed.bias, 12)) == {-0.3, 0.3}  # bias_stddev 0: ± bias_mean


@pytest.mark.parametrize("dt", [0.5, 5.0, 35.0])
def test_the_dynamic_bias_is_gauss_markov_whatever_the_sample_rate(dt: float):
    sigma, tau = 3.75e-4, 175.0
    noise = GaussianNoise(NoiseParams(dynamic_bias_stddev=sigma, dynamic_bias_correlation_time=tau),
                          np.random.default_rng(4), shape=(40000,))  # fmt: skip
    steps = round(tau / dt)
    for _ in range(steps):
        first = noise.apply(np.zeros(40000), dt)
    for _ in range(steps):
        second = noise.apply(np.zeros(40000), dt)
    stationary = sigma**2 * tau / 2  # σ_b is the driving intensity per √s
    var1, var2 = stationary * (1 - math.exp(-2)), stationary * (1 - math.exp(-4))  # grown from 0 for τ, then 2τ
    assert np.var(first) == pytest.approx(var1, rel=0.03) and np.var(second) == pytest.approx(var2, rel=0.03)
    corr = np.corrcoef(first, second)[0, 1]
    assert corr == pytest.approx(math.exp(-1) * math.sqrt(var1 / var2), abs=0.015)  # e^(-lag/τ), lag = τ


def test_the_drawn_bias_decays_over_the_correlation_time():
    p = NoiseParams(bias_mean=0.05, dynamic_bias_stddev=1e-9, dynamic_bias_correlation_time=10.0)
    noise = GaussianNoise(p, np.random.default_rng(5), shape=(4,))
    start = noise.bias.copy()
    for _ in range(100):
        y = noise.apply(np.zeros(4), 0.1)
    np.testing.assert_allclose(y, start * math.exp(-1), atol=1e-7)


def test_precision_rounds_to_its_steps():
    noise = GaussianNoise(NoiseParams(precision=0.005), np.random.default_rng(6))
    ramp = np.linspace(9.80, 9.82, 401)
    y = np.array([noise.apply(x, 0.01) for x in ramp])
    np.testing.assert_allclose(y / 0.005, np.round(y / 0.005), atol=1e-9)
    assert sorted(set(np.round(y, 9))) == pytest.approx([9.8, 9.805, 9.81, 9.815, 9.82])
    assert np.max(np.abs(y - ramp)) <= 0.0025 + 1e-12


def test_the_vrx_accelerometer_block_reads_gravity_within_its_errors():
    noise = GaussianNoise(ACCEL, np.random.default_rng(7), shape=(3,))
    y = np.array([noise.apply([0.0, 0.0, 9.8], 0.01) for _ in range(5000)])  # 50 s at 100 Hz
    assert np.all(np.abs(y.mean(axis=0) - [0.0, 0.0, 9.8]) < 0.05 + 4 * 0.0075)  # the bias, within 4 sigma
    assert np.allclose(y.std(axis=0), 0.021, rtol=0.1)  # white noise (+ rounding's 0.005/sqrt(12))


def test_the_same_generator_gives_the_same_noise():
    a = GaussianNoise(ACCEL, np.random.default_rng(8), shape=(3,))
    b = GaussianNoise(ACCEL, np.random.default_rng(8), shape=(3,))
    for _ in range(10):
        np.testing.assert_array_equal(a.apply([1.0, 2.0, 3.0], 0.01), b.apply([1.0, 2.0, 3.0], 0.01))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"stddev": -1.0}, "noise stddev must be >= 0"),
        ({"precision": math.nan}, "noise precision must be a finite number"),
        ({"dynamic_bias_stddev": 1e-3}, "dynamic_bias_correlation_time must be > 0 s"),
        ({"mean": "0"}, "noise mean must be a finite number"),
    ],
)
def test_bad_noise_blocks_are_refused(kwargs: dict, message: str):
    with pytest.raises(UsvError, match=message):
        NoiseParams(**kwargs)
