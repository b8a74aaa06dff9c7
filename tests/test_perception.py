"""Perception: objects shown at their times and poses, VRX's attempt balance and errors, a built-in run rescored
from its reports, the task file."""

from __future__ import annotations

import math

import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.task import load_task, task_from_dict

SHORT = {"name": "p", "initial": {"x": 10.0, "y": -5.0, "yaw_deg": 30.0}, "dt": 0.004, "sensors": True,
         "task": {"kind": "perception", "initial": 1.0, "ready": 1.0, "running": 20.0, "sequences": [{
             "runs": [0], "objects": [
                 {"type": "mb_marker_buoy_red", "name": "red", "time": 1.0, "x": 8.0, "y": 2.0, "yaw_deg": 20.0},
                 {"type": "mb_round_buoy_black", "name": "black", "time": 1.0, "x": 6.0, "y": -1.0, "duration": 3.0},
                 {"type": "mb_marker_buoy_white", "name": "white", "time": 8.0, "x": 5.0, "y": 0.0}]}]}}  # fmt: skip


@pytest.fixture()
def short():
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.perception import PerceptionMonitor

    spec = task_from_dict(SHORT)
    prepared = prepare(spec.run_scenario(0))
    sim = prepared.simulation
    return sim, PerceptionMonitor(spec.sequence(0), sim, spec.clock, spec.origin, 0.02), spec


def _until(sim, monitor, t_end):
    while sim.time < t_end - 1e-9:
        sim.step()
        monitor.after_step(sim)


def _report_at(monitor, spec, kind, x, y):
    from usv_mujoco.sensors.geodesy import to_geodetic

    lat, lon, _ = to_geodetic(x, y, 0.0, spec.origin)
    monitor.report(kind, float(lat), float(lon))


def test_objects_are_shown_at_their_pose_then_taken_away(short):
    sim, monitor, spec = short
    _until(sim, monitor, 3.0)  # running from 2 s: nothing before 1 s of it
    assert monitor.balance == 0 and not monitor.active.any()
    _until(sim, monitor, 3.02)  # the first period's end after 1 s of running
    assert monitor.balance == 2 and list(monitor.active) == [True, True, False]
    x, y, yaw = sim.planar_state()[1:4]
    shown = monitor.shown[0]
    want = (x + 8.0 * math.cos(yaw) - 2.0 * math.sin(yaw), y + 8.0 * math.sin(yaw) + 2.0 * math.cos(yaw))
    assert shown[:2] == pytest.approx(want, abs=1e-9)
    assert sim.data.mocap_pos[monitor.mocap[0]] == pytest.approx((*want, 0.0))
    half = (yaw + math.radians(20.0)) / 2  # turned with the vessel, and its own 20°
    assert sim.data.mocap_quat[monitor.mocap[0]] == pytest.approx((math.cos(half), 0.0, 0.0, math.sin(half)))
    _until(sim, monitor, 6.04)  # black's 3 s are over
    assert list(monitor.active) == [True, False, False] and monitor.balance == 1
    assert monitor.score == 10.0  # its error, never reported
    assert sim.data.mocap_pos[monitor.mocap[1]] == pytest.approx(monitor.parked[1])


def test_reports_are_scored_by_type_capped_at_2_and_limited_by_the_balance(short):
    sim, monitor, spec = short
    _until(sim, monitor, 3.02)
    red = monitor.shown[0]
    _report_at(monitor, spec, "mb_marker_buoy_green", red[0], red[1])  # the wrong type: an attempt spent
    _report_at(monitor, spec, "mb_marker_buoy_red", red[0] + 0.3, red[1] - 0.4)
    _report_at(monitor, spec, "mb_round_buoy_black", 0.0, 0.0)  # the balance is 0 by now: dropped
    _until(sim, monitor, 3.04)
    assert monitor.error[0] == pytest.approx(0.5, abs=1e-6) and monitor.error[1] == 10.0
    assert [r[4] for r in monitor.reports] == [True, True, False] and monitor.balance == 0
    _until(sim, monitor, 10.04)  # white shown
    _report_at(monitor, spec, "mb_marker_buoy_white", monitor.shown[2][0] + 50.0, monitor.shown[2][1])
    _until(sim, monitor, 15.1)
    assert monitor.error[2] == 2.0  # 50 m off, the right type: capped at 2
    assert monitor.finished and monitor.finish_time == pytest.approx(15.02)  # 13 s of running, one period on
    assert monitor.score == pytest.approx((0.5 + 10.0 + 2.0) / 3, abs=1e-6)


def vrx_perception_score(objects, reports, origin, t_run: float, period: float = 0.02) -> float:
    """VRX's PerceptionScoringPlugin restated over task.json's objects and reports: an object is shown at the
    first period's end after its time (running from ``t_run``) and taken away at the first after its time and
    duration; at a period's end the objects first, then the reports, each spending one attempt of the balance
    (shown +1, taken away -1) and scoring every shown object of its type."""
    from usv_mujoco.sensors.geodesy import to_enu

    events = sorted([(t_run + o["time"] + period, 0, i) for i, o in enumerate(objects)] +
                    [(t_run + o["time"] + o["duration"] + period, 1, i) for i, o in enumerate(objects)])  # fmt: skip
    error = [10.0] * len(objects)
    active, balance, k = set(), 0, 0
    reports = sorted(reports, key=lambda r: r["t"])
    for when, what, i in events:
        while k < len(reports) and reports[k]["t"] < when - 1e-6:  # the reports before this event's moment
            r = reports[k]
            k += 1
            if balance == 0:
                continue
            balance -= 1
            rx, ry, _ = to_enu(r["latitude"], r["longitude"], 0.0, origin)
            for j in active:
                if objects[j]["type"] == r["type"]:
                    error[j] = min(2.0, error[j], math.hypot(rx - objects[j]["x"], ry - objects[j]["y"]))
        if what == 0:
            active.add(i)
            balance += 1
        else:
            active.discard(i)
            balance = max(0, balance - 1)
    return sum(error) / len(error)


def test_the_built_in_solution_on_practice_world_0_and_its_reports_rescored():
    from usv_mujoco.tasks.runner import run_task

    outcome = run_task("perception", run=0)
    d = outcome.to_dict()
    assert d["score"] <= 2.5  # the bar
    assert d["finished"] and all(o["error"] < 2.0 for o in d["objects"])
    rescored = vrx_perception_score(d["objects"], d["reports"], outcome.info.origin, outcome.info.clock.start)
    assert rescored == pytest.approx(d["score"], abs=1e-9)
    assert outcome.result.cameras.frames  # it asked the cameras
    assert len(outcome.result.cameras.frames) < 20  # only when there was something to see


def test_the_task_file_and_its_errors():
    spec = load_task("perception")
    assert spec.runs() == (0, 1, 2) and len(spec.sequence(2)) == 18
    sc = spec.run_scenario(1)
    assert sc.camera_trigger and sc.lidar and all(o.movable for o in sc.objects)
    with pytest.raises(UsvError, match="no sequences given"):
        task_from_dict({"name": "p", "task": {"kind": "perception"}})
    with pytest.raises(UsvError, match="type must be one of"):
        task_from_dict({"name": "p", "task": {"kind": "perception", "sequences": [{"runs": [0], "objects": [
            {"type": "crocodile", "name": "c", "time": 1.0, "x": 1.0, "y": 1.0}]}]}})  # fmt: skip
    with pytest.raises(UsvError, match="has no object sequence"):
        task_from_dict({"name": "p", "task": {"kind": "wildlife", "sequences": [{"runs": [0], "objects": []}]}})


def test_a_landmark_report_is_checked():
    from usv_mujoco.tasks.perception import PerceptionMonitor

    monitor = PerceptionMonitor.__new__(PerceptionMonitor)
    monitor.queue = []
    with pytest.raises(UsvError, match="type is a string"):
        monitor.report(3, 0.0, 0.0)
    with pytest.raises(UsvError, match="finite degrees"):
        monitor.report("mb_marker_buoy_red", math.nan, 0.0)
    monitor.report("mb_marker_buoy_red", -33.7, 150.7)
    assert len(monitor.queue) == 1  # a good one waits for the period's end


def test_a_shaded_colour_is_named_by_its_family():
    from usv_mujoco.controllers.solutions.landmark_reporter import colour_of

    assert colour_of((0.6, 0.6, 0.6), "mb_marker_buoy") == "white"  # white in the shade, not black
    assert colour_of((0.45, 0.03, 0.03), "mb_marker_buoy") == "red"
    assert colour_of((0.05, 0.05, 0.05), "mb_marker_buoy") == "black"
    assert colour_of((0.7, 0.3, 0.02), "mb_round_buoy") == "orange"
    assert colour_of((0.04, 0.45, 0.08), "mb_marker_buoy") == "green"
