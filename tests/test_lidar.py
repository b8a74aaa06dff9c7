"""The 3D lidar and the objects it sees: ranges to a wall and to a sphere at known poses against the geometry
(exact without noise, within 3 σ with it), water and hull never hit, the noise's statistics, VRX's fan."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from usv_mujoco.description.load import load_vessel
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.sensors.lidar import VRX2_LIDAR, VRX2_LIDAR_32, Lidar, LidarSpec
from usv_mujoco.world.objects import CATALOGUE, ObjectKind, Shape, WorldObject
from usv_mujoco.world.scene import OBJECT_GROUP, with_objects

WALL = ObjectKind("wall", (Shape("box", (0.5, 6.0, 3.0)),), (0.5, 0.5, 0.5, 1.0), 1000.0)
BALL = ObjectKind("ball", (Shape("sphere", (1.5,)),), (1.0, 0.0, 0.0, 1.0), 10.0)


@pytest.fixture(scope="module")
def wamv():
    return load_vessel("wamv")


def posed(vessel, objects, position, rpy):
    """The model with ``objects`` and a data with the hull at ``position`` [m], attitude ``rpy`` [rad]."""
    model = with_objects(vessel, objects).model
    data = mujoco.MjData(model)
    data.qpos[0:3] = position
    data.qpos[3:7] = euler_zyx_to_quat(*rpy)
    mujoco.mj_forward(model, data)
    return model, data


def world_rays(lidar: Lidar, data) -> tuple[np.ndarray, np.ndarray]:
    origin, axes = lidar.origin_and_axes(data.qpos)
    return origin, lidar.spec.directions().reshape(-1, 3) @ axes.T


POSES = [((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), ((1.0, -2.0, 0.1), (0.04, -0.03, 0.35))]


@pytest.mark.parametrize(("position", "rpy"), POSES)
def test_ranges_to_a_wall_are_the_distance_to_its_face_along_each_ray(wamv, position, rpy):
    """A wall (a box 1 m thick, 12 m wide, 6 m high) 20 m east: every ray towards its face reads the distance
    to the plane x = 19.5 along the ray, and no other ray reads anything."""
    model, data = posed(wamv, [WorldObject(WALL, "wall", (20.0, 0.0, 0.0))], position, rpy)
    lidar = Lidar(VRX2_LIDAR, np.random.default_rng(3))
    ranges = lidar.true_ranges(model, data).reshape(-1)
    origin, rays = world_rays(lidar, data)
    t = (19.5 - origin[0]) / np.where(rays[:, 0] > 0, rays[:, 0], np.nan)
    hit = origin + t[:, None] * rays
    on_face = (rays[:, 0] > 0) & (np.abs(hit[:, 1]) < 6.0 - 1e-6) & (np.abs(hit[:, 2]) < 3.0 - 1e-6)
    assert on_face.sum() > 100
    np.testing.assert_allclose(ranges[on_face], t[on_face], rtol=0, atol=1e-9)
    clear = (rays[:, 0] <= 0) | (np.abs(hit[:, 1]) > 6.0 + 0.5) | (np.abs(hit[:, 2]) > 3.0 + 0.5)
    assert np.all(np.isinf(ranges[clear]))  # nothing else: neither the water nor the hull
    noisy = lidar.scan(model, data).reshape(-1)
    assert np.mean(np.abs(noisy[on_face] - t[on_face]) < 3 * 0.01) > 0.99  # within 3 σ (99.7 % of them)
    assert np.all(np.isinf(noisy[clear]))


def test_ranges_to_a_sphere_are_the_nearest_root_along_each_ray(wamv):
    centre = np.array([-8.0, 6.0, 1.0])
    model, data = posed(wamv, [WorldObject(BALL, "ball", tuple(centre))], (0.5, 0.3, 0.0), (0.0, 0.02, -0.4))
    lidar = Lidar(VRX2_LIDAR_32, np.random.default_rng(4))
    ranges = lidar.true_ranges(model, data).reshape(-1)
    origin, rays = world_rays(lidar, data)
    oc = origin - centre
    b = rays @ oc
    disc = b * b - (oc @ oc - 1.5**2)
    meets = disc > 1e-6
    t = -b - np.sqrt(np.where(meets, disc, 0.0))
    meets &= t > 0
    assert meets.sum() > 50
    np.testing.assert_allclose(ranges[meets], t[meets], rtol=0, atol=1e-9)
    assert np.all(np.isinf(ranges[~meets & (disc < -1e-3)]))
    noise = lidar.scan(model, data).reshape(-1)[meets] - t[meets]
    assert abs(noise.mean()) < 3 * 0.01 / math.sqrt(noise.size)
    assert noise.std(ddof=1) == pytest.approx(0.01, abs=3 * 0.01 / math.sqrt(2 * noise.size))


def test_nothing_is_hit_in_open_water_and_out_of_range_reads_infinity(wamv):
    model, data = posed(wamv, [], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert np.all(np.isinf(Lidar(VRX2_LIDAR).scan(model, data)))  # the water plane and the hull are not seen
    far = [WorldObject(WALL, "far", (150.0, 0.0, 0.0))]
    model, data = posed(wamv, far, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert np.all(np.isinf(Lidar(VRX2_LIDAR).true_ranges(model, data)))  # beyond 130 m
    near = Lidar(LidarSpec(range=(0.1, 200.0), stddev=0.0)).true_ranges(model, data)
    nearest = (149.5 - 0.7) / math.cos(math.radians(1.0))  # straight ahead on the ±1° beams
    assert np.min(near) == pytest.approx(nearest, abs=1e-6)


def test_vrx_fan_and_the_points_of_a_scan(wamv):
    d = VRX2_LIDAR.directions()
    assert d.shape == (16, 1875, 3)
    elevation = np.degrees(np.arcsin(d[:, 0, 2]))
    np.testing.assert_allclose(np.diff(elevation), 2.0, atol=1e-9)  # 2° apart, -15 ... +15
    azimuth = np.arctan2(d[0, :, 1], d[0, :, 0])
    assert azimuth[0] == pytest.approx(-math.pi) and abs(abs(azimuth[-1]) - math.pi) < 1e-9  # both ends
    model, data = posed(wamv, [WorldObject(WALL, "wall", (20.0, 0.0, 0.0))], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    lidar = Lidar(LidarSpec(stddev=0.0))
    points = lidar.points(lidar.scan(model, data))
    origin, axes = lidar.origin_and_axes(data.qpos)
    world = points @ axes.T + origin
    np.testing.assert_allclose(world[:, 0], 19.5, atol=1e-9)  # every point on the wall's face
    assert quat_to_mat(data.qpos[3:7]) == pytest.approx(np.eye(3))


def test_the_catalogue_and_bad_specs_in_words(wamv):
    assert CATALOGUE["mb_round_buoy_black"].shapes[0].size == (0.25,) and CATALOGUE["mb_marker_buoy_red"].mass == 20
    with pytest.raises(UsvError, match="unknown kind 'mb_kayak'"):
        WorldObject("mb_kayak", "k", (0.0, 0.0, 0.0))
    with pytest.raises(UsvError, match="two objects are named 'a'"):
        with_objects(wamv, [WorldObject(BALL, "a", (1.0, 0.0, 0.0)), WorldObject(BALL, "a", (2.0, 0.0, 0.0))])
    assert with_objects(wamv, []) is wamv
    bad = [({"rate": 0.0}, "rate must be in"), ({"beams": 0}, "beams must be an integer"),
           ({"range": (5.0, 1.0)}, "range must be"), ({"stddev": -1.0}, "stddev must be")]  # fmt: skip
    for kwargs, message in bad:
        with pytest.raises(UsvError, match=message):
            LidarSpec(**kwargs)


def test_a_single_beam_lies_midway_and_the_range_limits_are_inclusive():
    from usv_mujoco.sensors.lidar import fan, hits_to_ranges

    flat = fan((math.radians(-4.0), math.radians(10.0)), 1, (-1.0, 1.0), 3)  # one beam: at +3°
    assert flat.shape == (1, 3, 3)
    np.testing.assert_allclose(np.degrees(np.arcsin(flat[0, :, 2])), 3.0)
    np.testing.assert_allclose(np.arctan2(flat[0, :, 1], flat[0, :, 0]) / np.cos(0.0), [-1.0, 0.0, 1.0], atol=1e-12)
    ranges = hits_to_ranges(np.array([0.1, 130.0, 0.0999, 130.001, 5.0, 5.0, -1.0]),
                            np.array([0, 0, 0, 0, -1, 3, -1], dtype=np.int32), 0.1, 130.0)  # fmt: skip
    np.testing.assert_array_equal(ranges, [0.1, 130.0, math.inf, math.inf, math.inf, 5.0, math.inf])


def test_the_lidar_is_read_from_the_description(tmp_path):
    import dataclasses
    import xml.etree.ElementTree as ET

    from conftest import SHARED, VRX_ENTRY, VRX_LINES

    from usv_mujoco.description.convert import convert_description
    from usv_mujoco.description.sensor_mounts import parse_sensors
    from usv_mujoco.errors import DescriptionError
    from usv_mujoco.sensors.lidar import lidar_spec
    from usv_mujoco.sensors.models import specs_from_mounts

    ours = load_vessel("wamv").params.sensors
    assert lidar_spec(ours) == VRX2_LIDAR  # our WAM-V declares VRX 2's
    assert "lidar" not in [s.kind for s in specs_from_mounts(ours)]  # a plain run does not scan
    source = SHARED / "vrx_wamv" / VRX_LINES["vrx2"] / VRX_ENTRY
    if source.is_file():
        vrx2 = convert_description(source, tmp_path / "wamv.xml", args={"lidar_enabled": "true"}).params.sensors
        assert lidar_spec(vrx2) == dataclasses.replace(VRX2_LIDAR, position=(0.7, -0.3, 1.8))  # its y = -0.3 mount
    block = ('<robot name="r"><link name="base_link"/><gazebo reference="base_link"><sensor type="gpu_lidar" '
             'name="l"><update_rate>5</update_rate><pose>1 0 2 0 0 0</pose><ray><scan><horizontal><samples>1093'
             '</samples><resolution>2</resolution><min_angle>-3.14159</min_angle><max_angle>3.14159</max_angle>'
             '</horizontal><vertical><samples>32</samples><min_angle>-0.186</min_angle><max_angle>0.54</max_angle>'
             '</vertical></scan><range><min>0.5</min><max>100</max></range><noise type="gaussian"><stddev>0.02'
             '</stddev></noise></ray></sensor></gazebo></robot>')  # fmt: skip
    (mount,) = parse_sensors(ET.fromstring(block), lambda link: np.eye(4), "base_link")
    spec = lidar_spec((mount,))
    assert (spec.rate, spec.beams, spec.samples, spec.range, spec.stddev) == (5.0, 32, 2186, (0.5, 100.0), 0.02)
    assert spec.vertical == (-0.186, 0.54) and spec.position == (1.0, 0.0, 2.0)
    with pytest.raises(DescriptionError, match="no <scan><horizontal> block"):
        parse_sensors(ET.fromstring(block.replace("horizontal>", "wide>")), lambda link: np.eye(4), "base_link")


def test_a_scenario_chooses_vrx2s_32_beam_lidar(tmp_path):
    from usv_mujoco.errors import UsvError
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.runs.scenario import Scenario
    from usv_mujoco.sensors.lidar import lidar_spec
    from usv_mujoco.world.objects import WorldObject

    buoy = WorldObject("mb_round_buoy_orange", "b", (10.0, 0.0, 0.0))
    result = prepare(Scenario(duration=0.1, objects=(buoy,), lidar=True, lidar_beams=32)).run()
    spec = result.lidar.lidar.spec
    assert (spec.beams, spec.samples, spec.vertical) == (32, 2187, (-0.186, 0.54))
    assert spec.position == lidar_spec(result.simulation.params.sensors).position  # at the description's mount
    assert result.lidar.scans[0][3].max() < 32 * 2187
    path = tmp_path / "s.toml"
    path.write_text(result.scenario.to_toml())  # the written scenario keeps the choice
    assert Scenario.load(path).lidar_beams == 32
    with pytest.raises(UsvError, match="16 or 32"):
        Scenario(lidar=True, lidar_beams=24)
    with pytest.raises(UsvError, match="needs lidar = true"):
        Scenario(lidar_beams=32)


def full_fan(lidar: Lidar, model, data) -> np.ndarray:
    """The ranges of every ray of the fan cast (what a scan was before only the candidates were cast)."""
    from usv_mujoco.sensors.lidar import hits_to_ranges

    origin, axes = lidar.origin_and_axes(data.qpos)
    world = np.ascontiguousarray(lidar.directions @ axes.T).reshape(-1)
    geom, dist = np.zeros(len(lidar.directions), np.int32), np.zeros(len(lidar.directions))
    groups = np.zeros(6, np.uint8)
    groups[OBJECT_GROUP] = 1
    mujoco.mj_multiRay(model, data, origin, world, groups, True, -1, geom, dist, None, len(dist), lidar.spec.range[1])
    return hits_to_ranges(dist, geom, *lidar.spec.range).reshape(lidar.spec.beams, lidar.spec.samples)


@pytest.mark.parametrize("task", ["follow-path", "scan-dock-deliver"])
def test_casting_only_the_candidate_rays_gives_the_whole_fans_scan_bit_for_bit(wamv, task):
    """Random poses near the objects (some inside a bounding sphere), turned and heeled: the scan of the
    candidate rays equals the whole fan cast, and far fewer rays are cast than the fan has."""
    from usv_mujoco.tasks.task import load_task

    objects = load_task(task).run_scenario(0).objects
    model = with_objects(wamv, objects).model
    data = mujoco.MjData(model)
    lidar = Lidar(VRX2_LIDAR)
    rng = np.random.default_rng(5)
    centres = np.array([o.position for o in objects])
    cast, hits = [], []
    for k in range(25):
        near = centres[rng.integers(len(centres))]
        data.qpos[:3] = near + (rng.normal(0.0, 0.4, 3) if k % 5 == 0 else rng.normal(0.0, [15.0, 15.0, 0.5]))
        data.qpos[3:7] = euler_zyx_to_quat(rng.normal(0.0, 0.4), rng.normal(0.0, 0.4), rng.uniform(-math.pi, math.pi))
        mujoco.mj_forward(model, data)
        full = full_fan(lidar, model, data)
        assert np.array_equal(lidar.true_ranges(model, data), full), k
        cast.append(lidar.rays_cast)
        hits.append(np.count_nonzero(np.isfinite(full)))
    assert sum(h > 0 for h in hits) >= 15  # objects were hit
    assert np.median(cast) < 0.2 * lidar.directions.shape[0]


def test_the_candidate_rays_hold_every_ray_within_a_spheres_cone_and_few_others():
    """Against the cone test done ray by ray: every ray within the cone of a sphere is a candidate (spheres
    ahead, astern across the ±π seam, overhead, and one around the origin: every ray), and at 30 m a 1 m sphere
    makes a few dozen candidates of the fan's 30,000."""
    from usv_mujoco.sensors.lidar import fan_candidates

    spec = VRX2_LIDAR
    directions = spec.directions()
    azimuths = spec.azimuths()
    out = np.zeros((spec.beams, spec.samples), dtype=np.bool_)

    def candidates(centre, radius):
        fan_candidates(np.array([centre], dtype=float), np.array([radius]), spec.elevations(), azimuths[0],
                       azimuths[1] - azimuths[0], out)  # fmt: skip
        return out.copy()

    e8 = spec.elevations()[8]  # a far sphere on one beam: its cone meets no other, so no neighbour covers it
    far = (60.0 * math.cos(e8) * math.cos(0.7), 60.0 * math.cos(e8) * math.sin(0.7), 60.0 * math.sin(e8))
    for centre, radius in [((30.0, 2.0, 1.0), 1.0), ((-20.0, 0.05, -3.0), 0.8), ((-20.0, -0.05, 4.0), 2.5),
                           ((0.3, -0.2, 6.0), 1.5), ((5.0, 5.0, 0.0), 0.2), (far, 0.3)]:  # fmt: skip
        c = np.array(centre)
        within = directions @ (c / np.linalg.norm(c)) >= math.cos(math.asin(radius / np.linalg.norm(c)))
        marked = candidates(centre, radius)
        assert np.all(marked[within]), centre
        assert marked.sum() < 0.05 * marked.size, centre
    assert 10 <= candidates((30.0, 2.0, 1.0), 1.0).sum() <= 100
    assert candidates((0.2, 0.0, 0.0), 0.5).all()  # the origin inside the sphere: every ray
    assert candidates((30.0, 0.0, 0.0), 0.0).all()  # no bounding radius (a plane): every ray


def test_a_fan_up_to_the_zenith_marks_every_ray_of_the_beam_at_the_pole():
    """A fan whose beams reach ±90°: the rays of the zenith beam all point up (one direction, every azimuth), so
    a sphere overhead makes all of them candidates, and those of the beams within its cone."""
    from usv_mujoco.sensors.lidar import fan_candidates

    spec = LidarSpec(beams=19, vertical=(-math.pi / 2, math.pi / 2), samples=36)
    azimuths = spec.azimuths()
    out = np.zeros((spec.beams, spec.samples), dtype=np.bool_)
    centre = np.array([0.5, 0.0, 10.0])
    fan_candidates(centre[None, :], np.array([1.0]), spec.elevations(), azimuths[0], azimuths[1] - azimuths[0], out)
    within = spec.directions() @ (centre / np.linalg.norm(centre)) >= math.cos(math.asin(1.0 / np.linalg.norm(centre)))
    assert within[-1].all() and np.all(out[within]) and out[-1].all()
    assert not out[: spec.beams // 2].any()  # nothing below the horizon
