"""Floating objects: VRX's buoyancy and drag of a sphere or a mesh, the trajectory follower, the animals in a run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces import floating as fl
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat, rotation_from_quat
from usv_mujoco.world.objects import CATALOGUE, Buoyancy, Follower, Shape, WorldObject
from usv_mujoco.world.scene import CYLINDER_SIDES, floating_rows, shape_mesh, with_objects

G = 9.81
IDENTITY = rotation_from_quat(1.0, 0.0, 0.0, 0.0)


def _cap(r: float, h: float) -> tuple[float, float]:
    """(volume, centroid height above the sphere's bottom) of a cap of height h, by quadrature."""
    z = np.linspace(-r, -r + min(h, 2 * r), 20001)
    area = math.pi * (r * r - z * z)
    volume = np.trapezoid(area, z)
    return float(volume), float(np.trapezoid(area * z, z) / volume + r)


@pytest.mark.parametrize("h", [0.05, 0.2, 0.35, 0.6, 0.7])
def test_sphere_cap_is_the_closed_form(h):
    r, z = 0.35, 1.0
    volume, cx, cy, cz = fl.submerged_sphere(r, 2.0, 3.0, z, z - r + h)
    want_v, want_c = _cap(r, h)
    assert volume == pytest.approx(want_v, rel=1e-6)
    assert volume == pytest.approx(math.pi * h * h * (3 * r - h) / 3, rel=1e-12)
    assert (cx, cy) == (2.0, 3.0)
    assert cz - (z - r) == pytest.approx(want_c, rel=1e-6)


def test_sphere_in_the_air_and_under_water():
    assert fl.submerged_sphere(0.3, 0.0, 0.0, 1.0, 0.69)[0] == 0.0  # its bottom at 0.7 m: above the water
    volume, _, _, cz = fl.submerged_sphere(0.3, 0.0, 0.0, -1.0, 0.0)
    assert volume == pytest.approx(4 / 3 * math.pi * 0.3**3, rel=1e-12)
    assert cz == pytest.approx(-1.0, abs=1e-12)


def test_box_mesh_upright_is_exact():
    box = Shape("box", (0.4, 0.2, 0.075))
    mesh = shape_mesh(box)
    assert mesh.shape == (12, 9)
    for level in (-0.2, -0.075, -0.03, 0.0, 0.05, 0.075, 0.3):
        depth = min(max(level + 0.075, 0.0), 0.15)
        volume, cx, cy, cz = fl.submerged_mesh(mesh, 0, 12, IDENTITY, 0.0, 0.0, 0.0, level)
        assert volume == pytest.approx(0.8 * 0.4 * depth, abs=1e-15)
        if depth > 0:
            assert cz == pytest.approx(-0.075 + depth / 2, abs=1e-12)
            assert abs(cx) < 1e-12 and abs(cy) < 1e-12


def test_tilted_box_volume_and_centroid_match_sampling():
    rng = np.random.default_rng(3)
    half = np.array([0.4, 0.2, 0.075])
    mesh = shape_mesh(Shape("box", tuple(half)))
    points = rng.uniform(-1.0, 1.0, (200_000, 3)) * half
    full = 8 * float(np.prod(half))
    for _ in range(6):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        level = rng.uniform(-0.25, 0.25)
        volume, cx, cy, cz = fl.submerged_mesh(mesh, 0, 12, rotation_from_quat(*q), 0.5, -0.2, 0.0, level)
        world = points @ quat_to_mat(q).T + [0.5, -0.2, 0.0]
        inside = world[:, 2] < level
        share = inside.mean()
        sigma = math.sqrt(share * (1 - share) / len(points)) * full
        assert abs(volume - share * full) < 4 * sigma + 1e-12
        if share > 0.05:
            np.testing.assert_allclose((cx, cy, cz), world[inside].mean(axis=0), atol=3e-3)


def test_cylinder_mesh_is_vrxs_twenty_sided_prism():
    r, half = 0.35, 0.115
    mesh = shape_mesh(Shape("cylinder", (r, half)))
    prism = CYLINDER_SIDES / 2 * r * r * math.sin(2 * math.pi / CYLINDER_SIDES) * 2 * half
    assert fl.submerged_mesh(mesh, 0, len(mesh), IDENTITY, 0.0, 0.0, 0.0, 5.0)[0] == pytest.approx(prism, rel=1e-12)
    assert fl.submerged_mesh(mesh, 0, len(mesh), IDENTITY, 0.0, 0.0, 0.0, 0.0)[0] == pytest.approx(prism / 2, rel=1e-12)


def _row(kind: str = "crocodile", **follower) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The floating arrays of one ``kind`` object at the origin (its own model: the vessel's and one object)."""
    from usv_mujoco.description.load import load_vessel

    f = Follower(**follower) if follower else None
    vessel = with_objects(load_vessel("wamv"), (WorldObject(kind, "a", (50.0, 0.0, 0.0), 0.0, f),))
    return vessel.floating


def _water(f, triangles, z=0.0, v=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0), water_speed=0.0, r=IDENTITY):
    from usv_mujoco.physics.forces.waves import calm_law

    waves = calm_law()[0]
    f[fl.F_HEIGHT] = -water_speed * 0.004  # η_prev: the water rising at water_speed
    return np.array(fl.water_wrench(f, triangles, waves, 1.0, 1.0, 0.004, r, 0.0, 0.0, z, *v, *w, 0.0, 0.0, -G))


def test_water_wrench_in_the_air_is_nothing():
    floats, triangles, _ = _row()
    assert np.all(_water(floats[0], triangles, z=0.2) == 0.0)  # the box's bottom 0.125 m above the water


def test_water_wrench_at_rest_is_the_displaced_weight():
    floats, triangles, _ = _row()
    wrench = _water(floats[0], triangles, z=0.0)
    assert wrench[2] == pytest.approx(1000.0 * 0.8 * 0.4 * 0.075 * G, rel=1e-12)
    np.testing.assert_allclose(wrench[[0, 1, 3, 4, 5]], 0.0, atol=1e-9)


def test_water_wrench_linear_drag_on_the_relative_velocity():
    floats, triangles, _ = _row()
    f = floats[0]
    partial = 20.0 * (0.8 * 0.4 * 0.075) / (0.8 * 0.4 * 0.15)  # half submerged: half the mass
    wrench = _water(f, triangles, v=(0.3, -0.2, 0.05), water_speed=0.1)
    assert wrench[0] == pytest.approx(-25.0 * partial * 0.3, rel=1e-12)
    assert wrench[1] == pytest.approx(25.0 * partial * 0.2, rel=1e-12)
    assert wrench[2] == pytest.approx(1000.0 * 0.024 * G + 25.0 * partial * (0.1 - 0.05), rel=1e-12)
    # the drag acts at the submerged centroid, 0.0375 m under the CoM: a moment about the horizontal axes
    assert wrench[4] == pytest.approx(-0.0375 * wrench[0], rel=1e-9)
    assert wrench[3] == pytest.approx(0.0375 * wrench[1], rel=1e-9)


def test_water_wrench_never_pulls_down():
    floats, triangles, _ = _row()
    wrench = _water(floats[0], triangles, v=(0.0, 0.0, 5.0))  # rising fast: the drag exceeds the buoyancy
    assert wrench[2] == 0.0


def test_water_wrench_angular_drag():
    floats, triangles, _ = _row()
    omega = (0.1, -0.2, 0.5)
    wrench = _water(floats[0], triangles, w=omega)
    partial = 10.0
    length = (0.8 + 0.4 + 0.15) / 3
    np.testing.assert_allclose(wrench[3:], -partial * 2.0 * length**2 * np.array(omega), rtol=1e-12)


def _follow(f, waypoints, x, y, yaw):
    return np.array(fl.follower_wrench(f, waypoints, rotation_from_quat(*euler_zyx_to_quat(0.0, 0.0, yaw)), x, y))


def test_follower_pushes_along_the_bow_when_aligned():
    floats, _, waypoints = _row(waypoints=((10.0, 10.0), (0.0, 0.0)), force=18.0, torque=1.5)
    wrench = _follow(floats[0], waypoints, 0.0, 0.0, math.pi / 4 + math.radians(1.9))
    yaw = math.pi / 4 + math.radians(1.9)
    np.testing.assert_allclose(wrench, [18 * math.cos(yaw), 18 * math.sin(yaw), 0, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize(("yaw", "sign"), [(0.0, 1.0), (math.pi / 2, -1.0)])
def test_follower_turns_toward_the_waypoint(yaw, sign):
    floats, _, waypoints = _row(waypoints=((10.0, 10.0), (0.0, 0.0)), force=18.0, torque=1.5)
    wrench = _follow(floats[0], waypoints, 0.0, 0.0, yaw)  # the waypoint 45° to port (yaw 0) or starboard
    np.testing.assert_allclose(wrench, [0, 0, 0, 0, 0, sign * 1.5], atol=1e-12)


def test_follower_takes_the_next_waypoint_and_loops():
    floats, _, waypoints = _row(waypoints=((0.0, 0.0), (5.0, 0.0)), force=6.0, torque=1.0)
    f = floats[0]
    assert np.all(_follow(f, waypoints, 0.3, 0.3, 0.0) == 0.0)  # within 0.5 m of the first: nothing pushed
    assert f[fl.F_WPI] == 1.0
    assert _follow(f, waypoints, 0.3, 0.0, 0.0)[0] == pytest.approx(6.0)  # then on to the second
    _follow(f, waypoints, 4.8, 0.0, 0.0)
    assert f[fl.F_WPI] == 0.0  # and round again


def test_follower_without_loop_keeps_its_last_waypoint():
    floats, _, waypoints = _row(waypoints=((0.0, 0.0), (5.0, 0.0)), loop=False)
    f = floats[0]
    _follow(f, waypoints, 0.0, 0.0, 0.0)
    _follow(f, waypoints, 5.0, 0.0, 0.0)
    assert (f[fl.F_WPI], f[fl.F_WPLEFT]) == (1.0, 1.0)
    assert _follow(f, waypoints, 0.0, 0.0, 0.0)[0] == pytest.approx(60.0)  # pushed away: back to the last one


def _animal_sim(follower=None, kind="crocodile"):
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.physics.simulation import Simulation

    vessel = with_objects(load_vessel("wamv"), (WorldObject(kind, "a", (30.0, 0.0, 0.1), 0.0, follower),))
    return Simulation(vessel, dt=0.004)


def test_an_animal_floats_at_its_draft_and_swims_at_its_terminal_speed():
    sim = _animal_sim(Follower(((200.0, 0.0),), force=18.0, torque=1.5))
    qa = int(sim._floats0[0, fl.F_QA])
    sim.advance(5000)  # 20 s
    z = sim.data.qpos[qa + 2]
    draft = 20.0 / (1000.0 * 0.8 * 0.4)  # the weight displaced: 0.0625 m of the 0.15 m box
    assert z == pytest.approx(0.075 - draft, abs=2e-4)  # the bottom at z - 0.075 m, the draft under water
    x0 = sim.data.qpos[qa]
    sim.advance(2500)
    speed = (sim.data.qpos[qa] - x0) / 10.0
    assert speed == pytest.approx(18.0 / (25.0 * 20.0 * draft / 0.15), rel=0.02)  # F = c m (V_s / V) v


def test_python_steps_equal_the_compiled_loop():
    a = _animal_sim(Follower(((35.0, 3.0), (30.0, 0.0)), force=18.0, torque=1.5))
    b = _animal_sim(Follower(((35.0, 3.0), (30.0, 0.0)), force=18.0, torque=1.5))
    for _ in range(600):
        a.step()
    b.advance(600)
    assert np.array_equal(a.data.qpos, b.data.qpos)
    assert np.array_equal(a._floats, b._floats)


def test_reset_restores_the_followers():
    sim = _animal_sim(Follower(((30.0, 0.2), (60.0, 0.0)), force=18.0, torque=1.5))
    sim.advance(3000)
    assert sim._floats[0, fl.F_WPI] == 1.0  # the first waypoint, 0.2 m off, reached
    sim.reset()
    assert np.array_equal(sim._floats, sim._floats0)


def test_floating_rows_of_each_kind():
    from usv_mujoco.description.load import load_vessel

    objects = tuple(WorldObject(k, k, (10.0 * i, 40.0, 0.0)) for i, k in enumerate(("crocodile", "platypus",
                                                                                      "turtle")))  # fmt: skip
    vessel = with_objects(load_vessel("wamv"), objects)
    floats, triangles, waypoints = floating_rows(vessel.model, objects)
    assert [int(s) for s in floats[:, fl.F_SHAPE]] == [fl.SHAPE_MESH, fl.SHAPE_MESH, fl.SHAPE_SPHERE]
    assert floats[2, fl.F_VOLUME] == pytest.approx(4 / 3 * math.pi * 0.35**3)
    assert floats[2, fl.F_OFF_Z] == 0.2 and floats[2, fl.F_LENGTH] == pytest.approx(0.7)
    assert triangles.shape == (24, 9) and waypoints.shape == (0, 2)
    assert vessel.model.nq == 7 + 3 * 7  # a free joint each, after the vessel's


def test_static_kinds_refuse_a_follower():
    with pytest.raises(UsvError, match="fixed where it is placed"):
        WorldObject("mb_round_buoy_orange", "b", (0.0, 0.0, 0.0), 0.0, Follower(((1.0, 1.0),)))
    with pytest.raises(UsvError, match="waypoints"):
        Follower(())
    with pytest.raises(UsvError, match="force"):
        Follower(((1.0, 1.0),), force=-1.0)
    assert CATALOGUE["turtle"].buoyancy == Buoyancy(Shape("sphere", (0.35,), (0.0, 0.0, 0.2)))


def test_a_scenario_file_keeps_the_followers_and_buoyancy(tmp_path):
    from usv_mujoco.runs.scenario import Scenario
    from usv_mujoco.runs.scenario_file import scenario_toml

    objects = (WorldObject("platypus", "p", (5.0, 6.0, 0.0), 0.0, Follower(((5.0, 9.0), (5.0, 6.0)), 6.0, 1.0),
                           Buoyancy(Shape("sphere", (0.35,), (0.0, 0.0, 0.2)))),)  # fmt: skip
    sc = Scenario(duration=1.0, objects=objects)
    path = tmp_path / "s.toml"
    path.write_text(scenario_toml(sc))
    assert Scenario.load(path).objects == objects


def test_the_follower_pushes_at_the_body_origin():
    floats, _, waypoints = _row("pinger", waypoints=((100.0, 0.0),), force=350.0, torque=1.5)
    f = floats[0]
    assert f[fl.F_COM_Z] == -0.3
    wrench = _follow(f, waypoints, 0.0, 0.0, 0.0)
    # 350 N along the bow, 0.3 m above the CoM: a bow-down moment of 105 N m (about +y)
    np.testing.assert_allclose(wrench, [350.0, 0.0, 0.0, 0.0, 105.0, 0.0], atol=1e-9)
