"""ROS bags with VRX's topics: a run written as a ROS 2 bag, and a recorded bag read for identification.

Pure Python (the ``rosbags`` library): no ROS installation is needed.

Topics and message types (VRX 2's names; ``<n>`` is a thruster, ``<s>`` a sensor's name):

=====================================================  ==========================  =========================
topic                                                  type                        what
=====================================================  ==========================  =========================
``/wamv/sensors/gps/<s>/fix``                          ``sensor_msgs/NavSatFix``   the antenna's WGS-84 fix
``/wamv/sensors/imu/<s>/data``                         ``sensor_msgs/Imu``         orientation (sensor frame
                                                                                   in ENU), rates [rad/s],
                                                                                   specific force [m/s²]
``/wamv/sensors/position/ground_truth_odometry``       ``nav_msgs/Odometry``       base_link's true pose in
                                                                                   ENU, twist in body FLU
``/wamv/thrusters/<n>/thrust``                         ``std_msgs/Float64``        the command (the
                                                                                   thruster's own units)
``/wamv/thrusters/<n>/pos``                            ``std_msgs/Float64``        engine angle [rad]
``/wamv/sensors/lidars/<s>_sensor/points``             ``sensor_msgs/PointCloud2`` a scan's hits: x, y, z
                                                                                   float32 [m], sensor frame
``/wamv/sensors/cameras/<s>_sensor/image_raw``         ``sensor_msgs/Image``       a frame, ``rgb8``
=====================================================  ==========================  =========================

Writing (:func:`write_bag`, ``usv-mujoco run --rosbag``): a ROS 2 bag (format
8, sqlite3 storage: what Humble, Jazzy and later read). Every message's
header stamp and bag time is the simulation time, from 0, to the same
nanosecond. Header frames: the GPS's, the IMU's, the lidar's and the
cameras' are their sensor links (``wamv/<s>_link``; a camera's is gz's camera frame, x along its view, not the
optical frame); the odometry's is the world frame (:data:`WORLD_FRAME`,
its pose's) and its child frame the body's, ``wamv/base_link`` (its
twist's). A command is
published when it changes, at the time it starts to act (the run's log holds
the command over each interval at the interval's end).

Reading (:func:`read_bag`, ``usv-mujoco identify BAG``): ROS 1 (``.bag``) or
ROS 2 (a folder with ``metadata.yaml``, its ``.mcap``/``.db3`` file, or
such a file bare, without its metadata). The position comes from the GPS
fixes (the antenna's mount offset taken off), the heading from the IMU's
orientation (the mount's rotation taken off), the commands and angles from
the thruster topics; VRX 1's ``/wamv/thrusters/<n>_thrust_cmd`` and
``<n>_thrust_angle`` are found too, a single ``NavSatFix``/``Imu`` topic of
another name as well, and ``columns`` maps any other name (``gps=/my/fix,
imu=/my/imu,cmd_left=/port/thrust``). Times are the bag's receive times (one
clock for every topic), from the first message.
"""

from __future__ import annotations

import errno
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["GPS_TOPIC", "IMU_TOPIC", "ODOMETRY_TOPIC", "angle_topic", "camera_topic", "is_bag", "lidar_topic",
           "read_bag", "thrust_topic", "write_bag"]  # fmt: skip

NAMESPACE = "/wamv"
GPS_TOPIC = f"{NAMESPACE}/sensors/gps/gps/fix"
IMU_TOPIC = f"{NAMESPACE}/sensors/imu/imu/data"
ODOMETRY_TOPIC = f"{NAMESPACE}/sensors/position/ground_truth_odometry"
#: the odometry's header frame: the world-fixed ENU frame its pose is in (VRX's odometry publisher calls it
#: "map": wamv_p3d.xacro's odom_frame); the child frame, that of its twist, is the body's, <prefix>/base_link
WORLD_FRAME = "map"
NAVSATFIX, IMU, ODOMETRY, FLOAT64 = ("sensor_msgs/msg/NavSatFix", "sensor_msgs/msg/Imu", "nav_msgs/msg/Odometry",
                                     "std_msgs/msg/Float64")  # fmt: skip
POINTCLOUD2, IMAGE = "sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/Image"
#: the sensor kinds whose readings go into a bag (the pinger receiver's ParamVec is not in the standard types)
BAG_KINDS = ("gps", "imu", "odometry")


def lidar_topic(name: str) -> str:
    """VRX 2's point-cloud topic of a lidar."""
    return f"{NAMESPACE}/sensors/lidars/{name}_sensor/points"


def camera_topic(name: str) -> str:
    """VRX 2's image topic of a camera."""
    return f"{NAMESPACE}/sensors/cameras/{name}_sensor/image_raw"


def thrust_topic(thruster: str) -> str:
    """VRX 2's command topic of a thruster."""
    return f"{NAMESPACE}/thrusters/{thruster}/thrust"


def angle_topic(thruster: str) -> str:
    """VRX 2's engine-angle topic of a thruster."""
    return f"{NAMESPACE}/thrusters/{thruster}/pos"


def sensor_topic(kind: str, name: str) -> str:
    """The topic a sensor of ``kind`` named ``name`` publishes on (VRX 2's layout)."""
    if kind == "gps":
        return f"{NAMESPACE}/sensors/gps/{name}/fix"
    if kind == "imu":
        return f"{NAMESPACE}/sensors/imu/{name}/data"
    return ODOMETRY_TOPIC if name == "odometry" else f"{NAMESPACE}/sensors/position/{name}"


def _vrx1_topics(thruster: str) -> tuple[str, str]:
    return f"{NAMESPACE}/thrusters/{thruster}_thrust_cmd", f"{NAMESPACE}/thrusters/{thruster}_thrust_angle"


def is_bag(path: Path) -> bool:
    """Whether ``path`` names a bag: a folder (taken for a ROS 2 bag, and told so if it is not one), a ROS 1
    ``.bag`` or a ROS 2 storage file (``.mcap``, ``.db3``), in its bag folder or bare."""
    return path.is_dir() or path.suffix in (".bag", ".db3", ".mcap")


def _bag_path(path: Path) -> Path:
    """What the reader opens: the bag folder of a storage file that has its metadata.yaml beside it, else
    ``path`` itself (a folder, a ``.bag`` or a bare ``.mcap``/``.db3``, which rosbags reads without one)."""
    if path.suffix in (".db3", ".mcap") and (path.parent / "metadata.yaml").is_file():
        return path.parent
    return path


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _ns(t: float) -> int:
    """A time [s] in whole nanoseconds (the bag time of a message)."""
    return int(round(t * 1e9))


def _stamp(types, t: float):
    """The header stamp of time ``t`` [s]: the same nanosecond as its bag time (:func:`_ns`)."""
    sec, nanosec = divmod(_ns(t), 1_000_000_000)
    return types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def write_bag(folder: Path, log: Mapping[str, np.ndarray], thrusters: Sequence[str], readings=(),
              frame_prefix: str = "wamv", scans=(), images=()) -> Path:  # fmt: skip
    """Write a run as a ROS 2 bag in ``folder`` (replaced if there; the module docstring says what is in it).

    Args:
        folder: the bag's folder.
        log: the run's log columns: ``t`` [s], ``cmd_<n>`` and (if steered) ``angle_<n>`` [rad].
        thrusters: the thruster names.
        readings: the run's sensor readings (:class:`usv_mujoco.sensors.models.Reading`), in time order (those
            of :data:`BAG_KINDS`; the others are not written).
        scans: (t [s], lidar name, (n, 3) hits in the sensor frame [m]) per lidar scan.
        images: (t [s], camera name, (height, width, 3) uint8 image) per camera frame.
    """
    from rosbags.rosbag2 import Writer

    ts = _typestore()
    types = ts.types
    folder = Path(folder)
    if folder.is_symlink():  # replaced below: never through a link someone planted at its name
        raise OSError(errno.ELOOP, f"a symbolic link (to {os.readlink(folder)}) where the bag is written: refused",
                      str(folder))  # fmt: skip
    partial = folder.with_name(f".{folder.name}.partial-{os.getpid()}")  # the bag is made in here, then moved
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    messages: list[tuple[int, int, str, object]] = []  # (time ns, order, topic, message)
    topics: dict[str, str] = {}

    def header(t: float, frame: str):
        return types["std_msgs/msg/Header"](stamp=_stamp(types, t), frame_id=f"{frame_prefix}/{frame}")

    for k, (when, topic, kind, msg) in enumerate(_sensor_messages(types, header, readings, frame_prefix)):
        topics[topic] = kind
        messages.append((_ns(when), k, topic, msg))
    for k, (when, topic, kind, msg) in enumerate(_perception_messages(types, header, scans, images)):
        topics[topic] = kind
        messages.append((_ns(when), len(readings) + k, topic, msg))
    t = np.asarray(log["t"], float)
    if len(t) >= 2:
        since = np.r_[t[0] - (t[1] - t[0]), t[:-1]]  # each row's command acted from the row before on
        acted = since >= 0.0  # (a first row at t = 0 holds no command that acted)
        for n in thrusters:
            for column, topic in ((f"cmd_{n}", thrust_topic(n)), (f"angle_{n}", angle_topic(n))):
                if column not in log:
                    continue
                values = np.asarray(log[column], float)[acted]
                changed = np.r_[True, values[1:] != values[:-1]]
                topics[topic] = FLOAT64
                for when, value in zip(since[acted][changed], values[changed]):
                    messages.append((_ns(when), -1, topic, types[FLOAT64](data=float(value))))
    messages.sort(key=lambda m: (m[0], m[1]))
    try:
        with Writer(partial / folder.name, version=8) as writer:
            connections = {topic: writer.add_connection(topic, kind, typestore=ts) for topic, kind in topics.items()}
            for stamp, _, topic, msg in messages:
                writer.write(connections[topic], stamp, ts.serialize_cdr(msg, topics[topic]))
        if folder.exists():
            shutil.rmtree(folder)
        os.replace(partial / folder.name, folder)
    finally:
        shutil.rmtree(partial, ignore_errors=True)
    return folder


def _sensor_messages(types, header, readings, frame_prefix: str):
    """(t [s], topic, type, message) of each reading of :data:`BAG_KINDS` (``NavSatFix``, ``Imu``, ``Odometry``)."""
    vector, quaternion = types["geometry_msgs/msg/Vector3"], types["geometry_msgs/msg/Quaternion"]
    unknown = np.zeros(9)
    for r in readings:
        if r.kind not in BAG_KINDS:
            continue
        v = r.values
        topic = sensor_topic(r.kind, r.name)
        if r.kind == "gps":
            status = types["sensor_msgs/msg/NavSatStatus"](status=0, service=1)
            yield r.t, topic, NAVSATFIX, types[NAVSATFIX](
                header=header(r.t, f"{r.name}_link"), status=status, latitude=v["latitude"],
                longitude=v["longitude"], altitude=v["altitude"], position_covariance=unknown,
                position_covariance_type=0)  # fmt: skip
        elif r.kind == "imu":
            yield r.t, topic, IMU, types[IMU](
                header=header(r.t, f"{r.name}_link"),
                orientation=quaternion(x=v["qx"], y=v["qy"], z=v["qz"], w=v["qw"]), orientation_covariance=unknown,
                angular_velocity=vector(x=v["gyro_x"], y=v["gyro_y"], z=v["gyro_z"]),
                angular_velocity_covariance=unknown,
                linear_acceleration=vector(x=v["accel_x"], y=v["accel_y"], z=v["accel_z"]),
                linear_acceleration_covariance=unknown)  # fmt: skip
        else:
            world = types["std_msgs/msg/Header"](stamp=_stamp(types, r.t), frame_id=WORLD_FRAME)
            yield r.t, topic, ODOMETRY, _odometry_message(types, world, v, f"{frame_prefix}/base_link")


def _perception_messages(types, header, scans, images):
    """(t [s], topic, type, message) of each lidar scan (``PointCloud2``) and camera frame (``Image``)."""
    fields = [types["sensor_msgs/msg/PointField"](name=axis, offset=4 * i, datatype=7, count=1)  # 7: FLOAT32
              for i, axis in enumerate("xyz")]  # fmt: skip
    for when, name, points in scans:
        data = np.ascontiguousarray(points, dtype="<f4").reshape(-1)
        count = len(data) // 3
        yield when, lidar_topic(name), POINTCLOUD2, types[POINTCLOUD2](
            header=header(when, f"{name}_link"), height=1, width=count, fields=fields, is_bigendian=False,
            point_step=12, row_step=12 * count, data=data.view(np.uint8), is_dense=True)  # fmt: skip
    for when, name, image in images:
        height, width, _ = image.shape
        yield when, camera_topic(name), IMAGE, types[IMAGE](
            header=header(when, f"{name}_link"), height=height, width=width, encoding="rgb8", is_bigendian=0,
            step=3 * width, data=np.ascontiguousarray(image, dtype=np.uint8).reshape(-1))  # fmt: skip


def read_bag(path: Path, thrusters: Sequence[str], columns: Mapping[str, str] | None = None, sensors: Sequence = ()):
    """A ROS 1 or ROS 2 bag as a :class:`usv_mujoco.analysis.pose_sources.Recording` (module docstring)."""
    from rosbags.highlevel import AnyReader

    path = Path(path)
    bag = _bag_path(path)
    if bag.is_dir() and not (bag / "metadata.yaml").is_file():
        inside = [n for n in ("rosbag", "log.csv", "sensors.csv") if (bag / n).exists()]
        hint = f"; it holds {', '.join(inside)}: give one of those" if inside else ""
        raise UsvError(f"{bag} is a folder but not a ROS 2 bag (no metadata.yaml in it){hint}")
    try:
        reader = AnyReader([bag], default_typestore=_typestore())
        reader.open()
    except Exception as exc:  # the library's errors (corrupt file, unknown version) have no common base
        raise UsvError(f"cannot read the bag {bag}: {exc}") from None
    try:
        raw = _BagTopics(reader, bag, dict(columns or {})).series_of(thrusters)
    except UsvError:
        raise
    except Exception as exc:  # a message of an unexpected type on a mapped topic, a truncated bag
        raise UsvError(f"cannot read the bag {bag}: {type(exc).__name__}: {exc}") from None
    finally:
        reader.close()
    empty = [k for k, (t, _) in raw.items() if len(t) == 0]
    if empty:
        raise UsvError(f"{bag}: no messages for {', '.join(empty)}")
    return _recording(raw, bag, thrusters, sensors)


class _BagTopics:
    """The topics of an open bag: each input found by its ``--columns`` name, VRX's topic or its message type,
    and read as a time series."""

    def __init__(self, reader, bag: Path, columns: dict[str, str]) -> None:
        self.reader, self.bag, self.columns = reader, bag, columns
        self.present = {c.topic: c.msgtype for c in reader.connections}

    def find(self, key: str, candidates: Sequence[str], msgtype: str | None, required: bool) -> str | None:
        """The topic of input ``key``: as mapped, else the first of ``candidates`` present, else the only one of
        ``msgtype``; None (or an error when ``required``) when there is none."""
        present, bag = self.present, self.bag
        if key in self.columns:
            if self.columns[key] not in present:
                raise UsvError(f"{bag}: no topic {self.columns[key]!r} ({key}); it has: {_listing(present)}")
            return self.columns[key]
        for topic in candidates:
            if topic in present:
                return topic
        of_type = [t for t, m in present.items() if msgtype and m == msgtype]
        if len(of_type) == 1:
            return of_type[0]
        if required:
            why = f"{len(of_type)} topics of type {msgtype}" if of_type else f"no {' or '.join(candidates)}"
            raise UsvError(f"{bag}: {why} for {key}; name it with --columns {key}=TOPIC "
                           f"(the bag has: {_listing(present)})")  # fmt: skip
        return None

    def series(self, topic: str, read) -> tuple[np.ndarray, np.ndarray]:
        """(receive times [ns], values) of every message on ``topic``, each turned into values by ``read``."""
        conns = [c for c in self.reader.connections if c.topic == topic]
        t, values = [], []
        for conn, stamp, raw in self.reader.messages(connections=conns):
            t.append(stamp)
            values.append(read(self.reader.deserialize(raw, conn.msgtype)))
        return np.array(t, dtype=np.int64), np.array(values, float)

    def series_of(self, thrusters: Sequence[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The series a recording needs: GPS fixes, IMU orientations and/or odometry poses, the commands and
        the engine angles of each thruster."""
        gps = self.find("gps", [GPS_TOPIC], NAVSATFIX, required=False)
        imu = self.find("imu", [IMU_TOPIC], IMU, required=False)
        odometry = self.find("odometry", [ODOMETRY_TOPIC], ODOMETRY, required=gps is None or imu is None)
        commands = {n: self.find(f"cmd_{n}", [thrust_topic(n), _vrx1_topics(n)[0]], None, required=True)
                    for n in thrusters}  # fmt: skip
        angles = {n: self.find(f"angle_{n}", [angle_topic(n), _vrx1_topics(n)[1]], None, required=False)
                  for n in thrusters}  # fmt: skip
        raw = {}
        if gps:
            raw["gps"] = self.series(gps, lambda m: (m.latitude, m.longitude) if m.status.status >= 0
                                     else (math.nan,) * 2)  # fmt: skip
        if imu:
            raw["imu"] = self.series(imu, lambda m: (m.orientation.w, m.orientation.x, m.orientation.y,
                                                     m.orientation.z))  # fmt: skip
        if odometry:
            raw["odometry"] = self.series(odometry, lambda m: _odometry_pose(m.pose.pose))
        for n, topic in commands.items():
            raw[f"cmd_{n}"] = self.series(topic, lambda m: m.data)  # type: ignore[arg-type]
        for n, topic in angles.items():
            if topic:
                raw[f"angle_{n}"] = self.series(topic, lambda m: m.data)
        return raw


def _recording(raw: dict, bag: Path, thrusters: Sequence[str], sensors: Sequence):
    """The :class:`~usv_mujoco.analysis.pose_sources.Recording` of a bag's series (times from its first
    message): base_link's position from the GPS (its antenna taken off) or the odometry, its heading from the
    IMU or the odometry."""
    from usv_mujoco.analysis.pose_sources import (
        Recording,
        base_of_antenna,
        base_rotations,
        enu_of_fixes,
        sensor_spec,
        yaw_of,
    )

    t0 = min(int(t[0]) for t, _ in raw.values())
    sec = {k: ((t - t0) * 1e-9, v) for k, (t, v) in raw.items()}
    if "imu" in sec:
        t_att, q = sec["imu"]
        rotations = base_rotations(q, sensor_spec(sensors, "imu").rpy)
    else:
        t_att, pose = sec["odometry"]
        rotations = base_rotations(pose[:, 2:6])
    heading = (t_att, yaw_of(rotations))
    if "gps" in sec:
        t, fix = sec["gps"]
        east, north = enu_of_fixes(bag, fix[:, 0], fix[:, 1])
        position = (t, *base_of_antenna(t, east, north, t_att, rotations, sensor_spec(sensors, "gps").position))
    else:
        t, pose = sec["odometry"]
        position = (t, pose[:, 0], pose[:, 1])
    commands = {n: sec[f"cmd_{n}"] for n in thrusters}
    angles = {n: sec[f"angle_{n}"] for n in thrusters if f"angle_{n}" in sec}
    return Recording(position, heading, commands, angles, str(bag))


def _odometry_message(types, header, v: Mapping[str, float], child_frame: str):
    """nav_msgs/Odometry of an odometry reading: pose in world ENU (``header``'s frame, the world's), twist in
    body FLU (``child_frame``, the body's: ROS's convention)."""
    from usv_mujoco.physics.frames import euler_zyx_to_quat

    vector = types["geometry_msgs/msg/Vector3"]
    qw, qx, qy, qz = euler_zyx_to_quat(v["roll"], v["pitch"], v["yaw"])
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=v["x"], y=v["y"], z=v["z"]),
        orientation=types["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )
    twist = types["geometry_msgs/msg/Twist"](linear=vector(x=v["u"], y=v["v"], z=v["w"]),
                                             angular=vector(x=v["p"], y=v["q"], z=v["r"]))  # fmt: skip
    return types[ODOMETRY](
        header=header,
        child_frame_id=child_frame,
        pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)),
    )


def _odometry_pose(pose) -> tuple[float, ...]:
    """x, y [m] and the orientation quaternion w, x, y, z of an odometry pose."""
    q = pose.orientation
    return pose.position.x, pose.position.y, q.w, q.x, q.y, q.z


def _listing(present: Mapping[str, str]) -> str:
    return ", ".join(f"{t} ({m})" for t, m in sorted(present.items())) or "no topics"
