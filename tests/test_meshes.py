"""Mesh loading (Collada units and up axis, URDF scale) and byte-stable STL output."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.description.meshes import (
    STL_HEADER,
    binary_stl_bytes,
    collada_unit_and_up,
    load_mesh,
    up_axis_rotation,
    write_binary_stl,
)
from usv_mujoco.errors import DescriptionError

#: Unit cube corners and outward-wound triangles.
CUBE_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
CUBE_F = np.array(
    [
        [0, 1, 3], [0, 3, 2],  # x = 0
        [4, 6, 7], [4, 7, 5],  # x = 1
        [0, 4, 5], [0, 5, 1],  # y = 0
        [2, 3, 7], [2, 7, 6],  # y = 1
        [0, 2, 6], [0, 6, 4],  # z = 0
        [1, 5, 7], [1, 7, 3],  # z = 1
    ]
)  # fmt: skip


def signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    """Divergence theorem: positive for a closed mesh with outward normals."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def write_dae(
    path: Path,
    size: tuple[float, float, float],
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
    meter: float | None = None,
    up: str | None = None,
) -> None:
    """A one-box Collada file: box ``size`` (file units), its node translated by ``offset``."""
    v = CUBE_V * np.asarray(size)
    asset = ""
    if meter is not None or up is not None:
        asset = "<asset>"
        if meter is not None:
            asset += f'<unit name="u" meter="{meter}"/>'
        if up is not None:
            asset += f"<up_axis>{up}</up_axis>"
        asset += "</asset>"
    ox, oy, oz = offset
    positions = " ".join(f"{c:g}" for c in v.ravel())
    path.write_text(
        f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  {asset}
  <library_geometries>
    <geometry id="box-mesh" name="box"><mesh>
      <source id="box-pos">
        <float_array id="box-pos-array" count="{v.size}">{positions}</float_array>
        <technique_common><accessor source="#box-pos-array" count="{len(v)}" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common>
      </source>
      <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
      <triangles count="{len(CUBE_F)}"><input semantic="VERTEX" source="#box-vtx" offset="0"/>
        <p>{" ".join(str(i) for i in CUBE_F.ravel())}</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene" name="Scene">
    <node id="box" name="box"><matrix>1 0 0 {ox} 0 1 0 {oy} 0 0 1 {oz} 0 0 0 1</matrix>
      <instance_geometry url="#box-mesh"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
"""
    )


def bounds(v: np.ndarray) -> np.ndarray:
    return np.array([v.min(axis=0), v.max(axis=0)])


@pytest.fixture
def cm_yup_dae(tmp_path: Path) -> Path:
    """Box 100 × 200 × 300 cm translated by (50, 0, 0) cm, declared in centimetres, Y_UP."""
    path = tmp_path / "box_cm_yup.dae"
    write_dae(path, (100, 200, 300), offset=(50, 0, 0), meter=0.01, up="Y_UP")
    return path


def test_collada_unit_and_up_read_from_asset(cm_yup_dae: Path, tmp_path: Path) -> None:
    assert collada_unit_and_up(cm_yup_dae) == (0.01, "Y_UP")
    plain = tmp_path / "plain.dae"
    write_dae(plain, (1, 1, 1))
    assert collada_unit_and_up(plain) == (1.0, "Y_UP")  # Collada's defaults


def test_collada_unit_is_applied_after_node_transforms(cm_yup_dae: Path) -> None:
    v, f = load_mesh(cm_yup_dae)
    # metres: x from 0.5 to 1.5, y 0..2, z 0..3 (up axis ignored by default, like Gazebo and RViz)
    np.testing.assert_allclose(bounds(v), [[0.5, 0, 0], [1.5, 2, 3]], atol=1e-12)
    assert len(f) == 12


def test_collada_up_axis_rotation_on_request(cm_yup_dae: Path) -> None:
    v, f = load_mesh(cm_yup_dae, apply_up_axis=True)
    # Y_UP → Z_UP: (x, y, z) → (x, −z, y)
    np.testing.assert_allclose(bounds(v), [[0.5, -3, 0], [1.5, 0, 2]], atol=1e-12)
    assert signed_volume(v, f) == pytest.approx(1 * 2 * 3)  # a rotation keeps the winding


@pytest.mark.parametrize(("up", "up_vector"), [("Y_UP", (0, 1, 0)), ("X_UP", (1, 0, 0)), ("Z_UP", (0, 0, 1))])
def test_up_axis_rotations_are_proper_and_send_up_to_z(up: str, up_vector: tuple) -> None:
    r = up_axis_rotation(up)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r @ np.asarray(up_vector, dtype=float), [0, 0, 1], atol=1e-15)


def test_x_up_follows_the_collada_axes() -> None:
    # X_UP: right axis −y, up +x, in +z; Z_UP: right +x, up +z, in −y
    r = up_axis_rotation("X_UP")
    np.testing.assert_allclose(r @ [0, -1, 0], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(r @ [0, 0, 1], [0, -1, 0], atol=1e-15)


def test_urdf_scale_multiplies_after_units(cm_yup_dae: Path) -> None:
    v, _ = load_mesh(cm_yup_dae, (2.0, 1.0, 0.5))
    np.testing.assert_allclose(bounds(v), [[1.0, 0, 0], [3.0, 2, 1.5]], atol=1e-12)


def test_mirroring_scale_keeps_normals_outward(tmp_path: Path) -> None:
    path = tmp_path / "cube.stl"
    write_binary_stl(path, CUBE_V, CUBE_F)
    v, f = load_mesh(path)
    assert signed_volume(v, f) == pytest.approx(1.0)
    vm, fm = load_mesh(path, (-1.0, 2.0, 1.0))
    np.testing.assert_allclose(bounds(vm), [[-1, 0, 0], [0, 2, 1]], atol=1e-7)
    assert signed_volume(vm, fm) == pytest.approx(2.0)


@pytest.mark.parametrize("scale", [(0.0, 1.0, 1.0), (float("nan"), 1.0, 1.0)])
def test_degenerate_scale_is_rejected(tmp_path: Path, scale: tuple) -> None:
    path = tmp_path / "cube.stl"
    write_binary_stl(path, CUBE_V, CUBE_F)
    with pytest.raises(DescriptionError, match="scale must be 3 finite non-zero numbers"):
        load_mesh(path, scale)


def test_binary_stl_layout_and_stability(tmp_path: Path) -> None:
    data = binary_stl_bytes(CUBE_V, CUBE_F)
    assert len(data) == 80 + 4 + 50 * len(CUBE_F)  # header, count, 50 bytes per triangle
    assert data[:80] == STL_HEADER.ljust(80, b" ")
    assert int.from_bytes(data[80:84], "little") == len(CUBE_F)
    assert binary_stl_bytes(CUBE_V.copy(), CUBE_F.copy()) == data
    a, b = tmp_path / "a.stl", tmp_path / "b" / "b.stl"
    write_binary_stl(a, CUBE_V, CUBE_F)
    write_binary_stl(b, CUBE_V, CUBE_F)
    assert a.read_bytes() == b.read_bytes() == data


def test_binary_stl_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "cube.stl"
    write_binary_stl(path, CUBE_V, CUBE_F)
    v, f = load_mesh(path)
    np.testing.assert_allclose(v[f], CUBE_V[CUBE_F], atol=1e-7)  # same triangles, same order
    # the normals stored are the unit face normals
    normals = np.frombuffer(path.read_bytes()[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])["n"]
    tri = CUBE_V[CUBE_F]
    expected = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    np.testing.assert_allclose(normals, expected / np.linalg.norm(expected, axis=1, keepdims=True), atol=1e-7)


def test_missing_and_empty_meshes(tmp_path: Path) -> None:
    missing = tmp_path / "missing.stl"
    with pytest.raises(DescriptionError) as err:
        load_mesh(missing)
    assert str(err.value) == f"mesh file not found: {missing}"
    empty = tmp_path / "empty.stl"
    write_binary_stl(empty, np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    with pytest.raises(DescriptionError, match=r"has no triangles$"):
        load_mesh(empty)


def test_a_mesh_over_the_size_limit_is_refused_before_it_is_read(tmp_path: Path) -> None:
    """A sparse 4 GiB file: refused from its size at once (trimesh took 106 s and gigabytes to refuse it)."""

    huge = tmp_path / "huge.stl"
    with huge.open("wb") as fh:
        fh.truncate(4 * 2**30)  # sparse: no disk used
    with pytest.raises(DescriptionError, match=r"is 4096 MiB, larger than 256 MiB: refused"):
        load_mesh(huge)


def test_bad_collada_unit(tmp_path: Path) -> None:
    path = tmp_path / "bad_unit.dae"
    write_dae(path, (1, 1, 1), meter=-1)
    with pytest.raises(DescriptionError, match=r"<unit meter='-1'> must be > 0"):
        load_mesh(path)


def test_vrx2_hull_loads_at_its_true_length(vrx_dir: Path) -> None:
    """The VRX 2 hull declares centimetres (<unit meter="0.01">): 5.0 m long, not 501."""
    import trimesh

    hull = vrx_dir / "vrx2_jazzy" / "wamv_description" / "models" / "WAM-V-Base" / "mesh" / "WAM-V-Base.dae"
    assert collada_unit_and_up(hull)[0] == 0.01
    v, _ = load_mesh(hull)
    extent = v.max(axis=0) - v.min(axis=0)
    assert extent[0] == pytest.approx(5.0, abs=0.05)  # PHYSICS.md §8 envelope 5.0 × 2.5 × 1.3 m
    assert extent[1] == pytest.approx(2.5, abs=0.05)
    assert extent[2] == pytest.approx(1.3, abs=0.05)
    raw = trimesh.load(str(hull), force="mesh", process=False)
    assert raw.extents[0] == pytest.approx(100 * extent[0], rel=1e-6)  # what ignoring the unit gives


def test_vrx1_hull_is_already_in_metres(vrx_dir: Path) -> None:
    hull = vrx_dir / "vrx1_gazebo_classic" / "wamv_description" / "models" / "WAM-V-Base" / "mesh" / "WAM-V-Base.dae"
    assert collada_unit_and_up(hull)[0] == 1.0
    v, _ = load_mesh(hull)
    # ../shared/vrx_wamv/README.md: 5.011 × 2.487 × 1.291 m, z from 0.006 to 1.297
    np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), [5.011, 2.487, 1.291], atol=2e-3)
    assert v[:, 2].min() == pytest.approx(0.006, abs=1e-3)
    assert v[:, 2].max() == pytest.approx(1.297, abs=1e-3)


def test_convert_cli_collada_up_axis_option_rotates_y_up_meshes(tmp_path: Path) -> None:
    """`convert --collada-up-axis` turns a Y_UP mesh's +y extent into +z (the issue's convention on request)."""
    import subprocess
    import sys

    import mujoco

    dae = tmp_path / "post.dae"
    dae.write_text(
        '<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">'
        '<asset><unit meter="1"/><up_axis>Y_UP</up_axis></asset>'
        '<library_geometries><geometry id="g"><mesh>'
        '<source id="p"><float_array id="pa" count="12">0 0 0 0.1 0 0 0 2 0 0 0 0.1</float_array>'
        '<technique_common><accessor source="#pa" count="4" stride="3"><param name="X" type="float"/>'
        '<param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>'
        '<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>'
        '<triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/>'
        "<p>0 1 2 0 1 3 0 2 3 1 2 3</p></triangles>"
        "</mesh></geometry></library_geometries>"
        '<library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>'
        '</library_visual_scenes><scene><instance_visual_scene url="#s"/></scene></COLLADA>'
    )
    wamv = Path(__file__).resolve().parents[1] / "models" / "wamv"
    urdf = tmp_path / "v.urdf.xacro"
    text = (
        (wamv / "wamv.urdf.xacro")
        .read_text()
        .replace(
            '<xacro:include filename="wamv_macros.xacro"/>', f'<xacro:include filename="{wamv}/wamv_macros.xacro"/>'
        )
    )
    text = text.replace('filename="assets/deck.stl"', f'filename="{dae}"')
    urdf.write_text(text)
    (tmp_path / "assets").mkdir()
    (tmp_path / "assets" / "pontoon.stl").write_bytes((wamv / "assets" / "pontoon.stl").read_bytes())
    extents = {}
    for flag in ([], ["--collada-up-axis"]):
        out = tmp_path / ("up" if flag else "plain") / "v.xml"
        r = subprocess.run([sys.executable, "-m", "usv_mujoco", "convert", str(urdf), "-o", str(out), *flag],
                           capture_output=True, text=True, timeout=120, check=False)  # fmt: skip
        assert r.returncode == 0, r.stderr
        m = mujoco.MjModel.from_xml_path(str(out))
        mid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MESH, "post")
        verts = m.mesh_vert[m.mesh_vertadr[mid] : m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
        geom = [g for g in range(m.ngeom) if m.geom_dataid[g] == mid][0]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, m.geom_quat[geom])
        world = verts @ rot.reshape(3, 3).T
        extents["up" if flag else "plain"] = np.ptp(world, axis=0)
    assert extents["plain"][1] == pytest.approx(2.0, abs=1e-3)  # as Gazebo: the tall axis stays y
    assert extents["up"][2] == pytest.approx(2.0, abs=1e-3)  # honouring Y_UP: the tall axis becomes z
