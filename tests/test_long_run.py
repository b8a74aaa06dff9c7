"""One hour adrift in waves and gusts, zero commands: bounded, no energy growth, drift along the wind.

900 000 steps at the default dt of 4 ms (about 15 s with the compiled
force kernel). When the step is slow (the pure-Python backend, about
0.5 ms a step: some 8 minutes) the test is skipped with the estimate, unless
``USV_MUJOCO_LONG_RUN=1`` asks for it anyway.
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest

from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment, Waves, Wind
from usv_mujoco.runs.drivers import HeldCommands
from usv_mujoco.runs.log import STATE_COLUMNS
from usv_mujoco.runs.loop import run_for

DURATION = 3600.0  # [s]
WINDOW = 600.0  # [s]: compare the first and the last 10 minutes
WIND_SPEED, WIND_DIRECTION, GUST_GAIN, GUST_TAU = 5.0, math.radians(30.0), 1.0, 2.0
#: longest acceptable estimated run time [s] before the test skips itself
BUDGET = 120.0


def balance_drift(sim: Simulation, heading: float) -> np.ndarray:
    """World drift velocity [m/s] where damping balances the mean wind force at ``heading`` [rad].

    Body wind model: relative wind V_R = Rz(ψ)ᵀ V, force (C_x V_Rx|V_Rx|, C_y V_Ry|V_Ry|);
    each axis solves d_lin s + d_quad s|s| = F.
    """
    h, c = sim.params.hydrodynamics, sim.params.wind
    rel = WIND_DIRECTION - heading
    wx, wy = WIND_SPEED * math.cos(rel), WIND_SPEED * math.sin(rel)

    def solve(lin: float, quad: float, force: float) -> float:
        f = abs(force)
        s = f / lin if quad == 0 else (-lin + math.sqrt(lin * lin + 4 * quad * f)) / (2 * quad)
        return math.copysign(s, force)

    u = solve(h.x_u, h.x_uu, c.cx * wx * abs(wx))
    v = solve(h.y_v, h.y_vv, c.cy * wy * abs(wy))
    ch, sh = math.cos(heading), math.sin(heading)
    return np.array([ch * u - sh * v, sh * u + ch * v])


@pytest.mark.slow
def test_one_hour_adrift_stays_bounded_without_energy_growth() -> None:
    env = Environment(wind=Wind(WIND_SPEED, WIND_DIRECTION, GUST_GAIN, GUST_TAU), waves=Waves(5.0, 0.5), seed=1)
    sim = Simulation("wamv", env)
    for _ in range(50):  # warm up (kernel loading)
        sim.step()
    start = time.perf_counter()
    for _ in range(1000):
        sim.step()
    estimate = (time.perf_counter() - start) / 1000 * DURATION / sim.dt
    if estimate > BUDGET and not os.environ.get("USV_MUJOCO_LONG_RUN"):
        pytest.skip(f"one simulated hour would take about {estimate:.0f} s here; set USV_MUJOCO_LONG_RUN=1 to run it")
    sim.reset()

    result = run_for(sim, DURATION, HeldCommands(), progress=False, log_every=25)  # a row every 0.1 s
    assert result.stop_reason == "completed", result.error
    rec = result.recorder
    assert np.all(np.isfinite(rec.rows[:, : len(STATE_COLUMNS)]))
    t = rec.column("t")
    assert t[-1] == pytest.approx(DURATION)

    nu = np.column_stack([rec.column(c) for c in ("u", "v", "w", "p", "q", "r")])
    inertia = sim.vessel.inertia_com
    kinetic = 0.5 * sim.mass * np.sum(nu[:, :3] ** 2, axis=1) + 0.5 * np.einsum(
        "ni,ij,nj->n", nu[:, 3:], inertia, nu[:, 3:]
    )
    first = (t >= 60.0) & (t < 60.0 + WINDOW)  # after the start-up (wave ramp, drift building up)
    last = t >= DURATION - WINDOW
    assert np.mean(kinetic[last]) < 1.25 * np.mean(kinetic[first])

    roll = np.degrees(rec.column("roll"))
    pitch = np.degrees(rec.column("pitch") - sim.equilibrium.pitch)
    for angle in (roll, pitch):
        assert np.max(np.abs(angle[last])) < 1.25 * np.max(np.abs(angle[first])) + 0.5
        assert np.max(np.abs(angle)) < 15.0
    z = rec.column("z")
    assert np.std(z[last]) == pytest.approx(np.std(z[first]), rel=0.25)
    assert np.max(np.abs(z - sim.equilibrium.z)) < 1.5

    steady = t >= WINDOW
    drift = np.array([np.polyfit(t[steady], rec.column(c)[steady], 1)[0] for c in ("x", "y")])
    off_wind = math.atan2(drift[1], drift[0]) - WIND_DIRECTION
    assert abs(math.degrees(math.atan2(math.sin(off_wind), math.cos(off_wind)))) < 30.0
    yaw = rec.column("yaw")[steady]
    heading = math.atan2(np.mean(np.sin(yaw)), np.mean(np.cos(yaw)))
    expected = np.linalg.norm(balance_drift(sim, heading))
    assert 0.5 * expected < np.linalg.norm(drift) < 1.5 * expected
