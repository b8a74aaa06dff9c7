"""Twin-thruster allocation: exact inverse when feasible, yaw moment kept when saturated."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.allocation import TwinThrusterAllocation
from usv_mujoco.controllers.gains import ControllerError

# Asymmetric lever arms catch swapped terms; y_p, y_s are positive distances.
Y_P, Y_S = 1.1, 0.9
LIMITS_P = (-100.0, 242.7)
LIMITS_S = (-90.0, 230.0)


def _alloc() -> TwinThrusterAllocation:
    return TwinThrusterAllocation(port_y=Y_P, starboard_y=-Y_S, port_limits=LIMITS_P, starboard_limits=LIMITS_S)


def _wrench(tp: float, ts: float) -> tuple[float, float]:
    """PHYSICS.md §1: X = T_p + T_s, N = y_s T_s - y_p T_p."""
    return tp + ts, Y_S * ts - Y_P * tp


def test_forward_model_matches_physics_convention() -> None:
    a = _alloc()
    for tp, ts in [(10.0, 0.0), (0.0, 10.0), (50.0, -20.0)]:
        assert a.forward(tp, ts) == pytest.approx(_wrench(tp, ts))
    # More starboard thrust turns to port (N > 0).
    assert a.forward(0.0, 10.0)[1] > 0


def test_feasible_requests_are_reproduced_exactly() -> None:
    rng = np.random.default_rng(7)
    a = _alloc()
    for _ in range(200):
        tp = rng.uniform(*LIMITS_P)
        ts = rng.uniform(*LIMITS_S)
        x, n = _wrench(tp, ts)
        res = a.allocate(x, n)
        assert not res.saturated
        assert res.port_thrust == pytest.approx(tp, abs=1e-9)
        assert res.starboard_thrust == pytest.approx(ts, abs=1e-9)
        assert _wrench(res.port_thrust, res.starboard_thrust) == pytest.approx((x, n), abs=1e-9)


def test_positive_yaw_moment_means_more_starboard_thrust() -> None:
    res = _alloc().allocate(100.0, 50.0)
    assert res.starboard_thrust > res.port_thrust


def test_saturation_keeps_yaw_moment_and_reduces_surge() -> None:
    a = _alloc()
    x_req, n_req = 480.0, 60.0  # more surge than the thrusters give with this N
    res = a.allocate(x_req, n_req)
    assert res.saturated
    assert res.yaw_moment == pytest.approx(n_req, abs=1e-9)
    assert res.surge_force < x_req
    assert LIMITS_P[0] <= res.port_thrust <= LIMITS_P[1]
    assert LIMITS_S[0] <= res.starboard_thrust <= LIMITS_S[1]
    # The largest surge force with that N: one thruster at its forward limit.
    # Starboard at its max: T_p = (y_s T_s,max - N) / y_p.
    tp_if_s_max = (Y_S * LIMITS_S[1] - n_req) / Y_P
    # Port at its max: T_s = (N + y_p T_p,max) / y_s.
    ts_if_p_max = (n_req + Y_P * LIMITS_P[1]) / Y_S
    candidates = []
    if LIMITS_P[0] <= tp_if_s_max <= LIMITS_P[1]:
        candidates.append(tp_if_s_max + LIMITS_S[1])
    if LIMITS_S[0] <= ts_if_p_max <= LIMITS_S[1]:
        candidates.append(LIMITS_P[1] + ts_if_p_max)
    assert res.surge_force == pytest.approx(max(candidates), abs=1e-9)
    assert res.requested_surge_force == x_req and res.requested_yaw_moment == n_req


def test_infeasible_yaw_moment_is_clipped_to_its_maximum() -> None:
    a = _alloc()
    n_max = Y_S * LIMITS_S[1] - Y_P * LIMITS_P[0]
    n_min = Y_S * LIMITS_S[0] - Y_P * LIMITS_P[1]
    assert a.yaw_moment_range == pytest.approx((n_min, n_max))
    res = a.allocate(0.0, 10 * n_max)
    assert res.saturated
    assert res.yaw_moment == pytest.approx(n_max)
    assert (res.port_thrust, res.starboard_thrust) == pytest.approx((LIMITS_P[0], LIMITS_S[1]))
    res = a.allocate(0.0, -1e6)
    assert res.yaw_moment == pytest.approx(n_min)


def test_surge_force_range_is_tight() -> None:
    a = _alloc()
    for n in (-200.0, 0.0, 75.0, 300.0):
        lo, hi = a.surge_force_range(n)
        assert lo < hi
        for x in (lo, hi):
            res = a.allocate(x, n)
            assert not res.saturated
        for x in (lo - 1.0, hi + 1.0):
            res = a.allocate(x, n)
            assert res.saturated and res.yaw_moment == pytest.approx(n)


def test_zero_lateral_offset_thruster_is_supported() -> None:
    # CoM above the starboard thruster: only the port one makes a yaw moment.
    a = TwinThrusterAllocation(port_y=2.0, starboard_y=0.0, port_limits=(-10, 10), starboard_limits=(-10, 10))
    res = a.allocate(5.0, -4.0)
    assert res.port_thrust == pytest.approx(2.0) and res.starboard_thrust == pytest.approx(3.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"port_y": -1.0, "starboard_y": 1.0}, r"allocation\.port_y must be > starboard_y"),
        ({"port_limits": (10.0, 20.0)}, r"allocation\.port_limits must satisfy min <= 0 <= max"),
        ({"starboard_limits": (0.0, 0.0)}, r"allocation\.starboard_limits must satisfy"),
        ({"port_y": math.nan}, r"allocation\.port_y must be a finite number"),
    ],
)
def test_validation(kwargs: dict, message: str) -> None:
    base = {"port_y": 1.0, "starboard_y": -1.0, "port_limits": (-1, 1), "starboard_limits": (-1, 1)}
    base.update(kwargs)
    with pytest.raises(ControllerError, match=message):
        TwinThrusterAllocation(**base)


def test_non_finite_request_is_rejected() -> None:
    with pytest.raises(ControllerError, match=r"allocation\.surge_force must be a finite number"):
        _alloc().allocate(math.nan, 0.0)
