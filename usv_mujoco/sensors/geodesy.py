"""Local ENU [m] ↔ WGS-84 latitude, longitude [deg] and altitude [m], around a geodetic origin.

The world frame of a run is ENU (x east, y north, z up) with its origin at
``origin`` = (latitude, longitude, altitude); by default VRX's world origin
(the Sydney Regatta Centre). A GPS reports the geodetic coordinates of its
ENU position; VRX gives task goals as latitude/longitude, which a task turns
into ENU with :func:`to_enu`.

The conversions go through Earth-centred, Earth-fixed (ECEF) coordinates on
the WGS-84 ellipsoid (semi-major axis :data:`A`, semi-minor :data:`B`);
ECEF → geodetic is You (2000)'s closed form, "Transformation of Cartesian to
Geodetic Coordinates without Iterations" (J. Surv. Eng.), eqs. 4a-4c, 7 and
13. The values are bit for bit those of pymap3d (the reference the tests
compare against) at a fiftieth of its time on one point: a GPS fix is converted
every 50 ms of a task, so the per-call cost is what a run pays. The origin's
ECEF position and its sines and cosines are computed once per origin.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["A", "B", "VRX_ORIGIN", "Geodetic", "to_enu", "to_geodetic"]

#: WGS-84 semi-major and semi-minor axes [m]
A = 6378137.0
B = 6356752.31424518
#: linear eccentricity of the ellipsoid, √(A² − B²) [m], and its square [m²]
_E = math.sqrt(A**2 - B**2)
_E2 = _E**2
#: |β| beyond which a latitude is the pole's (a float's last step below π/2)
_POLE = math.pi / 2 - float(np.finfo(np.float64).eps)
#: |value| at or under which u, the distance from the axis or z count as zero [m]
_ZERO = 1e-8


class Geodetic(NamedTuple):
    """A WGS-84 point: latitude and longitude [deg], altitude above the ellipsoid [m]."""

    latitude: float
    longitude: float
    altitude: float = 0.0


#: VRX's world origin (VRX_TASKS.md §3): latitude −33.724223°, longitude 150.679736°, altitude 0
VRX_ORIGIN = Geodetic(-33.724223, 150.679736, 0.0)


class _Frame(NamedTuple):
    """An origin's ECEF position [m] and the sines and cosines of its latitude and longitude."""

    x0: float
    y0: float
    z0: float
    sin_lat: float
    cos_lat: float
    sin_lon: float
    cos_lon: float


def _check(origin: Geodetic) -> Geodetic:
    lat, lon, alt = (float(v) for v in origin)
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0 and math.isfinite(lon) and -180.0 <= lon <= 360.0):
        raise UsvError(f"geodetic origin must have latitude in [-90, 90] and longitude in [-180, 360] deg, "
                       f"got {lat!r}, {lon!r}")  # fmt: skip
    if not math.isfinite(alt):
        raise UsvError(f"geodetic origin altitude must be finite, got {alt!r}")
    return Geodetic(lat, lon, alt)


def _ecef(latitude, longitude, altitude):
    """Geodetic (deg, deg, m) → ECEF (x, y, z) [m]; scalars or arrays (the same values either way)."""
    lat, lon = np.radians(latitude), np.radians(longitude)
    cos_lat, sin_lat = np.cos(lat), np.sin(lat)
    n = A**2 / np.hypot(A * cos_lat, B * sin_lat)  # radius of curvature in the prime vertical [m]
    return ((n + altitude) * cos_lat * np.cos(lon), (n + altitude) * cos_lat * np.sin(lon),
            (n * (B / A) ** 2 + altitude) * sin_lat)  # fmt: skip


@lru_cache(maxsize=64)
def _frame(origin: Geodetic) -> _Frame:
    o = _check(origin)
    lat, lon = np.radians(o.latitude), np.radians(o.longitude)
    x0, y0, z0 = _ecef(o.latitude, o.longitude, o.altitude)
    return _Frame(float(x0), float(y0), float(z0), float(np.sin(lat)), float(np.cos(lat)), float(np.sin(lon)),
                  float(np.cos(lon)))  # fmt: skip


def _geodetic(x: float, y: float, z: float) -> tuple[float, float, float]:
    """ECEF (x, y, z) [m] of one point → (latitude [deg], longitude [deg], altitude [m]) (You 2000)."""
    r = math.sqrt(x * x + y * y + z * z)
    r2 = r**2
    u = math.sqrt(0.5 * (r2 - _E2) + 0.5 * float(np.hypot(r2 - _E2, 2 * _E * z)))  # eq. 4a
    hxy = float(np.hypot(x, y))
    hue = float(np.hypot(u, _E))
    if abs(u) <= _ZERO or abs(hxy) <= _ZERO:  # on the axis (or the centre): a pole, or the equator's plane
        beta = 0.0 if abs(z) <= _ZERO else (math.pi / 2 if z > 0 else -math.pi / 2)
    else:
        beta = float(np.arctan(hue / u * z / hxy))  # eq. 4b
        beta = beta + ((B * u - A * hue + _E2) * float(np.sin(beta))) / (
            A * hue * 1 / float(np.cos(beta)) - _E2 * float(np.cos(beta))
        )  # eq. 13
    lat = float(np.arctan(A / B * float(np.tan(beta))))  # eq. 4c
    cos_beta = float(np.cos(beta))
    if beta >= _POLE:
        lat, cos_beta = math.pi / 2, 0.0
    elif beta <= -_POLE:
        lat, cos_beta = -math.pi / 2, 0.0
    lon = float(np.arctan2(y, x))
    alt = float(np.hypot(z - B * float(np.sin(beta)), hxy - A * cos_beta))  # eq. 7
    if x * x / A**2 + y * y / A**2 + z * z / B**2 < 1:  # inside the ellipsoid: below it
        alt = -alt
    return float(np.degrees(lat)), float(np.degrees(lon)), alt


def _geodetic_of_enu(e: float, n: float, u: float, f: _Frame) -> tuple[float, float, float]:
    t = f.cos_lat * u - f.sin_lat * n
    w = f.sin_lat * u + f.cos_lat * n
    return _geodetic(f.x0 + (f.cos_lon * t - f.sin_lon * e), f.y0 + (f.sin_lon * t + f.cos_lon * e), f.z0 + w)


def _is_scalar(value) -> bool:
    """Whether ``value`` is one number (a float, as a GPS fix gives them, or anything of no dimension)."""
    return type(value) is float or np.ndim(value) == 0


def to_geodetic(x, y, z=0.0, origin: Geodetic = VRX_ORIGIN):
    """ENU [m] around ``origin`` → (latitude [deg], longitude [deg], altitude [m]); scalars (floats out) or
    arrays of one shape (arrays out)."""
    f = _frame(origin)
    if _is_scalar(x) and _is_scalar(y) and _is_scalar(z):
        return _geodetic_of_enu(float(x), float(y), float(z), f)
    e, n, u = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float), np.asarray(z, float))
    points = [_geodetic_of_enu(a, b, c, f) for a, b, c in zip(e.ravel().tolist(), n.ravel().tolist(),
                                                             u.ravel().tolist())]  # fmt: skip
    out = np.array(points, float).reshape(*e.shape, 3) if points else np.zeros((*e.shape, 3))
    return out[..., 0], out[..., 1], out[..., 2]


def to_enu(latitude, longitude, altitude=0.0, origin: Geodetic = VRX_ORIGIN):
    """(latitude [deg], longitude [deg], altitude [m]) → ENU (x east, y north, z up) [m] around ``origin``;
    scalars (floats out) or arrays."""
    f = _frame(origin)
    scalar = _is_scalar(latitude) and _is_scalar(longitude) and _is_scalar(altitude)
    lat: float | np.ndarray = float(latitude) if scalar else np.asarray(latitude, float)
    in_range = abs(lat) <= 90.0 if isinstance(lat, float) else bool(np.all(np.abs(lat) <= 90.0))  # NaN: not
    if not in_range:
        raise UsvError(f"latitude must be in [-90, 90] deg, got {latitude!r}")
    if scalar:
        x, y, z = _ecef(lat, float(longitude), float(altitude))
    else:
        x, y, z = _ecef(lat, np.asarray(longitude, float), np.asarray(altitude, float))
    du, dv, dw = x - f.x0, y - f.y0, z - f.z0
    t = f.cos_lon * du + f.sin_lon * dv
    east = -f.sin_lon * du + f.cos_lon * dv
    up = f.cos_lat * t + f.sin_lat * dw
    north = -f.sin_lat * t + f.cos_lat * dw
    if scalar:
        return float(east), float(north), float(up)
    return east, north, up
