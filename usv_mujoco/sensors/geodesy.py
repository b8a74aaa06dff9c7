"""Local ENU [m] ↔ WGS-84 latitude, longitude [deg] and altitude [m], around a geodetic origin (pymap3d).

The world frame of a run is ENU (x east, y north, z up) with its origin at
``origin`` = (latitude, longitude, altitude); by default VRX's world origin
(the Sydney Regatta Centre). A GPS reports the geodetic coordinates of its
ENU position; VRX gives task goals as latitude/longitude, which a task turns
into ENU with :func:`to_enu`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["VRX_ORIGIN", "Geodetic", "to_enu", "to_geodetic"]


class Geodetic(NamedTuple):
    """A WGS-84 point: latitude and longitude [deg], altitude above the ellipsoid [m]."""

    latitude: float
    longitude: float
    altitude: float = 0.0


#: VRX's world origin (VRX_TASKS.md §3): latitude −33.724223°, longitude 150.679736°, altitude 0
VRX_ORIGIN = Geodetic(-33.724223, 150.679736, 0.0)


def _check(origin: Geodetic) -> Geodetic:
    lat, lon, alt = (float(v) for v in origin)
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0 and math.isfinite(lon) and -180.0 <= lon <= 360.0):
        raise UsvError(f"geodetic origin must have latitude in [-90, 90] and longitude in [-180, 360] deg, "
                       f"got {lat!r}, {lon!r}")  # fmt: skip
    if not math.isfinite(alt):
        raise UsvError(f"geodetic origin altitude must be finite, got {alt!r}")
    return Geodetic(lat, lon, alt)


def to_geodetic(x, y, z=0.0, origin: Geodetic = VRX_ORIGIN):
    """ENU [m] around ``origin`` → (latitude [deg], longitude [deg], altitude [m]); scalars or arrays."""
    import pymap3d

    o = _check(origin)
    lat, lon, alt = pymap3d.enu2geodetic(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float),
                                         o.latitude, o.longitude, o.altitude)  # fmt: skip
    return lat, lon, alt


def to_enu(latitude, longitude, altitude=0.0, origin: Geodetic = VRX_ORIGIN):
    """(latitude [deg], longitude [deg], altitude [m]) → ENU (x east, y north, z up) [m] around ``origin``."""
    import pymap3d

    o = _check(origin)
    lat = np.asarray(latitude, float)
    if np.any(~np.isfinite(lat)) or np.any(np.abs(lat) > 90.0):
        raise UsvError(f"latitude must be in [-90, 90] deg, got {latitude!r}")
    x, y, z = pymap3d.geodetic2enu(lat, np.asarray(longitude, float), np.asarray(altitude, float),
                                   o.latitude, o.longitude, o.altitude)  # fmt: skip
    return x, y, z
