"""Step-response metrics against analytic first- and second-order responses."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from usv_mujoco.analysis.metrics import MetricsError, rms_error_after, step_metrics


def _first_order(tau: float, amp: float, t_step: float, dt: float = 1e-3, t_end: float = 20.0):
    t = np.arange(0.0, t_end, dt)
    y = np.where(t < t_step, 0.0, amp * (1.0 - np.exp(-(t - t_step) / tau)))
    return t, y


@pytest.mark.parametrize(("tau", "amp", "t_step"), [(1.0, 1.5, 0.0), (0.7, -2.0, 1.2345)])
def test_first_order_step(tau: float, amp: float, t_step: float) -> None:
    t_end = 20.0
    t, y = _first_order(tau, amp, t_step, t_end=t_end)
    # Off the sample grid y(t_step) interpolates the record, so pass y0 there.
    on_grid = t_step == 0.0
    m = step_metrics(t, y, amp, t_step, y0=None if on_grid else 0.0)
    assert m["initial"] == pytest.approx(0.0, abs=1e-12)
    assert m["rise_time"] == pytest.approx(tau * math.log(9.0), rel=1e-4)
    assert m["settling_time"] == pytest.approx(tau * math.log(50.0), rel=1e-4)
    assert m["settled"] is True
    assert m["overshoot_percent"] == 0.0
    # Mean of amp·e^(-s/τ) over the last 10 % of the window [t_step, t_end].
    w = t[-1] - t_step
    s0 = 0.9 * w
    mean_err = amp * tau * (math.exp(-s0 / tau) - math.exp(-w / tau)) / (0.1 * w)
    assert m["steady_state_error"] == pytest.approx(mean_err, rel=1e-2, abs=1e-12)
    assert m["steady_state_error_percent"] == pytest.approx(100 * mean_err / abs(amp), rel=1e-2)


def test_underdamped_second_order_overshoot_and_peak_time() -> None:
    zeta, w = 0.3, 2.0
    wd = w * math.sqrt(1 - zeta**2)
    t = np.arange(0.0, 30.0, 1e-3)
    phi = math.acos(zeta)
    y = 1 - np.exp(-zeta * w * t) / math.sqrt(1 - zeta**2) * np.sin(wd * t + phi)
    m = step_metrics(t, y, 1.0, 0.0, y0=0.0)
    assert m["overshoot_percent"] == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-4)
    assert m["peak_time"] == pytest.approx(math.pi / wd, abs=2e-3)
    # Settling: the envelope e^(-ζωt)/sqrt(1-ζ²) bounds it from above.
    assert m["settling_time"] < math.log(50 / math.sqrt(1 - zeta**2)) / (zeta * w)
    assert m["settling_time"] > math.pi / wd


def test_downward_step_and_zero_setpoint() -> None:
    t = np.linspace(0.0, 10.0, 10001)
    y = 2.0 * np.exp(-t)  # 2 → 0
    m = step_metrics(t, y, 0.0, 0.0)
    assert m["initial"] == 2.0
    assert m["rise_time"] == pytest.approx(math.log(9.0), rel=1e-4)
    assert m["settling_time"] == pytest.approx(math.log(50.0), rel=1e-4)
    assert m["steady_state_error_percent"] is None


def test_never_settling_window_is_reported_without_nan() -> None:
    t = np.linspace(0.0, 10.0, 1001)
    y = 1.0 + 0.1 * np.sin(3 * t)  # oscillates ±10 % around the setpoint forever
    m = step_metrics(t, y, 1.0, 0.0, y0=0.0)
    assert m["settled"] is False and m["settling_time"] is None
    never = step_metrics(t, 0.5 * np.ones_like(t), 1.0, 0.0, y0=0.0)
    assert never["rise_time"] is None and never["settling_time"] is None
    for d in (m, never):
        json.dumps(d, allow_nan=False)  # raises on NaN or inf


def test_already_settled_is_zero() -> None:
    t = np.linspace(0.0, 5.0, 501)
    m = step_metrics(t, np.full_like(t, 1.01), 1.0, 0.0, y0=0.0)
    assert m["settling_time"] == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"setpoint": 0.0}, "there is no step"),
        ({"t_step": 50.0}, "t_step must lie in"),
        ({"y": [0.0, math.nan, 1.0]}, "finite"),
        ({"t": [0.0, 0.0, 1.0]}, "strictly increasing"),
        ({"y": [0.0, 1.0]}, "same length"),
        ({"band": 0.0}, r"band must be in \(0, 1\)"),
    ],
)
def test_step_metrics_validation(kwargs: dict, message: str) -> None:
    args = {"t": [0.0, 1.0, 2.0], "y": [0.0, 0.5, 1.0], "setpoint": 1.0, "t_step": 0.0}
    args.update(kwargs)
    with pytest.raises(MetricsError, match=message):
        step_metrics(**args)


def test_rms_error_after() -> None:
    t = np.linspace(0.0, 10.0, 100001)
    amp, w = 0.3, 2 * math.pi  # whole periods after t = 2
    y = 5.0 + amp * np.sin(w * t)
    assert rms_error_after(t, y, 5.0, 2.0) == pytest.approx(amp / math.sqrt(2), rel=1e-6)
    assert rms_error_after(t, np.full_like(t, 1.5), 1.0, 3.0) == pytest.approx(0.5)
    ref = np.cos(t)
    assert rms_error_after(t, ref + 0.2, ref, 0.0) == pytest.approx(0.2)
    # Non-uniform sampling: time-weighted.
    tn = np.array([0.0, 0.1, 10.0])
    assert rms_error_after(tn, np.array([1.0, 1.0, 1.0]), 0.0, 0.0) == pytest.approx(1.0)
    with pytest.raises(MetricsError, match="no samples at or after"):
        rms_error_after(t, y, 5.0, 11.0)
    with pytest.raises(MetricsError, match="setpoint must be a number or match"):
        rms_error_after(t, y, np.ones(3), 0.0)


def test_itae_of_constant_errors_is_the_closed_form_per_step():
    """|e| = c over a step of length T gives c T²/2; each setpoint change restarts the clock."""
    from usv_mujoco.analysis.metrics import itae

    t = np.linspace(0.0, 10.0, 100001)
    assert itae(t, np.zeros_like(t), 1.0) == pytest.approx(50.0, rel=1e-9)
    steps = np.where(t < 4.0, 1.0, 3.0)  # errors 1 for 4 s, then 3 for 6 s
    assert itae(t, np.zeros_like(t), steps) == pytest.approx(1 * 16 / 2 + 3 * 36 / 2, rel=1e-4)
    assert itae(t, steps, steps) == 0.0
    with_nan = np.where(t < 2.0, np.nan, 1.0)  # no setpoint yet: left out, the clock starts at t = 2
    assert itae(t, np.zeros_like(t), with_nan) == pytest.approx(64 / 2, rel=1e-4)


def test_itae_needs_two_samples_with_a_setpoint():
    from usv_mujoco.analysis.metrics import itae

    assert itae([0.0, 2.0], [0.0, 0.0], 1.0) == pytest.approx(2.0)  # trapezoid of (0, 2 s · 1) over 2 s
    with pytest.raises(MetricsError, match="at least two samples"):
        itae([0.0, 2.0], [0.0, 0.0], [np.nan, 1.0])


def test_cross_track_of_a_square_flown_off_its_legs() -> None:
    """A track 1 m outside each leg of a square, 4 m off at the start of the second leg (the turn in):
    max 4 m, beyond the first 10 m 1 m, RMS from the samples; samples of no leg are left out."""
    from usv_mujoco.analysis.metrics import cross_track

    wps = [(30.0, 0.0), (30.0, 30.0)]
    s = np.linspace(0.0, 30.0, 301)
    x = np.r_[s, 31.0 + np.where(s < 5.0, 3.0, 0.0), [99.0]]
    y = np.r_[np.full_like(s, -1.0), s, [99.0]]
    leg = np.r_[np.zeros_like(s), np.ones_like(s), [2.0]]
    y[:1] = 0.0  # the first leg starts at the first position on it
    r = cross_track(x, y, leg, wps)
    first, second = r["legs"]
    assert first["from"] == [0.0, 0.0] and second["from"] == [30.0, 0.0] and second["length_m"] == 30.0
    assert first["max_m"] == pytest.approx(1.0) and first["max_beyond_turn_m"] == pytest.approx(1.0)
    assert second["max_m"] == pytest.approx(4.0) and second["max_beyond_turn_m"] == pytest.approx(1.0)
    e2 = np.where(s < 5.0, 4.0, 1.0)
    assert second["rms_m"] == pytest.approx(math.sqrt(np.mean(e2**2)))
    assert r["max_m"] == pytest.approx(4.0) and r["max_beyond_turn_m"] == pytest.approx(1.0)
    assert cross_track(x, y, np.full_like(x, 7.0), wps)["legs"] == []


def test_cross_track_on_an_oblique_leg_away_from_the_origin() -> None:
    """A 3-4-5 leg from (5, 3) to (25, 18), the track 2 m to its left for the first 10 m, then 0.5 m to its
    right: the figures are those offsets (the leg's frame, not the world's axes)."""
    from usv_mujoco.analysis.metrics import cross_track

    start, end = np.array([5.0, 3.0]), np.array([25.0, 18.0])
    along_dir = (end - start) / 25.0
    left = np.array([-along_dir[1], along_dir[0]])
    s = np.linspace(0.0, 25.0, 501)
    offset = np.where(s < 9.0, 2.0, -0.5)
    points = start + np.outer(s, along_dir) + np.outer(offset, left)
    prior = np.array([[-5.0, 3.0], [0.0, 3.0]])  # the first leg, from the first position to (5, 3)
    xy = np.vstack([prior, points])
    leg = np.r_[[0, 0], np.ones(len(s))]
    r = cross_track(xy[:, 0], xy[:, 1], leg, [(5.0, 3.0), (25.0, 18.0)])
    first, second = r["legs"]
    assert first["from"] == [-5.0, 3.0] and first["length_m"] == pytest.approx(10.0) and first["max_m"] == 0.0
    assert second["from"] == [5.0, 3.0] and second["length_m"] == pytest.approx(25.0)
    assert second["max_m"] == pytest.approx(2.0) and second["max_beyond_turn_m"] == pytest.approx(0.5)
    assert second["rms_m"] == pytest.approx(math.sqrt(np.mean(offset**2)))
