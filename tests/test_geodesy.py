"""ENU ↔ WGS-84 around VRX's origin: round trips to well under a millimetre, the right sense and scale."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.sensors.geodesy import VRX_ORIGIN, Geodetic, to_enu, to_geodetic


def test_the_origin_maps_to_itself_and_north_east_up_have_their_senses():
    lat, lon, alt = to_geodetic(0.0, 0.0, 0.0)
    assert (float(lat), float(lon), float(alt)) == pytest.approx(tuple(VRX_ORIGIN), abs=1e-8)  # deg, deg, m
    lat_n, lon_n, _ = to_geodetic(0.0, 100.0)  # 100 m north: latitude up by ~100 / 111 km per degree
    assert float(lat_n) - VRX_ORIGIN.latitude == pytest.approx(100 / 110_900, rel=0.01)
    assert float(lon_n) == pytest.approx(VRX_ORIGIN.longitude, abs=1e-9)
    _, lon_e, _ = to_geodetic(100.0, 0.0)  # 100 m east: longitude up by ~100 / (111.3 km cos(lat)) per degree
    expected = 100 / (111_320 * math.cos(math.radians(VRX_ORIGIN.latitude)))
    assert float(lon_e) - VRX_ORIGIN.longitude == pytest.approx(expected, rel=0.01)
    assert float(to_geodetic(0.0, 0.0, 3.0)[2]) == pytest.approx(3.0, abs=1e-6)


def test_round_trips_within_a_millimetre_over_a_vrx_course():
    rng = np.random.default_rng(1)
    x, y, z = rng.uniform(-800, 800, 200), rng.uniform(-800, 800, 200), rng.uniform(-2, 3, 200)
    back = np.array(to_enu(*to_geodetic(x, y, z)))
    assert np.max(np.abs(back - np.array([x, y, z]))) < 1e-6  # [m]
    other = Geodetic(51.5, -0.12, 30.0)
    back = np.array(to_enu(*to_geodetic(x, y, z, other), origin=other))
    assert np.max(np.abs(back - np.array([x, y, z]))) < 1e-6


@pytest.mark.parametrize("origin", [Geodetic(91.0, 0.0), Geodetic(0.0, math.nan), Geodetic(0.0, 0.0, math.inf)])
def test_bad_origins_are_refused(origin: Geodetic):
    with pytest.raises(UsvError, match="geodetic origin"):
        to_geodetic(0.0, 0.0, 0.0, origin)


def test_a_latitude_beyond_the_pole_is_refused():
    with pytest.raises(UsvError, match=r"latitude must be in \[-90, 90\] deg"):
        to_enu(95.0, 0.0)


pymap3d = pytest.importorskip("pymap3d")  # the reference implementation (test extra)
ORIGINS = [VRX_ORIGIN, Geodetic(51.5, -0.12, 30.0), Geodetic(-10.0, -170.0, -50.0), Geodetic(89.99, 10.0, 0.0)]


@pytest.mark.parametrize("origin", ORIGINS)
def test_both_directions_are_bit_for_bit_pymap3d_on_one_point_and_on_arrays(origin: Geodetic):
    rng = np.random.default_rng(11)
    x, y, z = rng.uniform(-3000, 3000, 400), rng.uniform(-3000, 3000, 400), rng.uniform(-20, 20, 400)
    ref = pymap3d.enu2geodetic(x, y, z, *origin)
    for i in range(0, 400, 7):  # one point at a time, as a GPS fix is converted
        one = pymap3d.enu2geodetic(np.asarray(x[i]), np.asarray(y[i]), np.asarray(z[i]), *origin)
        assert to_geodetic(x[i], y[i], z[i], origin) == tuple(float(v) for v in one)
    got = to_geodetic(x, y, z, origin)
    for a, b in zip(got, ref):  # arrays: pymap3d squares r there (not pow), so equal to the last bit or two
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 if a is not got[2] else 1e-8)
    lat, lon, alt = got
    back = pymap3d.geodetic2enu(lat, lon, alt, *origin)
    assert all(np.array_equal(a, b) for a, b in zip(to_enu(lat, lon, alt, origin), back))
    one = pymap3d.geodetic2enu(np.asarray(lat[3]), np.asarray(lon[3]), np.asarray(alt[3]), *origin)
    assert to_enu(lat[3], lon[3], alt[3], origin) == tuple(float(v) for v in one)


@pytest.mark.parametrize(
    ("origin", "enu"),
    [
        (Geodetic(90.0, 0.0, 0.0), (0.0, 0.0, 0.0)),  # on the axis at the north pole: latitude +90
        (Geodetic(-90.0, 0.0, 10.0), (0.0, 0.0, 0.0)),  # and the south pole, 10 m up
        (Geodetic(0.0, 0.0, 0.0), (0.0, 0.0, -6378137.0)),  # the Earth's centre: on the axis, z = 0
        (Geodetic(0.0, 45.0, -100.0), (5.0, -3.0, 0.0)),  # inside the ellipsoid: a negative altitude
        (Geodetic(45.0, 0.0, 0.0), (0.0, 1.0e6, 2.0e5)),  # far from the origin
    ],
)
def test_the_poles_the_axis_and_points_inside_the_ellipsoid_agree_with_pymap3d(origin, enu):
    ref = tuple(float(v) for v in pymap3d.enu2geodetic(*(np.asarray(v) for v in enu), *origin))
    assert to_geodetic(*enu, origin) == ref
    if abs(origin.latitude) == 90.0:
        assert abs(ref[0]) == 90.0
    if origin.altitude < 0:
        assert ref[2] < 0


def test_a_pole_is_a_valid_latitude_and_one_point_comes_back_as_plain_floats():
    for lat in (90.0, -90.0):
        ref = pymap3d.geodetic2enu(np.asarray(lat), np.asarray(0.0), np.asarray(0.0), *VRX_ORIGIN)
        assert to_enu(lat, 0.0) == tuple(float(v) for v in ref)
    assert all(type(v) is float for v in (*to_enu(-33.7, 150.6), *to_geodetic(1.0, 2.0, 3.0)))
    assert all(
        np.shape(v) == (2, 3) for v in (*to_enu(np.full((2, 3), -33.7), 150.6), *to_geodetic(np.ones((2, 3)), 0.0))
    )
