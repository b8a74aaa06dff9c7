"""Tests of the analytic 3-DOF model (usv_mujoco.analysis.fossen3dof): invariants, closed forms,
an independent CoM-form reference of the exact projection, and finite differences."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from usv_mujoco.analysis.fossen3dof import FORMS, CoupledDamping, Fossen3DOF, wind_velocity
from usv_mujoco.description.params import (
    Buoyancy,
    Hydrodynamics,
    Thruster,
    ThrustMapping,
    VesselParams,
    WindCoefficients,
)
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces.thrusters import thrust_of_command

MASS = 258.0
YAW_INERTIA = 450.0
X_G = -0.2863
COM = (X_G, 0.0, 0.1456)

LEFT_POSITION = (-2.651932, 1.027135, -0.191134)
LEFT_PIVOT = (-2.373776, 1.027135, 0.318237)


def _mirror(p: tuple[float, float, float]) -> tuple[float, float, float]:
    return (p[0], -p[1], p[2])


def make_params(
    *,
    added_mass: tuple[float, float, float] = (0.0, 0.0, 0.0),
    y_vv: float = 0.0,
    n_rr: float = 0.0,
    mapping: ThrustMapping | None = None,
    time_constant: float = 0.0,
    wind_model: str = "body",
) -> VesselParams:
    """WAM-V, VRX 1 values (PHYSICS.md §6), optionally with added mass and other options."""
    hydro = Hydrodynamics(
        x_u=51.3,
        x_uu=72.4,
        y_v=40.0,
        y_vv=y_vv,
        n_r=400.0,
        n_rr=n_rr,
        x_dot_u=added_mass[0],
        y_dot_v=added_mass[1],
        n_dot_r=added_mass[2],
    )
    mapping = mapping or ThrustMapping(kind="glf", max_forward=250.0, max_reverse=-100.0)
    thrusters = (
        Thruster("left", mapping, LEFT_POSITION, LEFT_PIVOT, time_constant=time_constant),
        Thruster(
            "right",
            mapping,
            _mirror(LEFT_POSITION),
            _mirror(LEFT_PIVOT),
            time_constant=time_constant,
        ),
    )
    return VesselParams(
        name="wamv",
        hydrodynamics=hydro,
        buoyancy=Buoyancy(points=Buoyancy.vrx1_points(4.9, 2.4, 2)),
        thrusters=thrusters,
        wind=WindCoefficients(model=wind_model),
    )


ADDED = (15.0, 180.0, 60.0)  # a_v > a_u, as for real hulls


def world_velocity(run) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(run.yaw), np.sin(run.yaw)
    return run.u * c - run.v * s, run.u * s + run.v * c


# --------------------------------------------------------------------------- closed forms
@pytest.mark.parametrize("form", FORMS)
def test_steady_surge_speed_matches_closed_form(form: str) -> None:
    params = make_params()
    model = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form)
    run = model.simulate(60.0, 0.05, [0.6, 0.6])
    total = sum(thrust_of_command(t.mapping, 0.6) for t in params.thrusters)
    expected = model.steady_surge_speed(total)
    assert run.u[-1] == pytest.approx(expected, rel=1e-3)
    assert abs(run.v[-1]) < 1e-9 and abs(run.r[-1]) < 1e-9
    # The closed form solves the surge balance (x_u + x_uu |u|) u = X.
    h = params.hydrodynamics
    assert (h.x_u + h.x_uu * expected) * expected == pytest.approx(total, rel=1e-12)


def test_steady_surge_speed_reverse_and_linear_damping() -> None:
    model = Fossen3DOF(make_params(), MASS, YAW_INERTIA)
    h = model.params.hydrodynamics
    u = model.steady_surge_speed(-80.0)
    assert u < 0
    assert (h.x_u + h.x_uu * abs(u)) * u == pytest.approx(-80.0, rel=1e-12)
    assert model.steady_surge_speed(0.0) == 0.0

    linear = VesselParams(
        name="lin",
        hydrodynamics=Hydrodynamics(x_u=40.0, x_uu=0.0),
        buoyancy=Buoyancy(points=((0.0, 0.0, 0.0),)),
        thrusters=(),
    )
    assert Fossen3DOF(linear, MASS, YAW_INERTIA).steady_surge_speed(100.0) == pytest.approx(100.0 / 40.0)
    undamped = VesselParams(
        name="free",
        hydrodynamics=Hydrodynamics(x_u=0.0, x_uu=0.0),
        buoyancy=Buoyancy(points=((0.0, 0.0, 0.0),)),
        thrusters=(),
    )
    with pytest.raises(UsvError, match="x_u and x_uu are both 0"):
        Fossen3DOF(undamped, MASS, YAW_INERTIA).steady_surge_speed(10.0)


# --------------------------------------------------------------------------- structure
@pytest.mark.parametrize("form", FORMS)
def test_coriolis_is_skew_symmetric(form: str) -> None:
    model = Fossen3DOF(make_params(added_mass=ADDED), MASS, YAW_INERTIA, (X_G, 0.12), form=form)
    rng = np.random.default_rng(7)
    for nu in rng.normal(scale=2.0, size=(20, 3)):
        c = model.C(nu)
        np.testing.assert_allclose(c + c.T, 0.0, atol=1e-9)
        assert abs(nu @ c @ nu) < 1e-9
    m = model.M()
    np.testing.assert_allclose(m, m.T)
    assert np.all(np.linalg.eigvalsh(m) > 0)


def test_simplified_matrices_are_the_seeds() -> None:
    model = Fossen3DOF(make_params(added_mass=ADDED), MASS, YAW_INERTIA, COM)
    mu, mv, ir = MASS + ADDED[0], MASS + ADDED[1], YAW_INERTIA + ADDED[2]
    np.testing.assert_allclose(model.M(), np.diag([mu, mv, ir]))
    u, v, r = 1.3, -0.4, 0.2
    seed_c = [[0, 0, -mv * v], [0, 0, mu * u], [mv * v, -mu * u, 0]]
    np.testing.assert_allclose(model.C((u, v, r)), seed_c)
    h = model.params.hydrodynamics
    seed_d = np.diag([h.x_u + h.x_uu * abs(u), h.y_v + h.y_vv * abs(v), h.n_r + h.n_rr * abs(r)])
    np.testing.assert_allclose(model.D((u, v, r)), seed_d)


def test_exact_mass_matrix_has_the_com_offset_terms() -> None:
    model = Fossen3DOF(make_params(added_mass=ADDED), MASS, YAW_INERTIA, COM, form="exact")
    m = model.M()
    mv = MASS + ADDED[1]
    assert m[1, 2] == pytest.approx(mv * X_G) and m[2, 1] == pytest.approx(mv * X_G)
    # Parallel-axis theorem for the yaw inertia about base_link.
    assert m[2, 2] == pytest.approx(YAW_INERTIA + ADDED[2] + mv * X_G**2)
    assert m[0, 2] == 0.0


# --------------------------------------------------------------------------- energy
@pytest.mark.parametrize("form", FORMS)
def test_energy_balance_along_trajectory(form: str) -> None:
    """dE/dt = τ·ν_r − ν_rᵀ D(ν_r) ν_r, E the kinetic energy relative to the water."""
    com = (X_G, 0.08)
    model = Fossen3DOF(
        make_params(added_mass=ADDED, y_vv=30.0, n_rr=50.0),
        MASS,
        YAW_INERTIA,
        com,
        form=form,
        wind=wind_velocity(6.0, 2.0),
        current_speed=0.4,
        current_direction=-0.7,
    )
    commands, angles = [0.2, 0.9], [0.3, -0.1]
    dt = 0.01
    run = model.simulate(20.0, dt, commands, angles)
    states = np.column_stack([run.x, run.y, run.yaw, run.u, run.v, run.r])
    xg, yg = com if form == "exact" else (0.0, 0.0)
    mu, mv, ir = MASS + ADDED[0], MASS + ADDED[1], YAW_INERTIA + ADDED[2]

    energy = np.empty(len(run.t))
    power = np.empty(len(run.t))
    for i, (t, st) in enumerate(zip(run.t, states)):
        cx, cy = model.current_in_body(st[2])
        nu_r = np.array([st[3] - cx, st[4] - cy, st[5]])
        # CoM velocity relative to the water: ν_g = (u − r y_g, v + r x_g, r).
        ug, vg = nu_r[0] - nu_r[2] * yg, nu_r[1] + nu_r[2] * xg
        energy[i] = 0.5 * (mu * ug**2 + mv * vg**2 + ir * nu_r[2] ** 2)
        tau = model.generalized_force(t, st, commands, angles)
        power[i] = tau @ nu_r - nu_r @ model.D(nu_r) @ nu_r
    if form == "simplified":
        nu = states[:, 3:6] - np.array([[*model.current_in_body(p), 0.0] for p in run.yaw])
        np.testing.assert_allclose(energy, 0.5 * np.einsum("ij,jk,ik->i", nu, model.M(), nu))
    # Fourth-order central differences of E.
    de_dt = (energy[:-4] - 8 * energy[1:-3] + 8 * energy[3:-1] - energy[4:]) / (12 * dt)
    scale = np.max(np.abs(power))
    assert scale > 100.0  # the run does work
    np.testing.assert_allclose(de_dt, power[2:-2], atol=1e-6 * scale)


# --------------------------------------------------------------------------- reference
def com_form_derivative(params: VesselParams, t, state, cmds, angles, *, com, coupled, wind, current):
    """The brief's CoM equations, written independently of the module (exact form)."""
    xg, yg = com
    psi, u, v, r = state[2:6]
    c, s = math.cos(psi), math.sin(psi)
    vcx, vcy = current
    cx, cy = c * vcx + s * vcy, -s * vcx + c * vcy
    h = params.hydrodynamics
    m = MASS
    au, av, ar = h.x_dot_u, h.y_dot_v, h.n_dot_r
    # Velocities: CoM over ground, CoM and origin relative to the water.
    ug, vg = u - r * yg, v + r * xg
    ugr, vgr = ug - cx, vg - cy
    uor, vor = u - cx, v - cy
    # Damping on the origin's relative velocity, force at the CoM.
    fx = -(h.x_u + h.x_uu * abs(uor)) * uor
    fy = -(h.y_v + h.y_vv * abs(vor)) * vor - (coupled.y_r + coupled.y_vr * abs(vor) + coupled.y_rr * abs(r)) * r
    nz = -(coupled.n_v + coupled.n_vv * abs(vor) + coupled.n_rv * abs(r)) * vor - (h.n_r + h.n_rr * abs(r)) * r
    # Thrusters, moment about the CoM.
    for th, cmd, delta in zip(params.thrusters, cmds, angles):
        d = max(-th.max_angle, min(th.max_angle, delta))
        rot = np.array([[math.cos(d), -math.sin(d)], [math.sin(d), math.cos(d)]])
        p = np.array(th.pivot[:2]) + rot @ (np.array(th.position[:2]) - np.array(th.pivot[:2]))
        f = thrust_of_command(th.mapping, cmd) * (rot @ np.array(th.direction[:2]))
        fx += f[0]
        fy += f[1]
        nz += (p[0] - xg) * f[1] - (p[1] - yg) * f[0]
    # Wind at the CoM.
    wind = np.asarray(wind(t))
    w = params.wind
    if w.model == "body":
        vrx, vry = c * wind[0] + s * wind[1], -s * wind[0] + c * wind[1]
        fx += w.cx * vrx * abs(vrx)
        fy += w.cy * vry * abs(vry)
        nz += -2 * w.cn * vrx * vry
    else:
        ax, ay = wind[0] - (c * u - s * v), wind[1] - (s * u + c * v)
        gx, gy = w.cx * ax * abs(ax), w.cy * ay * abs(ay)
        fx += c * gx + s * gy
        fy += -s * gx + c * gy
        nz += -2 * w.cn * ax * ay
    # Rigid body on the ground velocity, added mass on the relative velocity whose
    # body-frame derivative is u̇_gr = u̇_g − r c_y, v̇_gr = v̇_g + r c_x.
    dug = (fx + m * r * vg + au * r * cy + av * r * vgr) / (m + au)
    dvg = (fy - m * r * ug - av * r * cx - au * r * ugr) / (m + av)
    dr = (nz - (av - au) * ugr * vgr) / (YAW_INERTIA + ar)
    return np.array([u * c - v * s, u * s + v * c, r, dug + dr * yg, dvg - dr * xg, dr])


@pytest.mark.parametrize("wind_model", ["body", "apparent"])
def test_exact_form_is_the_com_equations(wind_model: str) -> None:
    params = make_params(added_mass=ADDED, y_vv=25.0, n_rr=80.0, wind_model=wind_model)
    com = (X_G, 0.11)
    coupled = CoupledDamping(y_r=12.0, y_vr=3.0, y_rr=5.0, n_v=-7.0, n_vv=2.0, n_rv=4.0)

    def gust(t: float) -> np.ndarray:
        return wind_velocity(5.0 + math.sin(t), 0.4)

    model = Fossen3DOF(
        params,
        MASS,
        YAW_INERTIA,
        com,
        form="exact",
        coupled_damping=coupled,
        wind=gust,
        current_speed=0.6,
        current_direction=1.1,
    )
    current = (0.6 * math.cos(1.1), 0.6 * math.sin(1.1))
    rng = np.random.default_rng(3)
    for _ in range(20):
        state = np.concatenate([rng.normal(size=3) * [10, 10, 2], rng.normal(size=3) * [1.5, 0.5, 0.4]])
        t = float(rng.uniform(0, 10))
        cmds = rng.uniform(-1, 1, size=2)
        angles = rng.uniform(-2, 2, size=2)  # beyond ±π/2 too: clamped
        got = model.derivatives(t, state, cmds, angles)
        want = com_form_derivative(params, t, state, cmds, angles, com=com, coupled=coupled, wind=gust, current=current)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)


def test_munk_moment_sign() -> None:
    """(I_z + a_r) ṙ = (a_u − a_v) u v: with a_v > a_u it turns the boat broadside to the flow."""
    params = make_params(added_mass=ADDED, mapping=ThrustMapping(kind="linear"))
    model = Fossen3DOF(params, MASS, YAW_INERTIA)
    u, v = 2.0, 0.5
    deriv = model.derivatives(0.0, np.array([0, 0, 0, u, v, 0.0]), [0.0, 0.0])
    expected = (ADDED[0] - ADDED[1]) * u * v / (YAW_INERTIA + ADDED[2])
    assert deriv[5] < 0
    assert deriv[5] == pytest.approx(expected, rel=1e-12)
    # Opposite drift angle, opposite moment.
    assert model.derivatives(0.0, np.array([0, 0, 0, u, -v, 0.0]), [0.0, 0.0])[5] == pytest.approx(-expected)


# --------------------------------------------------------------------------- forms
def test_exact_and_simplified_agree_with_com_at_origin() -> None:
    kwargs = dict(
        wind=wind_velocity(4.0, -1.0),
        current_speed=0.3,
        current_direction=2.0,
    )
    params = make_params(added_mass=ADDED, y_vv=20.0, wind_model="apparent")
    runs = [
        Fossen3DOF(params, MASS, YAW_INERTIA, (0.0, 0.0), form=form, **kwargs).simulate(
            15.0, 0.02, lambda t, _s: [0.8, 0.3 + 0.2 * math.sin(t)], [0.2, 0.4]
        )
        for form in FORMS
    ]
    for name in ("x", "y", "yaw", "u", "v", "r"):
        np.testing.assert_allclose(getattr(runs[0], name), getattr(runs[1], name), rtol=1e-12, atol=1e-12)
    assert runs[0].path_length > 10.0
    # With the real CoM offset the two forms differ.
    offset = [
        Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form, **kwargs).simulate(15.0, 0.02, [0.8, 0.3])
        for form in FORMS
    ]
    assert np.max(np.abs(offset[0].yaw - offset[1].yaw)) > 1e-3


@pytest.mark.parametrize("form", FORMS)
def test_differential_thrust_turns_to_port(form: str) -> None:
    params = make_params()
    for cmds, sign in (([0.3, 0.8], 1.0), ([0.8, 0.3], -1.0)):  # [left (port), right (starboard)]
        run = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form).simulate(10.0, 0.05, cmds)
        assert sign * run.r[-1] > 0.05
        assert sign * run.yaw[-1] > 0.5


@pytest.mark.parametrize("form", FORMS)
def test_uniform_current_only_carries_the_boat(form: str) -> None:
    """Galilean invariance: relative to the water, the motion in a current is the calm one."""
    params = make_params(added_mass=ADDED, y_vv=20.0)
    speed, direction = 0.7, 0.9
    calm = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form)
    drift = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form, current_speed=speed, current_direction=direction)
    nu0 = np.array([1.0, 0.2, 0.1])
    yaw0 = 0.3
    calm.reset(pose=(0, 0, yaw0), velocity=nu0)
    cx, cy = drift.current_in_body(yaw0)
    drift.reset(pose=(0, 0, yaw0), velocity=nu0 + [cx, cy, 0.0])
    a = calm.simulate(20.0, 0.01, [0.2, 0.9])
    b = drift.simulate(20.0, 0.01, [0.2, 0.9])
    np.testing.assert_allclose(b.yaw, a.yaw, atol=1e-7)
    np.testing.assert_allclose(b.x, a.x + speed * math.cos(direction) * a.t, atol=1e-6)
    np.testing.assert_allclose(b.y, a.y + speed * math.sin(direction) * a.t, atol=1e-6)
    assert np.ptp(a.yaw) > 1.0  # it turned, so the transport term mattered


# --------------------------------------------------------------------------- linearisation
@pytest.mark.parametrize("nu", [(1.3, 0.4, -0.2), (-0.7, -0.3, 0.5), (0.2, 0.6, 0.3)])
def test_the_damping_jacobian_is_the_derivative_of_the_damping_force_away_from_straight_motion(nu) -> None:
    """∂(D(ν) ν)/∂ν by central differences, with every sway-yaw coupling term non-zero (straight motion, where
    the linearisation uses it, has v = r = 0 and leaves the coupling's slopes unchecked)."""
    from usv_mujoco.analysis.fossen_linear import damping_jacobian

    params = make_params(y_vv=30.0, n_rr=60.0)
    coupled = CoupledDamping(y_r=10.0, y_vr=4.0, y_rr=3.0, n_v=6.0, n_vv=2.0, n_rv=1.5)
    model = Fossen3DOF(params, MASS, YAW_INERTIA, (0.3, 0.1, 0.0), form="exact", coupled_damping=coupled)
    nu = np.array(nu)
    step = 1e-6
    fd = np.empty((3, 3))
    for j in range(3):
        plus, minus = nu.copy(), nu.copy()
        plus[j] += step
        minus[j] -= step
        fd[:, j] = (model.D(plus) @ plus - model.D(minus) @ minus) / (2 * step)
    np.testing.assert_allclose(damping_jacobian(model, nu), fd, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("form", FORMS)
def test_linearization_matches_finite_differences(form: str) -> None:
    newtons = ThrustMapping(kind="newtons", max_forward=2000.0, max_reverse=-1000.0)
    params = make_params(added_mass=ADDED, y_vv=30.0, n_rr=60.0, mapping=newtons)
    coupled = CoupledDamping(y_r=10.0, y_vr=4.0, y_rr=3.0, n_v=6.0, n_vv=2.0, n_rv=1.5) if form == "exact" else None
    model = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form=form, coupled_damping=coupled)
    speed = 1.7
    lin = model.linearize(speed)
    json.dumps(lin)  # serialisable
    a, b_thrust = np.array(lin["A"]), np.array(lin["B_thrust"])
    np.testing.assert_allclose(np.array(lin["B"]), np.linalg.inv(model.M()), rtol=1e-12)

    # τ₀ holds ν₀ steady: equal thrusts summing to X₀ (the boat is symmetric).
    tau0 = np.array(lin["tau0"])
    assert tau0[1:] == pytest.approx([0.0, 0.0], abs=1e-9)
    state0 = np.array([0.0, 0.0, 0.4, speed, 0.0, 0.0])
    cmd0 = np.array([tau0[0] / 2, tau0[0] / 2])
    assert model.derivatives(0.0, state0, cmd0)[3:6] == pytest.approx([0, 0, 0], abs=1e-9)

    step = 1e-6
    fd_a = np.empty((3, 3))
    for j in range(3):
        plus, minus = state0.copy(), state0.copy()
        plus[3 + j] += step
        minus[3 + j] -= step
        fd_a[:, j] = (model.derivatives(0, plus, cmd0)[3:6] - model.derivatives(0, minus, cmd0)[3:6]) / (2 * step)
    np.testing.assert_allclose(a, fd_a, rtol=1e-6, atol=1e-7)
    fd_b = np.empty((3, 2))
    for j in range(2):
        plus, minus = cmd0.copy(), cmd0.copy()
        plus[j] += 1.0
        minus[j] -= 1.0
        fd_b[:, j] = (model.derivatives(0, state0, plus)[3:6] - model.derivatives(0, state0, minus)[3:6]) / 2.0
    np.testing.assert_allclose(b_thrust, fd_b, rtol=1e-9, atol=1e-12)


# --------------------------------------------------------------------------- forces, lag, record
def test_body_wind_force_from_geometry() -> None:
    params = make_params()
    speed = 5.0
    model = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form="exact", wind=wind_velocity(speed, 0.0))
    # Heading north, air moving east: it blows from port to starboard, onto the body's −y.
    tau = model.wind_force(0.0, [0, 0, math.pi / 2, 0, 0, 0])
    w = params.wind
    assert tau == pytest.approx([0.0, -w.cy * speed**2, -X_G * w.cy * speed**2], abs=1e-9)
    # A callable returning the same vector gives the same force.
    same = Fossen3DOF(params, MASS, YAW_INERTIA, COM, form="exact", wind=lambda t: wind_velocity(speed, 0.0))
    state = [1, 2, 0.7, 1.0, 0.1, 0.05]
    assert same.wind_force(3.0, state) == pytest.approx(model.wind_force(3.0, state))


def test_apparent_wind_vanishes_when_moving_with_the_air() -> None:
    params = make_params(wind_model="apparent")
    model = Fossen3DOF(params, MASS, YAW_INERTIA, wind=wind_velocity(3.0, 0.5))
    assert model.wind_force(0.0, [0, 0, 0.5, 3.0, 0, 0]) == pytest.approx([0, 0, 0], abs=1e-12)
    assert model.wind_force(0.0, [0, 0, 0.5, 0.0, 0, 0])[0] > 0


def test_thrust_lag_is_first_order() -> None:
    tau = 0.5
    model = Fossen3DOF(make_params(time_constant=tau), MASS, YAW_INERTIA, COM)
    assert model.state_size == 8 and model.lagged_thrusters == ("left", "right")
    run = model.simulate(3.0, 0.01, [0.6, -0.4])
    target = model.commanded_thrusts([0.6, -0.4])
    expected = target[None, :] * (1 - np.exp(-run.t / tau))[:, None]
    np.testing.assert_allclose(run.thrusts, expected, atol=1e-6 * np.max(np.abs(target)))
    instant = Fossen3DOF(make_params(time_constant=tau), MASS, YAW_INERTIA, thrust_lag=False)
    assert instant.state_size == 6


def test_record_is_consistent_with_the_kinematics() -> None:
    model = Fossen3DOF(make_params(), MASS, YAW_INERTIA, COM, form="exact")
    dt = 0.01
    run = model.simulate(10.0, dt, lambda t, _s: [0.7, 0.4])
    assert run.t.shape == run.x.shape == (1001,)
    assert run.commands.shape == run.thrusts.shape == (1001, 2)
    np.testing.assert_allclose(np.diff(run.t), dt)
    vx, vy = world_velocity(run)
    np.testing.assert_allclose((run.x[2:] - run.x[:-2]) / (2 * dt), vx[1:-1], atol=1e-4)
    np.testing.assert_allclose((run.y[2:] - run.y[:-2]) / (2 * dt), vy[1:-1], atol=1e-4)
    np.testing.assert_allclose((run.yaw[2:] - run.yaw[:-2]) / (2 * dt), run.r[1:-1], atol=1e-5)
    assert model.time == pytest.approx(10.0)
    np.testing.assert_array_equal(model.state[:3], [run.x[-1], run.y[-1], run.yaw[-1]])
    # step() continues from where simulate() stopped.
    before = model.state
    after = model.step(dt, [0.7, 0.4])
    assert not np.array_equal(before, after)


def test_invalid_arguments() -> None:
    params = make_params()
    with pytest.raises(UsvError, match=r"^form must be one of simplified, exact, got 'full'$"):
        Fossen3DOF(params, MASS, YAW_INERTIA, form="full")
    with pytest.raises(UsvError, match=r"coupled damping needs form='exact'"):
        Fossen3DOF(params, MASS, YAW_INERTIA, coupled_damping=CoupledDamping(n_v=1.0))
    with pytest.raises(UsvError, match="mass must be a finite number > 0"):
        Fossen3DOF(params, 0.0, YAW_INERTIA)
    model = Fossen3DOF(params, MASS, YAW_INERTIA)
    with pytest.raises(UsvError, match=r"expected 2 values \(thrusters left, right\), got 3"):
        model.step(0.1, [0.1, 0.2, 0.3])
    with pytest.raises(UsvError, match=r"unknown thrusters \['middle'\]"):
        model.step(0.1, {"middle": 0.5})


def test_simulate_stops_when_asked_and_keeps_what_it_computed():
    """A callable input is called once per step, and ``should_stop`` polled there; with array or constant
    inputs the run is compiled in blocks of STOP_POLL_STEPS polled in between. Either way the record keeps
    every sample computed, the model is left at its last one, and continuing gives the uninterrupted run."""
    from usv_mujoco.analysis.fossen3dof import STOP_POLL_STEPS

    params = make_params()
    whole = Fossen3DOF(params, 258.0, 400.0, (0.0, 0.0)).simulate(50.0, 0.01, [0.5, 0.3])
    for commands, polls, expected in (
        (lambda t, s: [0.5, 0.3], 100, 101),  # one poll per step
        ([0.5, 0.3], 1, 2 * STOP_POLL_STEPS),  # one poll per block, none before the first
    ):
        model = Fossen3DOF(params, 258.0, 400.0, (0.0, 0.0))
        calls = {"n": 0}

        def should_stop() -> bool:
            calls["n"] += 1
            return calls["n"] > polls

        run = model.simulate(50.0, 0.01, commands, should_stop=should_stop)
        assert len(run.t) == expected and run.t[-1] == pytest.approx(0.01 * (expected - 1))
        assert model.time == pytest.approx(run.t[-1]) and np.allclose(
            model.state[:6], [run.x[-1], run.y[-1], run.yaw[-1], run.u[-1], run.v[-1], run.r[-1]]
        )
        rest = model.simulate(50.0 - run.t[-1], 0.01, [0.5, 0.3])
        assert np.allclose(np.concatenate([run.x, rest.x[1:]]), whole.x, rtol=0, atol=1e-9)
        assert np.allclose(np.concatenate([run.r, rest.r[1:]]), whole.r, rtol=0, atol=1e-12)


def _everything_model(wind) -> Fossen3DOF:
    """Exact form with added mass, quadratic damping, lagged thrusters, current and a wind input."""
    params = make_params(added_mass=(12.9, 129.0, 68.0), y_vv=30.0, n_rr=80.0, time_constant=0.3)
    return Fossen3DOF(params, MASS, YAW_INERTIA, COM, form="exact", wind=wind, current_speed=0.4,
                      current_direction=1.0)  # fmt: skip


def _schedule(n: int) -> tuple[np.ndarray, np.ndarray]:
    t = 0.01 * np.arange(n + 1)
    cmds = np.column_stack([0.3 + 0.6 * np.sin(0.3 * t), 0.8 - 0.5 * np.cos(0.2 * t)])
    angles = np.column_stack([0.2 * np.sin(0.5 * t), np.zeros_like(t)])
    return cmds, angles


def test_the_compiled_run_of_a_schedule_is_the_step_by_step_run() -> None:
    """simulate() with per-sample arrays (one compiled call), with callables (one call per step) and step()
    in a loop integrate the same equations: the same trajectory to rounding. The sampled wind read in one
    vectorised call equals the same samples read one time at a time."""
    from usv_mujoco.analysis.fossen3dof import SampledWind

    n = 1500
    cmds, angles = _schedule(n)
    times = 0.05 * np.arange(400)
    gusts = np.column_stack([5 + np.sin(times), 2 * np.cos(0.7 * times)])
    wind = SampledWind(times, gusts, delay=0.02)
    compiled = _everything_model(wind).simulate(n * 0.01, 0.01, cmds, angles)

    def one_time(t: float) -> np.ndarray:  # the same wind without SampledWind.at: read one time at a time
        return wind(t)

    by_step = _everything_model(one_time).simulate(
        n * 0.01, 0.01, lambda t, s: cmds[int(round(t / 0.01))], lambda t, s: angles[int(round(t / 0.01))]
    )
    model = _everything_model(one_time)
    track = [model.state]
    for i in range(n):
        track.append(model.step(0.01, cmds[i], angles[i]))
    track = np.array(track)
    assert np.ptp(compiled.x) > 5 and np.ptp(compiled.yaw) > 1  # it moved and turned
    for name in ("x", "y", "yaw", "u", "v", "r"):
        np.testing.assert_allclose(getattr(by_step, name), getattr(compiled, name), rtol=0, atol=1e-9)
    np.testing.assert_allclose(by_step.thrusts, compiled.thrusts, rtol=0, atol=1e-9)
    np.testing.assert_allclose(track[:, :6], np.column_stack([compiled.x, compiled.y, compiled.yaw, compiled.u,
                                                              compiled.v, compiled.r]), rtol=0, atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(compiled.angles, angles, rtol=0, atol=0)
    # the record's thrusts are the lag states: first-order towards the curve's thrust
    assert abs(compiled.thrusts[0, 0]) == 0.0 and compiled.thrusts[-1, 1] > 50.0


def test_sampled_wind_is_linear_between_samples_and_held_beyond() -> None:
    from usv_mujoco.analysis.fossen3dof import SampledWind

    wind = SampledWind([0.0, 1.0, 2.0], np.array([[0.0, 1.0, 0.0], [2.0, 3.0, 0.0], [4.0, -1.0, 0.0]]), delay=0.5)
    np.testing.assert_allclose(wind.at([0.5, 1.0, 2.0, 9.0]), [[0.0, 1.0], [1.0, 2.0], [3.0, 1.0], [4.0, -1.0]])
    np.testing.assert_allclose(wind(1.5), [2.0, 3.0])
    with pytest.raises(UsvError, match="wind samples need shape"):
        SampledWind([0.0, 1.0], np.zeros((3, 2)))
    with pytest.raises(UsvError, match="must be finite"):
        SampledWind([0.0, 1.0], np.array([[0.0, np.nan], [0.0, 0.0]]))


def test_bad_schedules_are_refused_in_words() -> None:
    model = _everything_model(None)
    with pytest.raises(UsvError, match=r"commands per sample need shape \(11, 2\) or \(10, 2\), got \(7, 2\)"):
        model.simulate(0.1, 0.01, np.zeros((7, 2)))
    with pytest.raises(UsvError, match="angles per sample must be finite"):
        model.simulate(0.1, 0.01, np.zeros((11, 2)), np.full((11, 2), np.nan))


COMPILED_3DOF_SCRIPT = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
from test_fossen3dof import _everything_model, _schedule
from usv_mujoco.physics import jit
cmds, angles = _schedule(800)
run = _everything_model([4.0, -2.0]).simulate(8.0, 0.01, cmds, angles)
print(json.dumps({"compiled": jit.ENABLED, "state": [run.x[-1], run.y[-1], run.yaw[-1], run.u[-1], run.v[-1],
                  run.r[-1], *run.thrusts[-1]]}))
"""


def test_compiled_and_uncompiled_3dof_of_the_one_definition_agree(tmp_path, with_and_without_numba) -> None:
    """The 3-DOF equations run by numba and as plain Python (USV_MUJOCO_NO_NUMBA=1) give the same run."""
    from pathlib import Path

    from usv_mujoco.physics import jit

    if not jit.ENABLED:
        pytest.skip("needs numba to compare compiled with uncompiled")
    runs = with_and_without_numba(COMPILED_3DOF_SCRIPT, tmp_path, str(Path(__file__).parent))
    results = {k: np.array(r["state"]) for k, r in runs.items()}
    np.testing.assert_allclose(results[True], results[False], rtol=0, atol=1e-10)


@pytest.mark.parametrize(
    "commands, angles, said",
    [
        (np.array([math.nan, 0.5]), None, "command for thruster 'left' must be finite, got nan"),
        ([0.5, math.inf], None, "command for thruster 'right' must be finite, got inf"),
        ({"right": -math.inf}, None, "command for thruster 'right' must be finite, got -inf"),
        ([0.5, 0.5], [0.0, math.nan], "angle for thruster 'right' must be finite, got nan"),
    ],
)
def test_a_non_finite_command_or_angle_is_named_not_integrated(commands, angles, said) -> None:
    """As the MuJoCo side says it (ThrusterBank.set_commands); before: a NaN became 'the state became
    non-finite (time step too large?)' and an infinite command was clamped to full thrust."""
    model = Fossen3DOF(make_params(), MASS, YAW_INERTIA, COM)
    with pytest.raises(UsvError, match=f"^{re.escape(said)}$"):
        model.step(0.05, commands, angles)
    assert model.time == 0.0 and np.all(model.state == 0.0)  # nothing was integrated
    assert np.all(np.isfinite(model.step(0.05, np.array([0.5, 0.5]))))  # and it still steps
