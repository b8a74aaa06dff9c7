"""PID: closed-form responses, anti-windup, derivative filter, bumpless reset, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.gains import AntiWindup, ControllerError, PidGains
from usv_mujoco.controllers.pid import Pid


def _plant_step(y: float, u: float, dt: float, tau: float, gain: float) -> float:
    """Exact zero-order-hold step of τ ẏ = -y + K u."""
    a = math.exp(-dt / tau)
    return a * y + (1.0 - a) * gain * u


def test_p_only_first_order_plant_matches_closed_form() -> None:
    tau, gain, kp, r, dt = 0.8, 2.0, 3.0, 1.5, 1e-3
    pid = Pid(PidGains(kp=kp))
    y = 0.0
    ys = []
    for _ in range(3000):
        ys.append(y)
        u = pid.update(r, y, dt)
        y = _plant_step(y, u, dt, tau, gain)
    ys = np.array(ys)
    k = np.arange(ys.size)
    y_ss = gain * kp * r / (1.0 + gain * kp)
    # Exact discrete closed loop: y_(k+1) = λ y_k + (1 - a) K kp r.
    a = math.exp(-dt / tau)
    lam = a - (1.0 - a) * gain * kp
    np.testing.assert_allclose(ys, y_ss * (1.0 - lam**k), rtol=0, atol=1e-12)
    # Continuous closed loop: y = y_ss (1 - exp(-(1 + K kp) t / τ)).
    t = k * dt
    continuous = y_ss * (1.0 - np.exp(-(1.0 + gain * kp) * t / tau))
    np.testing.assert_allclose(ys, continuous, rtol=0, atol=0.01 * y_ss)


def test_pi_removes_steady_state_error_under_disturbance() -> None:
    tau, gain, dt = 1.0, 2.0, 0.01
    pid = Pid(PidGains(kp=1.0, ki=2.0))
    y = 0.0
    for _ in range(3000):
        u = pid.update(1.0, y, dt)
        y = _plant_step(y, u - 0.3, dt, tau, gain)  # constant input disturbance
    assert y == pytest.approx(1.0, abs=1e-6)
    assert pid.integral == pytest.approx(0.5 + 0.3, abs=1e-5)  # K u = y → u = 0.5 + d


def _recovery_time(mode: AntiWindup) -> float:
    """Setpoint 5 (needs u = 2.5 > 1) for 10 s, then 1; time to get within 2 % of 1."""
    tau, gain, dt = 1.0, 2.0, 0.01
    pid = Pid(PidGains(kp=0.5, ki=1.0, output_min=-1.0, output_max=1.0, anti_windup=mode, tracking_gain=5.0))
    y = 0.0
    t_change, inside_since = 10.0, None
    for k in range(int(60 / dt)):
        t = k * dt
        r = 5.0 if t < t_change else 1.0
        u = pid.update(r, y, dt)
        assert -1.0 <= u <= 1.0
        y = _plant_step(y, u, dt, tau, gain)
        if t >= t_change:
            if abs(y - 1.0) <= 0.02:
                inside_since = t if inside_since is None else inside_since
            else:
                inside_since = None
    assert inside_since is not None, f"{mode} never recovered"
    return inside_since - t_change


def test_anti_windup_recovers_much_faster_than_plain_integration() -> None:
    plain = _recovery_time(AntiWindup.NONE)
    conditional = _recovery_time(AntiWindup.CONDITIONAL)
    back = _recovery_time(AntiWindup.BACK_CALCULATION)
    assert plain > 20.0  # 10 s of windup at error ~3 must be unwound
    assert conditional < 0.25 * plain
    assert back < 0.25 * plain


def test_conditional_integration_freezes_integrator_while_saturated() -> None:
    pid = Pid(PidGains(kp=1.0, ki=1.0, output_max=1.0))
    pid.update(10.0, 0.0, 0.1)
    frozen = pid.integral
    for _ in range(100):
        assert pid.update(10.0, 0.0, 0.1) == 1.0
    assert pid.integral == frozen
    # The error changes sign: the integrator unwinds immediately.
    pid.update(-1.0, 0.0, 0.1)
    assert pid.integral < frozen


def test_back_calculation_settles_at_the_tracking_equilibrium_for_any_dt() -> None:
    ki, kt, e = 1.0, 2.0, 5.0
    # Continuous back-calculation: dI/dt = ki e + kt (u_max - I) → I* = u_max + ki e / kt.
    continuous = 1.0 + ki * e / kt
    for dt in (0.001, 0.1, 10.0, 1e6):
        pid = Pid(
            PidGains(
                kp=0.0,
                ki=ki,
                output_max=1.0,
                anti_windup=AntiWindup.BACK_CALCULATION,
                tracking_gain=kt,
            )
        )
        for _ in range(int(max(20.0 / dt, 20))):
            out = pid.update(e, 0.0, dt)
            assert out <= 1.0
        assert out == 1.0
        assert 1.0 <= pid.integral <= continuous + 1e-9
        if dt <= 0.001:
            assert pid.integral == pytest.approx(continuous, rel=0.01)


def test_derivative_filter_decays_with_its_time_constant() -> None:
    kd, tf, dt, step = 2.0, 0.2, 1e-3, 0.5
    pid = Pid(PidGains(kp=0.0, kd=kd, derivative_time_constant=tf))
    pid.update(0.0, 0.0, dt)
    out = np.array([pid.update(0.0, step, dt) for _ in range(1000)])
    t = np.arange(out.size) * dt
    # Continuous response of the filtered derivative to a measurement step Δ:
    # D(t) = -kd (Δ / tf) exp(-t / tf).
    expected = -kd * step / tf * np.exp(-t / tf)
    np.testing.assert_allclose(out, expected, rtol=0, atol=0.01 * kd * step / tf)
    # Fitted decay time constant.
    slope = np.polyfit(t[:600], np.log(-out[:600]), 1)[0]
    assert -1.0 / slope == pytest.approx(tf, rel=1e-3)
    # Unfiltered derivative: a one-sample spike of -kd Δ / dt.
    raw = Pid(PidGains(kp=0.0, kd=kd))
    raw.update(0.0, 0.0, dt)
    assert raw.update(0.0, step, dt) == pytest.approx(-kd * step / dt)
    assert raw.update(0.0, step, dt) == 0.0


def test_no_derivative_kick_on_setpoint_step() -> None:
    pid = Pid(PidGains(kp=1.0, kd=5.0))
    pid.update(0.0, 0.0, 0.01)
    assert pid.update(1.0, 0.0, 0.01) == pytest.approx(1.0)  # P only, no kd·Δr/dt


def test_bumpless_reset_continues_the_output() -> None:
    pid = Pid(PidGains(kp=2.0, ki=1.0))
    for _ in range(50):
        out = pid.update(1.0, 0.2, 0.1)
    pid.reset(output=out)
    # A different error on the next update: the output still continues.
    assert pid.update(3.0, 0.0, 0.1) == pytest.approx(out, abs=1e-12)
    nxt = pid.update(3.0, 0.0, 0.1)
    assert nxt - out == pytest.approx(1.0 * 3.0 * 0.1)  # one integration step
    pid.reset()
    assert pid.integral == 0.0
    assert pid.update(1.0, 0.0, None) == pytest.approx(2.0)


def test_preload_is_clipped_to_the_limits() -> None:
    pid = Pid(PidGains(kp=1.0, ki=1.0, output_min=-1.0, output_max=1.0))
    pid.reset(output=5.0)
    assert pid.update(0.0, 0.0, 0.1) == 1.0


def test_output_limits_override_for_one_update() -> None:
    pid = Pid(PidGains(kp=10.0))
    assert pid.update(1.0, 0.0, 0.1, output_limits=(-2.0, 3.0)) == 3.0
    assert pid.update(1.0, 0.0, 0.1) == 10.0
    assert pid.update(0.0, 0.0, 0.1, feed_forward=-4.0, output_limits=(-2.0, 3.0)) == -2.0


def test_integral_zone_stops_integration_for_large_errors() -> None:
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_zone=0.5))
    pid.update(2.0, 0.0, 1.0)
    assert pid.integral == 0.0
    pid.update(0.4, 0.0, 1.0)
    assert pid.integral == pytest.approx(0.4)


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf])
def test_bad_dt_is_a_clear_error(dt: float) -> None:
    pid = Pid(PidGains())
    with pytest.raises(ControllerError, match=r"pid\.update\.dt must be"):
        pid.update(1.0, 0.0, dt)


def test_dt_none_only_on_first_update() -> None:
    pid = Pid(PidGains(kp=1.0, ki=1.0))
    assert pid.update(1.0, 0.0, None) == 1.0
    assert pid.integral == 0.0
    with pytest.raises(ControllerError, match="dt is required after the first update"):
        pid.update(1.0, 0.0, None)


@pytest.mark.parametrize("field", ["setpoint", "measurement", "feed_forward"])
def test_non_finite_inputs_are_rejected(field: str) -> None:
    pid = Pid(PidGains())
    kwargs = {"setpoint": 1.0, "measurement": 0.0, "dt": 0.1, "feed_forward": 0.0}
    kwargs[field] = math.nan
    with pytest.raises(ControllerError, match=f"pid.update.{field} must be a finite number"):
        pid.update(**kwargs)


def test_large_and_small_dt_stay_finite() -> None:
    pid = Pid(PidGains(kp=1.0, ki=0.5, kd=0.3, derivative_time_constant=0.05, output_min=-10.0, output_max=10.0))
    for dt, y in ((1e-9, 0.0), (1e-9, 1e-6), (1e4, 2.0), (1e-6, -3.0)):
        out = pid.update(1.0, y, dt)
        assert math.isfinite(out) and -10.0 <= out <= 10.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"kp": -1.0}, r"pid\.kp must be >= 0, got -1\.0"),
        ({"ki": math.nan}, r"pid\.ki must be a finite number"),
        ({"output_min": 1.0, "output_max": 1.0}, r"pid\.output_min must be < output_max"),
        ({"output_min": math.nan}, r"pid\.output_min must be a number or \+/-inf"),
        ({"derivative_time_constant": -0.1}, r"pid\.derivative_time_constant must be >= 0"),
        ({"tracking_gain": 0.0}, r"pid\.tracking_gain must be > 0"),
        ({"integral_zone": 0.0}, r"pid\.integral_zone must be > 0"),
        ({"anti_windup": "clamp"}, r"NONE, CONDITIONAL, BACK_CALCULATION"),
    ],
)
def test_gain_validation_names_field_and_range(kwargs: dict, message: str) -> None:
    with pytest.raises(ControllerError, match=message):
        PidGains(**kwargs)


def test_controller_error_is_a_value_error() -> None:
    with pytest.raises(ValueError):
        PidGains(kp=-1.0)
