"""The composed step kernel: each term is its law at the simulator's state, the sum reaches MuJoCo,
compiled and uncompiled runs of the one definition agree, and closed forms hold end to end."""

from __future__ import annotations

import dataclasses
import json
import math
import textwrap

import numpy as np
import pytest

from usv_mujoco.description.load import load_vessel
from usv_mujoco.description.params import ThrustMapping
from usv_mujoco.models import MODELS_DIR
from usv_mujoco.physics import jit, kernel
from usv_mujoco.physics.frames import quat_to_mat
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Current, Environment, InitialState, Waves, Wind

ENV = Environment(
    wind=Wind(speed=7.0, direction=1.1, gust_gain=1.5, gust_tau=2.0),
    waves=Waves(period=4.0, gain=0.4, direction=0.3),
    current=Current(speed=0.4, direction=2.0),
    seed=11,
)
ADDED_MASS_ARGS = {"x_dot_u": "129", "y_dot_v": "258", "n_dot_r": "300"}


@pytest.fixture(scope="module")
def heavy():
    return load_vessel(MODELS_DIR / "wamv" / "wamv.urdf.xacro", xacro_args=ADDED_MASS_ARGS)


def linear_mapped(vessel, max_forward=250.0, max_reverse=-100.0):
    """The vessel with VRX 1's linear mapping (mappingType 0) on every thruster."""
    mapping = ThrustMapping(kind="linear", max_cmd=1.0, max_forward=max_forward, max_reverse=max_reverse)
    thrusters = tuple(dataclasses.replace(t, mapping=mapping) for t in vessel.params.thrusters)
    return dataclasses.replace(vessel, params=dataclasses.replace(vessel.params, thrusters=thrusters))


def test_each_term_is_its_law_at_the_state_and_the_sum_reaches_xfrc(heavy):
    """Recompute every term from the raw MuJoCo state with NumPy (independent of the kernel)."""
    sim = Simulation(heavy, ENV, initial=InitialState(roll=0.1, pitch=-0.05, yaw=2.4, speed=1.5))
    sim.step({"left": 0.7, "right": -0.4}, {"left": 0.3, "right": -0.2})
    for _ in range(30):
        sim.step()
    qpos, qvel = sim.data.qpos.copy(), sim.data.qvel.copy()
    sim.compute_forces()
    rot = quat_to_mat(qpos[3:7])
    nu = np.r_[rot.T @ qvel[0:3], qvel[3:6]]
    cb = rot.T @ sim.current_world
    nu_r = np.r_[nu[:3] - cb, nu[3:]]
    hydro = heavy.params.hydrodynamics
    expected_damping = -(np.array(hydro.linear) + np.array(hydro.quadratic) * np.abs(nu_r)) * nu_r
    np.testing.assert_allclose(sim.wrenches["damping"], expected_damping, rtol=1e-12, atol=1e-12)

    air = sim.wind_world
    assert np.linalg.norm(air[:2]) != pytest.approx(7.0)  # the gust is in
    assert math.atan2(air[1], air[0]) == pytest.approx(1.1)
    c = heavy.params.wind  # the built-in WAM-V: VRX 1 body-axes wind
    vr = rot.T @ air
    expected_wind = [c.cx * vr[0] * abs(vr[0]), c.cy * vr[1] * abs(vr[1]), 0, 0, 0, -2 * c.cn * vr[0] * vr[1]]
    np.testing.assert_allclose(sim.wrenches["wind"], expected_wind, rtol=1e-12, atol=1e-12)

    thrust = np.zeros(6)
    for i in range(len(sim.thrusters.names)):
        p, d = sim.thrusters.point_and_direction(i)
        f = sim.thrusters.thrust[i] * d
        thrust += np.r_[f, np.cross(p - sim.com, f)]
    np.testing.assert_allclose(sim.wrenches["thrust"], thrust, rtol=1e-12, atol=1e-9)

    other = sum(sim.wrenches[k] for k in ("buoyancy", "damping", "wind", "thrust"))
    nu_c = nu.copy()
    nu_c[:3] += np.cross(nu[3:], sim.com)
    gravity = np.r_[sim.mass * (rot.T @ sim.gravity_world), 0, 0, 0]
    tau_a, acc = sim.added_mass.wrench(other + gravity, nu_c, cb)
    np.testing.assert_allclose(sim.wrenches["added_mass"], tau_a, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(sim.acceleration, acc, rtol=1e-10, atol=1e-10)
    total = other + tau_a
    np.testing.assert_allclose(sim.total_wrench, total, rtol=1e-10, atol=1e-8)
    xfrc = sim.data.xfrc_applied[sim.body]
    np.testing.assert_allclose(xfrc, np.r_[rot @ total[:3], rot @ total[3:]], rtol=1e-10, atol=1e-8)


def test_buoyancy_term_is_the_strip_sum_on_the_wave_height(heavy):
    sim = Simulation(heavy, ENV, initial=InitialState(roll=0.05, yaw=0.7))
    for _ in range(200):
        sim.step()
    qpos = sim.data.qpos.copy()
    sim.compute_forces()
    rot = quat_to_mat(qpos[3:7])
    b = heavy.params.buoyancy
    com_w = qpos[:3] + rot @ sim.com
    force, moment = np.zeros(3), np.zeros(3)
    for p in b.points:
        pw = qpos[:3] + rot @ np.array(p)
        h = min(max(b.water_level + sim.elevation(pw[0], pw[1], sim.time) - pw[2], 0.0), b.hull_radius)
        d = b.hull_radius - h
        area = b.hull_radius**2 * math.acos(d / b.hull_radius) - d * math.sqrt(max(2 * b.hull_radius * h - h * h, 0))
        f = np.array([0.0, 0.0, b.fluid_density * b.gravity * b.slice_length * area])
        force += f
        moment += np.cross(pw - com_w, f)
    np.testing.assert_allclose(rot @ sim.wrenches["buoyancy"][:3], force, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(rot @ sim.wrenches["buoyancy"][3:], moment, rtol=1e-10, atol=1e-8)


def steady_speed(x_u: float, x_uu: float, total_thrust: float) -> float:
    """Root of x_u u + x_uu u|u| = X."""
    s = math.copysign(1.0, total_thrust)
    return s * (-x_u + math.sqrt(x_u**2 + 4 * x_uu * abs(total_thrust))) / (2 * x_uu)


@pytest.mark.parametrize(("cmd", "thrust_each"), [(0.5, 125.0), (-0.5, -50.0)], ids=["forward", "reverse"])
def test_linear_mapped_vessel_reaches_the_closed_form_speed(cmd, thrust_each):
    """Linear mapping: 0.5 → 0.5·250 N, -0.5 → 0.5·100 N astern (written by hand, not from the law)."""
    vessel = linear_mapped(load_vessel("wamv"))
    sim = Simulation(vessel)
    sim.thrusters.set_commands({"left": cmd, "right": cmd}, None)
    sim.advance(int(60.0 / sim.dt))
    np.testing.assert_allclose(sim.thrusters.thrust, thrust_each)
    hydro = vessel.params.hydrodynamics
    assert sim.surge_speed() == pytest.approx(steady_speed(hydro.x_u, hydro.x_uu, 2 * thrust_each), rel=0.005)


def test_compiled_loop_equals_stepping(heavy):
    a, b = Simulation(heavy, ENV), Simulation(heavy, ENV)
    for sim in (a, b):
        sim.thrusters.set_commands({"left": 0.7, "right": 0.5}, {"left": 0.1})
    a.advance(5000)  # crosses a batch of pre-drawn gust deviates
    for _ in range(5000):
        b.step()
    assert a.steps == b.steps == 5000
    assert a.time == pytest.approx(b.time, abs=1e-12)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(a.data.qvel, b.data.qvel)


@pytest.mark.parametrize("component", range(7), ids=["vx", "vy", "vz", "wx", "wy", "wz", "z-nan"])
def test_kernel_reports_divergence_of_any_velocity_component(component):
    from usv_mujoco.errors import DivergenceError

    sim = Simulation("wamv")
    if component < 6:
        sim.data.qvel[component] = 150.0  # beyond 100 m/s or 100 rad/s
        expected = "absurd velocity"  # found by the kernel's own check, before MuJoCo steps
    else:
        sim.data.qpos[2] = float("nan")
        expected = "non-finite state"
    with pytest.raises(DivergenceError, match=f"diverged at t = 0.000 s .*{expected}"):
        sim.step()


def test_fast_but_sane_motion_is_not_divergence():
    sim = Simulation("wamv")
    sim.data.qvel[:] = (40.0, -30.0, 20.0, 30.0, -30.0, 30.0)  # each 1-norm below 100
    sim.compute_forces()


TRAJECTORY_SCRIPT = textwrap.dedent(
    """
    import json, math, sys
    from usv_mujoco.physics import jit
    from usv_mujoco.physics.values import Current
    from usv_mujoco.physics.values import Waves
    from usv_mujoco.physics.values import Wind
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.models import MODELS_DIR
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.physics.values import Environment, InitialState
    env = Environment(wind=Wind(speed=7.0, direction=1.1, gust_gain=1.5), waves=Waves(period=4.0, gain=0.4),
                      current=Current(speed=0.4, direction=2.0), seed=11)
    vessel = load_vessel(MODELS_DIR / "wamv" / "wamv.urdf.xacro", xacro_args=json.loads(sys.argv[1]))
    sim = Simulation(vessel, env, initial=InitialState(roll=0.1, yaw=0.5, speed=1.0))
    for k in range(600):
        t = k * sim.dt
        sim.step({"left": 0.3 + 0.6 * math.sin(0.3 * t), "right": -0.5}, {"left": 0.2 * math.sin(0.2 * t)})
    print(json.dumps({"compiled": jit.ENABLED, "state": list(sim.data.qpos) + list(sim.data.qvel)}))
    """
)


@pytest.mark.skipif(not jit.ENABLED, reason="needs numba to compare compiled with uncompiled")
def test_compiled_and_uncompiled_runs_of_the_one_definition_agree(tmp_path, with_and_without_numba):
    """The same kernel run by numba and as plain Python (USV_MUJOCO_NO_NUMBA=1) gives the same trajectory."""
    runs = with_and_without_numba(TRAJECTORY_SCRIPT, tmp_path, json.dumps(ADDED_MASS_ARGS))
    results = {k: np.array(r["state"]) for k, r in runs.items()}
    np.testing.assert_allclose(results[True], results[False], rtol=0, atol=1e-12)


def test_fleet_vessel_matches_a_single_simulation_without_gusts():
    """The fleet runs the same kernel: vessel i of a calm fleet follows a lone Simulation exactly."""
    from usv_mujoco.physics.fleet import Fleet

    if not kernel.HAVE_LOOP:
        pytest.skip("a fleet needs the compiled loop")
    env = Environment(waves=Waves(period=4.0, gain=0.3, random_phases=False), seed=2)
    fleet = Fleet(3, "wamv", env, spacing=0.0)  # same spot: same water
    lone = Simulation("wamv", env)
    fleet.set_commands(1, {"left": 0.6, "right": 0.2})
    lone.thrusters.set_commands({"left": 0.6, "right": 0.2}, None)
    fleet.advance(1500)
    lone.advance(1500)
    np.testing.assert_allclose(fleet.qpos(1), lone.data.qpos[:7], atol=1e-9)


def test_waves_switched_on_mid_run_ramp_up_from_then():
    sim = Simulation("wamv")
    sim.advance(500)
    t0 = sim.time
    sim.set_environment(Environment(waves=Waves(period=5.0, gain=1.0, ramp_time=2.0)))
    assert sim.elevation(3.0, 1.0, t0) == 0.0
    assert sim.waves.ramp(t0 + 2.0) == pytest.approx(1 - math.exp(-1))
    assert sim.waves.ramp(t0 - 1.0) == 0.0
    sim.compute_forces()
    calm = sim.wrenches["buoyancy"].copy()
    sim.advance(500)  # two seconds later the waves move the buoyancy
    sim.compute_forces()
    assert np.max(np.abs(sim.wrenches["buoyancy"] - calm)) > 1.0
