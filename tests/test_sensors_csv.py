"""sensors.csv and the per-sensor series: each channel in its own column to 12 digits, empty where a sensor has
no such channel or its value is not finite; the series are the readings' values, column by column."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from usv_mujoco.sensors.log import SENSOR_COLUMNS, sensor_series, write_sensors_csv
from usv_mujoco.sensors.models import Reading


def readings() -> list[Reading]:
    rng = np.random.default_rng(4)
    imu = ("gyro_x", "gyro_z", "accel_x", "qw")
    out = []
    for k in range(30):
        t = 0.01 * k
        out.append(Reading(t, "imu", "imu", {c: float(rng.normal()) for c in imu}))
        if k % 3 == 0:
            out.append(Reading(t, "gps%1", "gps", {"latitude": -33.7 + 1e-6 * k, "longitude": 150.6, "altitude": 0.5}))
    out.append(Reading(0.3, "gps%1", "gps", {"latitude": math.nan, "longitude": math.inf, "altitude": 1.0}))
    out.append(Reading(0.31, "imu", "imu", {"gyro_x": 1e308, "gyro_z": 1e308, "accel_x": -1.0, "qw": 1.0}))
    return out


def test_every_reading_is_one_row_with_its_channels_in_their_columns(tmp_path):
    rs = readings()
    with open(write_sensors_csv(tmp_path / "sensors.csv", rs), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(rs)
    for r, row in zip(rs, rows):
        assert (float(row["t"]), row["sensor"], row["kind"]) == (pytest.approx(r.t, rel=1e-12), r.name, r.kind)
        for c in SENSOR_COLUMNS:
            v = r.values.get(c)
            if v is None or not math.isfinite(v):
                assert row[c] == "", (c, v)
            else:
                assert float(row[c]) == pytest.approx(v, rel=1e-11) and len(row[c].lstrip("-").replace(".", "")) <= 17
    assert rows[-1]["gyro_x"] == "1e+308"  # a finite value whose sum with the others overflows is still written


def test_a_sensors_series_are_its_readings_channel_by_channel():
    rs = readings()
    s = sensor_series(rs, "gps%1")
    gps = [r for r in rs if r.name == "gps%1"]
    assert list(s) == ["t", "latitude", "longitude", "altitude"]
    np.testing.assert_array_equal(s["t"], [r.t for r in gps])
    np.testing.assert_array_equal(s["longitude"], [r.values["longitude"] for r in gps])
    assert sensor_series(rs, "missing") == {}


def test_the_sensor_table_holds_each_sensors_series_as_sensor_series_gives_it(tmp_path):
    import numpy as np

    import usv_mujoco as usv
    from usv_mujoco.sensors.log import sensor_series, sensor_table

    result = usv.run(usv.Scenario(duration=0.5, sensors=True, drive=usv.Drive(speed=1.0)))
    table = sensor_table(result.readings)
    assert set(table) == {r.name for r in result.readings} and len(table) >= 2
    for name, (kind, columns) in table.items():
        assert kind == next(r.kind for r in result.readings if r.name == name)
        alone = sensor_series(result.readings, name)
        assert columns.keys() == alone.keys() and all(np.array_equal(columns[c], alone[c]) for c in alone)
        assert len(columns["t"]) == sum(r.name == name for r in result.readings)
