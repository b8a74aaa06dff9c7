"""Force models in isolation: invariants and formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.forces.added_mass import AddedMass, coriolis_added, coriolis_added_matrix
from usv_mujoco.forces.buoyancy import buoyancy_wrench, segment_area
from usv_mujoco.forces.damping import damping_wrench
from usv_mujoco.forces.waves import PM_ALPHA, WaveField, WaveParams
from usv_mujoco.forces.wind import GustProcess
from usv_mujoco.params import Buoyancy, Hydrodynamics


def test_damping_never_adds_energy():
    rng = np.random.default_rng(0)
    hydro = Hydrodynamics(x_u=51.3, x_uu=72.4, y_v=40, y_vv=10, z_w=500, k_p=50, m_q=50, n_r=400, n_rr=20)
    for _ in range(1000):
        nu = rng.normal(scale=3.0, size=6)
        assert damping_wrench(hydro, nu) @ nu <= 0.0


def test_segment_area_limits_and_half_circle():
    r = 0.213
    assert segment_area(r, 0.0) == 0.0
    assert segment_area(r, r) == pytest.approx(math.pi * r * r / 2)
    assert segment_area(r, 2 * r) == pytest.approx(math.pi * r * r)
    h = np.linspace(0, 2 * r, 200)
    a = [segment_area(r, x) for x in h]
    assert np.all(np.diff(a) >= 0)


def test_buoyancy_bounded_when_pushed_under_and_zero_when_airborne():
    b = Buoyancy(points=Buoyancy.vrx1_points(4.9, 2.4, 2), slice_length=2.45, fluid_density=997.8)
    rot = np.eye(3)
    com = np.zeros(3)
    flat = lambda x, y, t: 0.0  # noqa: E731
    deep = buoyancy_wrench(b, np.array([0, 0, -10.0]), rot, com, 0.0, flat, full_submersion=True)
    cap = b.fluid_density * b.gravity * b.slice_length * math.pi * b.hull_radius**2 * len(b.points)
    assert deep[2] == pytest.approx(cap)
    vrx = buoyancy_wrench(b, np.array([0, 0, -10.0]), rot, com, 0.0, flat, full_submersion=False)
    assert vrx[2] == pytest.approx(cap / 2)
    air = buoyancy_wrench(b, np.array([0, 0, 2.0]), rot, com, 0.0, flat)
    assert np.all(air == 0.0)
    # upside down: still finite, vertical in world axes
    flip = np.diag([1.0, -1.0, -1.0])
    up = buoyancy_wrench(b, np.array([0, 0, -0.1]), flip, com, 0.0, flat)
    assert np.all(np.isfinite(up)) and (flip @ up[0:3])[2] > 0


def test_added_mass_coriolis_is_skew_symmetric_and_workless():
    rng = np.random.default_rng(1)
    added = np.array([30.0, 200.0, 50.0, 5.0, 40.0, 80.0])
    for _ in range(100):
        nu = rng.normal(size=6)
        c = coriolis_added_matrix(added, nu)
        np.testing.assert_allclose(c, -c.T, atol=1e-12)
        np.testing.assert_allclose(c @ nu, coriolis_added(added, nu), atol=1e-12)
        assert abs(nu @ coriolis_added(added, nu)) < 1e-9


def test_added_mass_solution_gives_coupled_acceleration():
    rng = np.random.default_rng(2)
    inertia = np.array([[300.0, 0, -20.0], [0, 600.0, 0], [-20.0, 0, 700.0]])
    am = AddedMass(258.0, inertia, (100.0, 258.0, 10.0, 5.0, 30.0, 200.0))
    for _ in range(20):
        tau = rng.normal(scale=100, size=6)
        nu = rng.normal(size=6)
        tau_a, acc = am.wrench(tau, nu)
        # rigid body driven by tau + tau_A reproduces acc (Newton-Euler at the CoM)
        rigid = np.linalg.solve(am.m_rb, tau + tau_a - am.rigid_coriolis(nu))
        np.testing.assert_allclose(rigid, acc, rtol=1e-10, atol=1e-10)
        # and acc solves the full equation (M_RB + M_A) acc + C_RB nu + C_A nu = tau
        lhs = (am.m_rb + np.diag(am.added)) @ acc + am.rigid_coriolis(nu) + coriolis_added(am.added, nu)
        np.testing.assert_allclose(lhs, tau, rtol=1e-10, atol=1e-8)


def test_wave_amplitudes_follow_pierson_moskowitz_and_variance_matches():
    p = WaveParams(period=5.0, gain=0.5, scale=2.5, angle=0.4, ramp_time=0.0)
    field = WaveField(p, np.random.default_rng(5))
    wp = 2 * math.pi / p.period
    s = p.scale
    omegas = [wp / s, wp, wp * s]
    widths = [wp * (1 - 1 / s), wp * (s - 1 / s) / 2, wp * (s - 1)]
    g = 9.81
    for a, w, d in zip(field.amplitudes, omegas, widths):
        spectrum = PM_ALPHA * g**2 / w**5 * math.exp(-1.25 * (wp / w) ** 4)
        assert a == pytest.approx(p.gain * math.sqrt(2 * spectrum * d))
    t = np.arange(0.0, 20000.0, 0.37)
    eta = field.elevation(np.full_like(t, 3.0), np.full_like(t, -2.0), 0.0)  # array x with scalar t
    series = np.array([field.elevation(3.0, -2.0, tt) for tt in t[:20000]])
    assert np.var(series) == pytest.approx(np.sum(field.amplitudes**2) / 2, rel=0.05)
    assert eta.shape == t.shape


def test_wave_ramp_starts_flat():
    field = WaveField(WaveParams(period=5.0, gain=1.0, ramp_time=2.0), np.random.default_rng(0))
    assert field.elevation(1.0, 2.0, 0.0) == 0.0


def test_gust_process_standard_deviation():
    g = GustProcess(gain=1.5, tau=2.0, rng=np.random.default_rng(9))
    dt = 0.01
    values = np.array([g.step(dt) for _ in range(400000)])
    assert np.std(values[5000:]) == pytest.approx(1.5, rel=0.1)
    # correlation time: autocorrelation at lag tau is about 1/e
    lag = int(2.0 / dt)
    v = values[5000:] - values[5000:].mean()
    rho = np.dot(v[:-lag], v[lag:]) / np.dot(v, v)
    assert rho == pytest.approx(math.exp(-1), abs=0.1)


def test_waves_switched_on_mid_run_ramp_up_from_then():
    from usv_mujoco.simulation import Environment, Simulation

    sim = Simulation("wamv")
    for _ in range(500):
        sim.step()
    t0 = sim.time
    sim.set_environment(Environment(waves=WaveParams(period=5.0, gain=1.0, ramp_time=2.0)))
    assert sim.elevation(3.0, 1.0, t0) == 0.0
    assert sim.waves.ramp(t0 + 2.0) == pytest.approx(1 - math.exp(-1))
    assert sim.waves.ramp(t0 - 1.0) == 0.0
