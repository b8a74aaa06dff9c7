"""Surge-speed and heading controllers: feed-forward, tuning formulas, wrap at ±180°."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.gains import ControllerError, PidGains
from usv_mujoco.controllers.heading import (
    HeadingController,
    HeadingGains,
    tune_heading_pid,
    wrap_angle,
)
from usv_mujoco.controllers.speed import (
    SpeedGains,
    SurgeSpeedController,
    surge_feed_forward,
    tune_surge_pi,
)
from usv_mujoco.description.params import Hydrodynamics

HYDRO = Hydrodynamics(x_u=51.3, x_uu=72.4, x_dot_u=0.0)


# --- speed ---


@pytest.mark.parametrize("speed", [0.0, 0.7, 1.5, -0.8])
def test_feed_forward_is_the_steady_damping_force(speed: float) -> None:
    expected = 51.3 * speed + 72.4 * speed * abs(speed)
    assert surge_feed_forward(HYDRO, speed) == pytest.approx(expected)
    ctrl = SurgeSpeedController(SpeedGains(pid=PidGains(kp=0.0), reference_time_constant=None), HYDRO)
    assert ctrl.update(speed, 0.3, None) == pytest.approx(expected)


def test_feed_forward_off_without_hydrodynamics_or_when_disabled() -> None:
    gains = SpeedGains(pid=PidGains(kp=0.0), reference_time_constant=None)
    assert SurgeSpeedController(gains).update(1.5, 0.0, None) == 0.0
    off = SpeedGains(pid=PidGains(kp=0.0), reference_time_constant=None, feed_forward=False)
    assert SurgeSpeedController(off, HYDRO).update(1.5, 0.0, None) == 0.0


def test_lambda_tuned_pi_gives_first_order_closed_loop_on_linear_plant() -> None:
    # Linearised surge at U0: m δu̇ = δX - d δu. The lambda-tuned PI (zero on the
    # plant pole) must make the closed loop first order with time constant λ.
    m, x_u, x_uu, u0, lam = 258.0, 51.3, 72.4, 1.5, 1.2
    d = x_u + 2 * x_uu * u0
    gains = SpeedGains(pid=tune_surge_pi(m, x_u, x_uu, u0, lam), reference_time_constant=None)
    ctrl = SurgeSpeedController(gains)  # no feed-forward: pure feedback on δu
    dt, sub, step = 0.01, 10, 0.1
    du, out = 0.0, []
    for k in range(1000):
        out.append(du)
        force = ctrl.update(step, du, dt if k else None)
        for _ in range(sub):
            du += dt / sub * (force - d * du) / m
    t = np.arange(len(out)) * dt
    np.testing.assert_allclose(out, step * (1 - np.exp(-t / lam)), atol=0.01 * step)


def test_speed_loop_has_zero_steady_state_error_with_model_mismatch() -> None:
    ctrl = SurgeSpeedController(SpeedGains(), HYDRO)
    m, x_u, x_uu = 300.0, 51.3 * 1.3, 72.4 * 0.8  # plant differs from the model
    u, dt = 0.0, 0.01
    for k in range(3000):
        force = ctrl.update(1.5, u, dt if k else None)
        for _ in range(5):
            u += dt / 5 * (force - x_u * u - x_uu * u * abs(u)) / m
    assert u == pytest.approx(1.5, abs=1e-4)


def test_speed_reference_model_is_first_order_from_measured_speed() -> None:
    tau = 1.5
    ctrl = SurgeSpeedController(SpeedGains(reference_time_constant=tau), HYDRO)
    dt = 0.05
    u0 = 0.4
    ctrl.update(2.0, u0, None)
    assert ctrl.reference == u0
    for k in range(1, 60):
        ctrl.update(2.0, u0, dt)
        expected = 2.0 + (u0 - 2.0) * math.exp(-k * dt / tau)
        assert ctrl.reference == pytest.approx(expected, rel=1e-12)
        assert ctrl.reference_acceleration == pytest.approx((2.0 - expected) / tau, rel=1e-9)


def test_speed_gains_validation() -> None:
    with pytest.raises(ControllerError, match=r"speed\.reference_time_constant must be > 0"):
        SpeedGains(reference_time_constant=0.0)
    with pytest.raises(ControllerError, match=r"speed\.feed_forward_mass must be >= 0"):
        SpeedGains(feed_forward_mass=-1.0)
    with pytest.raises(ControllerError, match=r"tune_surge_pi\.closed_loop_time_constant"):
        tune_surge_pi(258.0, 51.3, 72.4, 1.5, 0.0)


# --- heading ---


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 0.0),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (3 * math.pi, -math.pi),
        (2 * math.pi + 0.1, 0.1),
        (-2 * math.pi - 0.1, -0.1),
        (math.radians(358.0), math.radians(-2.0)),
        (-1e-20, -1e-20),
    ],
)
def test_wrap_angle(angle: float, expected: float) -> None:
    w = wrap_angle(angle)
    assert -math.pi <= w < math.pi
    assert w == pytest.approx(expected, abs=1e-12)


def test_heading_error_wraps_the_short_way_at_180() -> None:
    kp = 100.0
    ctrl = HeadingController(HeadingGains(pid=PidGains(kp=kp), yaw_rate_damping=0.0))
    # Want 179°, at -179°: the short way is 2° clockwise → negative yaw moment.
    n = ctrl.update(math.radians(179.0), math.radians(-179.0), 0.0, None)
    assert n == pytest.approx(kp * math.radians(-2.0))
    ctrl2 = HeadingController(HeadingGains(pid=PidGains(kp=kp), yaw_rate_damping=0.0))
    n2 = ctrl2.update(math.radians(-179.0), math.radians(179.0), 0.0, None)
    assert n2 == pytest.approx(kp * math.radians(2.0))


def test_no_derivative_spike_when_heading_crosses_180() -> None:
    kd, dt = 50.0, 0.01
    ctrl = HeadingController(HeadingGains(pid=PidGains(kp=0.0, kd=kd), yaw_rate_damping=0.0))
    rate = 0.5  # [rad/s], crossing +π → -π
    psi = math.pi - 0.05
    outs = []
    for k in range(20):
        outs.append(ctrl.update(math.pi, wrap_angle(psi), rate, dt if k else None))
        psi += rate * dt
    # Derivative on the unwrapped heading: -kd r, never -kd (2π/dt).
    np.testing.assert_allclose(outs[1:], -kd * rate, rtol=1e-6)


def test_yaw_rate_damping_term() -> None:
    ctrl = HeadingController(HeadingGains(pid=PidGains(kp=10.0), yaw_rate_damping=80.0))
    assert ctrl.update(0.3, 0.3, 0.25, None) == pytest.approx(-80.0 * 0.25)


def test_heading_tuning_places_the_closed_loop_poles() -> None:
    inertia, n_r, w, z = 450.0, 400.0, 0.7, 1.2
    pid, k_r = tune_heading_pid(inertia, n_r, w, z, None)
    roots = np.roots([inertia, n_r + k_r, pid.kp])
    # Roots of s² + 2 ζ ω s + ω²: -ω (ζ ± sqrt(ζ² - 1)).
    expected = -w * (z + np.array([1, -1]) * math.sqrt(z * z - 1))
    np.testing.assert_allclose(np.sort(roots.real), np.sort(expected), rtol=1e-9)
    assert pid.ki == 0.0
    pid_i, _ = tune_heading_pid(inertia, n_r, w, z, 20.0)
    assert pid_i.ki == pytest.approx(pid.kp / 20.0)


def test_heading_pd_step_on_linear_yaw_plant_matches_second_order() -> None:
    # Unsaturated small step with ζ = 1: ψ(t) = Δ (1 - (1 + ω t) e^(-ω t)).
    inertia, n_r, w = 450.0, 400.0, 0.6
    pid, k_r = tune_heading_pid(inertia, n_r, w, 1.0, None)
    ctrl = HeadingController(HeadingGains(pid=pid, yaw_rate_damping=k_r))
    dt, sub, step = 0.01, 10, 0.2
    psi = r = 0.0
    out = []
    for k in range(2000):
        out.append(psi)
        n = ctrl.update(step, psi, r, dt if k else None)
        for _ in range(sub):
            r += dt / sub * (n - n_r * r) / inertia
            psi += dt / sub * r
    t = np.arange(len(out)) * dt
    expected = step * (1 - (1 + w * t) * np.exp(-w * t))
    np.testing.assert_allclose(out, expected, atol=0.01 * step)


def test_heading_inputs_validated() -> None:
    ctrl = HeadingController()
    with pytest.raises(ControllerError, match=r"heading\.heading must be a finite number"):
        ctrl.update(0.0, math.nan, 0.0, None)
    with pytest.raises(ControllerError, match=r"heading\.yaw_rate_damping must be >= 0"):
        HeadingGains(yaw_rate_damping=-1.0)
