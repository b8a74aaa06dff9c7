"""The holonomic pose keeper of the X layout: its thrust matrix against the closed form, allocation that is
exact when feasible and keeps the force's direction when not, zero steady pose error against a steady
disturbance on the 3-DOF plant, and the VRX tasks on the converted VRX 2 X-layout description."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import linprog

from usv_mujoco.analysis.fossen3dof import Fossen3DOF
from usv_mujoco.controllers.estimation import PlanarEstimate
from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.controllers.holonomic import HolonomicGains, MatrixAllocation, PoseKeeper
from usv_mujoco.controllers.inverse_thrust import achievable_thrust_range
from usv_mujoco.description.load import load_vessel


@pytest.fixture(scope="module")
def x_vessel(convert_cached):
    return load_vessel(convert_cached("vrx2", "X").mjcf_path)


@pytest.fixture(scope="module")
def x_plant(x_vessel) -> Fossen3DOF:
    return Fossen3DOF(x_vessel.params, x_vessel.mass, float(x_vessel.inertia_com[2][2]), x_vessel.com,
                      thrust_lag=False)  # fmt: skip


@pytest.fixture(scope="module")
def x_allocation(x_vessel, x_plant) -> MatrixAllocation:
    return MatrixAllocation(x_plant.allocation_matrix(),
                            [achievable_thrust_range(t.mapping) for t in x_vessel.params.thrusters])  # fmt: skip


def test_the_x_layouts_thrust_matrix_is_the_closed_form_about_the_com(x_vessel, x_plant):
    """Column i: (c_i, s_i, x_i s_i − y_i c_i) with (x_i, y_i) relative to the CoM; the layout pushes
    sideways both ways (the two bow thrusters point one diagonal, the stern ones the other)."""
    cx, cy = x_vessel.com[0], x_vessel.com[1]
    expected = np.array([[t.direction[0], t.direction[1],
                          (t.position[0] - cx) * t.direction[1] - (t.position[1] - cy) * t.direction[0]]
                         for t in x_vessel.params.thrusters]).T  # fmt: skip
    np.testing.assert_allclose(x_plant.allocation_matrix(), expected, rtol=1e-12, atol=1e-12)
    assert len(x_vessel.params.thrusters) == 4 and np.linalg.matrix_rank(expected) == 3


def test_a_feasible_request_is_met_exactly_within_the_limits(x_allocation):
    rng = np.random.default_rng(3)
    lo, hi = x_allocation.limits[:, 0], x_allocation.limits[:, 1]
    for _ in range(200):
        tau = rng.uniform(-1, 1, 3) * (600.0, 600.0, 600.0)
        a = x_allocation.allocate(*tau)
        t = np.array(a.thrusts)
        assert not a.saturated and a.scale == 1.0
        np.testing.assert_allclose(x_allocation.matrix @ t, tau, atol=1e-6)
        np.testing.assert_allclose(a.achieved, tau, atol=1e-6)
        assert np.all(t >= lo - 1e-9) and np.all(t <= hi + 1e-9)
        least_norm = x_allocation.pseudo_inverse @ tau
        if np.all(least_norm >= lo) and np.all(least_norm <= hi):
            np.testing.assert_allclose(t, least_norm, atol=1e-9)  # no shift when none is needed


def test_the_redundant_thruster_moves_a_thrust_off_its_reverse_limit(x_allocation):
    """A pure sway force whose least-norm thrusts need more than the 1000 N a propeller gives in reverse
    is still met exactly, by shifting along B's null vector."""
    lo = x_allocation.limits[:, 0]
    for sway in np.linspace(500.0, 3000.0, 26):
        least_norm = x_allocation.pseudo_inverse @ np.array([0.0, sway, 0.0])
        a = x_allocation.allocate(0.0, sway, 0.0)
        if np.any(least_norm < lo) and not a.saturated:
            np.testing.assert_allclose(a.achieved, (0.0, sway, 0.0), atol=1e-6)
            assert np.all(np.array(a.thrusts) >= lo - 1e-9)
            return
    pytest.fail("no sway force in 500-3000 N needed the null-space shift")


@pytest.mark.parametrize("tau", [(8000.0, 0.0, 0.0), (-3000.0, 2500.0, 0.0), (0.0, 0.0, 9000.0),
                                 (1000.0, -4000.0, -3000.0)])  # fmt: skip
def test_an_infeasible_request_is_scaled_as_far_as_any_thrusts_allow_keeping_its_direction(x_allocation, tau):
    a = x_allocation.allocate(*tau)
    assert a.saturated and 0.0 < a.scale < 1.0
    np.testing.assert_allclose(a.achieved, a.scale * np.array(tau), rtol=1e-6, atol=1e-6)
    # the largest scale any thrusts inside the limits reach (a linear programme in (T, s)): maximise s
    n = x_allocation.matrix.shape[1]
    lp = linprog(np.r_[np.zeros(n), -1.0], A_eq=np.c_[x_allocation.matrix, -np.array(tau)], b_eq=np.zeros(3),
                 bounds=[*map(tuple, x_allocation.limits), (0.0, 1.0)])  # fmt: skip
    assert lp.status == 0 and a.scale == pytest.approx(lp.x[-1], rel=1e-6)


def test_thrusters_that_cannot_push_sideways_are_refused():
    twin = [[1.0, 1.0], [0.0, 0.0], [1.0, -1.0]]  # two stern thrusters along x at y = ±1 m
    with pytest.raises(ControllerError, match="rank < 3"):
        MatrixAllocation(twin, [(-100.0, 250.0)] * 2)
    with pytest.raises(ControllerError, match="min <= 0 < max"):
        MatrixAllocation(np.eye(3), [(10.0, 250.0)] * 3)
    with pytest.raises(ControllerError, match="3 x n"):
        MatrixAllocation(np.eye(3), [(-1.0, 1.0)] * 2)


def test_the_keeper_holds_position_and_heading_against_a_steady_wind_on_the_3dof_plant(x_vessel):
    """From 8 m and 40° off, in a steady 6 m/s cross wind, the pose error falls to < 2 cm and < 0.1°:
    the inner integrals take up the wind (no steady-state error). The plant is the 3-DOF model with the
    X layout's thrusters at engine angle 0."""
    iz = float(x_vessel.inertia_com[2][2])
    plant = Fossen3DOF(x_vessel.params, x_vessel.mass, iz, x_vessel.com, wind=(0.0, 6.0), thrust_lag=False)
    goal = (8.0, -2.0, math.radians(40.0))
    keeper = PoseKeeper.from_params(x_vessel.params, x_vessel.com, x_vessel.mass, iz, goal)
    plant.reset()
    dt, period = 0.01, 5
    commands = dict.fromkeys(plant.thruster_names, 0.0)
    errors = []
    for k in range(int(150.0 / dt)):
        x, y, yaw, u, v, r = plant.state[:6]
        if k % period == 0:
            commands = keeper.commands(PlanarEstimate(k * dt, x, y, yaw, u, v, r))
        plant.step(dt, commands)
        errors.append((math.hypot(goal[0] - x, goal[1] - y), abs(math.remainder(goal[2] - yaw, math.tau))))
    final = np.array(errors[-int(10.0 / dt) :])
    assert final[:, 0].max() < 0.02 and math.degrees(final[:, 1].max()) < 0.1
    assert keeper.hold_since is not None and keeper.hold_since < 60.0
    assert max(e[0] for e in errors) < 8.6  # no overshoot beyond the start's distance to speak of


def test_the_keeper_limits_its_speed_far_from_the_goal(x_vessel):
    gains = HolonomicGains(max_speed=1.2, max_yaw_rate=0.3)
    keeper = PoseKeeper.from_params(x_vessel.params, x_vessel.com, x_vessel.mass, 700.0, (100.0, 50.0, 0.0),
                                    gains)  # fmt: skip
    u, v, r = keeper.setpoints(0.0, 0.0, math.pi / 2)
    assert math.hypot(u, v) == pytest.approx(1.2) and r == pytest.approx(-0.3)
    assert math.atan2(v, u) == pytest.approx(math.atan2(50.0, 100.0) - math.pi / 2)  # towards the goal, body axes
    assert keeper.setpoints(100.0, 50.0, 0.0) == (0.0, 0.0, 0.0)


def test_both_tasks_run_on_the_x_layout_with_the_holonomic_keeper(convert_cached):
    """VRX run 1 (wind and waves): the holonomic keeper comes within 0.3 m of the station and of every
    waypoint, and its station-keeping score is below the twin's weathervaning keeper on the same run."""
    from usv_mujoco.errors import UsvWarning
    from usv_mujoco.tasks.runner import run_task
    from usv_mujoco.tasks.task import TaskClock, load_task

    mjcf = str(convert_cached("vrx2", "X").mjcf_path)  # converted without VRX's sensors: VRX 2's are used
    sk_task = replace(load_task("station-keeping"), clock=TaskClock(5.0, 5.0, 60.0))
    with pytest.warns(UsvWarning, match="declares no sensors"):
        sk = run_task(sk_task, run=1, model=mjcf)
    assert sk.controller.startswith("built-in holonomic") and sk.result.error is None
    assert sk.minima[0] < 0.3
    twin = run_task(sk_task, run=1)
    assert twin.controller == "built-in weathervaning keeper" and sk.score < twin.score
    with pytest.warns(UsvWarning, match="declares no sensors"):
        wf = run_task(replace(load_task("wayfinding"), clock=TaskClock(5.0, 5.0, 150.0)), run=1, model=mjcf)
    assert wf.result.error is None and max(wf.minima) < 0.3


def test_a_layout_without_redundancy_is_exact_when_feasible_and_scaled_as_far_as_possible_otherwise():
    """Two stern thrusters at y = ±1 m and a bow thruster pushing to port at x = 2 m: B is square, the
    thrusts are B⁻¹ τ, and beyond a limit the request shrinks to the largest feasible multiple."""
    b = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, -1.0, 2.0]])
    limits = [(-100.0, 250.0), (-100.0, 250.0), (-80.0, 80.0)]
    alloc = MatrixAllocation(b, limits)
    assert alloc.null is None
    a = alloc.allocate(300.0, 50.0, 20.0)
    np.testing.assert_allclose(a.thrusts, np.linalg.solve(b, [300.0, 50.0, 20.0]), atol=1e-9)
    assert not a.saturated
    a = alloc.allocate(300.0, 160.0, 0.0)  # the bow thruster would need 160 N of its 80
    assert a.saturated and a.scale == pytest.approx(0.5, rel=1e-9)
    np.testing.assert_allclose(a.achieved, (150.0, 80.0, 0.0), atol=1e-6)
    a = alloc.allocate(-300.0, 0.0, 0.0)  # 150 N astern each, of the 100 they give
    assert a.scale == pytest.approx(2.0 / 3.0, rel=1e-9) and a.thrusts[0] == pytest.approx(-100.0)


def test_two_bow_thrusters_at_one_point_share_a_sway_force_one_alone_could_not_give():
    """The null vector moves only the two bow thrusters (the stern ones are not redundant): a 150 N sway
    force is split 80 + 70 rather than refused, and the stern thrusters are untouched."""
    b = np.array([[1.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 1.0], [1.0, -1.0, 2.0, 2.0]])
    alloc = MatrixAllocation(b, [(-100.0, 250.0), (-100.0, 250.0), (-80.0, 80.0), (-80.0, 10.0)])
    assert alloc.null is not None and np.allclose(alloc.null[:2], 0.0)
    a = alloc.allocate(0.0, 85.0, 0.0)  # least-norm: 42.5 each, but the fourth gives at most 10
    assert not a.saturated
    np.testing.assert_allclose(a.achieved, (0.0, 85.0, 0.0), atol=1e-9)
    assert a.thrusts[3] == pytest.approx(10.0) and a.thrusts[2] == pytest.approx(75.0)
    a = alloc.allocate(0.0, 120.0, 0.0)  # 80 + 10 is the most: scaled to 90 N
    assert a.scale == pytest.approx(0.75, rel=1e-9)
    np.testing.assert_allclose(a.achieved, (0.0, 90.0, 0.0), atol=1e-6)


def test_the_loops_are_lambda_tuned_on_the_plants_inertia_and_damping(x_vessel):
    """kp = M_ii / λ and ki = d_i / λ with d_i = lin + quad V (the secant of the damping at V)."""
    gains = HolonomicGains(velocity_time_constant=2.0, design_speed=0.8)
    iz = float(x_vessel.inertia_com[2][2])
    keeper = PoseKeeper.from_params(x_vessel.params, x_vessel.com, x_vessel.mass, iz, (0.0, 0.0, 0.0), gains)
    h = x_vessel.params.hydrodynamics
    masses = (x_vessel.mass + h.x_dot_u, x_vessel.mass + h.y_dot_v, iz + h.n_dot_r)
    damping = (h.x_u + 0.8 * h.x_uu, h.y_v + 0.8 * h.y_vv, h.n_r + 0.8 * h.n_rr)
    for loop, m, d in zip(keeper.loops, masses, damping):
        assert loop.gains.kp == pytest.approx(m / 2.0, rel=1e-12)
        assert loop.gains.ki == pytest.approx(d / 2.0, rel=1e-12)
