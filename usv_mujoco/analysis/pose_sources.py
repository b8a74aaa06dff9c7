"""base_link's pose from what a boat measures, and a recorded run as its series.

:class:`Recording` holds each recorded quantity with its own (irregular)
times; the helpers turn GPS fixes and IMU orientations into base_link's
position and heading: WGS-84 fixes into ENU around the first one, an IMU's
orientation into base_link's by its mount's rotation, and a GPS antenna's
position into base_link's by taking off its mount offset turned by the
attitude. Units: SI, angles in radians, world ENU, body FLU.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["Recording", "base_of_antenna", "base_rotations", "enu_of_fixes", "sensor_spec", "yaw_of"]


@dataclass
class Recording:
    """A run as recorded: each quantity with its own (irregular) times.

    Attributes:
        position: (t [s], x [m], y [m]) of base_link in world ENU.
        heading: (t [s], yaw [rad]) of base_link, ENU.
        commands: thruster → (t [s], value): each value holds from its time until the next.
        angles: thruster → (t [s], engine angle [rad]), held the same way; a thruster without one is at 0.
        source: where it was read from (for messages).
    """

    position: tuple[np.ndarray, np.ndarray, np.ndarray]
    heading: tuple[np.ndarray, np.ndarray]
    commands: dict[str, tuple[np.ndarray, np.ndarray]]
    angles: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    source: str = ""


def enu_of_fixes(source, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """East, north [m] of WGS-84 fixes around the first finite one."""
    from usv_mujoco.sensors.geodesy import Geodetic, to_enu

    ok = np.isfinite(lat) & np.isfinite(lon)
    if not ok.any():
        raise UsvError(f"{source}: no finite latitude/longitude")
    bad = ok & ((np.abs(lat) > 90.0) | (np.abs(lon) > 360.0))
    if bad.any():
        i = int(np.argmax(bad))
        raise UsvError(f"{source}: latitude {lat[i]!r}, longitude {lon[i]!r} deg is not a position on Earth")
    first = int(np.argmax(ok))
    x, y, _ = to_enu(np.where(ok, lat, lat[first]), np.where(ok, lon, lon[first]), 0.0,
                     Geodetic(float(lat[first]), float(lon[first]), 0.0))  # fmt: skip
    return np.where(ok, x, np.nan), np.where(ok, y, np.nan)


def base_rotations(quats: np.ndarray, rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """base_link → world rotations (n, 3, 3) from orientations (n, 4: w, x, y, z) of a frame mounted on it with
    roll, pitch, yaw ``rpy`` [rad] (an IMU's; zeros: base_link's own); NaN where a quaternion is not finite."""
    from usv_mujoco.physics.frames import quat_to_mat
    from usv_mujoco.sensors.models import mount_rotation

    mount = mount_rotation(rpy)
    out = np.full((len(quats), 3, 3), np.nan)
    for i, q in enumerate(np.asarray(quats, float)):
        if np.all(np.isfinite(q)) and np.linalg.norm(q) > 0.5:
            out[i] = quat_to_mat(q / np.linalg.norm(q)) @ mount.T
    return out


def yaw_of(rotations: np.ndarray) -> np.ndarray:
    """The ZYX yaw [rad] of rotation matrices (n, 3, 3)."""
    return np.arctan2(rotations[:, 1, 0], rotations[:, 0, 0])


def base_of_antenna(t_fix, east, north, t_attitude, rotations, lever) -> tuple[np.ndarray, np.ndarray]:
    """base_link's x, y [m] from a GPS antenna's, taking off its mount offset ``lever`` (body FLU [m]) turned by
    the attitude (``rotations`` at times ``t_attitude`` [s]) nearest each fix."""
    t_fix, east, north = (np.asarray(v, float) for v in (t_fix, east, north))
    ok = np.all(np.isfinite(rotations), axis=(1, 2))
    t_att, rot = np.asarray(t_attitude, float)[ok], rotations[ok]
    if not len(t_att):
        return east, north
    order = np.argsort(t_att, kind="stable")
    t_att, rot = t_att[order], rot[order]
    i = np.clip(np.searchsorted(t_att, t_fix), 1, max(len(t_att) - 1, 1))
    nearest = np.where(np.abs(t_att[i - 1] - t_fix) <= np.abs(t_att[np.minimum(i, len(t_att) - 1)] - t_fix), i - 1,
                       np.minimum(i, len(t_att) - 1))  # fmt: skip
    arm = rot[nearest] @ np.asarray(lever, float)
    return east - arm[:, 0], north - arm[:, 1]


def sensor_spec(sensors: Sequence, kind: str, name: str | None = None):
    """The description's sensor of ``kind`` (by ``name`` when given), else the VRX 2 WAM-V's."""
    from usv_mujoco.sensors.models import VRX2_SENSORS

    for specs in (sensors, VRX2_SENSORS):
        for s in specs:
            if s.kind == kind and (name is None or s.name == name):
                return s
    return next(s for s in VRX2_SENSORS if s.kind == kind)
