"""The closed loop in compiled code: Simulation.advance(n, autopilot=...) runs the autopilot's one compiled
definition inside the step loop; it must fly the same trajectory as the autopilot called from Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco import fastpath
from usv_mujoco.controllers.autopilot import Autopilot
from usv_mujoco.errors import UsvError
from usv_mujoco.forces.waves import WaveParams
from usv_mujoco.forces.wind import WindParams
from usv_mujoco.simulation import Environment, Simulation

ENV = Environment(wind=WindParams(speed=5.0, direction=1.0, gust_gain=1.0, gust_tau=2.0),
                  waves=WaveParams(period=5.0, gain=0.3), seed=3)  # fmt: skip
SETPOINTS = [{"speed": 1.5, "heading": math.radians(45)}, {"speed": 1.2, "waypoints": [(20.0, 5.0), (25.0, 30.0)]}]


def _python_loop(sim: Simulation, pilot: Autopilot, periods: int, every: int) -> None:
    for _ in range(periods):
        sim.thrusters.set_commands(pilot.commands(*sim.planar_state()), None)
        sim.advance(every)


@pytest.mark.parametrize("setpoints", SETPOINTS, ids=["speed-heading", "waypoints"])
def test_the_compiled_closed_loop_flies_the_python_loop_trajectory(setpoints):
    every, periods = 5, 1500  # 30 s at 50 Hz
    sims = [Simulation("wamv", ENV) for _ in range(2)]
    pilots = [Autopilot.from_params(s.params, s.com, **setpoints) for s in sims]
    _python_loop(sims[0], pilots[0], periods, every)
    sims[1].advance(periods * every, autopilot=pilots[1], control_every=every)
    a, b = (np.array(s.planar_state()) for s in sims)
    assert a[0] == pytest.approx(30.0) and b[0] == pytest.approx(30.0)
    assert math.hypot(a[1], a[2]) > 20.0  # it went somewhere
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    last = pilots[0].last, pilots[1].last
    assert last[1].time == pytest.approx(last[0].time)
    assert last[1].commands == pytest.approx(last[0].commands, abs=1e-9)
    assert last[1].surge_force == pytest.approx(last[0].surge_force, abs=1e-6)
    if "waypoints" in setpoints:
        assert pilots[1].guidance.active_index == pilots[0].guidance.active_index >= 1


def test_calls_in_whole_periods_fly_the_one_call_trajectory():
    """Each call controls first: steps split into calls of whole periods (with a gust refill inside one,
    step 4096) fly the same trajectory as one call."""
    sims = [Simulation("wamv", ENV) for _ in range(2)]
    pilots = [Autopilot.from_params(s.params, s.com, speed=1.0, heading=0.5) for s in sims]
    sims[0].advance(5000, autopilot=pilots[0], control_every=10)
    for n in (10, 30, 0, 2400, 2560):  # 5000 in all
        sims[1].advance(n, autopilot=pilots[1], control_every=10)
    a, b = (np.array(s.planar_state()) for s in sims)
    assert a[0] == pytest.approx(20.0) and a[4] > 0.9
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12)


def test_bad_closed_loop_requests_are_refused_in_words():
    sim = Simulation("wamv")
    pilot = Autopilot.from_params(sim.params, sim.com, speed=1.0)
    with pytest.raises(UsvError, match="control_every must be an integer >= 1"):
        sim.advance(10, autopilot=pilot, control_every=0)
    with pytest.raises(UsvError, match="autopilot must be an Autopilot, got dict"):
        sim.advance(10, autopilot={"speed": 1.0})
    sim.advance(50, autopilot=pilot, control_every=5)
    sim.reset()
    with pytest.raises(UsvError, match="time went backwards"):
        sim.advance(10, autopilot=pilot, control_every=5)


@pytest.mark.skipif(not fastpath.HAVE_LOOP, reason="needs the compiled loop")
def test_the_closed_loop_is_cached_on_disk():
    """The loop takes mj_step's address as an argument, so numba caches it like the laws (no compile per
    process)."""
    assert fastpath.advance._cache.__class__.__name__ != "NullCache"
    assert fastpath.advance_closed_loop._cache.__class__.__name__ != "NullCache"


def test_a_run_in_compiled_blocks_logs_what_the_per_step_run_logs():
    """run_simulation steps a closed-loop run (setpoint steps, wind, gusts, waves) in compiled blocks of one
    control period; with a per-step hook it steps one by one. The two logs are the same."""
    from usv_mujoco.runner import compiled_block, run_simulation
    from usv_mujoco.scenarios import SetpointSchedule

    logs = []
    for hook in (None, lambda sim: None):
        sim = Simulation("wamv", ENV)
        pilot = Autopilot.from_params(sim.params, sim.com)
        schedule = SetpointSchedule(pilot, [(0.0, 1.0), (8.0, 1.8)], [(0.0, 0.0), (5.0, math.radians(60))])
        result = run_simulation(sim, 15.0, controller=schedule, progress=False, record_every=5, control_every=5,
                                after_step=hook)  # fmt: skip
        assert result.stop_reason == "completed"
        logs.append(result.recorder)
    assert compiled_block(sim, schedule, None, None, None, 5, 5) == (5 if fastpath.HAVE_LOOP else 0)
    a, b = logs
    assert a.n == b.n == 751
    for name in ("t", "x", "y", "yaw", "u", "r", "cmd_left", "cmd_right"):
        np.testing.assert_allclose(a.column(name), b.column(name), rtol=0, atol=1e-9)
    assert a.column("u")[-1] > 1.6 and abs(math.degrees(a.column("yaw")[-1]) - 60) < 5
