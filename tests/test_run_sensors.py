"""`run --sensors` / `Scenario(sensors=True)`: sensors.csv with the documented columns, the same readings from
the Python API, seeded noise, and a log that the sensors leave untouched."""

from __future__ import annotations

import csv
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from usv_mujoco.__main__ import command_line as main
from usv_mujoco.runs.prepare import run
from usv_mujoco.runs.scenario import Drive, Scenario
from usv_mujoco.sensors.geodesy import to_enu
from usv_mujoco.sensors.log import SENSOR_COLUMNS

SCENARIO = Scenario(duration=4.0, drive=Drive(speed=1.0, heading=math.radians(20.0)))


def test_the_api_returns_each_sensor_at_its_rate_and_the_log_is_unchanged():
    plain = run(SCENARIO)
    with_sensors = run(replace(SCENARIO, sensors=True))
    np.testing.assert_array_equal(plain.recorder.rows, with_sensors.recorder.rows)  # sensors only observe
    imu, gps, odo = (with_sensors.sensor(n) for n in ("imu", "gps", "odometry"))
    assert (len(imu["t"]), len(gps["t"]), len(odo["t"])) == (401, 81, 41)  # first poll + 100 / 20 / 10 Hz x 4 s
    assert with_sensors.summary["sensor_samples"] == {"imu": 401, "gps": 81, "odometry": 41}
    assert np.std(imu["accel_z"] - imu["true_accel_z"]) > 0.01  # VRX 2's noise is on
    x, y, _ = to_enu(gps["latitude"], gps["longitude"], gps["altitude"])
    assert np.max(np.hypot(x - gps["true_x"], y - gps["true_y"])) < 1e-3  # the GPS declares no noise
    np.testing.assert_allclose(odo["u"][-1], plain["u"][-1], atol=0.05)
    again = run(replace(SCENARIO, sensors=True))
    np.testing.assert_array_equal(again.sensor("imu")["accel_x"], imu["accel_x"])  # seeded
    other = run(replace(SCENARIO, sensors=True, environment=replace(SCENARIO.environment, seed=5)))
    assert not np.array_equal(other.sensor("imu")["accel_x"], imu["accel_x"])


def test_run_sensors_writes_the_documented_csv_and_its_plot(tmp_path: Path, capfd):
    out = tmp_path / "s"
    assert main(["run", "--speed", "1.0", "--duration", "3", "--sensors", "--out", str(out), "--no-progress"]) == 0
    with open(out / "sensors.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["t", "sensor", "kind", *SENSOR_COLUMNS]
    kinds = {r["sensor"]: r["kind"] for r in rows}
    assert kinds == {"imu": "imu", "gps": "gps", "odometry": "odometry"}
    imu = [r for r in rows if r["sensor"] == "imu"]
    assert len(imu) == 301 and all(r["latitude"] == "" for r in imu)
    assert math.isclose(float(imu[-1]["accel_z"]), 9.8, rel_tol=0.03)  # +g up (within noise and bias)
    assert (out / "sensors.png").stat().st_size > 10_000
    assert "sensors = true" in (out / "scenario.toml").read_text()
    capfd.readouterr()
