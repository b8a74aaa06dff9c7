"""The description pipeline end to end (usv_mujoco.description.convert): xacro → MJCF + sidecar + assets.

Reference values: PHYSICS.md §1, §3, §8, the VRX xacros (../shared/vrx_wamv) and an
independent forward-kinematics sum of the URDF's <inertial> blocks written here.
"""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from usv_mujoco.description.convert import convert_description, params_path_for
from usv_mujoco.description.meshes import write_binary_stl
from usv_mujoco.description.model import vessel_from_mjcf
from usv_mujoco.description.packages import PackageResolver
from usv_mujoco.description.xacro_expand import expand_xacro
from usv_mujoco.errors import DescriptionError

VRX_ENTRY = Path("wamv_gazebo") / "urdf" / "wamv_gazebo.urdf.xacro"
LINES = {"vrx1": "vrx1_gazebo_classic", "vrx2": "vrx2_jazzy"}
#: PHYSICS.md §3: propeller origins (−2.652, ±1.027, −0.191) m in base_link; engine pivots.
PROPELLER = np.array([-2.652, 1.027, -0.191])
PIVOT = np.array([-2.373776, 1.027135, 0.318237])
#: PHYSICS.md §2: the assembled WAM-V's CoM, about (−0.286, 0, 0.146) m from base_link.
COM_REFERENCE = np.array([-0.286, 0.0, 0.146])
ENGINE_MASS = 15.0 + 0.5  # engine + propeller (PHYSICS.md §8)


# ---------------------------------------------------------------- independent mass properties
def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin") if el is not None else None
    xyz = np.array([float(c) for c in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
    rpy = [float(c) for c in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return rpy_matrix(*rpy), xyz


def urdf_mass_properties(urdf: str) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, CoM, inertia about the CoM) of all links at zero joint angles, root-link axes."""
    root = ET.fromstring(urdf)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def link_pose(name: str) -> tuple[np.ndarray, np.ndarray]:
        if name not in pose:
            if name not in joints:
                pose[name] = (np.eye(3), np.zeros(3))
            else:
                j = joints[name]
                rp, tp = link_pose(j.find("parent").get("link"))
                rj, tj = origin(j)
                pose[name] = (rp @ rj, rp @ tj + tp)
        return pose[name]

    parts = []
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        m = float(inertial.find("mass").get("value"))
        i = inertial.find("inertia")
        g = {k: float(i.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array(
            [
                [g["ixx"], g["ixy"], g["ixz"]],
                [g["ixy"], g["iyy"], g["iyz"]],
                [g["ixz"], g["iyz"], g["izz"]],
            ]
        )
        rl, tl = link_pose(link.get("name"))
        ri, ti = origin(inertial)
        r = rl @ ri
        parts.append((m, rl @ ti + tl, r @ tensor @ r.T))
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = sum(i + m * (np.dot(c - com, c - com) * np.eye(3) - np.outer(c - com, c - com)) for m, c, i in parts)
    return mass, com, inertia


@pytest.fixture(scope="module")
def expanded(vrx_dir: Path):
    cache: dict[str, str] = {}

    def get(which: str) -> str:
        if which not in cache:
            entry = vrx_dir / LINES[which] / VRX_ENTRY
            cache[which] = expand_xacro(entry, PackageResolver(entry))
        return cache[which]

    return get


def model_of(result) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(result.mjcf_path))


def site_pos(model: mujoco.MjModel, name: str) -> np.ndarray:
    return model.site(name).pos.copy()


# ---------------------------------------------------------------- both VRX lines, default H layout
@pytest.mark.parametrize("which", ["vrx1", "vrx2"])
def test_vrx_converts_and_steps_1s_without_warnings(convert_cached, step_warnings, which: str) -> None:
    model = model_of(convert_cached(which))
    warnings = step_warnings(model, 1.0)
    assert len(warnings) == int(mujoco.mjtWarning.mjNWARNING)  # every kind of warning counted
    assert all(n == 0 for n in warnings.values()), warnings


@pytest.mark.parametrize("which", ["vrx1", "vrx2"])
def test_total_mass_is_the_sum_of_the_link_masses(convert_cached, expanded, which: str) -> None:
    result = convert_cached(which)
    link_masses = [float(m.get("value")) for m in ET.fromstring(expanded(which)).iter("mass")]
    model = model_of(result)
    hull = model.body("hull")
    assert result.total_mass == pytest.approx(sum(link_masses), abs=1e-9)
    assert float(model.body_mass[hull.id]) == pytest.approx(258.0, abs=0.1)
    assert float(model.body_mass.sum()) == pytest.approx(sum(link_masses), abs=1e-6)


@pytest.mark.parametrize("which", ["vrx1", "vrx2"])
def test_fused_mass_properties_match_an_independent_sum(convert_cached, expanded, which: str) -> None:
    mass, com, inertia = urdf_mass_properties(expanded(which))
    vessel = vessel_from_mjcf(convert_cached(which).mjcf_path)
    assert vessel.mass == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(vessel.com, com, atol=1e-6)
    np.testing.assert_allclose(vessel.inertia_com, inertia, rtol=1e-6, atol=1e-4)
    np.testing.assert_allclose(vessel.com, COM_REFERENCE, atol=1e-3)


@pytest.mark.parametrize("which", ["vrx1", "vrx2"])
def test_thruster_sites_sit_at_the_propellers(convert_cached, which: str) -> None:
    result = convert_cached(which)
    model = model_of(result)
    assert result.params.thruster_names == ("left", "right")
    hull = model.body("hull")
    np.testing.assert_allclose(model.body_pos[hull.id], 0.0)  # hull frame = base_link
    for name, side in (("left", 1.0), ("right", -1.0)):
        flip = np.array([1.0, side, 1.0])
        np.testing.assert_allclose(site_pos(model, f"thruster_{name}"), PROPELLER * flip, atol=5e-3)
        np.testing.assert_allclose(site_pos(model, f"engine_{name}"), PIVOT * flip, atol=1e-6)
        x_axis = np.zeros(9)
        mujoco.mju_quat2Mat(x_axis, model.site(f"thruster_{name}").quat)
        np.testing.assert_allclose(x_axis.reshape(3, 3)[:, 0], [1, 0, 0], atol=1e-9)
    # the sensors are off by default in the VRX descriptions (imu_enabled, gps_enabled...): no sensor sites
    assert result.params.sensors == ()
    assert not [model.site(i).name for i in range(model.nsite) if model.site(i).name.startswith("sensor_")]


def test_vrx2_hull_asset_is_written_at_its_true_length(convert_cached) -> None:
    import trimesh

    result = convert_cached("vrx2")
    hull = result.mjcf_path.parent / "assets" / "WAM-V-Base.stl"
    assert hull in result.mesh_files
    extent = trimesh.load(str(hull), force="mesh", process=False).extents
    np.testing.assert_allclose(extent, [5.0, 2.5, 1.3], atol=0.05)  # PHYSICS.md §8 envelope


def test_geom_classes_follow_the_menagerie_convention(convert_cached) -> None:
    model = model_of(convert_cached("vrx1"))
    visual = [i for i in range(model.ngeom) if "_visual_" in model.geom(i).name]
    collision = [i for i in range(model.ngeom) if "_collision_" in model.geom(i).name]
    assert visual and collision and len(visual) + len(collision) == model.ngeom
    assert all(
        model.geom_group[i] == 2 and model.geom_contype[i] == 0 and model.geom_conaffinity[i] == 0 for i in visual
    )
    assert all(model.geom_group[i] == 3 for i in collision)


def test_engine_geoms_name_each_thrusters_engine_and_propeller(convert_cached) -> None:
    result = convert_cached("vrx1")
    model = model_of(result)
    for name in ("left", "right"):
        geoms = result.params.engine_geoms[name]
        assert {g.rsplit("_visual_", 1)[0] for g in geoms} == {
            f"{name}_engine_link",
            f"{name}_propeller_link",
        }
        assert all(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) >= 0 for g in geoms)


# ---------------------------------------------------------------- T and X layouts
def layout_thrusters(vrx_dir: Path, which: str, config: str) -> list[str]:
    layout = (
        vrx_dir / LINES[which] / "wamv_gazebo" / "urdf" / "thruster_layouts" / f"wamv_{config.lower()}_thrusters.xacro"
    )
    return re.findall(r'<xacro:wamv_gazebo_thruster_config\s+name="([^"]+)"', layout.read_text())


@pytest.mark.parametrize("which", ["vrx1", "vrx2"])
@pytest.mark.parametrize("config", ["T", "X"])
def test_thruster_layouts(convert_cached, step_warnings, vrx_dir: Path, which: str, config: str) -> None:
    names = layout_thrusters(vrx_dir, which, config)
    assert len(names) == {"T": 3, "X": 4}[config]
    result = convert_cached(which, config)
    assert result.params.thruster_names == tuple(names)
    model = model_of(result)
    for name in names:
        assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"thruster_{name}") >= 0
    assert result.total_mass == pytest.approx(258.0 + ENGINE_MASS * (len(names) - 2), abs=1e-9)
    assert all(n == 0 for n in step_warnings(model, 1.0).values())


def test_x_layout_thrusts_along_the_rotated_engines(convert_cached) -> None:
    """wamv_x_thrusters.xacro yaws the engines by ±0.785 rad; thrust follows the engine's x axis."""
    params = convert_cached("vrx1", "X").params
    yaw = {"left_rear": 0.785, "right_rear": -0.785, "left_front": -0.785, "right_front": 0.785}
    for t in params.thrusters:
        np.testing.assert_allclose(t.direction, [np.cos(yaw[t.name]), np.sin(yaw[t.name]), 0], atol=1e-12)


# ---------------------------------------------------------------- our model against VRX 1
def test_ours_matches_vrx1(convert_cached) -> None:
    ours, vrx1 = convert_cached("ours"), convert_cached("vrx1")
    a, b = vessel_from_mjcf(ours.mjcf_path), vessel_from_mjcf(vrx1.mjcf_path)
    assert a.mass == pytest.approx(b.mass, abs=1e-9)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9)
    np.testing.assert_allclose(a.inertia_com, b.inertia_com, rtol=1e-9, atol=1e-9)
    assert ours.params.thruster_names == vrx1.params.thruster_names
    for ta, tb in zip(ours.params.thrusters, vrx1.params.thrusters):
        assert (ta.position, ta.pivot, ta.direction, ta.mapping, ta.max_angle) == (
            tb.position,
            tb.pivot,
            tb.direction,
            tb.mapping,
            tb.max_angle,
        )
        np.testing.assert_allclose(a.site_position(f"thruster_{ta.name}"), b.site_position(f"thruster_{tb.name}"))
    assert ours.params.hydrodynamics == vrx1.params.hydrodynamics
    assert ours.params.buoyancy == vrx1.params.buoyancy


def test_both_vrx_lines_have_the_same_rigid_body(convert_cached) -> None:
    a = vessel_from_mjcf(convert_cached("vrx1").mjcf_path)
    b = vessel_from_mjcf(convert_cached("vrx2").mjcf_path)
    assert a.mass == pytest.approx(b.mass, abs=1e-9)
    np.testing.assert_allclose(a.com, b.com, atol=1e-9)
    np.testing.assert_allclose(a.inertia_com, b.inertia_com, rtol=1e-9, atol=1e-9)
    for name in ("left", "right"):
        key = f"thruster_{name}"
        np.testing.assert_allclose(a.site_position(key), b.site_position(key), atol=1e-9)


def test_committed_scene_compiles_and_steps_without_warnings(wamv_dir: Path, step_warnings) -> None:
    model = mujoco.MjModel.from_xml_path(str(wamv_dir / "scene.xml"))
    assert all(n == 0 for n in step_warnings(model, 1.0).values())


def test_committed_files_are_what_the_pipeline_generates(convert_cached, wamv_dir: Path) -> None:
    result = convert_cached("ours")
    assert result.mjcf_path.read_bytes() == (wamv_dir / "wamv.xml").read_bytes()
    assert result.params_path.read_bytes() == (wamv_dir / "wamv.params.json").read_bytes()
    for f in result.mesh_files:
        assert f.read_bytes() == (wamv_dir / "assets" / f.name).read_bytes()


def tree_bytes(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("which", ["ours", "vrx2"])
def test_conversion_is_byte_stable(
    request: pytest.FixtureRequest, convert_cached, tmp_path: Path, wamv_dir: Path, which: str
) -> None:
    first = convert_cached(which)
    if which == "ours":
        source = wamv_dir / "wamv.urdf.xacro"
    else:
        source = request.getfixturevalue("vrx_dir") / LINES[which] / VRX_ENTRY
    again = convert_description(source, tmp_path / "again" / "wamv.xml")
    assert tree_bytes(first.mjcf_path.parent) == tree_bytes(again.mjcf_path.parent)


# ---------------------------------------------------------------- package mapping through convert
def test_package_mapping_picks_the_mesh_source(convert_cached, vrx_dir: Path, tmp_path: Path) -> None:
    """Map VRX 1's wamv_description to VRX 2's: the hull asset becomes VRX 2's."""
    out = tmp_path / "mixed" / "wamv.xml"
    convert_description(
        vrx_dir / LINES["vrx1"] / VRX_ENTRY,
        out,
        packages={"wamv_description": vrx_dir / LINES["vrx2"] / "wamv_description"},
    )
    hull = (out.parent / "assets" / "WAM-V-Base.stl").read_bytes()
    assert hull == (convert_cached("vrx2").mjcf_path.parent / "assets" / "WAM-V-Base.stl").read_bytes()
    assert hull != (convert_cached("vrx1").mjcf_path.parent / "assets" / "WAM-V-Base.stl").read_bytes()


def test_xacro_args_reach_the_description(wamv_dir: Path, tmp_path: Path) -> None:
    result = convert_description(wamv_dir / "wamv.urdf.xacro", tmp_path / "heavy.xml", args={"hull_mass": "200"})
    assert result.total_mass == pytest.approx(258.0 + 20.0)
    assert params_path_for(result.mjcf_path) == tmp_path / "heavy.params.json"


# ---------------------------------------------------------------- inputs and partial output
def test_in_place_conversion_keeps_the_source_assets(wamv_dir: Path, tmp_path: Path) -> None:
    folder = tmp_path / "wamv"
    shutil.copytree(wamv_dir, folder)
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (folder / "assets").iterdir()}
    convert_description(folder / "wamv.urdf.xacro", folder / "wamv.xml")
    after = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in (folder / "assets").iterdir()}
    assert after == before  # referenced in place, not rewritten
    assert (folder / "wamv.xml").read_bytes() == (wamv_dir / "wamv.xml").read_bytes()


def minimal_description(folder: Path, mesh: str) -> Path:
    """One 10 kg link with a visual mesh and the VRX 1 plugin blocks."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "boat.urdf"
    path.write_text(f"""<robot name="boat">
  <link name="base_link">
    <visual><geometry><mesh filename="{mesh}"/></geometry></visual>
    <inertial><mass value="10"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <gazebo>
    <plugin name="dyn" filename="libusv_gazebo_dynamics_plugin.so">
      <boatLength>2</boatLength></plugin>
    <plugin name="thrust" filename="libusv_gazebo_thrust_plugin.so">
      <thruster><linkName>base_link</linkName><cmdTopic>thrusters/main_thrust_cmd</cmdTopic></thruster>
    </plugin>
  </gazebo>
</robot>""")
    return path


BOX_V = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
BOX_F = np.array(
    [
        [0, 1, 3],
        [0, 3, 2],
        [4, 6, 7],
        [4, 7, 5],
        [0, 4, 5],
        [0, 5, 1],
        [2, 3, 7],
        [2, 7, 6],
        [0, 2, 6],
        [0, 6, 4],
        [1, 5, 7],
        [1, 7, 3],
    ]
)


def test_a_foreign_stl_in_the_output_assets_is_never_overwritten(tmp_path: Path) -> None:
    folder = tmp_path / "boat"
    (folder / "assets").mkdir(parents=True)
    foreign = folder / "assets" / "part.stl"
    write_binary_stl(foreign, BOX_V * 2.0, BOX_F)
    foreign.write_bytes(b"solid-ish custom header".ljust(80) + foreign.read_bytes()[80:])
    original = foreign.read_bytes()
    source = minimal_description(folder, "assets/part.stl")
    result = convert_description(source, folder / "boat.xml")
    assert foreign.read_bytes() == original
    assert [p.name for p in result.mesh_files] == ["part_2.stl"]
    model = mujoco.MjModel.from_xml_path(str(folder / "boat.xml"))
    assert model.nmesh == 1


def test_failed_conversion_writes_nothing(tmp_path: Path) -> None:
    source = minimal_description(tmp_path / "src", "assets/missing.stl")
    out = tmp_path / "out" / "boat.xml"
    with pytest.raises(DescriptionError, match=r"^mesh file not found: .*missing\.stl$"):
        convert_description(source, out)
    assert not out.parent.exists()


def test_a_model_mujoco_rejects_is_not_written(tmp_path: Path) -> None:
    src = tmp_path / "src"
    (src / "assets").mkdir(parents=True)
    write_binary_stl(src / "assets" / "flat.stl", np.eye(3), np.array([[0, 1, 2]]))  # one triangle
    out = tmp_path / "out" / "boat.xml"
    with pytest.raises(DescriptionError, match=r"^MuJoCo rejects the converted model: "):
        convert_description(minimal_description(src, "assets/flat.stl"), out)
    assert not out.parent.exists()


def test_output_must_be_xml(tmp_path: Path, wamv_dir: Path) -> None:
    with pytest.raises(DescriptionError, match=r"^output must be an \.xml file"):
        convert_description(wamv_dir / "wamv.urdf.xacro", tmp_path / "wamv.mjcf")
