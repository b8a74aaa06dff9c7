"""Sensor models on a Simulation: IMU, GPS and ground-truth odometry, each sampled at its own rate.

Every sensor is mounted on base_link at ``position`` [m] (body FLU) with
axes rotated by ``rpy`` [rad] (ZYX roll, pitch, yaw of the sensor frame in
base_link). :meth:`SensorSuite.poll` is called after each physics step; a
sensor whose next sample time has come (its period need not be a multiple
of dt) is read from the state after that step and its next time advanced by
one period, so its samples lie at most one step after their nominal times.

- IMU: angular velocity [rad/s] and specific force [m/s²] in the sensor
  frame, and the sensor frame's orientation (quaternion w, x, y, z, world
  ENU). The specific force is the acceleration of the sensor point minus
  gravity: a_p = a_o + α × r + ω × (ω × r) (body origin o, lever arm r),
  f = a_p − g; at rest it reads +g up. The accelerations are those MuJoCo
  integrated over the last step (``qacc``). Noise: :mod:`usv_mujoco.sensors.noise`,
  independently on x, y, z.
- GPS: latitude, longitude [deg] and altitude [m] of the antenna point, from
  its ENU position around ``origin`` (:mod:`usv_mujoco.sensors.geodesy`); optional
  noise on the ENU position before the conversion (VRX 2 declares none).
- Odometry: the true pose (x, y, z [m], roll, pitch, yaw [rad]) and body
  velocities (u, v, w [m/s], p, q, r [rad/s]) of base_link.

A run uses the sensors its description declares (``convert`` reads them into
the sidecar: :func:`specs_from_mounts`); a description that declares none gets
the VRX 2 WAM-V's (VRX_TASKS.md §4): :data:`VRX2_SENSORS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat, mat_to_quat, quat_to_euler_zyx, quat_to_mat
from usv_mujoco.sensors.geodesy import VRX_ORIGIN, Geodetic, to_geodetic
from usv_mujoco.sensors.noise import GaussianNoise, NoiseParams
from usv_mujoco.sim_time import TIME_SLACK  # a sample is due from within this of its nominal time

__all__ = [
    "VRX2_SENSORS",
    "GpsSpec",
    "ImuSpec",
    "OdometrySpec",
    "Reading",
    "SensorSuite",
    "mount_rotation",
    "specific_force",
    "specs_from_mounts",
]


@dataclass(frozen=True)
class ImuSpec:
    """An IMU: ``rate`` [Hz], mount ``position`` [m] / ``rpy`` [rad] on base_link, a noise block per channel."""

    name: str = "imu"
    rate: float = 100.0
    position: tuple[float, float, float] = (0.3, -0.2, 1.3)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angular_velocity: NoiseParams = field(default_factory=NoiseParams)
    linear_acceleration: NoiseParams = field(default_factory=NoiseParams)
    kind = "imu"


@dataclass(frozen=True)
class GpsSpec:
    """A GPS (navsat): ``rate`` [Hz], antenna ``position`` [m] on base_link, ENU noise, geodetic ``origin``."""

    name: str = "gps"
    rate: float = 20.0
    position: tuple[float, float, float] = (-0.85, 0.0, 1.3)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    horizontal: NoiseParams = field(default_factory=NoiseParams)
    vertical: NoiseParams = field(default_factory=NoiseParams)
    origin: Geodetic = VRX_ORIGIN
    kind = "gps"


@dataclass(frozen=True)
class OdometrySpec:
    """Ground-truth odometry of base_link at ``rate`` [Hz] (VRX's p3d plugin)."""

    name: str = "odometry"
    rate: float = 10.0
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    kind = "odometry"


#: the VRX 2 WAM-V's IMU (noise identical on x, y, z), GPS and p3d odometry
VRX2_SENSORS = (
    ImuSpec(
        angular_velocity=NoiseParams(stddev=0.009, bias_mean=0.00075, bias_stddev=0.005, dynamic_bias_stddev=2e-5,
                                     dynamic_bias_correlation_time=400.0, precision=0.00025),
        linear_acceleration=NoiseParams(stddev=0.021, bias_mean=0.05, bias_stddev=0.0075,
                                        dynamic_bias_stddev=3.75e-4, dynamic_bias_correlation_time=175.0,
                                        precision=0.005),
    ),
    GpsSpec(),
    OdometrySpec(),
)  # fmt: skip


def specs_from_mounts(mounts) -> tuple:
    """The sensor specs of a description's sensors (:class:`~usv_mujoco.description.params.SensorMount`, from
    ``convert``)."""
    out: list[ImuSpec | GpsSpec | OdometrySpec] = []
    for m in mounts:
        noise = {channel: NoiseParams(**block) for channel, block in m.noise.items()}
        common = dict(name=m.name, rate=m.rate, position=tuple(m.position), rpy=tuple(m.rpy))
        if m.kind == "imu":
            out.append(ImuSpec(**common, angular_velocity=noise.get("angular_velocity", NoiseParams()),
                               linear_acceleration=noise.get("linear_acceleration", NoiseParams())))  # fmt: skip
        elif m.kind == "gps":
            out.append(GpsSpec(**common, horizontal=noise.get("horizontal", NoiseParams()),
                               vertical=noise.get("vertical", NoiseParams())))  # fmt: skip
        else:
            out.append(OdometrySpec(**common))
    return tuple(out)


class Reading(NamedTuple):
    """One sample: time ``t`` [s], the sensor's ``name`` and ``kind``, its ``values`` by channel name."""

    t: float
    name: str
    kind: str
    values: dict[str, float]


def specific_force(a_origin_world, rotation, alpha_body, omega_body, lever_body, gravity: float) -> np.ndarray:
    """Specific force at a point of a rigid body, in body axes [m/s²] (module docstring).

    Args:
        a_origin_world: acceleration of the body origin, world ENU [m/s²].
        rotation: body → world rotation matrix (3×3).
        alpha_body, omega_body: angular acceleration [rad/s²] and velocity [rad/s], body axes.
        lever_body: the point relative to the body origin, body axes [m].
        gravity: magnitude of gravity [m/s²] (acting along world −z).
    """
    r = np.asarray(rotation, float)
    w, a, lever = (np.asarray(v, float) for v in (omega_body, alpha_body, lever_body))
    a_point_body = r.T @ np.asarray(a_origin_world, float) + np.cross(a, lever) + np.cross(w, np.cross(w, lever))
    return a_point_body - r.T @ np.array([0.0, 0.0, -gravity])


def mount_rotation(rpy) -> np.ndarray:
    """The sensor frame → body rotation matrix of a mount's roll, pitch, yaw [rad] (ZYX)."""
    return quat_to_mat(euler_zyx_to_quat(*rpy))


class SensorSuite:
    """The sensors of one Simulation; their noise draws from ``rng`` (the run's seeded generator)."""

    def __init__(self, sim, specs=VRX2_SENSORS, rng: np.random.Generator | None = None) -> None:
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise UsvError(f"sensor names must differ, got {names}")
        for s in specs:
            if not (isinstance(s.rate, (int, float)) and math.isfinite(s.rate) and 0 < s.rate <= 10_000):
                raise UsvError(f"sensor {s.name}: rate must be in (0, 10000] Hz, got {s.rate!r}")
        self.sim = sim
        self.specs = tuple(specs)
        rng = rng if rng is not None else np.random.default_rng(sim.environment.seed)
        self.noise: dict[str, dict[str, GaussianNoise]] = {}
        for s in self.specs:
            if s.kind == "imu":
                self.noise[s.name] = {"gyro": GaussianNoise(s.angular_velocity, rng, (3,)),
                                      "accel": GaussianNoise(s.linear_acceleration, rng, (3,))}  # fmt: skip
            elif s.kind == "gps":
                self.noise[s.name] = {"horizontal": GaussianNoise(s.horizontal, rng, (2,)),
                                      "vertical": GaussianNoise(s.vertical, rng, ())}  # fmt: skip
        self.mounts = {s.name: mount_rotation(s.rpy) for s in self.specs}
        self.latest: dict[str, Reading] = {}  # the last sample of each sensor (what a controller reads)
        start = sim.time
        self.next_time = {s.name: start for s in self.specs}
        self.last_time = {s.name: start for s in self.specs}

    def poll(self) -> list[Reading]:
        """The samples due now (call after every step; the first samples are at the start time)."""
        t = self.sim.time
        out = []
        for s in self.specs:
            if t + TIME_SLACK < self.next_time[s.name]:
                continue
            dt = t - self.last_time[s.name]
            reading = Reading(t, s.name, s.kind, self._read(s, dt))
            out.append(reading)
            self.latest[s.name] = reading
            self.last_time[s.name] = t
            period = 1.0 / s.rate
            while self.next_time[s.name] <= t + TIME_SLACK:  # one sample per step, even if dt > period
                self.next_time[s.name] += period
        return out

    def _state(self):
        sim = self.sim
        qa, va = sim.qpos_address, sim.qvel_address
        q = np.array(sim.data.qpos[qa + 3 : qa + 7])
        return (np.array(sim.data.qpos[qa : qa + 3]), q, quat_to_mat(q), np.array(sim.data.qvel[va : va + 6]),
                np.array(sim.data.qacc[va : va + 6]))  # fmt: skip

    def _read(self, s, dt: float) -> dict[str, float]:
        p, q, rot, qvel, qacc = self._state()
        mount = self.mounts[s.name]
        lever = np.asarray(s.position, float)
        if s.kind == "imu":
            omega = qvel[3:6]
            gyro = mount.T @ omega
            accel = mount.T @ specific_force(qacc[0:3], rot, qacc[3:6], omega, lever, self.sim.vessel.gravity)
            n = self.noise[s.name]
            gyro_m, accel_m = n["gyro"].apply(gyro, dt), n["accel"].apply(accel, dt)
            orientation = mat_to_quat(rot @ mount)
            values = {f"gyro_{a}": float(v) for a, v in zip("xyz", gyro_m)}
            values.update({f"accel_{a}": float(v) for a, v in zip("xyz", accel_m)})
            values.update({f"q{a}": float(v) for a, v in zip("wxyz", orientation)})
            values.update({f"true_gyro_{a}": float(v) for a, v in zip("xyz", gyro)})
            values.update({f"true_accel_{a}": float(v) for a, v in zip("xyz", accel)})
            return values
        if s.kind == "gps":
            antenna = p + rot @ lever
            n = self.noise[s.name]
            en = n["horizontal"].apply(antenna[:2], dt)
            up = float(n["vertical"].apply(antenna[2], dt))
            lat, lon, alt = to_geodetic(en[0], en[1], up, s.origin)
            return {"latitude": float(lat), "longitude": float(lon), "altitude": float(alt),
                    "true_x": float(antenna[0]), "true_y": float(antenna[1]), "true_z": float(antenna[2])}  # fmt: skip
        roll, pitch, yaw = quat_to_euler_zyx(q)
        u, v, w = rot.T @ qvel[0:3]
        return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2]), "roll": roll, "pitch": pitch, "yaw": yaw,
                "u": float(u), "v": float(v), "w": float(w), "p": float(qvel[3]), "q": float(qvel[4]),
                "r": float(qvel[5])}  # fmt: skip
