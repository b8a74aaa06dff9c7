"""The ROS 2 bag identify reads and ``run --rosbag`` writes: header stamps equal to the bag time to the
nanosecond, the odometry's header in the world frame and its child frame the body, a bare .mcap file read."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

THRUSTERS = ("left", "right")


def readings(n: int, dt: float):
    """``n`` GPS, IMU and odometry readings of a boat turning at 0.1 rad/s, ``dt`` [s] apart (times summed as a
    simulation clock does, so they carry its rounding)."""
    from usv_mujoco.sensors.models import Reading

    out, t = [], 0.0
    for k in range(n):
        yaw = 0.1 * t
        q = {"qw": math.cos(yaw / 2), "qx": 0.0, "qy": 0.0, "qz": math.sin(yaw / 2)}
        zero = dict.fromkeys(("gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"), 0.0)
        pose = {"x": 0.01 * k, "y": 0.0, "z": 0.0, "roll": 0.0, "pitch": 0.0, "yaw": yaw, "u": 1.0, "v": 0.0,
                "w": 0.0, "p": 0.0, "q": 0.0, "r": 0.1}  # fmt: skip
        out += [Reading(t, "gps", "gps", {"latitude": -33.7 + 1e-7 * k, "longitude": 150.7, "altitude": 1.0}),
                Reading(t, "imu", "imu", {**q, **zero}), Reading(t, "odometry", "odometry", pose)]  # fmt: skip
        t += dt
    return out


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    from usv_mujoco.io.rosbag import write_bag

    n, dt = 2000, 0.05
    t = dt * np.arange(n)
    log = {"t": t, "cmd_left": np.where(t < 50, 0.5, 1.0), "cmd_right": np.full(n, 0.5)}
    return write_bag(tmp_path_factory.mktemp("bag") / "rosbag", log, THRUSTERS, readings(n, dt))


def test_every_header_stamp_is_the_bag_time_to_the_nanosecond(bag):
    from rosbags.highlevel import AnyReader

    behind = checked = 0
    with AnyReader([bag]) as reader:
        for conn, stamp, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if hasattr(msg, "header"):
                checked += 1
                behind += msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec != stamp
    assert checked == 3 * 2000 and behind == 0


def test_the_odometry_header_is_the_world_frame_and_its_child_frame_the_body(bag):
    from rosbags.highlevel import AnyReader

    from usv_mujoco.io.rosbag import ODOMETRY_TOPIC, WORLD_FRAME

    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == ODOMETRY_TOPIC]
        conn, _stamp, raw = next(iter(reader.messages(connections=conns)))
        msg = reader.deserialize(raw, conn.msgtype)
    assert msg.header.frame_id == WORLD_FRAME and "base_link" not in WORLD_FRAME
    assert msg.child_frame_id == "wamv/base_link"


def test_a_bare_mcap_file_is_read_as_its_bag(bag, tmp_path):
    """The same messages in an MCAP bag, its .mcap file alone (no metadata.yaml): the same track."""
    from rosbags.highlevel import AnyReader
    from rosbags.rosbag2 import StoragePlugin, Writer

    from usv_mujoco.analysis.recording import read_track

    with AnyReader([bag]) as reader, Writer(tmp_path / "m", version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {c.topic: writer.add_connection(c.topic, c.msgtype, typestore=reader.typestore)
               for c in reader.connections}  # fmt: skip
        for conn, stamp, raw in reader.messages():
            writer.write(out[conn.topic], stamp, raw)
    (mcap,) = (tmp_path / "m").glob("*.mcap")
    bare = tmp_path / "alone" / "run.mcap"
    bare.parent.mkdir()
    shutil.copy(mcap, bare)
    track, reference = read_track(bare, THRUSTERS), read_track(bag, THRUSTERS)
    assert track.samples == reference.samples > 900
    assert np.allclose(track.pieces[0]["x"], reference.pieces[0]["x"])
    assert np.allclose(track.pieces[0]["commands"], reference.pieces[0]["commands"])


def test_scans_and_images_go_in_as_pointcloud2_and_image(tmp_path):
    from rosbags.highlevel import AnyReader

    from usv_mujoco.io.rosbag import camera_topic, lidar_topic, write_bag
    from usv_mujoco.sensors.models import Reading

    rng = np.random.default_rng(3)
    points = rng.normal(size=(7, 3))
    image = rng.integers(0, 256, size=(4, 5, 3), dtype=np.uint8)
    pinger = Reading(0.3, "pinger", "pinger", {"range": 5.0, "bearing": 0.1, "elevation": 0.2})
    log = {"t": np.array([0.0, 0.1]), "cmd_left": np.zeros(2), "cmd_right": np.zeros(2)}
    bag = write_bag(tmp_path / "bag", log, THRUSTERS, readings=(pinger,), scans=[(0.1, "lidar", points)],
                    images=[(0.2, "camera", image)])  # fmt: skip
    with AnyReader([bag]) as reader:
        got = {conn.topic: (stamp, reader.deserialize(raw, conn.msgtype)) for conn, stamp, raw in reader.messages()}
    assert not any("acoustic" in topic or "pinger" in topic for topic in got)  # no standard type: not written
    stamp, cloud = got[lidar_topic("lidar")]
    assert stamp == 100_000_000 and cloud.header.frame_id == "wamv/lidar_link"
    assert (cloud.width, cloud.point_step, [f.name for f in cloud.fields]) == (7, 12, ["x", "y", "z"])
    np.testing.assert_array_equal(np.frombuffer(bytes(cloud.data), "<f4").reshape(-1, 3), points.astype("<f4"))
    stamp, frame = got[camera_topic("camera")]
    assert stamp == 200_000_000 and (frame.width, frame.height, frame.encoding, frame.step) == (5, 4, "rgb8", 15)
    np.testing.assert_array_equal(np.frombuffer(bytes(frame.data), np.uint8).reshape(4, 5, 3), image)


def test_a_run_with_the_lidar_bags_each_scan(tmp_path):
    from rosbags.highlevel import AnyReader

    from usv_mujoco.cli.run import write_run_bag
    from usv_mujoco.io.rosbag import lidar_topic
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.runs.scenario import Scenario
    from usv_mujoco.world.objects import WorldObject

    buoy = WorldObject("mb_round_buoy_orange", "b", (10.0, 0.0, 0.0))
    result = prepare(Scenario(duration=0.5, sensors=True, lidar=True, objects=(buoy,))).run()
    write_run_bag(result, tmp_path / "rosbag")
    with AnyReader([tmp_path / "rosbag"]) as reader:
        clouds = [(stamp, reader.deserialize(raw, conn.msgtype)) for conn, stamp, raw in reader.messages()
                  if conn.topic == lidar_topic("lidar")]  # fmt: skip
    scans = result.lidar.clouds()
    assert len(clouds) == len(scans) == 5
    for (stamp, cloud), (t, _, points) in zip(clouds, scans):
        assert stamp == round(t * 1e9) and cloud.width == len(points) > 0
        np.testing.assert_array_equal(np.frombuffer(bytes(cloud.data), "<f4").reshape(-1, 3), points.astype("<f4"))
        assert np.all(np.abs(np.linalg.norm(points, axis=1) - 9.0) < 1.5)  # the buoy 10 m ahead of the origin
