"""The closed loop in compiled code: Simulation.advance(n, control=...) runs the autopilot's one compiled
definition inside the step loop; it must fly the same trajectory as the autopilot called from Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.autopilot import Autopilot
from usv_mujoco.errors import UsvError
from usv_mujoco.physics import kernel, sample
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment, Waves, Wind

ENV = Environment(wind=Wind(speed=5.0, direction=1.0, gust_gain=1.0, gust_tau=2.0),
                  waves=Waves(period=5.0, gain=0.3), seed=3)  # fmt: skip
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
    sims[1].advance(periods * every, control=pilots[1], control_every=every)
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
    sims[0].advance(5000, control=pilots[0], control_every=10)
    for n in (10, 30, 0, 2400, 2560):  # 5000 in all
        sims[1].advance(n, control=pilots[1], control_every=10)
    a, b = (np.array(s.planar_state()) for s in sims)
    assert a[0] == pytest.approx(20.0) and a[4] > 0.9
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-12)


def test_bad_closed_loop_requests_are_refused_in_words():
    sim = Simulation("wamv")
    pilot = Autopilot.from_params(sim.params, sim.com, speed=1.0)
    with pytest.raises(UsvError, match="control_every must be an integer >= 1"):
        sim.advance(10, control=pilot, control_every=0)
    with pytest.raises(UsvError, match="control must be a controller .*got dict"):
        sim.advance(10, control={"speed": 1.0})
    from usv_mujoco.controllers.fallback import FallbackAutopilot

    python_only = FallbackAutopilot(
        {"left": 1.0, "right": -1.0}, {"left": (-1.0, 1.0), "right": (-1.0, 1.0)}
    )  # no compiled form
    with pytest.raises(UsvError, match="control must be a controller .*got FallbackAutopilot"):
        sim.advance(10, control=python_only)
    sim.advance(50, control=pilot, control_every=5)
    sim.reset()
    with pytest.raises(UsvError, match="time went backwards"):
        sim.advance(10, control=pilot, control_every=5)


@pytest.mark.skipif(not kernel.HAVE_LOOP, reason="needs the compiled loop")
def test_the_closed_loop_is_cached_on_disk():
    """The loop takes mj_step's address as an argument, so numba caches it like the laws (no compile per
    process)."""
    assert kernel.advance._cache.__class__.__name__ != "NullCache"
    assert kernel.advance_controlled._cache.__class__.__name__ != "NullCache"
    from usv_mujoco.controllers.autopilot import autopilot_control

    assert autopilot_control.compiled._cache.__class__.__name__ != "NullCache"  # the law it calls by address


def test_a_run_in_compiled_blocks_logs_what_the_per_step_run_logs():
    """run_for steps a closed-loop run (setpoint steps, wind, gusts, waves) in compiled blocks of one
    control period; with a per-step observer it steps one by one. The two logs are the same."""
    from usv_mujoco.runs.drivers import AutopilotDrive, Observed
    from usv_mujoco.runs.loop import run_for
    from usv_mujoco.runs.setpoints import SetpointSchedule

    logs = []
    for observed in (False, True):
        sim = Simulation("wamv", ENV)
        pilot = Autopilot.from_params(sim.params, sim.com)
        schedule = SetpointSchedule(pilot, [(0.0, 1.0), (8.0, 1.8)], [(0.0, 0.0), (5.0, math.radians(60))])
        driver = AutopilotDrive(schedule, 5)
        assert (driver.compiled is not None) == kernel.HAVE_LOOP  # the autopilot offers a compiled law
        result = run_for(sim, 15.0, Observed(driver, [lambda sim: None]) if observed else driver, progress=False,
                         log_every=5)  # fmt: skip
        assert result.stop_reason == "completed"
        logs.append(result.recorder)
    a, b = logs
    assert a.n == b.n == 751
    for name in ("t", "x", "y", "yaw", "u", "r", "cmd_left", "cmd_right"):
        np.testing.assert_allclose(a.column(name), b.column(name), rtol=0, atol=1e-9)
    assert a.column("u")[-1] > 1.6 and abs(math.degrees(a.column("yaw")[-1]) - 60) < 5


def test_the_compiled_loop_logs_the_samples_the_python_loop_appends():
    """Simulation.advance(..., log=) writes the same raw samples, after the same steps (log_every 3, phase 1),
    as log.append after each of those steps; open loop and closed loop, with probes."""
    from usv_mujoco.runs.log import LogExtras, StateLog

    for closed in (False, True):
        sims = [Simulation("wamv", ENV) for _ in range(2)]
        pilots = [Autopilot.from_params(s.params, s.com, speed=1.2, waypoints=[(10.0, 3.0)]) for s in sims]
        logs = [StateLog(s, LogExtras(("a",), lambda samples: [samples.t], (p.state, p.guidance.state)), 4)
                for s, p in zip(sims, pilots)]  # fmt: skip
        sims[0].thrusters.set_commands({"left": 0.4, "right": 0.6}, None)
        sims[1].thrusters.set_commands({"left": 0.4, "right": 0.6}, None)
        for s in range(1, 301):  # 300 steps one by one: a sample after steps 2, 5, 8, ...
            if closed and (s - 1) % 5 == 0:
                sims[0].thrusters.set_commands(pilots[0].commands(*sims[0].planar_state()), None)
            sims[0].step()
            if (1 + s) % 3 == 0:
                logs[0].append(sims[0])
        for start, n in ((0, 100), (100, 200)):  # two calls, the second starting in the middle of a log interval
            sims[1].advance(n, control=pilots[1] if closed else None, control_every=5, log=logs[1], log_every=3,
                            log_phase=1 + start)  # fmt: skip
        a, b = logs
        assert a.n == b.n == 100 and a.width == b.width == sample.sample_width(2, (len(pilots[0].state), 7))
        np.testing.assert_allclose(b.raw[: b.n], a.raw[: a.n], rtol=0, atol=1e-9)
        assert np.all(np.diff(a.raw[: a.n, 0]) > 0) and a.raw[0, 0] == pytest.approx(2 * sims[0].dt)
        if closed:  # the probes: the autopilot's state at each sample (its "has run" slot), the guidance's
            assert np.all(b.raw[: b.n, -7 - len(pilots[0].state) + 1] == 1.0)
    with pytest.raises(UsvError, match="log_every must be an integer >= 1"):
        sims[1].advance(3, log=logs[1], log_every=0)


def test_a_run_logs_the_same_setpoints_guidance_and_environment_compiled_or_step_by_step():
    """run_for with the experiment's log columns (setpoints used, cross-track error, waypoint, wind,
    waves): the compiled run (setpoint changes off the log rows, a duration that ends between rows) logs every
    column as the step-by-step run."""
    from usv_mujoco.runs.drivers import AutopilotDrive, Observed
    from usv_mujoco.runs.log import LogExtras
    from usv_mujoco.runs.loop import run_for
    from usv_mujoco.runs.prepare import environment_columns
    from usv_mujoco.runs.setpoints import SetpointSchedule

    logs = []
    for observed in (False, True):
        sim = Simulation("wamv", ENV)
        pilot = Autopilot.from_params(sim.params, sim.com, waypoints=[(15.0, 0.0), (15.0, 15.0)])
        schedule = SetpointSchedule(pilot, [(0.0, 1.0), (6.05, 1.6), (6.1, 1.4)], [])
        extras = LogExtras(pilot.LOGGED_GUIDED, lambda samples, p=pilot: p.logged(*samples.probes),
                           (pilot.state, pilot.guidance.state)).joined(environment_columns(sim))  # fmt: skip
        driver = AutopilotDrive(schedule, 5)
        result = run_for(sim, 30.013, Observed(driver, [lambda sim: None]) if observed else driver, progress=False,
                         log_every=10, log_extras=extras)  # fmt: skip
        logs.append(result.recorder)
    a, b = logs
    assert a.n == b.n == 752 and a.column("t")[-1] == pytest.approx(30.012)  # the last step's row too
    assert a.columns == b.columns and a.columns[-6:] == (*Autopilot.LOGGED_GUIDED, "wind_speed", "wave_elevation")
    for name in a.columns:
        np.testing.assert_allclose(a.column(name), b.column(name), rtol=0, atol=1e-9, err_msg=name)
    speed = a.column("speed_setpoint")
    assert math.isnan(speed[0]) and a.column("waypoint")[0] == 0 and math.isnan(a.column("cross_track_error")[0])
    assert a.column("waypoint")[-1] >= 1 and np.nanmax(np.abs(a.column("cross_track_error"))) > 0.1
    t = a.column("t")
    before, after = speed[np.searchsorted(t, 6.0)], speed[np.searchsorted(t, 6.12)]
    assert after / before == pytest.approx(1.4, rel=0.05)  # the steps at 6.05 and 6.1 s were taken (cornering)
    assert a.column("wind_speed")[0] == pytest.approx(5.0)  # the mean before the first step, gusts after
    assert np.std(a.column("wind_speed")) > 0.2
    sim = Simulation("wamv", ENV)
    np.testing.assert_allclose(a.column("wave_elevation")[::50],
                               [sim.elevation(x, y, tt) for x, y, tt in zip(a.column("x")[::50], a.column("y")[::50],
                                                                           t[::50])], rtol=0, atol=1e-12)  # fmt: skip


def test_periods_before_a_setpoint_change_all_start_before_it():
    from usv_mujoco.runs.drivers import periods_before
    from usv_mujoco.runs.setpoints import SetpointSchedule

    schedule = SetpointSchedule(Autopilot.from_params(Simulation("wamv").params, np.zeros(3)),
                                [(0.0, 1.0), (6.05, 1.6)], [(3.0, 0.5)])  # fmt: skip
    assert schedule.next_change(0.0) == pytest.approx(3.0 - 1e-6)
    assert schedule.next_change(3.0) == pytest.approx(6.05 - 1e-6)
    assert schedule.next_change(3.0 - 1e-6) == pytest.approx(6.05 - 1e-6)  # due from then on: applied, not next
    assert schedule.next_change(6.05) == math.inf
    period = 0.02
    for t in (0.0, 2.96, 2.98, 3.0, 5.0, 6.0, 6.04):
        change = schedule.next_change(t)
        j = periods_before(change, t, period)
        assert j >= 1 and (j == 1 or t + (j - 1) * period < change)  # no period but the first starts after it
        assert t + (j + 1) * period >= change or change == math.inf  # and it stops at most one period short
    assert periods_before(math.inf, 0.0, period) > 10**9


def test_log_extras_refuse_what_a_sample_cannot_hold():
    from usv_mujoco.runs.log import LogExtras

    with pytest.raises(ValueError, match="at most two probe arrays"):
        LogExtras(("a",), lambda s: [s.t], (np.zeros(1),) * 3)
    with pytest.raises(ValueError, match="have no values function"):
        LogExtras(("a",))


def test_the_autopilot_log_columns_of_its_sampled_states():
    """Autopilot.logged: the setpoints the last period used (NaN before the first), the cross-track error
    (NaN before the first period and once the last waypoint is reached) and the active waypoint."""
    from usv_mujoco.controllers.autopilot import AP_HAS_T_PREV, AP_HEADING_USED, AP_SPEED_USED
    from usv_mujoco.controllers.los import LOS_CROSS_TRACK, LOS_INDEX, LOS_STATE_SIZE

    pilot = Autopilot.from_params(Simulation("wamv").params, np.zeros(3), waypoints=[(10.0, 0.0), (10.0, 10.0)])
    states = np.zeros((4, len(pilot.state)))
    states[1:, AP_HAS_T_PREV] = 1.0
    states[:, AP_SPEED_USED] = [9.0, 1.2, 0.8, 0.0]
    states[:, AP_HEADING_USED] = [9.0, 0.3, 1.5, 1.5]
    guidance = np.zeros((4, LOS_STATE_SIZE))
    guidance[:, LOS_INDEX] = [0, 0, 1, 2]  # 2: past the last of the two waypoints
    guidance[:, LOS_CROSS_TRACK] = [5.0, 0.7, -0.2, 0.1]
    speed, heading, cross, waypoint = pilot.logged(states, guidance)
    np.testing.assert_array_equal(speed, [np.nan, 1.2, 0.8, 0.0])
    np.testing.assert_array_equal(heading, [np.nan, 0.3, 1.5, 1.5])
    np.testing.assert_array_equal(cross, [np.nan, 0.7, -0.2, np.nan])
    np.testing.assert_array_equal(waypoint, [0, 0, 1, 2])
    assert len(pilot.logged(states)) == 2 == len(Autopilot.LOGGED)
