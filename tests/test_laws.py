"""Every branch of every force law, called directly, against closed forms or hand-computed values.

The expected values here are written from PHYSICS.md / VRX independently of
the code under test (NumPy's cross product and matrices, SciPy's rotations,
the formulas spelled out again), so a flipped sign or operator in a law fails.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from usv_mujoco.description.params import Buoyancy, Hydrodynamics, Thruster, ThrustMapping, WindCoefficients
from usv_mujoco.errors import UsvError, UsvWarning
from usv_mujoco.physics.forces.added_mass import AddedMass, coriolis_added
from usv_mujoco.physics.forces.buoyancy import buoyancy_law, buoyancy_wrench, segment_area, segment_area_derivative
from usv_mujoco.physics.forces.current import current_in_body, current_transport, relative_velocity
from usv_mujoco.physics.forces.damping import damping_law, damping_wrench
from usv_mujoco.physics.forces.thrusters import (
    GLF_FORWARD,
    GLF_REVERSE,
    GLF_SWITCH,
    S_ANGLE,
    S_COMMAND,
    S_SATURATED,
    S_THRUST,
    ThrusterBank,
    clamp_command,
    lagged_thrust,
    mapping_law,
    steered_thruster,
    thrust_of_command,
    thrust_wrench,
    thrusters_law,
    thrusters_step,
)
from usv_mujoco.physics.forces.waves import WaveField, calm_law, wave_elevation, wave_ramp
from usv_mujoco.physics.forces.wind import gust_step, wind_law, wind_velocity, wind_wrench
from usv_mujoco.physics.frames import (
    cross,
    euler_from_quat,
    quat_to_mat,
    rotate,
    rotate_inverse,
    rotation_from_quat,
    rotation_z,
    wrap_angle,
)
from usv_mujoco.physics.values import Waves, Wind

RNG = np.random.default_rng(20261215)


def random_rotation() -> tuple[np.ndarray, tuple[float, ...]]:
    """(3x3 matrix from SciPy, the same rotation as our 9-tuple)."""
    rot = Rotation.random(random_state=int(RNG.integers(1 << 30)))
    x, y, z, w = rot.as_quat()
    return rot.as_matrix(), rotation_from_quat(w, x, y, z)


def t3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def t6(v) -> tuple[float, ...]:
    return tuple(float(c) for c in v)


# ----------------------------------------------------------------------------- frames
def test_rotations_match_scipy():
    for _ in range(50):
        m, r = random_rotation()
        np.testing.assert_allclose(np.array(r).reshape(3, 3), m, atol=1e-12)
        v = RNG.normal(size=3)
        np.testing.assert_allclose(rotate(r, *v), m @ v, atol=1e-12)
        np.testing.assert_allclose(rotate_inverse(r, *v), m.T @ v, atol=1e-12)
        a, b = RNG.normal(size=3), RNG.normal(size=3)
        np.testing.assert_allclose(cross(*a, *b), np.cross(a, b), atol=1e-12)


def test_euler_zyx_and_rotation_z_match_scipy():
    for _ in range(50):
        roll, yaw = RNG.uniform(-3, 3, 2)
        pitch = RNG.uniform(-1.5, 1.5)
        x, y, z, w = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
        np.testing.assert_allclose(euler_from_quat(w, x, y, z), (roll, pitch, yaw), atol=1e-9)
        np.testing.assert_allclose(np.array(rotation_z(yaw)).reshape(3, 3), Rotation.from_euler("z", yaw).as_matrix())
    np.testing.assert_allclose(quat_to_mat(np.array([1.0, 0, 0, 0])), np.eye(3))


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_euler_pitch_at_the_poles_of_a_slightly_unnormalised_quaternion(sign):
    """|q| a hair above 1 (integration drift) puts sin(pitch) just beyond ±1: pitch is ±90°, not NaN."""
    w = 0.7071067811865476  # > 1/√2 by rounding: 2 w² = 1.0000000000000002
    _, pitch, _ = euler_from_quat(w, 0.0, sign * w, 0.0)
    assert pitch == sign * math.pi / 2


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [(0.0, 0.0), (math.pi, -math.pi), (-math.pi, -math.pi), (1.5 * math.pi, -0.5 * math.pi), (-7.0, 2 * math.pi - 7),
     (math.nextafter(-math.pi, -4.0), -math.pi)],  # the modulo rounds up to 2π here: the guard's case
)  # fmt: skip
def test_wrap_angle(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)
    assert -math.pi <= wrap_angle(angle) < math.pi


# ----------------------------------------------------------------------------- thrusters
GLF = ThrustMapping(kind="glf", max_cmd=1.0, max_forward=250.0, max_reverse=-100.0)
LINEAR = ThrustMapping(kind="linear", max_cmd=2.0, max_forward=250.0, max_reverse=-100.0)
NEWTONS = ThrustMapping(kind="newtons", max_forward=300.0, max_reverse=-120.0)


def glf_by_hand(a, k, b, nu, c, m, x):
    return a + (k - a) / (c + math.exp(-b * (x - m))) ** (1 / nu)


@pytest.mark.parametrize("x", [0.011, 0.2, 0.5, 1.0])
def test_glf_forward_branch(x):
    expected = glf_by_hand(0.01, 59.82, 5.0, 0.38, 0.56, 0.28, x)  # VRX 1 forward constants
    assert thrust_of_command(GLF, x) == pytest.approx(expected, rel=1e-12)
    assert GLF_FORWARD.thrust(x) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("x", [-0.2, -0.5, 0.0, GLF_SWITCH])
def test_glf_reverse_branch_up_to_the_switch(x):
    expected = glf_by_hand(-199.13, -0.09, 8.84, 5.34, 0.99, -0.57, x)  # VRX 1 reverse constants
    assert thrust_of_command(GLF, x) == pytest.approx(expected, rel=1e-12)
    assert GLF_REVERSE.thrust(x) == pytest.approx(expected, rel=1e-12)


def test_glf_dead_band_jump_at_the_switch():
    below = thrust_of_command(GLF, GLF_SWITCH)
    above = thrust_of_command(GLF, math.nextafter(GLF_SWITCH, 1.0))
    assert 0.0 < below < 0.1 and 1.1 < above < 1.3
    assert thrust_of_command(GLF, -1.0) == -100.0  # the reverse branch saturates at max_reverse
    assert thrust_of_command(GLF, 1.0) == pytest.approx(242.67, abs=0.01)  # below max_forward


def test_glf_scales_the_command_by_max_cmd():
    scaled = dataclasses.replace(GLF, max_cmd=2.5)
    assert thrust_of_command(scaled, 1.25) == pytest.approx(thrust_of_command(GLF, 0.5), rel=1e-12)


@pytest.mark.parametrize(("cmd", "thrust"), [(1.0, 125.0), (2.0, 250.0), (0.0, 0.0), (-1.0, -50.0), (-2.0, -100.0)])
def test_linear_mapping_forward_and_reverse(cmd, thrust):
    assert thrust_of_command(LINEAR, cmd) == pytest.approx(thrust, abs=1e-12)


@pytest.mark.parametrize(("cmd", "thrust"), [(-50.0, -50.0), (120.0, 120.0), (400.0, 300.0), (-500.0, -120.0)])
def test_newtons_mapping_is_the_thrust_clamped(cmd, thrust):
    assert thrust_of_command(NEWTONS, cmd) == thrust


@pytest.mark.parametrize(
    ("mapping", "cmd", "clamped"),
    [(GLF, 3.0, 1.0), (GLF, -3.0, -1.0), (GLF, 0.4, 0.4), (LINEAR, 3.0, 2.0), (LINEAR, -3.0, -2.0),
     (NEWTONS, 1e4, 300.0), (NEWTONS, -1e4, -120.0), (NEWTONS, -7.0, -7.0)],
)  # fmt: skip
def test_commands_are_clamped_to_the_command_range(mapping, cmd, clamped):
    assert clamp_command(mapping_law(mapping)[0], cmd) == clamped


def one_thruster(mapping, time_constant=0.0, **geometry) -> tuple[np.ndarray, np.ndarray]:
    t = Thruster(name="t", mapping=mapping, time_constant=time_constant, **geometry)
    law = thrusters_law((t,))
    return law, np.zeros((4, 1))


def step_one(law, state, dt, com=(0.0, 0.0, 0.0)):
    """thrusters_step on a lone thruster bank's (4, n) state (vessel 0 of a (1, 4, n) view)."""
    return thrusters_step(law[0], state.reshape(1, *state.shape), 0, dt, com)


def test_saturation_sets_the_flag_only_when_thrust_is_clamped():
    weak = ThrustMapping(kind="glf", max_forward=100.0, max_reverse=-40.0)
    law, state = one_thruster(weak)
    com = (0.0, 0.0, 0.0)
    state[S_COMMAND, 0] = 0.3  # ≈ 40 N: inside the limits
    step_one(law, state, 0.01, com)
    assert state[S_SATURATED, 0] == 0.0 and state[S_THRUST, 0] == pytest.approx(thrust_of_command(GLF, 0.3))
    state[S_COMMAND, 0] = 1.0  # 242.67 N asked, 100 N given
    step_one(law, state, 0.01, com)
    assert state[S_SATURATED, 0] == 1.0 and state[S_THRUST, 0] == 100.0
    state[S_COMMAND, 0], state[S_SATURATED, 0] = -1.0, 0.0  # -100 N asked, -40 N given
    step_one(law, state, 0.01, com)
    assert state[S_SATURATED, 0] == 1.0 and state[S_THRUST, 0] == -40.0


def test_bank_flags_a_clamped_command_and_warns_once():
    bank = ThrusterBank((Thruster(name="a", mapping=GLF),))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bank.set_commands({"a": 5.0}, None)
        bank.set_commands({"a": 6.0}, {"a": 2.0})  # the command again: not repeated
    assert [w.category for w in caught] == [UsvWarning, UsvWarning]
    assert [str(w.message) for w in caught] == [
        "command a=5 is outside [-1, 1]; clamped to 1",
        "angle a=114.592 deg is outside ±90 deg; clamped to 90",
    ]
    assert bank.commands[0] == 1.0 and bank.saturated[0] == 1.0
    bank.set_commands({"a": 0.5}, None)
    assert bank.commands[0] == 0.5 and bank.saturated[0] == 0.0


def test_first_order_lag_is_the_exact_exponential():
    tau, dt, target = 0.7, 0.01, 120.0
    law, state = one_thruster(LINEAR, time_constant=tau)
    state[S_COMMAND, 0] = 0.96  # 120 N
    for n in range(1, 201):
        step_one(law, state, dt)
        assert state[S_THRUST, 0] == pytest.approx(target * (1 - math.exp(-n * dt / tau)), rel=1e-9)
    assert lagged_thrust(10.0, 30.0, dt, 0.0) == 30.0  # no lag: at once
    assert lagged_thrust(10.0, 30.0, dt, tau) == pytest.approx(10.0 + 20.0 * (1 - math.exp(-dt / tau)))


def test_steering_swings_the_propeller_about_the_pivot():
    t = Thruster(name="s", position=(-3.0, 1.0, -0.2), pivot=(-2.5, 1.0, 0.1), direction=(1.0, 0.0, 0.0))
    rec = thrusters_law((t,))[0].thrusters[0]
    for angle in (0.0, 0.4, -1.1, math.pi / 2):
        point, direction = steered_thruster(rec, angle)
        rz = Rotation.from_euler("z", angle).as_matrix()
        np.testing.assert_allclose(point, np.array(t.pivot) + rz @ (np.array(t.position) - np.array(t.pivot)))
        np.testing.assert_allclose(direction, rz @ np.array(t.direction), atol=1e-15)
    point, direction = steered_thruster(rec, math.pi / 2)
    np.testing.assert_allclose(direction, (0.0, 1.0, 0.0), atol=1e-15)  # +90° points the thrust to port
    np.testing.assert_allclose(point, (-2.5, 0.5, -0.2), atol=1e-15)


def test_thrust_wrench_is_force_and_moment_about_the_com():
    for _ in range(20):
        p, d, com = RNG.normal(size=3), RNG.normal(size=3), RNG.normal(size=3)
        d /= np.linalg.norm(d)
        w = thrust_wrench(t3(p), t3(d), 80.0, t3(com))
        np.testing.assert_allclose(w[:3], 80.0 * d, atol=1e-12)
        np.testing.assert_allclose(w[3:], np.cross(p - com, 80.0 * d), atol=1e-12)


def test_thrust_roll_and_pitch_moments_of_a_steered_low_thruster():
    """A thruster below the CoM steered to port: roll from the side force, pitch from the forward force."""
    t = Thruster(name="s", mapping=LINEAR, position=(-2.0, 1.0, -0.5), pivot=(-2.0, 1.0, -0.5))
    law, state = one_thruster(LINEAR, position=t.position, pivot=t.pivot)
    state[S_COMMAND, 0], state[S_ANGLE, 0] = 2.0, math.pi / 6  # 250 N at 30°
    w = step_one(law, state, 0.01)
    fx, fy = 250.0 * math.cos(math.pi / 6), 250.0 * math.sin(math.pi / 6)
    np.testing.assert_allclose(w, (fx, fy, 0.0, 0.5 * fy, -0.5 * fx, -2.0 * fy - 1.0 * fx), atol=1e-9)


# ----------------------------------------------------------------------------- wind
COEFFS = WindCoefficients(cx=0.5, cy=0.7, cn=0.33, model="body")


def test_wind_body_model_uses_body_axes_and_ignores_boat_velocity():
    law = wind_law(COEFFS)[0]
    speed, direction, yaw = 8.0, math.radians(120), math.radians(30)
    air = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
    vx, vy = speed * math.cos(direction - yaw), speed * math.sin(direction - yaw)
    expected = (0.5 * vx * abs(vx), 0.7 * vy * abs(vy), 0.0, 0.0, 0.0, -2 * 0.33 * vx * vy)
    for boat in ((0.0, 0.0, 0.0), (3.0, -1.0, 0.2)):
        np.testing.assert_allclose(wind_wrench(law, air, rotation_z(yaw), boat), expected, atol=1e-12)


def test_wind_apparent_model_in_the_plane():
    law = wind_law(dataclasses.replace(COEFFS, model="apparent"))[0]
    air, boat, yaw = (4.0, -3.0, 0.0), (1.5, 2.0, 0.0), 0.8
    ax, ay = 4.0 - 1.5, -3.0 - 2.0
    fwx, fwy = 0.5 * ax * abs(ax), 0.7 * ay * abs(ay)
    c, s = math.cos(yaw), math.sin(yaw)
    expected = (c * fwx + s * fwy, -s * fwx + c * fwy, 0.0, 0.0, 0.0, -2 * 0.33 * ax * ay)
    np.testing.assert_allclose(wind_wrench(law, air, rotation_z(yaw), boat), expected, atol=1e-12)


def test_wind_apparent_model_on_a_tilted_hull_stays_horizontal_in_the_world():
    law = wind_law(dataclasses.replace(COEFFS, model="apparent"))[0]
    air, boat = (6.0, 2.0, 0.0), (0.5, -0.4, 0.1)
    ax, ay = 5.5, 2.4
    for _ in range(10):
        m, r = random_rotation()
        w = np.array(wind_wrench(law, air, r, boat))
        np.testing.assert_allclose(m @ w[:3], (0.5 * ax * abs(ax), 0.7 * ay * abs(ay), 0.0), atol=1e-12)
        np.testing.assert_allclose(m @ w[3:], (0.0, 0.0, -2 * 0.33 * ax * ay), atol=1e-12)


def test_wind_velocity_adds_the_gust_to_the_mean_along_the_direction():
    law = wind_law(COEFFS, Wind(speed=5.0, direction=math.radians(60)))[0]
    np.testing.assert_allclose(wind_velocity(law, 1.5), (6.5 * 0.5, 6.5 * math.sqrt(3) / 2, 0.0), atol=1e-12)


def test_gust_step_closed_form():
    dt, tau, gain = 0.01, 2.0, 1.5
    assert gust_step(1.0, gain, tau, dt, 0.0) == pytest.approx(1.0 - dt / tau)  # pure decay
    assert gust_step(0.0, gain, tau, dt, 1.0) == pytest.approx(gain * math.sqrt(2 * dt / tau))  # pure kick


def test_gust_process_standard_deviation_and_correlation_time():
    rng, dt, value = np.random.default_rng(9), 0.01, 0.0
    values = np.empty(400000)
    for i, normal in enumerate(rng.standard_normal(len(values))):  # the OU process of gust_step, step by step
        value = values[i] = gust_step(value, 1.5, 2.0, dt, normal)
    assert np.std(values[5000:]) == pytest.approx(1.5, rel=0.1)
    lag = int(2.0 / dt)
    v = values[5000:] - values[5000:].mean()
    assert np.dot(v[:-lag], v[lag:]) / np.dot(v, v) == pytest.approx(math.exp(-1), abs=0.1)
    assert gust_step(0.0, 0.0, 2.0, dt, 3.0) == 0.0  # no gain: no gust, whatever the deviate


# ----------------------------------------------------------------------------- waves
def test_wave_components_follow_pierson_moskowitz_and_the_direction_spread():
    p = Waves(period=5.0, gain=0.5, direction=0.3, scale=2.5, angle=0.4, ramp_time=0.0)
    field = WaveField(p, np.random.default_rng(5))
    wp = 2 * math.pi / p.period
    omegas = [wp / 2.5, wp, wp * 2.5]
    widths = [wp * (1 - 1 / 2.5), wp * (2.5 - 1 / 2.5) / 2, wp * (2.5 - 1)]
    for i, (a, w, d) in enumerate(zip(field.amplitudes, omegas, widths)):
        spectrum = 0.0081 * 9.81**2 / w**5 * math.exp(-1.25 * (wp / w) ** 4)
        assert a == pytest.approx(0.5 * math.sqrt(2 * spectrum * d))
        assert math.hypot(field.kx[i], field.ky[i]) == pytest.approx(w**2 / 9.81)
        assert math.atan2(field.ky[i], field.kx[i]) == pytest.approx(0.3 + (i - 1) * 0.4)


def test_wave_elevation_is_the_sum_of_the_components():
    p = Waves(period=4.0, gain=0.8, direction=-0.5, ramp_time=0.0)
    field = WaveField(p, np.random.default_rng(3))
    for x, y, t in RNG.normal(scale=20, size=(10, 3)):
        expected = sum(
            a * math.cos(kx * x + ky * y - w * t + ph)
            for a, kx, ky, w, ph in zip(field.amplitudes, field.kx, field.ky, field.omegas, field.phases)
        )
        assert field.elevation(x, y, t) == pytest.approx(expected, abs=1e-12)
        assert wave_elevation(field.law[0], x, y, t) == pytest.approx(expected, abs=1e-12)
    xs = RNG.normal(size=(4, 5))
    np.testing.assert_allclose(field.elevation(xs, 2.0, 1.5), [[field.elevation(x, 2.0, 1.5) for x in r] for r in xs])
    assert wave_elevation(calm_law()[0], 3.0, 4.0, 5.0) == 0.0


def test_wave_ramp_from_the_switch_on_time():
    field = WaveField(Waves(period=5.0, gain=1.0, ramp_time=2.0), np.random.default_rng(0), start_time=10.0)
    assert wave_ramp(field.law[0], 9.0) == 0.0
    assert wave_ramp(field.law[0], 10.0) == 0.0
    assert wave_ramp(field.law[0], 12.0) == pytest.approx(1 - math.exp(-1))
    assert field.elevation(1.0, 2.0, 10.0) == 0.0
    flat_ramp = WaveField(Waves(period=5.0, gain=1.0, ramp_time=0.0), np.random.default_rng(0))
    assert wave_ramp(flat_ramp.law[0], -5.0) == 1.0


def test_wave_variance_over_time():
    field = WaveField(Waves(period=5.0, gain=0.5, ramp_time=0.0), np.random.default_rng(5))
    series = np.array([field.elevation(3.0, -2.0, t) for t in np.arange(0.0, 7400.0, 0.37)])
    assert np.var(series) == pytest.approx(field.variance, rel=0.05)


# ----------------------------------------------------------------------------- buoyancy
R = 0.213
HULL = Buoyancy(hull_radius=R, slice_length=2.45, points=((-1.2, 1.0, 0.0), (1.2, 1.0, 0.0), (0.0, -1.0, 0.0)),
                fluid_density=1000.0, gravity=9.8)  # fmt: skip
K = 1000.0 * 9.8 * 2.45


def area_by_hand(h):
    return R * R * math.acos((R - h) / R) - (R - h) * math.sqrt(2 * R * h - h * h)


def level(z=0.0):
    return (0.0, 0.0, z), rotation_from_quat(1.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("h", [0.0, 0.05, R, 0.3, 2 * R])
def test_segment_area_and_its_derivative(h):
    assert segment_area(R, h) == pytest.approx(area_by_hand(h), abs=1e-15)
    eps = 1e-7
    if 0 < h < 2 * R:
        fd = (segment_area(R, h + eps) - segment_area(R, h - eps)) / (2 * eps)
        assert segment_area_derivative(R, h) == pytest.approx(fd, rel=1e-6)
    else:
        assert segment_area_derivative(R, h) == 0.0
    assert segment_area(R, -0.1) == 0.0 and segment_area(R, 3 * R) == pytest.approx(math.pi * R * R)


def test_buoyancy_takes_up_to_its_point_limit():
    from usv_mujoco.physics.forces.buoyancy import MAX_BUOYANCY_POINTS

    many = dataclasses.replace(HULL, points=((0.0, 0.0, 0.0),) * MAX_BUOYANCY_POINTS)
    assert buoyancy_law(many)[0].n_points == MAX_BUOYANCY_POINTS
    with pytest.raises(UsvError, match=f"at most {MAX_BUOYANCY_POINTS} are supported"):
        buoyancy_law(dataclasses.replace(HULL, points=((0.0, 0.0, 0.0),) * (MAX_BUOYANCY_POINTS + 1)))


def test_buoyancy_airborne_is_zero():
    pos, rot = level(0.5)
    assert buoyancy_wrench(buoyancy_law(HULL)[0], calm_law()[0], pos, rot, (0.0, 0.0, 0.0), 0.0) == (0.0,) * 6


def test_buoyancy_partial_immersion_force_and_moments_about_the_com():
    pos, rot = level(-0.08)  # every slice 8 cm deep
    com = (0.3, 0.2, 0.1)
    w = buoyancy_wrench(buoyancy_law(HULL)[0], calm_law()[0], pos, rot, com, 0.0)
    f = K * area_by_hand(0.08)
    mx = sum((y - 0.2) * f for _, y, _ in HULL.points)
    my = -sum((x - 0.3) * f for x, _, _ in HULL.points)
    np.testing.assert_allclose(w, (0.0, 0.0, 3 * f, mx, my, 0.0), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(("full", "area"), [(False, math.pi * R * R / 2), (True, math.pi * R * R)])
def test_buoyancy_fully_submerged_with_and_without_full_submersion(full, area):
    pos, rot = level(-10.0)
    w = buoyancy_wrench(
        buoyancy_law(replace(HULL, full_submersion=full))[0], calm_law()[0], pos, rot, (0.0, 0.0, 0.0), 0.0
    )
    assert w[2] == pytest.approx(3 * K * area, rel=1e-12)


def test_buoyancy_between_r_and_2r_only_with_full_submersion():
    pos, rot = level(-1.5 * R)
    deep = buoyancy_wrench(
        buoyancy_law(replace(HULL, full_submersion=True))[0], calm_law()[0], pos, rot, (0, 0, 0.0), 0.0
    )
    vrx = buoyancy_wrench(buoyancy_law(HULL)[0], calm_law()[0], pos, rot, (0.0, 0.0, 0.0), 0.0)
    assert deep[2] == pytest.approx(3 * K * area_by_hand(1.5 * R), rel=1e-12)
    assert vrx[2] == pytest.approx(3 * K * math.pi * R * R / 2, rel=1e-12)


def test_buoyancy_on_a_tilted_hull_acts_straight_up_at_each_point():
    law = buoyancy_law(replace(HULL, full_submersion=True))[0]
    for _ in range(10):
        m, r = random_rotation()
        pos = np.array([1.0, -2.0, -0.1])
        com = np.array([0.2, -0.1, 0.15])
        w = np.array(buoyancy_wrench(law, calm_law()[0], t3(pos), r, t3(com), 0.0))
        force_w = np.zeros(3)
        moment_w = np.zeros(3)
        for p in HULL.points:
            pw = pos + m @ np.array(p)
            h = min(max(-pw[2], 0.0), 2 * R)
            f = np.array([0.0, 0.0, K * segment_area(R, h)])
            force_w += f
            moment_w += np.cross(pw - (pos + m @ com), f)
        np.testing.assert_allclose(m @ w[:3], force_w, atol=1e-9)
        np.testing.assert_allclose(m @ w[3:], moment_w, atol=1e-9)


def test_buoyancy_follows_the_local_wave_height():
    field = WaveField(Waves(period=3.0, gain=2.0, direction=0.7, ramp_time=0.0), np.random.default_rng(1))
    pos, rot = level(-0.1)
    calm = 3 * K * area_by_hand(0.1)
    for t in (0.4, 1.3, 2.2):
        w = buoyancy_wrench(buoyancy_law(HULL)[0], field.law[0], pos, rot, (0.0, 0.0, 0.0), t)
        depths = [min(max(field.elevation(x, y, t) + 0.1, 0.0), R) for x, y, _ in HULL.points]
        assert w[2] == pytest.approx(sum(K * segment_area(R, h) for h in depths), rel=1e-12)
        assert abs(w[2] - calm) > 0.01 * calm  # the waves do change the force


# ----------------------------------------------------------------------------- damping, current
HYDRO = Hydrodynamics(x_u=51.3, x_uu=72.4, y_v=40, y_vv=10, z_w=500, k_p=50, m_q=60, n_r=400, n_rr=20)


def test_damping_each_axis_both_signs():
    law = damping_law(HYDRO)[0]
    lin = np.array(HYDRO.linear)
    quad = np.array(HYDRO.quadratic)
    for nu in (np.array([1.2, -0.4, 0.3, -0.2, 0.1, 0.5]), np.array([-2.0, 0.7, -0.1, 0.3, -0.25, -0.9])):
        np.testing.assert_allclose(damping_wrench(law, t6(nu)), -(lin + quad * np.abs(nu)) * nu, rtol=1e-14)


def test_damping_never_adds_energy():
    law = damping_law(HYDRO)[0]
    for _ in range(200):
        nu = RNG.normal(scale=3.0, size=6)
        assert np.dot(damping_wrench(law, t6(nu)), nu) <= 0.0


def test_current_in_body_axes_relative_velocity_and_transport():
    for _ in range(10):
        m, r = random_rotation()
        c_world = RNG.normal(size=3)
        cb = np.array(current_in_body(r, t3(c_world)))
        np.testing.assert_allclose(cb, m.T @ c_world, atol=1e-12)
        nu = RNG.normal(size=6)
        np.testing.assert_allclose(relative_velocity(t6(nu), t3(cb)), np.r_[nu[:3] - cb, nu[3:]], atol=1e-15)
        np.testing.assert_allclose(current_transport(t3(nu[3:]), t3(cb)), np.cross(nu[3:], cb), atol=1e-12)


# ----------------------------------------------------------------------------- added mass
ADDED = np.array([30.0, 200.0, 50.0, 5.0, 40.0, 80.0])
INERTIA = np.array([[300.0, 15.0, -20.0], [15.0, 600.0, 10.0], [-20.0, 10.0, 700.0]])  # every product of inertia set


def coriolis_matrix_by_hand(added, nu):
    """Fossen's C_A(ν) for diagonal M_A: [[0, -S(A1 v)], [-S(A1 v), -S(A2 ω)]]."""

    def skew(x):
        return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])

    a1v, a2w = added[:3] * nu[:3], added[3:] * nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -skew(a1v)
    c[3:, :3] = -skew(a1v)
    c[3:, 3:] = -skew(a2w)
    return c


def test_added_mass_coriolis_is_fossens_skew_symmetric_matrix_and_workless():
    for _ in range(100):
        nu = RNG.normal(size=6)
        c = coriolis_matrix_by_hand(ADDED, nu)
        np.testing.assert_allclose(c, -c.T)
        np.testing.assert_allclose(coriolis_added(ADDED, t6(nu)), c @ nu, atol=1e-12)
        assert abs(np.dot(nu, coriolis_added(ADDED, t6(nu)))) < 1e-9


def test_rigid_coriolis_is_newton_euler():
    am = AddedMass(258.0, INERTIA, tuple(ADDED))
    for _ in range(20):
        nu = RNG.normal(size=6)
        w = nu[3:]
        np.testing.assert_allclose(am.rigid_coriolis(nu), np.r_[258.0 * np.cross(w, nu[:3]), np.cross(w, INERTIA @ w)])


@pytest.mark.parametrize("with_current", [False, True], ids=["still-water", "current"])
def test_added_mass_solve_gives_the_coupled_acceleration(with_current):
    am = AddedMass(258.0, INERTIA, tuple(ADDED))
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = 258.0 * np.eye(3)
    m_rb[3:, 3:] = INERTIA
    for _ in range(20):
        tau = RNG.normal(scale=100, size=6)
        nu = RNG.normal(size=6)
        cb = RNG.normal(size=3) if with_current else np.zeros(3)
        tau_a, acc = am.wrench(tau, nu, cb if with_current else None)
        c_rb = np.r_[258.0 * np.cross(nu[3:], nu[:3]), np.cross(nu[3:], INERTIA @ nu[3:])]
        # MuJoCo's rigid body driven by tau + tau_A accelerates exactly by acc
        np.testing.assert_allclose(np.linalg.solve(m_rb, tau + tau_a - c_rb), acc, rtol=1e-10, atol=1e-10)
        # and acc solves Fossen's equation with ν̇_r = ν̇ + [ω × c_b, 0]
        nu_r = np.r_[nu[:3] - cb, nu[3:]]
        acc_r = acc + np.r_[np.cross(nu[3:], cb), 0, 0, 0]
        lhs = m_rb @ acc + c_rb + np.diag(ADDED) @ acc_r + coriolis_matrix_by_hand(ADDED, nu_r) @ nu_r
        np.testing.assert_allclose(lhs, tau, rtol=1e-10, atol=1e-8)
