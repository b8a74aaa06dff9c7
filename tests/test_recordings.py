"""Recorded runs from what a boat logs: a ROS 2 bag written by ``run --rosbag``, ``sensors.csv`` (GPS and IMU)
and a CSV with latitude/longitude and a compass heading all give the track of the run's own log.csv (the
GPS antenna's offset on the hull and the IMU's mount taken off), and identify fits from each."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.errors import UsvError

THRUSTERS = ("left", "right")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """The sysid scenario (forward and reverse steps, turns both ways, a zig-zag) with sensors and a bag."""
    from usv_mujoco import __main__ as cli

    out = tmp_path_factory.mktemp("rec") / "run"
    status = cli.command_line(["run", "--scenario", "sysid", "--rosbag", "--no-plots", "--no-progress",
                       "--out", str(out)])  # fmt: skip
    assert status == 0
    return out


def on_grid(track, t: np.ndarray, key: str) -> np.ndarray:
    piece = track.pieces[0]
    return np.interp(t, piece["t"], piece[key])


def compare(track, reference, t) -> tuple[np.ndarray, float, float]:
    """(mean offset [m], largest position difference after it [m], largest heading difference [deg])."""
    dx = on_grid(track, t, "x") - on_grid(reference, t, "x")
    dy = on_grid(track, t, "y") - on_grid(reference, t, "y")
    offset = np.array([dx.mean(), dy.mean()])
    position = float(np.hypot(dx - offset[0], dy - offset[1]).max())
    heading = float(np.degrees(np.abs(on_grid(track, t, "yaw") - on_grid(reference, t, "yaw")).max()))
    return offset, position, heading


def first_antenna(run: Path) -> np.ndarray:
    with (run / "sensors.csv").open() as fh:
        row = next(r for r in csv.DictReader(fh) if r["kind"] == "gps")
    return np.array([float(row["true_x"]), float(row["true_y"])])


@pytest.mark.parametrize("source", ["rosbag", "sensors.csv"])
def test_the_gps_and_imu_give_the_logged_track_with_the_antenna_offset_taken_off(recorded, source):
    from usv_mujoco.analysis.recording import read_track

    truth = read_track(recorded / "log.csv", THRUSTERS)
    track = read_track(recorded / source, THRUSTERS)
    assert len(track.pieces) == 1 and track.duration > 179.0
    t = np.arange(1.0, 179.0, 0.05)
    offset, position, heading = compare(track, truth, t)
    # the fixes are turned into ENU around the first one: the frame is shifted by the antenna's first position
    assert np.allclose(offset, -first_antenna(recorded), atol=0.01)
    assert position < 0.01  # the 0.85 m antenna offset is gone as the heading turns (roll and pitch neglected)
    assert heading < 0.02  # the log's 10 Hz and the IMU's 100 Hz, each interpolated: ~0.01 deg apart in turns
    # the commands on the grid are the log's (the bag publishes each when it starts to act)
    grid = track.pieces[0]["t"]
    from usv_mujoco.analysis.recording import read_recording

    logged = read_recording(recorded / "log.csv", THRUSTERS)
    for k, n in enumerate(THRUSTERS):
        t_cmd, value = logged.commands[n]
        expected = value[np.searchsorted(t_cmd, grid + 1e-9, side="right") - 1]
        assert np.array_equal(track.pieces[0]["commands"][:, k], expected)
    assert len(np.unique(track.pieces[0]["commands"][:, 0])) >= 3  # the steps are there


def test_without_the_mount_offset_the_track_would_be_off_by_the_antenna_lever(recorded):
    """The lever arm really is applied: a GPS declared at the hull's origin gives a track 0.85 m off in turns."""
    from usv_mujoco.analysis.recording import read_track
    from usv_mujoco.sensors.models import GpsSpec

    truth = read_track(recorded / "log.csv", THRUSTERS)
    wrong = read_track(recorded / "rosbag", THRUSTERS, sensors=(GpsSpec(position=(0.0, 0.0, 1.3)),))
    _, position, _ = compare(wrong, truth, np.arange(1.0, 179.0, 0.05))
    assert position > 0.3


def test_the_bag_has_vrx_topics_types_rates_and_stamps(recorded):
    from rosbags.highlevel import AnyReader

    from usv_mujoco.io.rosbag import GPS_TOPIC, IMU_TOPIC, ODOMETRY_TOPIC, thrust_topic

    with AnyReader([recorded / "rosbag"]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types[GPS_TOPIC] == "sensor_msgs/msg/NavSatFix" and types[IMU_TOPIC] == "sensor_msgs/msg/Imu"
        assert types[ODOMETRY_TOPIC] == "nav_msgs/msg/Odometry"
        assert types[thrust_topic("left")] == "std_msgs/msg/Float64"
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts[GPS_TOPIC] == pytest.approx(20 * 180, abs=2) and counts[IMU_TOPIC] == pytest.approx(18000, abs=2)
        conns = [c for c in reader.connections if c.topic == GPS_TOPIC]
        for conn, stamp, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp  # simulation time
            assert -34 < msg.latitude < -33 and 150 < msg.longitude < 151  # VRX's origin (Sydney)
            break


def test_a_csv_with_latitude_longitude_and_a_compass_heading_is_read_as_the_log(recorded, tmp_path):
    from usv_mujoco.analysis.recording import parse_columns, read_track
    from usv_mujoco.runs.log import read_csv
    from usv_mujoco.sensors.geodesy import to_geodetic

    log = read_csv(recorded / "log.csv")
    lat, lon, _ = to_geodetic(log["x"], log["y"])
    path = tmp_path / "boat.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "latitude", "longitude", "heading_deg", "port", "starboard"])
        for row in zip(log["t"], lat, lon, 90.0 - np.degrees(log["yaw"]), log["cmd_left"], log["cmd_right"]):
            w.writerow([f"{v:.12g}" for v in row])
    columns = parse_columns("t=time,cmd_left=port,cmd_right=starboard")
    truth = read_track(recorded / "log.csv", THRUSTERS)
    track = read_track(path, THRUSTERS, columns)
    offset, position, heading = compare(track, truth, np.arange(1.0, 179.0, 0.05))
    assert np.allclose(offset, [-log["x"][0], -log["y"][0]], atol=1e-3)  # ENU around the first fix
    assert position < 1e-3 and heading < 1e-6
    assert np.array_equal(track.pieces[0]["commands"], truth.pieces[0]["commands"])


def test_identify_fits_from_the_bag(recorded, tmp_path):
    out = tmp_path / "id"
    command = ["identify", str(recorded / "rosbag"), "--equation-error-only", "--fit", "x_u,x_uu", "--out", str(out)]
    p = subprocess.run([sys.executable, "-m", "usv_mujoco", *command], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    report = json.loads((out / "identified.json").read_text())
    from usv_mujoco.description.load import load_vessel

    nominal = load_vessel("wamv").params.hydrodynamics
    for name in ("x_u", "x_uu"):  # the run is of the description itself: the fit lands near it
        assert report["fitted"][name]["value"] == pytest.approx(getattr(nominal, name), rel=0.15)
    assert report["log"] == str(recorded / "rosbag")


def test_a_sensors_csv_takes_its_commands_from_the_log_beside_it_or_from_commands(recorded, tmp_path):
    from usv_mujoco.analysis.recording import read_track

    alone = tmp_path / "sensors.csv"
    shutil.copy(recorded / "sensors.csv", alone)
    with pytest.raises(UsvError, match="commands are read from .*log.csv, which is not there"):
        read_track(alone, THRUSTERS)
    track = read_track(alone, THRUSTERS, commands_from=recorded / "log.csv")
    assert track.duration > 179.0


@pytest.mark.parametrize(("case", "message"), [
    ("folder", "is a folder but not a ROS 2 bag"),
    ("no_pose", "no .*gps/gps/fix.* for gps|for odometry"),
    ("mapped_topic", "no topic '/nope' \\(gps\\)"),
    ("bad_latitude", "is not a position on Earth"),
    ("unknown_column_name", "--columns: unknown name 'heading' for this CSV; names: t, x, y"),
    ("unknown_topic_name", "--columns: unknown name 'gnss' for this bag; names: gps, imu, odometry"),
])  # fmt: skip
def test_bad_recordings_are_one_clear_error(recorded, tmp_path, case, message):
    from usv_mujoco.analysis.recording import read_track
    from usv_mujoco.io.rosbag import write_bag
    from usv_mujoco.runs.log import read_csv

    columns = None
    if case == "folder":
        path = tmp_path
    elif case == "no_pose":  # commands only: nothing gives the position
        log = read_csv(recorded / "log.csv")
        path = write_bag(tmp_path / "bag", log, THRUSTERS, readings=())
    elif case == "mapped_topic":
        path, columns = recorded / "rosbag", {"gps": "/nope"}
    elif case == "unknown_topic_name":  # a typo used to be ignored, the default topic read instead
        path, columns = recorded / "rosbag", {"gnss": "/nope"}
    elif case == "unknown_column_name":
        path, columns = recorded / "log.csv", {"heading": "yaw"}
    else:
        path = tmp_path / "bad.csv"
        rows = ["t,lat,lon,yaw,cmd_left,cmd_right"] + [f"{k},{-33 if k != 5 else 95},151,0,0.5,0.5" for k in range(30)]
        path.write_text("\n".join(rows) + "\n")
    with pytest.raises(UsvError, match=message):
        read_track(path, THRUSTERS, columns)


def test_a_csv_with_a_byte_order_mark_is_read_like_one_without(recorded, tmp_path):
    """Spreadsheet programs start a UTF-8 CSV with a BOM: it was read into the first column's name, and the
    file refused as having no column t."""
    from usv_mujoco.analysis.recording import read_track

    marked = tmp_path / "excel.csv"
    marked.write_bytes(b"\xef\xbb\xbf" + (recorded / "log.csv").read_bytes())
    a, b = read_track(marked, THRUSTERS), read_track(recorded / "log.csv", THRUSTERS)
    assert a.samples == b.samples and np.array_equal(a.pieces[0]["x"], b.pieces[0]["x"])


def test_the_grid_drops_short_pieces_keeps_every_step_and_starts_at_the_first_row(tmp_path):
    """Pieces between gaps over 1 s: one of 0.5 s is dropped (under 10 grid steps), the others are resampled
    from their first to their last sample inclusive; a log's first row starts the grid (its command is taken
    as acting from one spacing before it)."""
    from usv_mujoco.analysis.pose_sources import Recording
    from usv_mujoco.analysis.recording import read_track, track_of

    t = np.r_[np.arange(0.0, 5.0001, 0.1), np.arange(8.0, 8.5001, 0.1), np.arange(20.0, 30.0001, 0.1)]
    commands = {n: (np.array([-1.0, 10.0]), np.array([0.2, 0.7])) for n in THRUSTERS}
    track = track_of(Recording((t, t, 0 * t), (t, 0 * t), commands), THRUSTERS, dt=0.1, max_gap=1.0)
    assert [(p["t"][0], p["t"][-1], len(p["t"])) for p in track.pieces] == [
        (0.0, pytest.approx(5.0), 51), (20.0, pytest.approx(30.0), 101)]  # fmt: skip
    assert np.all(track.pieces[0]["commands"] == 0.2) and np.all(track.pieces[1]["commands"] == 0.7)
    log = tmp_path / "log.csv"
    rows = ["t,x,y,yaw,cmd_left,cmd_right"] + [f"{3.0 + 0.1 * k:.1f},{k},0,0,0.5,0.5" for k in range(40)]
    log.write_text("\n".join(rows) + "\n")
    assert read_track(log, THRUSTERS).pieces[0]["t"][0] == pytest.approx(3.0)
