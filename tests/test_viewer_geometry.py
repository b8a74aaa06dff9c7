"""Tests of usv_mujoco.viewer.geometry: MJCF visual geoms → trimesh meshes, water grid.

Expected sizes and poses are recomputed from the MJCF text (and the mesh
files it names) with independent formulas, never pasted numbers: a mesh's
body-frame bounding box must equal the bounding box of the primitive / the
file's vertices placed by the geom's ``pos`` and ``quat`` attributes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh

from usv_mujoco.description.load import load_vessel
from usv_mujoco.models import MODELS_DIR
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment, Waves
from usv_mujoco.viewer.geometry import VISUAL_GROUP, WaterGrid, visual_geom_ids, visual_meshes

WAMV_XML = MODELS_DIR / "wamv" / "wamv.xml"

# tessellation: a 32-gon's inscribed radius is r cos(pi/32); icospheres are a little inside too
TESSELLATION = 1.0 - math.cos(math.pi / 32)


# ------------------------------------------------------------ independent reference
def quat_matrix(q) -> np.ndarray:
    """Rotation matrix of a (w, x, y, z) quaternion (normalised, as MuJoCo does)."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def floats(text: str | None, default) -> np.ndarray:
    return np.array([float(v) for v in text.split()]) if text else np.asarray(default, dtype=float)


def primitive_half_extents(kind: str, size: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Half-extents along body x, y, z of a primitive rotated by ``rot`` (MuJoCo size conventions)."""
    axis = rot[:, 2]  # cylinders and capsules lie along the geom's z
    if kind == "box":
        return np.abs(rot) @ size[:3]
    if kind == "plane":
        return np.abs(rot[:, :2]) @ size[:2]
    if kind == "sphere":
        return np.full(3, size[0])
    if kind == "ellipsoid":
        return np.sqrt((rot * size[:3]) ** 2 @ np.ones(3))
    r, h = size[0], size[1]
    if kind == "cylinder":
        return h * np.abs(axis) + r * np.sqrt(np.clip(1 - axis**2, 0, 1))
    if kind == "capsule":
        return h * np.abs(axis) + r
    raise AssertionError(kind)


def visual_class_names(root: ET.Element) -> set[str]:
    """Default classes whose geom default puts geoms in the visual group."""
    out = set()
    for d in root.iter("default"):
        g = d.find("geom")
        if d.get("class") and g is not None and g.get("group") == str(VISUAL_GROUP):
            out.add(d.get("class"))
    return out


def expected_bounds_from_xml(geom: ET.Element, mesh_files: dict[str, Path], inline_meshes: dict[str, np.ndarray]):
    pos = floats(geom.get("pos"), [0, 0, 0])
    rot = quat_matrix(floats(geom.get("quat"), [1, 0, 0, 0]))
    kind = geom.get("type", "sphere")
    if kind == "mesh":
        name = geom.get("mesh")
        verts = inline_meshes[name] if name in inline_meshes else trimesh.load(mesh_files[name], force="mesh").vertices
        placed = np.asarray(verts) @ rot.T + pos
        return placed.min(axis=0), placed.max(axis=0), 1e-5
    size = floats(geom.get("size"), [0, 0, 0])
    half = primitive_half_extents(kind, size, rot)
    tol = 1e-6 if kind in ("box", "plane") else TESSELLATION * float(np.max(size[:3])) + 1e-6
    return pos - half, pos + half, tol


# ------------------------------------------------------------------------- WAM-V
@pytest.fixture(scope="module")
def wamv_model() -> mujoco.MjModel:
    return load_vessel("wamv").model


@pytest.fixture(scope="module")
def wamv_xml() -> ET.Element:
    return ET.parse(WAMV_XML).getroot()


def test_every_visual_geom_of_the_wamv_becomes_one_mesh(wamv_model, wamv_xml):
    classes = visual_class_names(wamv_xml)
    geoms = list(wamv_xml.find("worldbody").iter("geom"))
    in_xml = [g.get("name") for g in geoms if g.get("class") in classes or g.get("group") == "2"]
    meshes = visual_meshes(wamv_model)
    assert [m.name for m in meshes] == in_xml
    assert len(meshes) == len(visual_geom_ids(wamv_model)) > 0
    collision = {g.get("name") for g in geoms if g.get("class") not in classes}
    assert collision and not collision & {m.name for m in meshes}
    # the scene's water plane (group 1, world body) is not part of the vessel
    assert "water" not in {m.name for m in meshes}


def test_wamv_meshes_have_the_mjcf_size_and_pose(wamv_model, wamv_xml):
    classes = visual_class_names(wamv_xml)
    mesh_files = {m.get("name"): WAMV_XML.parent / m.get("file") for m in wamv_xml.iter("mesh")}
    by_name = {m.name: m for m in visual_meshes(wamv_model)}
    kinds = set()
    for geom in wamv_xml.find("worldbody").iter("geom"):
        if geom.get("class") not in classes:
            continue
        got = by_name[geom.get("name")]
        lo, hi, tol = expected_bounds_from_xml(geom, mesh_files, {})
        np.testing.assert_allclose(got.mesh.bounds[0], lo, atol=tol, err_msg=got.name)
        np.testing.assert_allclose(got.mesh.bounds[1], hi, atol=tol, err_msg=got.name)
        assert got.body_name == "hull"
        assert got.geom_type == geom.get("type")
        kinds.add(got.geom_type)
    assert {"mesh", "box", "cylinder"} <= kinds


def test_mesh_geoms_undo_mujocos_recentring(wamv_model, wamv_xml):
    """MuJoCo stores mesh vertices re-centred with a compensating geom pose; the output undoes it."""
    mesh_files = {m.get("name"): WAMV_XML.parent / m.get("file") for m in wamv_xml.iter("mesh")}
    by_name = {m.name: m for m in visual_meshes(wamv_model)}
    checked = 0
    for geom in wamv_xml.find("worldbody").iter("geom"):
        if geom.get("type") != "mesh" or geom.get("name") not in by_name:
            continue
        got = by_name[geom.get("name")]
        mesh_id = int(wamv_model.geom_dataid[got.geom_id])
        va = int(wamv_model.mesh_vertadr[mesh_id])
        stored = wamv_model.mesh_vert[va : va + int(wamv_model.mesh_vertnum[mesh_id])]
        raw = trimesh.load(mesh_files[geom.get("mesh")], force="mesh").vertices
        assert not np.allclose(stored.min(axis=0), raw.min(axis=0), atol=1e-3)  # MuJoCo moved them
        lo, hi, tol = expected_bounds_from_xml(geom, mesh_files, {})
        np.testing.assert_allclose(got.mesh.bounds, [lo, hi], atol=tol)
        checked += 1
    assert checked >= 2


def test_colours_are_the_geom_rgba(wamv_model):
    for m in visual_meshes(wamv_model):
        np.testing.assert_allclose(m.rgba, wamv_model.geom_rgba[m.geom_id])
        assert m.rgb255 == tuple(int(round(255 * c)) for c in wamv_model.geom_rgba[m.geom_id][:3])


# ------------------------------------------------------- every type, off-centre body
SYNTHETIC = """
<mujoco>
  <asset>
    <mesh name="wedge" vertex="1 2 3  2.5 2 3  1 3.2 3  1 2 4.1  2.5 3.2 4.1"/>
    <material name="red" rgba="0.9 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <body name="boat" pos="1 -2 0.5" quat="0.9 0.1 0.3 0.2">
      <freejoint/>
      <geom name="box" type="box" size="0.3 0.2 0.1" pos="0.5 0.1 -0.2" quat="0.8 0.3 -0.2 0.4" group="2" mass="1"/>
      <geom name="cyl" type="cylinder" size="0.1 0.4" pos="-0.3 0.2 0.1" quat="0.7 0.7 0.1 0" group="2" mass="1"/>
      <geom name="ball" type="sphere" size="0.15" pos="0 0 0.3" group="2" mass="1"/>
      <geom name="pill" type="capsule" size="0.05 0.2" pos="0.2 -0.3 0" quat="0.5 0.5 0.5 0.5" group="2" mass="1"/>
      <geom name="egg" type="ellipsoid" size="0.1 0.2 0.3" pos="0.1 0.1 0.1" quat="0.9 0 0.4 0.1" group="2" mass="1"/>
      <geom name="wedge" type="mesh" mesh="wedge" pos="0.2 0.1 0" quat="0.6 0.2 0.7 0.1" group="2" mass="1"/>
      <geom name="painted" type="box" size="0.1 0.1 0.1" material="red" group="2" mass="1"/>
      <geom name="collider" type="box" size="1 1 1" group="3" mass="1"/>
      <body name="mast" pos="0 0 1">
        <joint type="hinge"/>
        <geom name="pole" type="cylinder" size="0.02 0.5" group="2" mass="1"/>
      </body>
    </body>
    <geom name="sea" type="plane" size="0 0 1" group="2"/>
    <geom name="pad" type="plane" size="0.4 0.3 0.1" pos="3 1 -0.5" quat="0.95 0.2 0 0.1" group="2"/>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def synthetic():
    return mujoco.MjModel.from_xml_string(SYNTHETIC), ET.fromstring(SYNTHETIC)


def test_every_geom_type_has_its_mjcf_size_and_pose(synthetic):
    model, root = synthetic
    inline = {m.get("name"): floats(m.get("vertex"), []).reshape(-1, 3) for m in root.iter("mesh")}
    by_name = {m.name: m for m in visual_meshes(model)}
    for geom in root.find("worldbody").iter("geom"):
        name = geom.get("name")
        if geom.get("group") != "2" or name == "sea":
            continue
        lo, hi, tol = expected_bounds_from_xml(geom, {}, inline)
        got = by_name[name].mesh.bounds
        np.testing.assert_allclose(got[0], lo, atol=tol, err_msg=name)
        np.testing.assert_allclose(got[1], hi, atol=tol, err_msg=name)
    assert {m.geom_type for m in by_name.values()} == {
        "box",
        "cylinder",
        "sphere",
        "capsule",
        "ellipsoid",
        "plane",
        "mesh",
    }


def test_meshes_stay_in_their_own_body_frame_and_group(synthetic):
    model, _ = synthetic
    meshes = {m.name: m for m in visual_meshes(model)}
    assert "collider" not in meshes  # collision group
    assert "sea" not in meshes  # infinite plane: no finite surface
    assert meshes["pole"].body_name == "mast" and meshes["box"].body_name == "boat"
    assert meshes["pad"].body_name == "world"
    assert meshes["pole"].body_id == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "mast")


def test_material_colour_replaces_the_default_rgba(synthetic):
    model, root = synthetic
    meshes = {m.name: m for m in visual_meshes(model)}
    red = next(m for m in root.iter("material") if m.get("name") == "red")
    np.testing.assert_allclose(meshes["painted"].rgba, floats(red.get("rgba"), []))
    np.testing.assert_allclose(meshes["box"].rgba, model.geom_rgba[meshes["box"].geom_id])


def test_triangles_are_closed_surfaces(synthetic):
    model, _ = synthetic
    for m in visual_meshes(model):
        if m.geom_type in ("box", "cylinder", "sphere", "capsule", "ellipsoid"):
            assert m.mesh.is_watertight, m.name
            assert m.mesh.volume > 0, m.name


# ------------------------------------------------------------------ water surface
def test_water_grid_heights_are_the_simulations_elevation():
    sim = Simulation("wamv", Environment(waves=Waves(period=4.0, gain=1.5, direction=0.5, ramp_time=0.0)))
    for _ in range(10):
        sim.step()
    grid = WaterGrid(size=20.0, n=21)
    centre = grid.centre(3.3, -7.6)
    verts = grid.vertices(sim.elevation, centre, sim.time, water_level=0.25)
    xs, ys = verts[:, 0] + centre[0], verts[:, 1] + centre[1]
    expected = 0.25 + np.array([sim.elevation(float(x), float(y), sim.time) for x, y in zip(xs, ys)])
    np.testing.assert_allclose(verts[:, 2], expected, atol=1e-5)
    assert np.ptp(verts[:, 2]) > 0.05  # there are waves to see


def test_water_grid_follows_in_whole_cells_and_faces_up():
    grid = WaterGrid(size=10.0, n=11, far=0.0)
    assert grid.centre(2.4, -3.6) == pytest.approx((2.0, -4.0))
    verts = grid.vertices(lambda x, y, t: np.zeros_like(x), (0.0, 0.0), 0.0)
    mesh = trimesh.Trimesh(vertices=verts, faces=grid.faces, process=False)
    assert len(verts) == grid.n**2 and len(grid.faces) == 2 * (grid.n - 1) ** 2
    assert mesh.area == pytest.approx(grid.size**2)
    assert np.all(mesh.face_normals[:, 2] > 0.99)
    np.testing.assert_allclose(mesh.bounds, [[-5, -5, 0], [5, 5, 0]])


def test_water_grid_skirt_reaches_the_horizon_in_one_surface():
    grid = WaterGrid(size=10.0, n=11, far=100.0)
    verts = grid.vertices(lambda x, y, t: 0.1 * np.cos(x) * np.sin(y), (3.0, 4.0), 0.0)
    mesh = trimesh.Trimesh(vertices=verts, faces=grid.faces, process=False)
    assert len(verts) == (grid.n + 2) ** 2 and grid.half_width == 100.0
    assert mesh.area == pytest.approx(200.0**2, rel=1e-3)
    assert np.all(mesh.face_normals[:, 2] > 0.9)
    assert mesh.is_winding_consistent and len(mesh.outline().entities) == 1  # one sheet, one border
    fine = np.all(np.abs(verts[:, :2]) <= 5.0 + 1e-9, axis=1)
    assert fine.sum() == grid.n**2


def test_water_grid_rejects_bad_sizes():
    with pytest.raises(ValueError, match="size must be > 0"):
        WaterGrid(size=0.0)
    with pytest.raises(ValueError, match="n >= 2"):
        WaterGrid(n=1)
