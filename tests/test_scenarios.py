"""Closed-loop runs on the 3D simulation (behaviour; the tuning figures are in the run reports)."""

from __future__ import annotations

import json
import math

import numpy as np

from usv_mujoco.controllers.autopilot import Autopilot
from usv_mujoco.recorder import read_csv
from usv_mujoco.runner import run_simulation
from usv_mujoco.simulation import Simulation


def test_waypoint_run_reaches_every_waypoint_within_2m():
    waypoints = [(30.0, 0.0), (30.0, 30.0), (0.0, 30.0), (0.0, 0.0)]
    sim = Simulation("wamv")
    ap = Autopilot.from_params(sim.params, sim.com, speed=1.5, waypoints=waypoints)
    res = run_simulation(sim, 150.0, controller=ap, progress=False)
    x, y, t = res.recorder.column("x"), res.recorder.column("y"), res.recorder.column("t")
    start = 0
    for wx, wy in waypoints:  # visited in order: search after the previous visit
        d = np.hypot(x[start:] - wx, y[start:] - wy)
        k = int(np.argmin(d))
        assert d[k] < 2.0, f"waypoint ({wx}, {wy}) missed by {d[k]:.2f} m"
        start += k
    assert t[start] > 60.0  # the final (0, 0) is reached at the end of the loop, not at the start


def test_speed_steps_scenario_tracks_setpoints(tmp_path, run_cli):
    out = tmp_path / "steps"
    r = run_cli("run", "--scenario", "speed-steps", "--out", str(out), "--json", "--no-progress", timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    steps = summary["speed_tracking"]
    assert [s["setpoint"] for s in steps] == [0.5, 1.0, 2.0]
    log = read_csv(out / "log.csv")
    for s, t_end in zip(steps, (20.0, 40.0, 60.0)):
        window = (log["t"] > t_end - 2.0) & (log["t"] < t_end - 1e-6)
        assert abs(np.mean(log["u"][window]) - s["setpoint"]) < 0.01 * s["setpoint"]
        assert s["settled"]
    for name in ("left", "right"):
        assert np.all(np.abs(log[f"cmd_{name}"]) <= 1.0)
    assert (out / "scope.png").is_file() and (out / "speeds.png").is_file()


def test_heading_setpoint_is_world_enu_yaw(tmp_path, run_cli):
    out = tmp_path / "hdg"
    r = run_cli(
        "run",
        "--speed",
        "1.0",
        "--heading",
        "-45",
        "--duration",
        "40",
        "--out",
        str(out),
        "--json",
        "--no-progress",
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    final = json.loads(r.stdout)["final"]
    assert abs(math.degrees(final["yaw"]) + 45.0) < 1.0
    log = read_csv(out / "log.csv")
    course = math.degrees(math.atan2(log["y"][-1] - log["y"][-500], log["x"][-1] - log["x"][-500]))
    assert abs(course + 45.0) < 3.0
