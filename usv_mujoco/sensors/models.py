"""Sensor models on a Simulation: IMU, GPS, ground-truth odometry and an acoustic pinger receiver, each sampled at
its own rate.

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
- Pinger receiver (VRX's acoustic pinger plugin): range [m], bearing and
  elevation [rad] of a pinger at a world point (set by the task:
  :meth:`SensorSuite.set_pinger`) in the receiver's frame, with Gaussian noise
  (VRX: σ 3 m, 0.01 rad, 0.01 rad, 1 Hz): :mod:`usv_mujoco.sensors.kernel`.

A run uses the navigation sensors its description declares (``convert`` reads
them into the sidecar: :func:`specs_from_mounts`); a description that declares
none gets the VRX 2 WAM-V's (VRX_TASKS.md §4): :data:`VRX2_SENSORS`. A pinger
receiver listens only where a task places a pinger (:func:`pinger_spec`: the
description's, else :data:`VRX2_PINGER`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.callbacks import CompiledControl
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.sensors.geodesy import VRX_ORIGIN, Geodetic, to_geodetic
from usv_mujoco.sensors.kernel import (
    IMU_VALUES,
    KIND_GPS,
    KIND_IMU,
    KIND_ODOMETRY,
    KIND_PINGER,
    ODOMETRY_VALUES,
    PINGER_VALUES,
    ROW_WIDTH,
    SENSOR,
    draws_per_sample,
    poll_sensors,
    sensors_observer,
    specific_force_at,
)
from usv_mujoco.sensors.noise import GaussianNoise, NoiseParams

__all__ = [
    "NAVIGATION_KINDS",
    "VRX2_PINGER",
    "VRX2_SENSORS",
    "GpsSpec",
    "ImuSpec",
    "OdometrySpec",
    "PingerSpec",
    "Reading",
    "SensorSuite",
    "mount_rotation",
    "pinger_spec",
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


@dataclass(frozen=True)
class PingerSpec:
    """An acoustic pinger receiver: ``rate`` [Hz], mount ``position`` [m] / ``rpy`` [rad] on base_link, a noise
    block for the range [m] and one for the bearing and the elevation [rad] (VRX gives both the same), and
    where its pinger is until a task moves it: ``pinger`` [m] world ENU (VRX's default, −528, 191, −2)."""

    name: str = "pinger"
    rate: float = 1.0
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    range: NoiseParams = field(default_factory=NoiseParams)
    angles: NoiseParams = field(default_factory=NoiseParams)
    pinger: tuple[float, float, float] = (-528.0, 191.0, -2.0)
    kind = "pinger"


#: the VRX 2 WAM-V's pinger receiver (``wamv_pinger.xacro``: at base_link's origin; the plugin's 1 Hz default)
VRX2_PINGER = PingerSpec(range=NoiseParams(stddev=3.0), angles=NoiseParams(stddev=0.01))

#: the sensor kinds every run with sensors samples (a pinger needs a pinger in the world: a task's)
NAVIGATION_KINDS = ("imu", "gps", "odometry")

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


def specs_from_mounts(mounts, kinds: tuple[str, ...] = NAVIGATION_KINDS) -> tuple:
    """The sensor specs of a description's sensors (:class:`~usv_mujoco.description.params.SensorMount`, from
    ``convert``) of these ``kinds`` (by default the navigation sensors every run samples)."""
    out: list[ImuSpec | GpsSpec | OdometrySpec | PingerSpec] = []
    for m in mounts:
        if m.kind not in kinds:
            continue
        noise = {channel: NoiseParams(**block) for channel, block in m.noise.items()}
        common = dict(name=m.name, rate=m.rate, position=tuple(m.position), rpy=tuple(m.rpy))
        if m.kind == "pinger":
            out.append(PingerSpec(**common, range=noise.get("range", NoiseParams()),
                                  angles=noise.get("angles", NoiseParams()),
                                  pinger=tuple(m.target) if m.target else PingerSpec.pinger))  # fmt: skip
        elif m.kind == "imu":
            out.append(ImuSpec(**common, angular_velocity=noise.get("angular_velocity", NoiseParams()),
                               linear_acceleration=noise.get("linear_acceleration", NoiseParams())))  # fmt: skip
        elif m.kind == "gps":
            out.append(GpsSpec(**common, horizontal=noise.get("horizontal", NoiseParams()),
                               vertical=noise.get("vertical", NoiseParams())))  # fmt: skip
        else:
            out.append(OdometrySpec(**common))
    return tuple(out)


def pinger_spec(mounts) -> PingerSpec:
    """The description's (first) pinger receiver, else VRX 2's (:data:`VRX2_PINGER`)."""
    found = specs_from_mounts(mounts, ("pinger",))
    return found[0] if found else VRX2_PINGER


class Reading(NamedTuple):
    """One sample: time ``t`` [s], the sensor's ``name`` and ``kind``, its ``values`` by channel name."""

    t: float
    name: str
    kind: str
    values: dict[str, float]


def specific_force(a_origin_world, rotation, alpha_body, omega_body, lever_body, gravity: float) -> np.ndarray:
    """Specific force at a point of a rigid body, in body axes [m/s²] (module docstring; the one definition is
    :func:`usv_mujoco.sensors.kernel.specific_force_at`).

    Args:
        a_origin_world: acceleration of the body origin, world ENU [m/s²].
        rotation: body → world rotation matrix (3×3).
        alpha_body, omega_body: angular acceleration [rad/s²] and velocity [rad/s], body axes.
        lever_body: the point relative to the body origin, body axes [m].
        gravity: magnitude of gravity [m/s²] (acting along world −z).
    """
    r = tuple(float(v) for v in np.asarray(rotation, float).reshape(9))
    values = [float(v) for part in (a_origin_world, alpha_body, omega_body, lever_body) for v in part]
    return np.array(specific_force_at(r, *values, float(gravity)))


def mount_rotation(rpy) -> np.ndarray:
    """The sensor frame → body rotation matrix of a mount's roll, pitch, yaw [rad] (ZYX)."""
    return quat_to_mat(euler_zyx_to_quat(*rpy))


#: N(0, 1) deviates drawn at a time for the noise (any size gives the same sequence)
DEVIATE_BATCH = 4096


class SensorSuite:
    """The sensors of one Simulation; their noise draws from ``rng`` (the run's seeded generator).

    The sensors live in one compiled table (:mod:`usv_mujoco.sensors.kernel`): :meth:`poll` takes the samples
    due after a Python step, and as a step observer of the kernel's loop (:meth:`compiled_observer`,
    :meth:`collect`) the loop takes them itself; either way the same samples, in :attr:`readings`.

    Attributes:
        latest: the last sample of each sensor by name (what a controller reads).
        readings: every sample taken as a step observer (:meth:`after_step`, :meth:`collect`), in time order.
    """

    def __init__(self, sim, specs=VRX2_SENSORS, rng: np.random.Generator | None = None) -> None:
        names = [s.name for s in specs]
        if len(set(names)) != len(names):
            raise UsvError(f"sensor names must differ, got {names}")
        for s in specs:
            if not (isinstance(s.rate, (int, float)) and math.isfinite(s.rate) and 0 < s.rate <= 10_000):
                raise UsvError(f"sensor {s.name}: rate must be in (0, 10000] Hz, got {s.rate!r}")
        self.sim = sim
        self.specs = tuple(specs)
        self.rng = rng if rng is not None else np.random.default_rng(sim.environment.seed)
        self.table = np.zeros(len(self.specs), dtype=SENSOR).view(np.recarray)
        start = sim.time
        for row, s in zip(self.table, self.specs):
            groups: tuple[GaussianNoise, ...] = ()  # drawn in this order: the biases come from the generator
            if s.kind == "imu":
                row.kind = KIND_IMU
                groups = (GaussianNoise(s.angular_velocity, self.rng, (3,)),
                          GaussianNoise(s.linear_acceleration, self.rng, (3,)))  # fmt: skip
            elif s.kind == "gps":
                row.kind = KIND_GPS
                groups = (GaussianNoise(s.horizontal, self.rng, (2,)), GaussianNoise(s.vertical, self.rng, ()))
            elif s.kind == "pinger":
                row.kind = KIND_PINGER
                groups = (GaussianNoise(s.range, self.rng, ()), GaussianNoise(s.angles, self.rng, (2,)))
                row.target[:] = s.pinger
            else:
                row.kind = KIND_ODOMETRY
            for g, noise in enumerate(groups):
                size = int(np.prod(noise.shape))
                row.channels[g] = size
                row.noise[g] = noise.params.as_array()
                row.bias[g, :size] = np.reshape(noise.bias, -1)
            row.period = 1.0 / s.rate
            row.next_time = row.last_time = start
            row.lever[:] = s.position
            row.mount[:] = mount_rotation(s.rpy).reshape(9)
            row.gravity = sim.vessel.gravity
        self.draws_per_step = sum(draws_per_sample(row) for row in self.table)
        self.latest: dict[str, Reading] = {}
        self.readings: list[Reading] = []
        self._normals = np.zeros(0)
        self._cursor = np.zeros(1, dtype=np.int64)
        self._rows = np.zeros((len(self.specs), ROW_WIDTH))
        self._written = np.zeros(1, dtype=np.int64)
        self._observer: CompiledControl | None = None  # its context, rebuilt when a buffer is replaced

    def poll(self) -> list[Reading]:
        """The samples due now (call after every step; the first samples are at the start time)."""
        sim = self.sim
        self._reserve(1)
        poll_sensors(self.table, sim.time, sim.data.qpos, sim.data.qvel, sim.data.qacc, sim.qpos_address,
                     sim.qvel_address, self._normals, self._cursor, self._rows, self._written)  # fmt: skip
        return self._taken()

    def after_step(self, sim) -> None:
        """As a step observer of a Python loop: the samples due now, kept in :attr:`readings`."""
        self.readings += self.poll()

    def compiled_observer(self, sim, n_steps: int) -> CompiledControl:
        """As a step observer of the compiled loop: room for ``n_steps`` steps of samples and deviates."""
        self._reserve(n_steps)
        o = self._observer  # only the deviates and the rows are ever replaced (by _reserve)
        if o is None or o.keep[1] is not self._normals or o.keep[3] is not self._rows:
            o = self._observer = CompiledControl.over(sensors_observer.address, self.table, len(self.table),
                                                      self._normals, len(self._normals), self._cursor, self._rows,
                                                      len(self._rows), self._written)  # fmt: skip
        return o

    def collect(self, sim) -> None:
        """After a call of the compiled loop: the samples it took, kept in :attr:`readings`."""
        self.readings += self._taken()

    def _reserve(self, n_steps: int) -> None:
        """Deviates and rows for ``n_steps`` steps (every sensor due at each), the rows emptied."""
        need = n_steps * self.draws_per_step
        left = len(self._normals) - int(self._cursor[0])
        if left < need:  # the rest first, then fresh ones: the same sequence as one draw per use
            fresh = self.rng.standard_normal(max(DEVIATE_BATCH, need - left))
            self._normals = np.concatenate([self._normals[int(self._cursor[0]) :], fresh])
            self._cursor[0] = 0
        if len(self._rows) < n_steps * len(self.specs):
            self._rows = np.zeros((n_steps * len(self.specs), ROW_WIDTH))
        self._written[0] = 0

    def set_pinger(self, name: str, position) -> None:
        """Move the pinger that receiver ``name`` listens to, to the world ENU ``position`` [m] (what VRX's
        ``/pinger/set_pinger_position`` does): its samples from the next one on measure it there."""
        index = next((i for i, s in enumerate(self.specs) if s.name == name and s.kind == "pinger"), None)
        if index is None:
            raise UsvError(f"no pinger receiver {name!r} among the sensors: {', '.join(s.name for s in self.specs)}")
        try:
            p = [float(c) for c in position]
        except (TypeError, ValueError):
            p = []
        if len(p) != 3 or not all(math.isfinite(c) for c in p):
            raise UsvError(f"a pinger position is 3 finite numbers (x, y, z [m] world ENU), got {position!r}")
        self.table[index].target[:] = p

    def _taken(self) -> list[Reading]:
        """The rows written since the last :meth:`_reserve` as Readings (:attr:`latest` updated)."""
        out = []
        for row in self._rows[: int(self._written[0])].tolist():
            s = self.specs[int(row[1])]
            reading = Reading(row[0], s.name, s.kind, _values(s, row[2:]))
            out.append(reading)
            self.latest[s.name] = reading
        return out


def _values(spec, v: list[float]) -> dict[str, float]:
    """A sample's channels by name from its row's values (:mod:`usv_mujoco.sensors.kernel`)."""
    if spec.kind == "imu":
        return dict(zip(IMU_VALUES, v))
    if spec.kind == "gps":
        lat, lon, alt = to_geodetic(v[0], v[1], v[2], spec.origin)
        return {"latitude": float(lat), "longitude": float(lon), "altitude": float(alt), "true_x": v[3],
                "true_y": v[4], "true_z": v[5]}  # fmt: skip
    if spec.kind == "pinger":
        return dict(zip(PINGER_VALUES, v))
    return dict(zip(ODOMETRY_VALUES, v))
