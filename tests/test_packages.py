"""ROS package resolution without ROS (usv_mujoco.description.packages)."""

from __future__ import annotations

from pathlib import Path

import pytest

from usv_mujoco.description.packages import PackageResolver, parse_package_mappings
from usv_mujoco.errors import DescriptionError


def make_package(folder: Path, name: str) -> Path:
    """A folder with a format-3 package.xml declaring ``name``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "package.xml").write_text(
        f'<?xml version="1.0"?>\n<package format="3">\n  <name>{name}</name>\n  <version>0.0.1</version>\n</package>\n'
    )
    return folder


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """ws/src/{boat_description (folder name != package name), boat_meshes}, and a description."""
    src = tmp_path / "ws" / "src"
    make_package(src / "boat_description_folder", "boat_description")
    make_package(src / "boat_meshes", "boat_meshes")
    urdf = src / "boat_description_folder" / "urdf"
    urdf.mkdir()
    (urdf / "boat.urdf.xacro").write_text("<robot/>")
    return tmp_path


def test_parse_package_mappings_resolves_directories(tmp_path: Path) -> None:
    (tmp_path / "a").mkdir()
    mappings = parse_package_mappings([f"pkg_a={tmp_path / 'a'}", f" pkg_b ={tmp_path}"])
    assert mappings == {"pkg_a": (tmp_path / "a").resolve(), "pkg_b": tmp_path.resolve()}


@pytest.mark.parametrize("item", ["nodir", "=dir", "name="])
def test_parse_package_mappings_rejects_malformed_items(item: str) -> None:
    with pytest.raises(DescriptionError, match=r"^--package expects NAME=DIR, got "):
        parse_package_mappings([item])


def test_parse_package_mappings_rejects_missing_directory(tmp_path: Path) -> None:
    missing = tmp_path / "missing"
    with pytest.raises(DescriptionError) as err:
        parse_package_mappings([f"p={missing}"])
    assert str(err.value) == f"--package p: directory {str(missing)!r} does not exist"


def test_discovery_uses_package_xml_name_not_folder_name(workspace: Path) -> None:
    start = workspace / "ws" / "src" / "boat_description_folder" / "urdf" / "boat.urdf.xacro"
    resolver = PackageResolver(start)
    src = (workspace / "ws" / "src").resolve()
    assert resolver.find("boat_description") == src / "boat_description_folder"
    # a sibling package, found by walking up from the description's folder
    assert resolver.find("boat_meshes") == src / "boat_meshes"


def test_discovery_prefers_the_nearest_package(tmp_path: Path) -> None:
    far = make_package(tmp_path / "other" / "dup", "dup")
    near = make_package(tmp_path / "ws" / "dup_here", "dup")
    start = tmp_path / "ws" / "robot" / "robot.urdf"
    start.parent.mkdir(parents=True)
    start.write_text("<robot/>")
    assert PackageResolver(start).find("dup") == near.resolve()
    assert far.resolve() != near.resolve()


def test_mapping_wins_over_discovery(workspace: Path, tmp_path: Path) -> None:
    start = workspace / "ws" / "src" / "boat_description_folder" / "urdf" / "boat.urdf.xacro"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    resolver = PackageResolver(start, {"boat_meshes": elsewhere})
    assert resolver.find("boat_meshes") == elsewhere


def test_search_roots_find_packages_outside_the_ancestors(tmp_path: Path) -> None:
    lib = make_package(tmp_path / "lib" / "a" / "b" / "deep_pkg", "deep_pkg")
    start = tmp_path / "desc" / "x.urdf"
    start.parent.mkdir()
    start.write_text("<robot/>")
    assert PackageResolver(start, roots=[tmp_path / "lib"]).find("deep_pkg") == lib.resolve()


def test_unknown_package_names_it_and_the_fix(tmp_path: Path) -> None:
    start = tmp_path / "x.urdf"
    start.write_text("<robot/>")
    with pytest.raises(DescriptionError) as err:
        PackageResolver(start).find("no_such_pkg_xyz")
    assert str(err.value) == (
        "unknown ROS package 'no_such_pkg_xyz': pass --package no_such_pkg_xyz=DIR "
        "or put a package.xml naming it above the description"
    )


def test_resolve_uri_forms(workspace: Path, tmp_path: Path) -> None:
    start = workspace / "ws" / "src" / "boat_description_folder" / "urdf" / "boat.urdf.xacro"
    resolver = PackageResolver(start)
    src = (workspace / "ws" / "src").resolve()
    base = tmp_path / "base"
    assert resolver.resolve_uri("package://boat_meshes/meshes/hull.dae", base) == (
        src / "boat_meshes" / "meshes" / "hull.dae"
    )
    assert resolver.resolve_uri("meshes/hull.stl", base) == base / "meshes" / "hull.stl"
    assert resolver.resolve_uri("/abs/hull.stl", base) == Path("/abs/hull.stl")
    assert resolver.resolve_uri("file:///abs/hull.stl", base) == Path("/abs/hull.stl")
    with pytest.raises(DescriptionError, match="unknown ROS package 'nope'"):
        resolver.resolve_uri("package://nope/hull.stl", base)


@pytest.mark.parametrize("line", ["vrx1_gazebo_classic", "vrx2_jazzy"])
def test_vrx_packages_resolve_inside_their_own_line(vrx_dir: Path, line: str) -> None:
    entry = vrx_dir / line / "wamv_gazebo" / "urdf" / "wamv_gazebo.urdf.xacro"
    resolver = PackageResolver(entry)
    for pkg in ("wamv_gazebo", "wamv_description", "vrx_gazebo"):
        assert resolver.find(pkg) == (vrx_dir / line / pkg).resolve()
