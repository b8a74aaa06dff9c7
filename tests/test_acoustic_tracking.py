"""Acoustic tracking: VRX's mean-distance score, the swimming pinger, the receiver told where it is, a built-in
run rescored from its log, the task file."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels import tracking as tk
from usv_mujoco.tasks.scoring import TaskClock
from usv_mujoco.tasks.task import load_task, task_from_dict

DT = 0.004


def _step(t, vessel, pinger, keeper, probe, clock, penalty=1.0):
    qpos = np.zeros(14)
    qpos[0:2], qpos[7:9] = vessel, pinger
    tk.tracking_step(t, qpos, 0, 7, clock, penalty, keeper, probe)


def test_the_score_is_the_mean_distance_and_the_collisions_come_last():
    clock = TaskClock(initial=1.0, ready=1.0, running=1.0).as_array()
    keeper, probe = np.array([0.0, 0.0, math.nan, 0.0, 0.0]), np.zeros(6)
    _step(1.5, (0.0, 0.0), (30.0, 40.0), keeper, probe, clock)  # ready: nothing counted
    assert keeper[tk.K_SAMPLES] == 0 and math.isnan(keeper[tk.K_SCORE]) and probe[3] == 50.0
    distances = []
    keeper[tk.K_COLLISIONS] = 2.0  # counted in any state (the collision counter's write)
    for k in range(1, 251):
        t = 2.0 + k * DT
        d = 3.0 + math.sin(k)
        distances.append(d)
        _step(t, (1.0, 1.0), (1.0 + d * 0.6, 1.0 - d * 0.8), keeper, probe, clock)
        if k < 250:
            assert keeper[tk.K_SCORE] == pytest.approx(sum(distances) / k, rel=1e-12)
    assert keeper[tk.K_FINISHED] == 1.0 and probe[0] == 3  # the step ending at the end of running
    assert keeper[tk.K_SCORE] == pytest.approx(sum(distances) / 250 + 2.0, rel=1e-12)
    _step(3.5, (0.0, 0.0), (0.0, 0.0), keeper, probe, clock)  # past the end: nothing changes
    assert keeper[tk.K_SCORE] == pytest.approx(sum(distances) / 250 + 2.0, rel=1e-12)


def test_a_run_past_its_end_unscored_times_out_with_the_penalty():
    clock = TaskClock(initial=1.0, ready=1.0, running=1.0).as_array()
    keeper, probe = np.array([4.0, 2.0, 2.0, 0.0, 3.0]), np.zeros(6)
    _step(3.5, (0.0, 0.0), (1.0, 0.0), keeper, probe, clock, penalty=0.5)
    assert keeper[tk.K_FINISHED] == 1.0 and keeper[tk.K_SCORE] == 2.0 + 1.5
    zero = np.array([0.0, 0.0, math.nan, 0.0, 0.0])
    _step(3.5, (0.0, 0.0), (1.0, 0.0), zero, probe, clock)
    assert math.isnan(zero[tk.K_SCORE])  # never ran: no score


@pytest.fixture(scope="module")
def run0():
    from usv_mujoco.tasks.runner import run_task

    return run_task("acoustic-tracking", run=0)


def test_a_built_in_run_rescores_from_its_log(run0):
    log, d = run0.result, run0.to_dict()
    clock = run0.info.clock
    total, count, score = 0.0, 0, math.nan
    for t, x, y, px, py in zip(log["t"], log["x"], log["y"], log["pinger_x"], log["pinger_y"]):
        if clock.start + 1e-9 < t <= clock.end + 1e-9:  # VRX's running steps
            total += math.sqrt((px - x) ** 2 + (py - y) ** 2)
            count += 1
            score = total / count
    score += 1.0 * log["collisions"][-1]
    assert count == 75000 == d["samples"]
    assert d["score"] == pytest.approx(score, abs=1e-9)
    assert d["collisions"] == int(log["collisions"][-1])
    assert d["mean_distance"] < 20.0  # it follows


def test_the_pinger_swims_its_loop_afloat(run0):
    log = run0.result
    running = log["t"] > 20.0
    px, py = log["pinger_x"][running], log["pinger_y"][running]
    speed = np.hypot(np.diff(px), np.diff(py)) / DT
    assert 0.9 < float(np.median(speed)) < 1.6  # 350 N against 25 m (V_s/V) of drag: about 1.3 m/s
    waypoints = ((-526.0, 170.0), (-530.0, 210.0), (-502.0, 201.0))
    for wx, wy in waypoints:  # every waypoint reached, within 0.5 m
        assert float(np.min(np.hypot(px - wx, py - wy))) < 0.6


def test_the_receiver_hears_the_pinger_where_it_is_from_running_on():
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.runner import task_sensors
    from usv_mujoco.tasks.tracking import PingerMover, TrackingMonitor

    spec = load_task("acoustic-tracking")
    prepared = prepare(spec.run_scenario(1))
    sim = prepared.simulation
    suite = task_sensors(prepared, spec, 1)
    monitor = TrackingMonitor(sim, spec.clock)
    receiver = next(s for s in suite.specs if s.kind == "pinger")
    mover = PingerMover(monitor, suite, receiver.name, spec.clock, spec.pinger_depth)
    index = suite.specs.index(receiver)
    for _ in range(int(round(19.9 / sim.dt))):
        sim.step()
        mover.after_step(sim)
    assert list(suite.table[index].target) == [-536.0, 167.0, 2.0]  # before running: its start
    for _ in range(int(round(0.1 / sim.dt))):
        sim.step()
        mover.after_step(sim)
    a = monitor.address
    assert list(suite.table[index].target) == [sim.data.qpos[a], sim.data.qpos[a + 1], 2.0]


def test_the_worlds_and_the_task_file():
    from usv_mujoco.tasks.scoring import competition_environment

    four = competition_environment("acoustic-tracking", 4)  # phase 2's run 4: run 2's wind, run 1's waves
    assert (four.wind.speed, four.waves.gain, four.seed) == (8.0, 0.6, 19)
    assert competition_environment("acoustic-tracking", 1).wind.speed == 3.0
    assert competition_environment("acoustic-tracking", 5).waves.gain == 0.8
    spec = load_task("acoustic-tracking")
    assert spec.runs() == (0, 1, 2, 3, 4, 5) and len(spec.track(3).follower.waypoints) == 18
    assert spec.pinger(0) == (-525.0, 167.0, 2.0)
    objects = spec.run_scenario(0).objects
    assert objects[0].name == "pinger" and len(objects) == 11
    with pytest.raises(UsvError, match="no tracks given"):
        task_from_dict({"name": "a", "task": {"kind": "acoustic-tracking"}})
    with pytest.raises(UsvError, match="needs runs, start"):
        task_from_dict({"name": "a", "task": {"kind": "acoustic-tracking", "tracks": [{"runs": [0]}]}})
    with pytest.raises(UsvError, match="has no moving pinger"):
        task_from_dict({"name": "a", "task": {"kind": "wildlife", "tracks": [
            {"runs": [0], "start": [0.0, 0.0], "waypoints": [[1.0, 1.0]]}]}})  # fmt: skip
