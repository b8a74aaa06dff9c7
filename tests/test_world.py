"""Objects in the water in a scenario, and a run's lidar: the file's [[objects]] and ``lidar`` (read, checked in
words, written back to an equal scenario), the scans a run takes (when, what they see, where they are written),
the same scans on a rerun of the written scenario."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.runs.scenario import Drive, Scenario
from usv_mujoco.world.objects import WorldObject

BUOYS = (WorldObject("mb_round_buoy_orange", "orange", (25.0, 3.0, 0.0)),
         WorldObject("mb_marker_buoy_red", "red", (30.0, -4.0, 0.0), math.radians(30.0)))  # fmt: skip


def test_objects_and_the_lidar_round_trip_through_the_scenario_file():
    sc = Scenario(name="buoys", objects=BUOYS, lidar=True, duration=2.0)
    again = Scenario.from_dict(sc.to_dict())
    assert again == sc
    assert "objects" not in Scenario().to_dict() and "lidar" not in Scenario().to_dict()  # as written before
    data = {"objects": [{"kind": "mb_round_buoy_black", "name": "b", "x": 1.0, "y": 2.0, "yaw_deg": 90.0}]}
    (b,) = Scenario.from_dict(data).objects
    assert b.position == (1.0, 2.0, 0.0) and b.yaw == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(("objects", "message"), [
    ([{"kind": "mb_kayak", "name": "k"}], "unknown kind 'mb_kayak'"),
    ([{"kind": "mb_round_buoy_black"}], "needs a kind and a name"),
    ([{"kind": "mb_round_buoy_black", "name": "b", "colour": "red"}], "unknown key"),
    ([{"kind": "mb_round_buoy_black", "name": "b", "x": "far"}], "objects b.x must be a number"),
    ([{"kind": "mb_round_buoy_black", "name": "b"}, {"kind": "mb_round_buoy_orange", "name": "b"}], "its own name"),
    ({"kind": "mb_round_buoy_black"}, "objects must be a list"),
])  # fmt: skip
def test_bad_objects_are_refused_in_words(objects, message):
    with pytest.raises(UsvError, match=message):
        Scenario.from_dict({"objects": objects})


@pytest.fixture(scope="module")
def scanned(tmp_path_factory):
    from usv_mujoco.runs.outputs import write_run_outputs
    from usv_mujoco.runs.prepare import prepare

    sc = Scenario(name="buoys", objects=BUOYS, lidar=True, duration=3.0, dt=0.004,
                  drive=Drive(speed=1.0, heading=0.0))  # fmt: skip
    out = tmp_path_factory.mktemp("scanned")
    result = prepare(sc).run()
    write_run_outputs(result, out)
    return result, out


def test_a_run_scans_at_ten_hertz_and_sees_the_buoys_where_they_are(scanned):
    result, _ = scanned
    scans = result.lidar.scans
    times = np.array([s[0] for s in scans])
    np.testing.assert_allclose(times, 0.1 * np.arange(1, 31), atol=1e-9)  # one period after the start, to the end
    t, origin, axes, hit, ranges = scans[-1]
    assert hit.size > 0
    lidar = result.lidar.lidar
    directions = lidar.spec.directions().reshape(-1, 3)[hit] @ axes.T
    points = origin + directions * ranges[:, None].astype(float)
    centre = np.array([25.0, 3.0, 0.0])
    near_ball = np.linalg.norm(points - centre, axis=1) < 1.0
    assert near_ball.any()
    np.testing.assert_allclose(np.linalg.norm(points[near_ball] - centre, axis=1), 0.25, atol=3 * 0.01 + 1e-5)
    radial = np.hypot(points[:, 0] - 30.0, points[:, 1] + 4.0)  # the marker: a cylinder r 0.15 m and a skirt
    on_marker = radial < 1.0  # (r 0.325 m, z -0.35 ... -0.25 m): every hit on one of its surfaces
    assert on_marker.any()
    z = points[on_marker, 2]
    assert np.all(radial[on_marker] < 0.325 + 0.03) and np.all((z > -0.35 - 0.03) & (z < 0.575 + 0.03))
    skirt = np.abs(radial[on_marker] - 0.325) < 0.03
    assert np.all(np.abs(z[skirt] + 0.3) < 0.05 + 0.03)  # what reaches out to 0.325 m is the skirt


def test_the_scans_are_written_compactly_and_read_back(scanned):
    from usv_mujoco.sensors.lidar import load_scan

    result, out = scanned
    files = sorted((out / "lidar").glob("scan_*.npz"))
    assert len(files) == len(result.lidar.scans) == 30
    t, ranges, origin, axes = load_scan(files[-1])
    kept = result.lidar.scans[-1]
    assert t == kept[0] and ranges.shape == (16, 1875)
    np.testing.assert_array_equal(np.flatnonzero(np.isfinite(ranges)), kept[3])
    np.testing.assert_array_equal(ranges.reshape(-1)[kept[3]], kept[4])
    assert sum(f.stat().st_size for f in files) < 30 * 20_000  # the hits only (not 16 x 1875 ranges each)


def test_the_written_scenario_scans_the_same(scanned, tmp_path):
    from usv_mujoco.runs.prepare import prepare

    result, out = scanned
    again = prepare(Scenario.load(out / "scenario.toml")).run()
    for a, b in zip(result.lidar.scans, again.lidar.scans, strict=True):
        assert a[0] == b[0]
        np.testing.assert_array_equal(a[3], b[3])
        np.testing.assert_array_equal(a[4], b[4])


def test_a_rerun_into_the_same_folder_leaves_none_of_the_earlier_scans(scanned, tmp_path):
    import shutil

    from usv_mujoco.runs.outputs import write_run_outputs
    from usv_mujoco.runs.prepare import prepare

    result, out = scanned
    folder = tmp_path / "again"
    shutil.copytree(out, folder)  # 30 scans there
    shorter = prepare(Scenario(name="buoys", objects=BUOYS, lidar=True, duration=1.0, dt=0.004)).run()
    write_run_outputs(shorter, folder)
    assert len(list((folder / "lidar").glob("scan_*.npz"))) == len(shorter.lidar.scans) == 10
