"""VRX tasks end to end: the life cycle, the score recomputed from log.csv, controllers from Python and the CLI.

Short life cycles (1 s / 1 s / a few s) keep the runs quick; the formula, the clock and the goal files are
those of the shipped tasks (VRX_TASKS.md).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import SHARED, VRX_ENTRY, VRX_LINES

from usv_mujoco.errors import UsvError
from usv_mujoco.runs.log import read_csv
from usv_mujoco.sensors.geodesy import to_enu
from usv_mujoco.tasks.runner import run_task
from usv_mujoco.tasks.scoring import TaskClock, pose_error, score_from_log
from usv_mujoco.tasks.task import TASK_DIR, load_task, task_from_dict

SHORT = TaskClock(initial=1.0, ready=1.0, running=4.0)


def short(name: str):
    return replace(load_task(name), clock=SHORT)


def turning(t, readings, task):
    """A controller that only turns (the pose error changes every step, heading included)."""
    return {"left": 0.6, "right": -0.2}


@pytest.mark.parametrize("name", ["station-keeping", "wayfinding"])
@pytest.mark.parametrize("head_error", [True, False])
def test_the_score_recomputed_from_log_csv_is_the_reported_one(tmp_path: Path, name: str, head_error: bool):
    out = tmp_path / "log.csv"
    outcome = run_task(short(name), run=1, controller=turning, head_error=head_error, log_path=out)
    log = read_csv(out)
    goals = outcome.info.goals_enu
    score, samples = score_from_log(log["t"], log["x"], log["y"], log["yaw"], goals, name, SHORT, head_error)
    assert samples == outcome.samples == round(SHORT.running / 0.004) == 1000  # every physics step while running
    assert score == pytest.approx(outcome.score, rel=1e-9)
    assert np.isfinite(outcome.score) and outcome.score > 0
    states = log["task_state"]
    assert set(np.unique(states)) == {0.0, 1.0, 2.0}  # initial, ready, running (finished: after the last step)
    running = states == 2.0
    np.testing.assert_allclose(log["score"][running][-1], outcome.score, rtol=1e-12)
    assert np.all(np.isnan(log["score"][~running]))  # no score before running
    column = "pose_error" if name == "station-keeping" else "pose_error_1"
    assert np.all(np.isfinite(log[column][1:]))


def test_head_error_switches_the_heading_term(tmp_path: Path):
    on = run_task(short("station-keeping"), run=0, controller=turning)
    off = run_task(short("station-keeping"), run=0, controller=turning, head_error=False)
    assert on.score > off.score  # e_psi >= 0 adds to d; the same trajectory (no noise in the plant)
    np.testing.assert_array_equal(on.result["x"], off.result["x"])


def test_goals_are_the_files_latitude_longitude_in_enu():
    task = load_task("wayfinding")
    for run in range(6):
        poses = task.goal_poses(run)
        for pose, (x, y, heading) in zip(poses, task.goals_enu(run)):
            ex, ey, _ = to_enu(pose.latitude, pose.longitude, 0.0, task.origin)
            assert (x, y, heading) == (pytest.approx(float(ex), abs=1e-9), pytest.approx(float(ey), abs=1e-9),
                                       pose.heading)  # fmt: skip
    spawn = np.array([-532.0, 162.0])
    distances = [np.hypot(*(np.array(g[:2]) - spawn)) for g in task.goals_enu(0)]
    np.testing.assert_allclose(distances, [17, 42, 71], atol=1.5)  # VRX_TASKS.md §3: ≈ 17, 42, 71 m
    sk = load_task("station-keeping")
    for run in range(6):
        (g,) = sk.goals_enu(run)
        assert 6.0 <= np.hypot(*(np.array(g[:2]) - spawn)) <= 12.0  # 6-12 m from the spawn point


def test_the_controller_sees_sensors_only_and_the_task():
    seen = []

    def control(t, readings, task):
        seen.append((t, dict(readings), task))
        return {"left": 0.2}

    run_task(short("station-keeping"), run=0, controller=control)
    t, readings, task = seen[-1]
    assert set(readings) == {"imu", "gps", "odometry"} and readings["gps"].kind == "gps"
    assert task.kind == "station-keeping" and task.thrusters == ("left", "right")
    assert len(seen) == pytest.approx(SHORT.end / 0.02, abs=1)  # 50 Hz
    assert task.state(0.5) == "initial" and task.state(1.5) == "ready" and task.state(3.0) == "running"


@pytest.mark.parametrize(
    ("controller", "message"),
    [
        (lambda t, r, task: {"middle": 1.0}, "unknown thruster 'middle'"),
        (lambda t, r, task: {"left": math.nan}, "command for 'left' is nan"),
        (lambda t, r, task: [1.0, 2.0], "returned list"),
        (lambda t, r, task: 1 / 0, "raised ZeroDivisionError"),
    ],
)
def test_a_bad_controller_ends_the_run_with_one_clear_line(controller, message: str):
    outcome = run_task(short("station-keeping"), run=0, controller=controller)
    assert outcome.result.error is not None and message in outcome.result.error
    assert outcome.result.recorder.n >= 1  # the log so far is kept


def test_a_controller_class_whose_constructor_raises_is_one_input_error(tmp_path: Path):
    """It ended in "internal error" (exit 1); now exit 2 and a line naming the class and what it raised."""
    ctl = tmp_path / "mine.py"
    ctl.write_text("class Keeper:\n    def __init__(self, task):\n        raise RuntimeError('no gains file')\n")
    p = cli("station-keeping", "--controller", f"{ctl}:Keeper", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "Traceback" not in p.stderr and "internal error" not in p.stderr, p.stderr
    assert "--controller: Keeper(task) failed: RuntimeError: no gains file" in p.stderr
    assert not (tmp_path / "o").exists()


def test_bad_task_files_are_refused_with_the_field(tmp_path: Path):
    base = {"task": {"kind": "station-keeping", "goals": [{"runs": [0], "poses": [
        {"latitude": -33.7, "longitude": 150.6, "heading": 0.0}]}]}}  # fmt: skip
    task_from_dict(base)
    cases = [
        ({"task": {**base["task"], "kind": "racing"}}, "task.kind must be one of"),
        ({"task": {**base["task"], "goals": []}}, "no goals given"),
        ({"task": {**base["task"], "speed": 1}}, "unknown key(s) speed"),
        ({"task": {**base["task"], "goals": [{"runs": [7], "poses": base["task"]["goals"][0]["poses"]}]}},
         "integers in [0, 5]"),
        ({"task": {**base["task"], "goals": [{"runs": [0], "poses": [{"latitude": 95, "longitude": 0,
                                                                      "heading": 0}]}]}}, "goal latitude"),
        ({**base, "duration": 5.0}, "a task's duration is its life cycle"),
        ({}, "needs a [task] table"),
    ]  # fmt: skip
    for data, message in cases:
        with pytest.raises(UsvError, match=message.replace("[", r"\[").replace("]", r"\]").replace("(", r"\(")
                           .replace(")", r"\)")):  # fmt: skip
            task_from_dict(data)
    with pytest.raises(UsvError, match="no goals for run 4"):
        task_from_dict(base).goal_poses(4)


def test_the_built_in_controllers_reach_the_goals_in_calm_water():
    """An honest baseline, not a tuned target: in run 0 the station keeper comes within 1 m of the station
    and stays there once its retries are done (its hold used to come to rest 2.9 m off, sideways, and stay;
    the last retry, backing up along the goal's line and driving back, ends near t = 130 s), and the waypoint
    sequence comes within 1 m of every waypoint (VRX 2019's best teams: 0.14-0.98)."""
    sk = run_task(replace(load_task("station-keeping"), clock=TaskClock(10.0, 10.0, 130.0)), run=0)
    assert sk.minima[0] < 1.0
    r = sk.result
    last = r["t"] > r["t"][-1] - 20.0  # the last 20 s of running
    errors = pose_error(r["x"][last], r["y"][last], r["yaw"][last], sk.info.goals_enu[0], True)
    assert np.mean(errors) < 0.5
    wf = run_task("wayfinding", run=0)
    assert max(wf.minima) < 1.5 and wf.score < 1.0
    assert_slew_limited(wf)  # through the ESC's slew-rate limit: no step reversals of the commands


def assert_slew_limited(outcome) -> None:
    """Every command of the run moves by at most COMMAND_RATE × span per 20 ms control period."""
    from usv_mujoco.controllers.command_rate import COMMAND_RATE
    from usv_mujoco.tasks.runner import CONTROL_PERIOD

    for t in outcome.result.simulation.params.thrusters:
        lo, hi = t.mapping.command_range
        steps = np.abs(np.diff(outcome.result[f"cmd_{t.name}"]))
        assert steps.max() <= COMMAND_RATE * max(-lo, hi) * CONTROL_PERIOD * (1 + 1e-9), t.name


def test_both_tasks_run_on_the_converted_vrx2_description(tmp_path: Path):
    from usv_mujoco.description.convert import convert_description

    source = SHARED / "vrx_wamv" / VRX_LINES["vrx2"] / VRX_ENTRY
    if not source.is_file():
        pytest.skip(f"VRX reference description {source} is missing")
    args = {"imu_enabled": "true", "gps_enabled": "true", "ground_truth_enabled": "true"}
    mjcf = convert_description(source, tmp_path / "wamv.xml", args=args).mjcf_path
    for name in ("station-keeping", "wayfinding"):
        outcome = run_task(replace(load_task(name), clock=TaskClock(1.0, 1.0, 20.0)), run=1, model=str(mjcf))
        assert outcome.result.error is None and outcome.samples == 5000
        assert [s.name for s in outcome.info.sensors] == ["gps", "imu", "odometry"]  # the description's own
        assert np.isfinite(outcome.score)
        if name == "wayfinding":
            assert_slew_limited(outcome)


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "usv_mujoco", "task", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)  # fmt: skip


def test_the_task_command_writes_task_json_and_takes_a_controller_file(tmp_path: Path, lists_every_file):
    ctl = tmp_path / "mine.py"
    ctl.write_text('def control(t, readings, task):\n    return {"left": 0.3, "right": 0.5}\n')
    spec = tmp_path / "sk.toml"
    text = (TASK_DIR / "station-keeping.toml").read_text()
    spec.write_text(text.replace("running = 300.0", "running = 3.0").replace("initial = 10.0", "initial = 1.0"))
    p = cli(str(spec), "--run", "4", "--out", str(tmp_path / "o"), "--controller", f"{ctl}:control", "--no-plots")
    assert p.returncode == 0, p.stderr
    report = json.loads((tmp_path / "o" / "task.json").read_text())
    assert report["run"] == 4 and report["samples"] == 750 and report["complete"] is True
    assert report["controller"].endswith("mine.py:control") and "score" in p.stdout
    log = read_csv(tmp_path / "o" / "log.csv")
    score, _ = score_from_log(log["t"], log["x"], log["y"], log["yaw"], [(g["x"], g["y"], g["heading"])
                              for g in report["goals"]], "station-keeping", TaskClock(1.0, 10.0, 3.0))  # fmt: skip
    assert score == pytest.approx(report["score"], rel=1e-9)
    assert (tmp_path / "o" / "sensors.csv").is_file()
    lists_every_file(p.stdout.splitlines()[-1], tmp_path / "o")  # it said "task.json, log.csv" of six files


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["racing"], "unknown task 'racing'"),
        (["wayfinding", "--run", "9"], "--run must be in 0..5"),
        (["wayfinding", "--controller", "nomodule_xyz:f"], "cannot import nomodule_xyz"),
        (["wayfinding", "--controller", "json"], "must be module:function"),
        (["wayfinding", "--controller", "json:nothing_here"], "json has no 'nothing_here'"),
        (["follow-path", "--run", "4"], "has no course for run 4"),
        (["acoustic-perception", "--no-head-error"], "--no-head-error: acoustic-perception is not scored"),
    ],
)
def test_bad_task_command_input_is_one_line(tmp_path: Path, args: list[str], message: str):
    p = cli(*args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert message in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "o").exists()
