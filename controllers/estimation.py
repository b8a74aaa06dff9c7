"""The vessel's planar state from its GPS and IMU, the way a VRX competitor has to get it.

Each call (:meth:`GpsImuEstimator.update`) takes the latest sample of each
sensor (:class:`usv_mujoco.sensors.models.Reading` by name):

- orientation: the IMU's quaternion (sensor frame in world ENU; VRX 2
  declares no orientation noise) turned back into base_link's through the
  IMU's mount; yaw ψ is its ZYX Euler z angle;
- yaw rate r: the IMU's gyro z (noise and bias included);
- position: the GPS fix (latitude, longitude, altitude) in world ENU around
  the task's origin (:func:`usv_mujoco.sensors.geodesy.to_enu`), minus the antenna's
  lever arm rotated by that orientation: base_link's (x, y);
- velocity: the change of that position between GPS fixes, low-passed with
  time constant ``velocity_time_constant`` [s], in body axes (u, v).

Units SI; world ENU z-up; body FLU.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from usv_mujoco.physics.frames import euler_zyx_to_quat, mat_to_quat, quat_to_euler_zyx, quat_to_mat, rotation_from_quat
from usv_mujoco.sensors.geodesy import VRX_ORIGIN, Geodetic, to_enu

__all__ = ["GpsImuEstimator", "PlanarEstimate"]


class PlanarEstimate(NamedTuple):
    """Estimated planar state: time t [s], x, y [m] world ENU, yaw [rad], u, v [m/s] body, r [rad/s]."""

    t: float
    x: float
    y: float
    yaw: float
    u: float
    v: float
    r: float


class GpsImuEstimator:
    """Planar state from a GPS and an IMU (module docstring).

    Args:
        gps, imu: the two sensors' specs (``name``, mount ``position`` [m] and ``rpy`` [rad] on base_link).
        origin: the geodetic origin of world ENU.
        velocity_time_constant: low-pass of the GPS-differenced velocity [s], > 0.
    """

    def __init__(self, gps, imu, origin: Geodetic = VRX_ORIGIN, velocity_time_constant: float = 0.3) -> None:
        self.gps_name, self.imu_name = gps.name, imu.name
        self.lever = np.asarray(gps.position, float)
        self.imu_mount = quat_to_mat(euler_zyx_to_quat(*imu.rpy))
        self.origin = origin
        self.tau = float(velocity_time_constant)
        self._fix_time: float | None = None
        self._position: tuple[float, float] | None = None  # base_link's (x, y) at the last fix [m]
        self._velocity = (0.0, 0.0)  # the low-passed world (vx, vy) [m/s]
        self._fix: tuple[Any, tuple[float, float, float]] | None = None  # the last GPS reading, its ENU

    def update(self, readings: Mapping) -> PlanarEstimate | None:
        """The estimate from the latest readings (None until both sensors have reported)."""
        gps, imu = readings.get(self.gps_name), readings.get(self.imu_name)
        if gps is None or imu is None:
            return None
        iv = imu.values
        sensor_rot = np.array(rotation_from_quat(float(iv["qw"]), float(iv["qx"]), float(iv["qy"]),
                                                 float(iv["qz"]))).reshape(3, 3)  # fmt: skip
        rot = sensor_rot @ self.imu_mount.T  # base_link → world
        _, _, yaw = quat_to_euler_zyx(mat_to_quat(rot))
        if self._fix is None or self._fix[0] is not gps:  # a new fix (the same one is read again each period)
            gv = gps.values
            self._fix = (gps, to_enu(gv["latitude"], gv["longitude"], gv["altitude"], self.origin))
        east, north, _ = self._fix[1]
        lever_x, lever_y, _ = (rot @ self.lever).tolist()
        x, y = float(east) - lever_x, float(north) - lever_y
        if self._fix_time is None or gps.t > self._fix_time:
            if self._fix_time is not None and self._position is not None:
                dt = gps.t - self._fix_time
                raw_x, raw_y = (x - self._position[0]) / dt, (y - self._position[1]) / dt
                alpha = dt / (self.tau + dt)
                vx, vy = self._velocity
                self._velocity = (vx + alpha * (raw_x - vx), vy + alpha * (raw_y - vy))
            self._fix_time, self._position = gps.t, (x, y)
        c, s = math.cos(yaw), math.sin(yaw)
        vx, vy = self._velocity
        return PlanarEstimate(max(gps.t, imu.t), x, y, float(yaw), c * vx + s * vy, -s * vx + c * vy,
                              float(iv["gyro_z"]))  # fmt: skip
