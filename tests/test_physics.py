"""Physics of the 3D simulation against closed-form answers (PHYSICS.md §5, §6, §9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from usv_mujoco.description.load import load_vessel
from usv_mujoco.models import MODELS_DIR
from usv_mujoco.physics.forces.buoyancy import segment_area
from usv_mujoco.physics.forces.thrusters import thrust_of_command
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Current, Environment, InitialState, Waves, Wind

WAMV_XACRO = MODELS_DIR / "wamv" / "wamv.urdf.xacro"


@pytest.fixture(scope="module")
def wamv():
    return load_vessel("wamv")


def run(sim: Simulation, seconds: float, commands=None, angles=None) -> dict[str, np.ndarray]:
    """Step and record state arrays every step."""
    n = int(round(seconds / sim.dt))
    out = {k: np.zeros(n) for k in ("t", "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "r")}
    sim.thrusters.set_commands(commands, angles)
    for i in range(n):
        sim.step()
        s = sim.state()
        out["t"][i] = s.t
        out["x"][i], out["y"][i], out["z"][i] = s.position
        out["roll"][i], out["pitch"][i], out["yaw"][i] = s.euler
        out["u"][i], out["v"][i], out["r"][i] = s.nu[0], s.nu[1], s.nu[5]
    return out


def closed_form_residual(vessel, z: float, pitch: float) -> tuple[float, float]:
    """ΣF - m g and Σ X F - m g X_CoM of the strip model, written independently of the solver."""
    b = vessel.params.buoyancy
    g = vessel.gravity
    m = vessel.mass
    c, s = math.cos(pitch), math.sin(pitch)
    forces, moments = 0.0, 0.0
    for x, _, zp in b.points:
        h = min(max(b.water_level - (z - x * s + zp * c), 0.0), b.hull_radius)
        f = b.fluid_density * b.gravity * b.slice_length * segment_area(b.hull_radius, h)
        forces += f
        moments += (x * c + zp * s) * f
    xc, zc = vessel.com[0], vessel.com[2]
    return forces - m * g, moments - m * g * (xc * c + zc * s)


@pytest.mark.parametrize("hull_mass", [None, "230.0"], ids=["wamv", "heavier"])
def test_rest_equilibrium_matches_strip_closed_form(hull_mass):
    vessel = load_vessel("wamv") if hull_mass is None else load_vessel(WAMV_XACRO, xacro_args={"hull_mass": hull_mass})
    sim = Simulation(vessel)
    eq = sim.equilibrium
    fz, my = closed_form_residual(vessel, eq.z, eq.pitch)
    assert abs(fz) < 1e-6 * vessel.mass * 9.81 and abs(my) < 1e-6 * vessel.mass * 9.81
    assert eq.pitch < 0  # CoM aft of base_link: trims by the stern (bow up, negative pitch in FLU)
    # start 3 cm high and level: the simulation must settle on the closed form
    sim.reset(InitialState(z=eq.z + 0.03, pitch=0.0))
    rec = run(sim, 40.0)
    tail = rec["t"] > 30.0
    assert abs(np.mean(rec["z"][tail]) - eq.z) < 1e-3
    assert abs(math.degrees(np.mean(rec["pitch"][tail]) - eq.pitch)) < 0.05
    assert np.max(np.abs(rec["roll"])) < 1e-9


def test_spawn_is_at_equilibrium(wamv):
    sim = Simulation(wamv)
    rec = run(sim, 5.0)
    assert np.ptp(rec["z"]) < 2e-4
    assert math.degrees(np.ptp(rec["pitch"])) < 0.01


def test_heave_natural_frequency_matches_waterplane_stiffness(wamv):
    sim = Simulation(wamv)
    eq = sim.equilibrium
    b = wamv.params.buoyancy
    # waterplane stiffness from the section breadths at the equilibrium drafts
    k = sum(
        b.fluid_density * b.gravity * b.slice_length * 2 * math.sqrt(2 * b.hull_radius * h - h * h) for h in eq.drafts
    )
    omega = math.sqrt(k / (wamv.mass + wamv.params.hydrodynamics.z_dot_w))
    sim.reset(InitialState(z=eq.z + 0.01, pitch=eq.pitch))
    rec = run(sim, 3.0)
    dz = rec["z"] - eq.z
    ups = np.where((dz[:-1] < 0) & (dz[1:] >= 0))[0]
    assert len(ups) >= 3
    t_up = rec["t"][ups] - dz[ups] * (rec["t"][ups + 1] - rec["t"][ups]) / (dz[ups + 1] - dz[ups])
    measured = 2 * math.pi / np.mean(np.diff(t_up))
    assert measured == pytest.approx(omega, rel=0.05)


def steady_speed(x_u: float, x_uu: float, total_thrust: float) -> float:
    """Root of x_u u + x_uu u|u| = X."""
    s = math.copysign(1.0, total_thrust)
    return s * (-x_u + math.sqrt(x_u**2 + 4 * x_uu * abs(total_thrust))) / (2 * x_uu)


@pytest.mark.parametrize("cmd", [0.3, 0.6, 1.0, -1.0])
def test_steady_surge_speed_is_root_of_damping_quadratic(wamv, cmd):
    sim = Simulation(wamv)
    hydro = wamv.params.hydrodynamics
    thrust = sum(thrust_of_command(t.mapping, cmd) for t in wamv.params.thrusters)
    expected = steady_speed(hydro.x_u, hydro.x_uu, thrust)
    rec = run(sim, 40.0 if cmd > 0.5 else 60.0, {"left": cmd, "right": cmd})
    assert rec["u"][-1] == pytest.approx(expected, rel=0.005)


def test_spin_in_place_yaw_rate_balances_yaw_damping(wamv):
    sim = Simulation(wamv)
    left, right = wamv.params.thruster("left"), wamv.params.thruster("right")
    reverse = thrust_of_command(left.mapping, -0.8)
    cmd_r = brentq(lambda c: thrust_of_command(right.mapping, c) + reverse, 0.02, 1.0)
    lever = abs(sim.thrusters.thrusters[0].position[1] - sim.com[1])
    n = lever * (thrust_of_command(right.mapping, cmd_r) - reverse)
    hydro = wamv.params.hydrodynamics
    r_expected = brentq(lambda r: hydro.n_r * r + hydro.n_rr * r * abs(r) - n, 0.0, 10.0)
    rec = run(sim, 15.0, {"left": -0.8, "right": cmd_r})
    assert rec["r"][-1] == pytest.approx(r_expected, rel=0.02)


def test_more_starboard_thrust_turns_to_port_and_mirror_is_exact(wamv):
    a = run(Simulation(wamv), 20.0, {"left": 0.3, "right": 0.8})
    b = run(Simulation(wamv), 20.0, {"left": 0.8, "right": 0.3})
    assert np.all(a["r"][100:] > 0) and a["yaw"][-1] > a["yaw"][100]
    for key, sign in (
        ("x", 1),
        ("y", -1),
        ("z", 1),
        ("yaw", -1),
        ("roll", -1),
        ("pitch", 1),
        ("u", 1),
        ("v", -1),
        ("r", -1),
    ):
        np.testing.assert_allclose(b[key], sign * a[key], atol=1e-9)


@pytest.mark.parametrize("fraction", [0.0, 0.5, 1.0])
def test_initial_surge_acceleration_includes_added_mass(fraction):
    m = 258.0
    vessel = load_vessel(WAMV_XACRO, xacro_args={"x_dot_u": str(fraction * m)})
    sim = Simulation(vessel)
    sim.thrusters.set_commands({"left": 1.0, "right": 1.0}, None)
    sim.step()
    thrust = float(np.sum(sim.thrusters.thrust))
    u_com = sim.com_velocity()[0]
    assert u_com / sim.dt == pytest.approx(thrust / (vessel.mass + fraction * m), rel=0.01)


def test_large_added_mass_is_stable_at_10ms():
    m = 258.0
    vessel = load_vessel(WAMV_XACRO, xacro_args={"x_dot_u": str(m), "y_dot_v": str(m), "n_dot_r": "450"})
    sim = Simulation(vessel, dt=0.01)
    rec = run(sim, 60.0, {"left": 0.4, "right": 1.0})
    for key in rec:
        assert np.all(np.isfinite(rec[key]))
    assert np.max(np.abs(rec["u"])) < 5 and np.max(np.abs(rec["r"])) < 2
    assert np.max(np.abs(np.degrees(rec["roll"]))) < 10 and np.max(np.abs(np.degrees(rec["pitch"]))) < 10


def test_wind_force_on_held_boat_equals_formula(wamv):
    speed, direction, yaw = 8.0, math.radians(120.0), math.radians(30.0)
    sim = Simulation(wamv, Environment(wind=Wind(speed=speed, direction=direction)), initial=InitialState(yaw=yaw))
    sim.compute_forces()
    c = wamv.params.wind
    vx = speed * math.cos(direction - yaw)
    vy = speed * math.sin(direction - yaw)
    # small trim pitch tilts the body axes: project with the actual rotation
    expected = np.array([c.cx * vx * abs(vx), c.cy * vy * abs(vy), -2 * c.cn * vx * vy])
    got = sim.wrenches["wind"][[0, 1, 5]]
    np.testing.assert_allclose(got, expected, rtol=2e-3, atol=1e-6)


def test_current_carries_drifting_boat_at_current_speed(wamv):
    current = Current(speed=0.5, direction=math.radians(45.0))
    sim = Simulation(wamv, Environment(current=current))
    run(sim, 60.0, {"left": 0.0, "right": 0.0})
    v_world = sim.data.qvel[0:2]
    np.testing.assert_allclose(v_world, current.velocity_world()[:2], atol=0.01)


def test_same_seed_same_trajectory_different_seed_differs(wamv):
    def trajectory(seed):
        env = Environment(
            wind=Wind(speed=6, direction=1.0, gust_gain=1.5, gust_tau=2),
            waves=Waves(period=4, gain=0.3),
            seed=seed,
        )
        rec = run(Simulation(wamv, env), 10.0, {"left": 0.5, "right": 0.5})
        return np.column_stack([rec[k] for k in ("x", "y", "z", "roll", "pitch", "yaw")])

    a, b, c = trajectory(3), trajectory(3), trajectory(4)
    assert np.array_equal(a, b)
    assert np.max(np.abs(a - c)) > 1e-3


def test_planar_state_equals_full_readout(wamv):
    sim = Simulation(wamv, initial=InitialState(roll=0.2, pitch=-0.1, yaw=2.0, speed=1.3))
    run(sim, 2.0, {"left": 0.2, "right": 0.9})
    s = sim.state()
    expected = (s.t, s.position[0], s.position[1], s.euler[2], s.nu[0], s.nu[1], s.nu[5])
    np.testing.assert_allclose(sim.planar_state(), expected, atol=1e-12)


def test_an_implausibly_light_vessel_is_refused_with_the_reason(wamv):
    from usv_mujoco.errors import UsvError
    from usv_mujoco.physics.hydrostatics import solve_equilibrium

    with pytest.raises(UsvError, match=r"mass \(1e-09 kg\) is implausibly small .*reserve buoyancy"):
        solve_equilibrium(wamv.params.buoyancy, 1e-9, wamv.com, wamv.gravity)
    with pytest.raises(UsvError, match="too heavy to float"):
        solve_equilibrium(wamv.params.buoyancy, 1e4, wamv.com, wamv.gravity)
