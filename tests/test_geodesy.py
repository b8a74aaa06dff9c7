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
