"""xacro expansion with ROS-free package lookup (usv_mujoco.description.xacro_expand)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from usv_mujoco.description.packages import PackageResolver
from usv_mujoco.description.xacro_expand import expand_xacro, parse_xacro_args
from usv_mujoco.errors import DescriptionError

XACRO_NS = 'xmlns:xacro="http://ros.org/wiki/xacro"'


@pytest.fixture
def two_packages(tmp_path: Path) -> Path:
    """``desc_pkg/urdf/robot.urdf.xacro`` including a macro from ``parts_pkg`` via $(find)."""
    for name in ("desc_pkg", "parts_pkg"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "package.xml").write_text(f"<package><name>{name}</name></package>")
    (tmp_path / "parts_pkg" / "box.xacro").write_text(
        f"""<robot {XACRO_NS}>
  <xacro:macro name="box_link" params="name mass">
    <link name="${{name}}"><inertial><mass value="${{mass * 2}}"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  </xacro:macro>
</robot>"""
    )
    (tmp_path / "desc_pkg" / "urdf").mkdir()
    entry = tmp_path / "desc_pkg" / "urdf" / "robot.urdf.xacro"
    entry.write_text(
        f"""<robot {XACRO_NS} name="r">
  <xacro:arg name="mass" default="1.5"/>
  <xacro:arg name="flavour" default="plain"/>
  <xacro:include filename="$(find parts_pkg)/box.xacro"/>
  <xacro:box_link name="base_link" mass="$(arg mass)"/>
  <xacro:if value="${{'$(arg flavour)' == 'fancy'}}"><link name="fancy_link"/></xacro:if>
</robot>"""
    )
    return entry


def masses(urdf: str) -> list[float]:
    return [float(m.get("value")) for m in ET.fromstring(urdf).iter("mass")]


def test_parse_xacro_args_accepts_both_spellings() -> None:
    assert parse_xacro_args(["a=1", "thruster_config:=T", "expr=x=y", "empty="]) == {
        "a": "1",
        "thruster_config": "T",
        "expr": "x=y",
        "empty": "",
    }


@pytest.mark.parametrize("item", ["novalue", "=1", ":=1"])
def test_parse_xacro_args_rejects_malformed_items(item: str) -> None:
    with pytest.raises(DescriptionError) as err:
        parse_xacro_args([item])
    assert str(err.value) == f"--arg expects K=V, got {item!r}"


def test_find_and_defaults(two_packages: Path) -> None:
    urdf = expand_xacro(two_packages, PackageResolver(two_packages))
    assert masses(urdf) == [3.0]  # 2 × the default 1.5
    assert [link.get("name") for link in ET.fromstring(urdf).iter("link")] == ["base_link"]


def test_args_are_passed_through(two_packages: Path) -> None:
    urdf = expand_xacro(two_packages, PackageResolver(two_packages), {"mass": "4", "flavour": "fancy"})
    assert masses(urdf) == [8.0]
    assert [link.get("name") for link in ET.fromstring(urdf).iter("link")] == [
        "base_link",
        "fancy_link",
    ]


def test_package_mapping_overrides_discovery(two_packages: Path, tmp_path: Path) -> None:
    other = tmp_path / "other_parts"
    other.mkdir()
    (other / "box.xacro").write_text(
        f"""<robot {XACRO_NS}><xacro:macro name="box_link" params="name mass">
  <link name="${{name}}_other"/></xacro:macro></robot>"""
    )
    urdf = expand_xacro(two_packages, PackageResolver(two_packages, {"parts_pkg": other}))
    assert [link.get("name") for link in ET.fromstring(urdf).iter("link")] == ["base_link_other"]


def test_xacro_state_is_restored(two_packages: Path) -> None:
    import xacro.substitution_args as subst

    before = (subst._eval_find, subst._eval_dict["find"])
    expand_xacro(two_packages, PackageResolver(two_packages))
    assert (subst._eval_find, subst._eval_dict["find"]) == before


def test_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.urdf.xacro"
    with pytest.raises(DescriptionError) as err:
        expand_xacro(missing, PackageResolver(tmp_path))
    assert str(err.value) == f"description file not found: {missing}"


def test_malformed_xml_names_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf.xacro"
    bad.write_text(f"<robot {XACRO_NS}><link name='a'>\n")
    with pytest.raises(DescriptionError, match=r"^malformed XML in .*bad\.urdf\.xacro: "):
        expand_xacro(bad, PackageResolver(bad))


def test_unknown_package_is_reported_as_such(tmp_path: Path) -> None:
    entry = tmp_path / "x.urdf.xacro"
    entry.write_text(f'<robot {XACRO_NS}><xacro:include filename="$(find ghost_pkg)/a.xacro"/></robot>')
    with pytest.raises(DescriptionError, match=r"^unknown ROS package 'ghost_pkg': "):
        expand_xacro(entry, PackageResolver(entry))


def test_bad_expression_is_one_line_naming_the_macro(tmp_path: Path) -> None:
    (tmp_path / "m.xacro").write_text(
        f'<robot {XACRO_NS}><xacro:macro name="bad"><link name="${{1 +}}"/></xacro:macro></robot>'
    )
    entry = tmp_path / "x.urdf.xacro"
    entry.write_text(f'<robot {XACRO_NS}><xacro:include filename="m.xacro"/><xacro:bad/></robot>')
    with pytest.raises(DescriptionError) as err:
        expand_xacro(entry, PackageResolver(entry))
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith("xacro failed on ")
    assert "in macro 'bad'" in msg and "1 +" in msg


def test_xacro_warnings_become_prefixed_lines(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    entry = tmp_path / "w.urdf.xacro"
    entry.write_text(f'<robot {XACRO_NS} name="w"><xacro:property name="pi" value="3"/><link name="a"/></robot>')
    expand_xacro(entry, PackageResolver(entry))
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("usv-mujoco: warning: xacro: redefining global symbol: pi")


def count_links(urdf: str) -> int:
    return len(ET.fromstring(urdf).findall("link"))


@pytest.mark.parametrize(("fixture", "n_links"), [("vrx1_xacro", 8), ("vrx2_xacro", 7)])
def test_vrx_descriptions_expand(request: pytest.FixtureRequest, fixture: str, n_links: int) -> None:
    """Link counts from ../shared/vrx_wamv/README.md (VRX 1 has an extra dummy_link)."""
    entry: Path = request.getfixturevalue(fixture)
    urdf = expand_xacro(entry, PackageResolver(entry))
    assert count_links(urdf) == n_links
    assert sum(masses(urdf)) == pytest.approx(258.0, abs=1e-9)


@pytest.mark.parametrize("config", ["T", "X"])
def test_vrx_thruster_config_arg_selects_the_layout(vrx1_xacro: Path, config: str) -> None:
    layout = vrx1_xacro.parent / "thruster_layouts" / f"wamv_{config.lower()}_thrusters.xacro"
    expected = len(re.findall(r"<xacro:engine\b", layout.read_text()))
    urdf = expand_xacro(vrx1_xacro, PackageResolver(vrx1_xacro), {"thruster_config": config})
    assert len(ET.fromstring(urdf).findall(".//plugin/thruster")) == expected


def test_an_argument_the_description_does_not_declare_is_refused(two_packages: Path) -> None:
    with pytest.raises(DescriptionError) as err:
        expand_xacro(two_packages, PackageResolver(two_packages), {"mas": "2", "flavour": "fancy"})
    assert str(err.value) == (f"xacro argument 'mas' is not an argument of {two_packages} (it declares: flavour, mass)")


def test_an_argument_read_with_arg_but_never_declared_is_accepted(tmp_path: Path) -> None:
    """``$(arg name)`` without a ``<xacro:arg>`` is how a launch file passes arguments: the name is used."""
    entry = tmp_path / "r.urdf.xacro"
    entry.write_text(f'<robot {XACRO_NS} name="r"><link name="$(arg link_name)"/></robot>')
    urdf = expand_xacro(entry, PackageResolver(tmp_path), {"link_name": "hull"})
    assert [link.get("name") for link in ET.fromstring(urdf).iter("link")] == ["hull"]
