"""Closed-loop runs on the 3D simulation (behaviour; the tuning figures are in the run reports)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from usv_mujoco.runs.log import read_csv


def test_the_readme_square_stays_within_3m_of_its_legs_and_stops_at_the_end():
    """The README's 30 m square: in order, < 3 m off each leg beyond the first 10 m after its corner, and the
    log holds the setpoints the loop used (the LOS heading, the speed down to 0 at the end)."""
    import usv_mujoco as usv
    from usv_mujoco.analysis.metrics import cross_track

    waypoints = ((30.0, 0.0), (30.0, 30.0), (0.0, 30.0), (0.0, 0.0))
    result = usv.run(usv.Scenario(duration=150.0, drive=usv.Drive(speed=1.5, waypoints=waypoints)))
    x, y, t = result["x"], result["y"], result["t"]
    report = result.summary["cross_track"]
    assert [leg["to"] for leg in report["legs"]] == [list(w) for w in waypoints]
    assert report["max_beyond_turn_m"] < 3.0, report
    assert all(leg["rms_m"] < 2.0 for leg in report["legs"])
    # the report is the geometry of the logged track (its own check of the summary's figures)
    assert cross_track(x, y, result["waypoint"], waypoints) == report
    start = 0
    for wx, wy in waypoints:  # visited in order: search after the previous visit
        d = np.hypot(x[start:] - wx, y[start:] - wy)
        start += int(np.argmin(d))
        assert d.min() < 3.0, f"waypoint ({wx}, {wy}) missed by {d.min():.2f} m"
    assert t[start] > 60.0  # the final (0, 0) is reached at the end of the loop, not at the start
    done = result["waypoint"] == len(waypoints)
    assert done[-1] and np.all(result["speed_setpoint"][done] == 0.0) and abs(result["u"][-1]) < 0.05
    heading = result["heading_setpoint"][t > 0.1]
    assert np.all(np.isfinite(heading)) and np.ptp(np.unwrap(heading)) > math.radians(250)  # turned 3 × 90°
    assert result["speed_setpoint"][(t > 20) & (t < 60)].min() < 1.0  # slowed into the corner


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
    assert abs(final["yaw_deg"] + 45.0) < 1.0
    log = read_csv(out / "log.csv")
    course = math.degrees(math.atan2(log["y"][-1] - log["y"][-500], log["x"][-1] - log["x"][-500]))
    assert abs(course + 45.0) < 3.0


def test_a_speed_setpoint_alone_holds_the_start_heading_in_wind():
    """No heading and no waypoints given: the heading the boat starts at is held (logged as the setpoint), so a
    quartering wind of 5 m/s with gusts pushes the boat sideways but does not turn it (unheld it yaws 15° in 30 s)."""
    import usv_mujoco as usv

    start = math.radians(20.0)
    wind = usv.Environment(wind=usv.Wind(5.0, math.radians(45.0), 1.0, 2.0))
    result = usv.run(usv.Scenario(duration=30.0, initial=usv.InitialState(yaw=start), drive=usv.Drive(speed=1.5),
                                  environment=wind))  # fmt: skip
    t, yaw = result["t"], result["yaw"]
    assert np.all(result["heading_setpoint"][t > 0.1] == start)
    assert np.max(np.abs(yaw - start)) < math.radians(2.0), math.degrees(np.max(np.abs(yaw - start)))
    assert result["u"][-1] == pytest.approx(1.5, abs=0.05)
