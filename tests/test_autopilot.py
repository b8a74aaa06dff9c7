"""Autopilot on a simple planar plant: default WAM-V gains meet the step targets; API checks."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from usv_mujoco.analysis.metrics import step_metrics
from usv_mujoco.controllers.autopilot import Autopilot, AutopilotGains
from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.controllers.heading import wrap_angle
from usv_mujoco.description.params import (
    Buoyancy,
    Hydrodynamics,
    Thruster,
    ThrustMapping,
    VesselParams,
)
from usv_mujoco.physics.forces.thrusters import thrust_of_command

# Built-in WAM-V (VRX 1): the plant of the brief.
MASS, X_U, X_UU, I_Z, N_R, Y_ARM = 258.0, 51.3, 72.4, 450.0, 400.0, 1.027
HYDRO = Hydrodynamics(x_u=X_U, x_uu=X_UU, n_r=N_R, x_dot_u=0.0, n_dot_r=0.0)
MAPPINGS = {"left": ThrustMapping(), "right": ThrustMapping()}
LATERAL = {"left": Y_ARM, "right": -Y_ARM}


def _simulate(
    ap: Autopilot,
    t_end: float,
    *,
    u0: float = 0.0,
    i_z: float = I_Z,
    n_r: float = N_R,
    dt: float = 0.01,
    substeps: int = 5,
):
    """First-order surge and yaw-rate plant driven by the GLF thrust of the commands.

    (m) u̇ = X - x_u u - x_uu u|u|,  I_z ṙ = N - n_r r,  ψ̇ = r, planar kinematics.
    """
    u, r, psi, x, y = u0, 0.0, 0.0, 0.0, 0.0
    n = int(round(t_end / dt))
    log = np.zeros((n + 1, 6))
    for k in range(n + 1):
        t = k * dt
        cmds = ap.commands(t, x, y, psi, u, 0.0, r)
        for name, c in cmds.items():
            lo, hi = MAPPINGS[name].command_range
            assert lo <= c <= hi
        t_port = thrust_of_command(MAPPINGS["left"], cmds["left"])
        t_stbd = thrust_of_command(MAPPINGS["right"], cmds["right"])
        force = t_port + t_stbd
        moment = Y_ARM * t_stbd - Y_ARM * t_port  # PHYSICS.md §1
        log[k] = (t, u, psi, x, y, r)
        h = dt / substeps
        for _ in range(substeps):
            u += h * (force - X_U * u - X_UU * u * abs(u)) / MASS
            r += h * (moment - n_r * r) / i_z
            psi += h * r
            x += h * u * math.cos(psi)
            y += h * u * math.sin(psi)
    return log


def test_speed_step_meets_targets_with_margin() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.5, heading=0.0)
    log = _simulate(ap, 25.0)
    m = step_metrics(log[:, 0], log[:, 1], 1.5, 0.0, y0=0.0)
    # Targets: settle ±2 % ≤ 10 s, overshoot ≤ 5 %, steady-state error ≤ 0.5 %.
    assert m["settling_time"] is not None and m["settling_time"] <= 7.0
    assert m["overshoot_percent"] <= 1.0
    assert abs(m["steady_state_error_percent"]) <= 0.05
    assert np.max(np.abs(log[:, 2])) < 1e-9  # symmetric thrust: no yaw


def test_heading_step_meets_targets_with_margin() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.5, heading=math.pi / 2)
    log = _simulate(ap, 40.0, u0=1.5)
    m = step_metrics(log[:, 0], log[:, 2], math.pi / 2, 0.0, y0=0.0)
    # Targets: settle ≤ 20 s, overshoot ≤ 5°.
    assert m["settling_time"] is not None and m["settling_time"] <= 14.0
    overshoot_deg = math.degrees(m["overshoot_percent"] / 100 * math.pi / 2)
    assert overshoot_deg <= 1.5
    # Speed is held during the turn (yaw first, but surge recovers).
    assert abs(log[-1, 1] - 1.5) < 0.01


@pytest.mark.parametrize(("i_z", "n_r"), [(600.0, 250.0), (350.0, 550.0)])
def test_heading_step_robust_to_yaw_model_errors(i_z: float, n_r: float) -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.5, heading=math.pi / 2)
    log = _simulate(ap, 40.0, u0=1.5, i_z=i_z, n_r=n_r)
    m = step_metrics(log[:, 0], log[:, 2], math.pi / 2, 0.0, y0=0.0)
    assert m["settling_time"] is not None and m["settling_time"] <= 20.0
    assert math.degrees(m["overshoot_percent"] / 100 * math.pi / 2) <= 5.0


def test_waypoints_are_followed_and_the_boat_stops() -> None:
    wps = [(30.0, 0.0), (30.0, 25.0), (0.0, 25.0)]
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.5, waypoints=wps)
    log = _simulate(ap, 90.0)
    assert ap.guidance is not None and ap.guidance.finished
    for wx, wy in wps:
        assert np.min(np.hypot(log[:, 3] - wx, log[:, 4] - wy)) <= ap.gains.acceptance_radius
    assert ap.last is not None and ap.last.speed_setpoint == 0.0
    assert abs(log[-1, 1]) < 0.05  # stopped


def test_port_and_starboard_follow_lateral_position_not_dict_order() -> None:
    ap = Autopilot({"b": ThrustMapping(), "a": ThrustMapping()}, {"a": 1.0, "b": -1.0}, HYDRO)
    assert (ap.port_thruster, ap.starboard_thruster) == ("a", "b")
    ap.set_heading(0.5)  # turn to port: more starboard ("b") thrust
    ap.commands(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert ap.thrusts["b"] > ap.thrusts["a"]
    assert ap.desired_yaw_moment > 0


def test_record_is_consistent() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.0, heading=0.3)
    cmds = ap.commands(0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.1)
    rec = ap.last
    assert rec is not None and rec.commands == cmds
    x, n = ap.allocation.forward(rec.thrusts["left"], rec.thrusts["right"])
    assert (x, n) == pytest.approx((rec.allocation.surge_force, rec.allocation.yaw_moment))
    assert ap.desired_surge_force == rec.surge_force
    assert rec.heading_setpoint == 0.3 and rec.speed_setpoint == 1.0


def test_no_setpoints_gives_only_yaw_rate_damping() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO)
    ap.commands(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.2)
    k_r = ap.gains.heading.yaw_rate_damping
    assert ap.desired_surge_force == 0.0
    assert ap.desired_yaw_moment == pytest.approx(-k_r * 0.2)
    assert ap.thrusts["left"] == pytest.approx(-ap.thrusts["right"])


def test_live_setpoint_changes_and_timing_rules() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=0.0)
    first = ap.commands(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert ap.commands(0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0) == first  # same t: same commands
    ap.set_speed(1.5)
    ap.commands(0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert ap.desired_surge_force > 0
    ap.set_heading(-1.0)
    ap.commands(0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert ap.desired_yaw_moment < 0
    with pytest.raises(ControllerError, match="time went backwards"):
        ap.commands(0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ControllerError, match=r"autopilot\.speed must be a finite number"):
        ap.set_speed(math.nan)
    with pytest.raises(ControllerError, match=r"autopilot\.commands\.yaw must be a finite"):
        ap.commands(0.3, 0.0, 0.0, math.inf, 0.0, 0.0, 0.0)


def test_setters_from_another_thread() -> None:
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.0, heading=0.0)
    stop = threading.Event()

    def viewer() -> None:
        k = 0
        while not stop.is_set():
            ap.set_speed(0.5 + (k % 3) * 0.5)
            ap.set_heading(wrap_angle(0.1 * k))
            k += 1

    th = threading.Thread(target=viewer)
    th.start()
    try:
        for k in range(500):
            cmds = ap.commands(k * 0.01, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
            assert all(-1.0 <= c <= 1.0 for c in cmds.values())
    finally:
        stop.set()
        th.join()


def test_newtons_mapping_commands_are_thrusts() -> None:
    m = ThrustMapping(kind="newtons", max_forward=2353.5, max_reverse=-1000.0)
    ap = Autopilot({"l": m, "r": m}, {"l": 1.03, "r": -1.03}, HYDRO, speed=1.0)
    cmds = ap.commands(0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    assert cmds["l"] == pytest.approx(ap.thrusts["l"]) and cmds["l"] > 0


@pytest.mark.parametrize(
    ("mappings", "lateral", "message"),
    [
        (
            {"a": ThrustMapping(), "b": ThrustMapping(), "c": ThrustMapping()},
            {"a": 1.0, "b": -1.0, "c": 0.0},
            r"exactly two .* got 3: a, b, c",
        ),
        ({"solo": ThrustMapping()}, {"solo": 0.0}, r"got 1: solo"),
        (
            {"a": ThrustMapping(), "b": ThrustMapping()},
            {"a": 1.0, "x": -1.0},
            r"lateral_positions names \['a', 'x'\] must match the thrusters \['a', 'b'\]",
        ),
        (
            {"a": ThrustMapping(), "b": ThrustMapping()},
            {"a": 0.5, "b": 0.5},
            r"'a' and 'b' are both at y = 0\.5 m",
        ),
    ],
)
def test_unsupported_layouts_name_the_thrusters(mappings, lateral, message) -> None:
    with pytest.raises(ControllerError, match=message):
        Autopilot(mappings, lateral, HYDRO)


def test_heading_and_waypoints_are_exclusive() -> None:
    with pytest.raises(ControllerError, match="heading setpoint or waypoints, not both"):
        Autopilot(MAPPINGS, LATERAL, HYDRO, heading=0.0, waypoints=[(1.0, 1.0)])


def _params(direction=(1.0, 0.0, 0.0)) -> VesselParams:
    thrusters = (
        Thruster(name="left", position=(-2.652, 1.027, -0.191), direction=direction),
        Thruster(name="right", position=(-2.652, -1.027, -0.191)),
    )
    return VesselParams(
        name="wamv",
        hydrodynamics=HYDRO,
        buoyancy=Buoyancy(points=((0.0, 0.0, 0.0),)),
        thrusters=thrusters,
    )


def test_from_params_takes_lever_arms_relative_to_the_com() -> None:
    com = (-0.286, 0.05, 0.146)
    ap = Autopilot.from_params(_params(), com, speed=1.0)
    assert ap.allocation.port_y == pytest.approx(1.027 - 0.05)
    assert ap.allocation.starboard_y == pytest.approx(-1.027 - 0.05)
    assert ap.port_thruster == "left" and ap.speed_setpoint == 1.0


def test_from_params_rejects_non_axial_thrusters() -> None:
    d = (math.sqrt(0.5), math.sqrt(0.5), 0.0)
    with pytest.raises(ControllerError, match="'left' points"):
        Autopilot.from_params(_params(direction=d), (0.0, 0.0, 0.0))


def test_gains_validation() -> None:
    with pytest.raises(ControllerError, match=r"autopilot\.lookahead must be > 0"):
        AutopilotGains(lookahead=0.0)


def _cornering(waypoints, position, heading_error=0.0, speed=1.5, **gains):
    gains = {"corner_speed": 0.5, **gains}  # round figures (the default is 0.3 m/s)
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, AutopilotGains(**gains), speed=speed, waypoints=waypoints)
    g = ap.guidance
    assert g is not None
    g.update(0.0, 0.0)  # the first leg starts at the origin
    g.update(*position)
    return ap.cornering_speed(speed, g, heading_error)


@pytest.mark.parametrize(("turn_deg", "expected"), [(90.0, 0.5), (180.0, 0.5), (45.0, 1.0), (0.0, 1.5)])
def test_the_speed_comes_down_into_a_corner_in_proportion_to_its_turn(turn_deg, expected) -> None:
    """At the acceptance radius the setpoint is corner_speed for a turn of 90° or more, proportionally less
    slowing below; slowdown_distance (10 m) before that, the full speed; linear in between."""
    a = math.radians(turn_deg)
    wps = [(50.0, 0.0), (50.0 + 20.0 * math.cos(a), 20.0 * math.sin(a))]
    at_radius = _cornering(wps, (50.0 - 2.5 - 1e-9, 0.0))
    assert at_radius == pytest.approx(expected)
    assert _cornering(wps, (50.0 - 12.5, 0.0)) == pytest.approx(1.5)
    assert _cornering(wps, (50.0 - 7.5, 0.0)) == pytest.approx(0.5 * (1.5 + expected))  # halfway down the ramp
    assert _cornering(wps, (50.0 - 12.5, 0.0), slowdown_distance=0.0) == pytest.approx(1.5)


def test_the_speed_waits_for_the_heading_and_the_last_waypoint_is_a_stop() -> None:
    wps = [(50.0, 0.0)]  # the last waypoint: a full stop at its radius
    assert _cornering(wps, (50.0 - 2.5 - 1e-9, 0.0)) == pytest.approx(0.5)
    far = [(500.0, 0.0), (600.0, 0.0)]
    assert _cornering(far, (10.0, 0.0), math.radians(30.0)) == pytest.approx(1.5 * math.cos(math.radians(30)) ** 4)
    assert _cornering(far, (10.0, 0.0), math.radians(-30.0)) == pytest.approx(1.5 * math.cos(math.radians(30)) ** 4)
    assert _cornering(far, (10.0, 0.0), math.radians(120.0)) == pytest.approx(0.5)  # never below corner_speed
    assert _cornering(far, (10.0, 0.0), 0.0, speed=0.4) == 0.4  # slower than the corner speed: unchanged
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, AutopilotGains(corner_speed=0.5), speed=1.5, waypoints=wps,
                   stop_at_end=False)  # fmt: skip
    ap.guidance.update(0.0, 0.0)
    ap.guidance.update(40.0, 0.0)
    assert ap.cornering_speed(1.5, ap.guidance, 0.0) == 1.5  # goes on past the last one: no slowing


def test_the_crab_angle_steers_the_course_onto_the_leg() -> None:
    from usv_mujoco.controllers.autopilot import crab_angle

    assert crab_angle(1.0, -0.1) == pytest.approx(math.atan2(-0.1, 1.0))
    assert crab_angle(1.0, 0.1) == pytest.approx(math.atan2(0.1, 1.0))
    assert crab_angle(0.5, -2.0) == pytest.approx(-math.radians(10.0))  # limited
    assert crab_angle(0.5, 2.0) == pytest.approx(math.radians(10.0))
    assert crab_angle(0.1, 0.5) == 0.0  # too slow to tell a course
    # sliding to starboard (v < 0) on a leg along +x: the heading setpoint turns to port by β
    ap = Autopilot(MAPPINGS, LATERAL, HYDRO, speed=1.5, waypoints=[(100.0, 0.0)])
    ap.commands(0.0, 0.0, 0.0, 0.0, 1.0, -0.1, 0.0)
    assert ap.last.heading_setpoint == pytest.approx(-math.atan2(-0.1, 1.0))


def test_corner_gains_are_checked() -> None:
    with pytest.raises(ControllerError, match="corner_speed"):
        AutopilotGains(corner_speed=-0.1)
    with pytest.raises(ControllerError, match="slowdown_distance"):
        AutopilotGains(slowdown_distance=float("nan"))
