"""Gazebo plugin blocks → VesselParams (usv_mujoco.description.gazebo).

Expected values come from the plugin blocks of the VRX xacros and from
PHYSICS.md §3, §5, §6, never from earlier output of the code.
"""

from __future__ import annotations

import math
from dataclasses import asdict

import pytest

from usv_mujoco.description.gazebo import VRX1_DYNAMICS, parse_vessel_params, plugin_key
from usv_mujoco.description.params import Hydrodynamics, VesselParams
from usv_mujoco.description.thruster_frames import ThrusterFrames
from usv_mujoco.errors import DescriptionError

# PHYSICS.md §6
VRX1_DAMPING = {
    "x_u": 51.3,
    "x_uu": 72.4,
    "y_v": 40.0,
    "y_vv": 0.0,
    "z_w": 500.0,
    "k_p": 50.0,
    "m_q": 50.0,
    "n_r": 400.0,
    "n_rr": 0.0,
}
VRX2_DAMPING = {
    "x_u": 100.0,
    "x_uu": 150.0,
    "y_v": 100.0,
    "y_vv": 100.0,
    "z_w": 500.0,
    "k_p": 300.0,
    "k_pp": 600.0,
    "m_q": 900.0,
    "m_qq": 900.0,
    "n_r": 800.0,
    "n_rr": 800.0,
}
# engine pivots (thruster layout xacro) plus the propeller joint's offset (engine.xacro), base_link
PIVOT = (-2.373776, 1.027135, 0.318237)
PROPELLER = (
    PIVOT[0] - 0.278156,
    PIVOT[1],
    PIVOT[2] - 0.509371,
)  # PHYSICS.md §3: (-2.652, 1.027, -0.191)


def frames_stub(link, prop_joint, engine_joint) -> ThrusterFrames:
    return ThrusterFrames(
        position=(0.0, 0.0, 0.0),
        direction=(1.0, 0.0, 0.0),
        pivot=(0.0, 0.0, 0.0),
        link=link or prop_joint or "",
    )


def vrx1_urdf(dynamics: str, thruster: str = "<mappingType>1</mappingType>") -> str:
    """A minimal URDF with a VRX 1 dynamics block (inner tags given) and one thruster."""
    return f"""<robot name="t">
  <link name="base_link"/>
  <gazebo>
    <plugin name="dyn" filename="{VRX1_DYNAMICS}">{dynamics}</plugin>
    <plugin name="thrust" filename="libusv_gazebo_thrust_plugin.so">
      <thruster><linkName>prop_link</linkName><cmdTopic>thrusters/aft_thrust_cmd</cmdTopic>{thruster}</thruster>
    </plugin>
  </gazebo>
</robot>"""


def assert_hydro(h: Hydrodynamics, expected: dict[str, float]) -> None:
    actual = asdict(h)
    for key, value in expected.items():
        assert actual[key] == pytest.approx(value), key


# ---------------------------------------------------------------- VRX 1
@pytest.fixture(scope="module")
def vrx1(convert_cached) -> VesselParams:
    return convert_cached("vrx1").params


@pytest.fixture(scope="module")
def vrx2(convert_cached) -> VesselParams:
    return convert_cached("vrx2").params


def test_vrx1_hydrodynamics(vrx1: VesselParams) -> None:
    assert_hydro(vrx1.hydrodynamics, VRX1_DAMPING)
    # added mass: xDotU = yDotV = nDotR = 0 in the block, the others at the plugin default 0.1
    assert_hydro(
        vrx1.hydrodynamics,
        {"x_dot_u": 0, "y_dot_v": 0, "n_dot_r": 0, "z_dot_w": 0.1, "k_dot_p": 0.1, "m_dot_q": 0.1},
    )


def test_vrx1_buoyancy_grid(vrx1: VesselParams) -> None:
    b = vrx1.buoyancy
    # boatLength 4.9, boatWidth 2.4, length_n 2 → slice centres at x = ±L/4, y = ±W/2
    assert sorted(b.points) == sorted((sx * 1.225, sy * 1.2, 0.0) for sx in (1, -1) for sy in (1, -1))
    assert b.slice_length == pytest.approx(4.9 / 2)
    assert b.hull_radius == 0.213
    assert b.fluid_density == 997.8
    assert b.gravity == 9.815
    assert b.water_level == 0.0
    assert b.layout == "vrx1"


def test_vrx1_thrusters(vrx1: VesselParams) -> None:
    assert vrx1.thruster_names == ("left", "right")
    for t, side in zip(vrx1.thrusters, (1, -1)):
        assert t.mapping.kind == "glf"
        assert (t.mapping.max_cmd, t.mapping.max_forward, t.mapping.max_reverse) == (
            1.0,
            250.0,
            -100.0,
        )
        assert t.max_angle == pytest.approx(math.pi / 2)
        assert t.position == pytest.approx((PROPELLER[0], side * PROPELLER[1], PROPELLER[2]), abs=1e-9)
        assert t.pivot == pytest.approx((PIVOT[0], side * PIVOT[1], PIVOT[2]), abs=1e-9)
        assert t.direction == pytest.approx((1.0, 0.0, 0.0))
        assert t.link == f"wamv/{'left' if side > 0 else 'right'}_propeller_link"
    assert vrx1.wind.model == "body"


# ---------------------------------------------------------------- VRX 2
def test_vrx2_surface_points(vrx2: VesselParams) -> None:
    b = vrx2.buoyancy
    expected = [(x, y, 0.0) for y in (1.03, -1.03) for x in (0.6, -1.4)]
    assert sorted(b.points) == sorted(expected)
    assert b.slice_length == pytest.approx(4.9 / 2)  # hull_length / points per hull
    assert b.hull_radius == 0.213
    assert b.gravity == 9.8
    assert b.layout == "vrx2"


def test_vrx2_simple_hydrodynamics(vrx2: VesselParams) -> None:
    assert_hydro(vrx2.hydrodynamics, VRX2_DAMPING)
    assert_hydro(vrx2.hydrodynamics, {"x_dot_u": 0, "y_dot_v": 0, "n_dot_r": 0})


def test_vrx2_thrusters_take_newtons(vrx2: VesselParams) -> None:
    x_u, x_uu, v_max = 51.3, 72.4, 7.71667  # wamv_gazebo_thruster_config.xacro
    max_thrust = ((x_u + x_uu * v_max) * v_max) / 2
    assert vrx2.thruster_names == ("left", "right")
    for t, side in zip(vrx2.thrusters, (1, -1)):
        assert t.mapping.kind == "newtons"
        assert t.mapping.max_forward == pytest.approx(max_thrust, rel=1e-12)
        assert t.mapping.max_reverse == -1000.0  # gz Thruster's default min_thrust_cmd
        assert t.position == pytest.approx((PROPELLER[0], side * PROPELLER[1], PROPELLER[2]), abs=1e-9)
        assert t.pivot == pytest.approx((PIVOT[0], side * PIVOT[1], PIVOT[2]), abs=1e-9)
    assert vrx2.wind.model == "apparent"


# ---------------------------------------------------------------- defaults and errors
def test_missing_tag_takes_the_documented_default() -> None:
    """description.py's docstring: zW defaults to 20, length_n to 2, waterLevel to 0.5."""
    p = parse_vessel_params(vrx1_urdf("<xU>51.3</xU><boatLength>4.0</boatLength>"), "t", frames_stub)
    assert p.hydrodynamics.x_u == 51.3
    assert p.hydrodynamics.z_w == 20.0
    assert p.buoyancy.slice_length == pytest.approx(4.0 / 2)
    assert p.buoyancy.water_level == 0.5


def test_thruster_defaults_linear_mapping_and_no_steering() -> None:
    p = parse_vessel_params(vrx1_urdf("", thruster=""), "t", frames_stub)
    (t,) = p.thrusters
    assert t.name == "aft"  # from thrusters/aft_thrust_cmd
    assert t.mapping.kind == "linear"  # mappingType 0
    assert (t.mapping.max_forward, t.mapping.max_reverse) == (250.0, -100.0)
    assert t.max_angle == 0.0  # enableAngle absent → false


def test_non_number_tag_is_one_clear_error() -> None:
    with pytest.raises(DescriptionError) as err:
        parse_vessel_params(vrx1_urdf("<xU>abc</xU>"), "t", frames_stub)
    assert str(err.value) == f"plugin {VRX1_DYNAMICS}: <xU> must be a number, got 'abc'"


def test_negative_damping_names_the_field() -> None:
    with pytest.raises(DescriptionError, match=r"^hydrodynamics\.y_v must be >= 0, got -1\.0$"):
        parse_vessel_params(vrx1_urdf("<yV>-1</yV>"), "t", frames_stub)


def test_no_dynamics_block() -> None:
    with pytest.raises(DescriptionError, match="^no dynamics plugin block found"):
        parse_vessel_params('<robot name="t"><link name="a"/></robot>', "t", frames_stub)


def test_bad_mapping_type() -> None:
    with pytest.raises(DescriptionError, match=r"<mappingType> must be 0 \(linear\) or 1 \(GLF\), got 2"):
        parse_vessel_params(vrx1_urdf("", "<mappingType>2</mappingType>"), "t", frames_stub)


@pytest.mark.parametrize(
    ("filename", "key"),
    [
        ("libusv_gazebo_dynamics_plugin.so", "usv_gazebo_dynamics_plugin"),
        ("libSurface.so", "Surface"),
        ("gz-sim-thruster-system", "gz-sim-thruster-system"),
        ("libgz-sim8-thruster-system.so", "gz-sim-thruster-system"),
        ("ignition-gazebo6-thruster-system", "gz-sim-thruster-system"),
    ],
)
def test_plugin_filenames_are_normalised(filename: str, key: str) -> None:
    assert plugin_key(filename) == key


# ---------------------------------------------------------------- sidecar
@pytest.mark.parametrize("which", ["vrx1", "vrx2", "ours"])
def test_sidecar_round_trips(convert_cached, which: str) -> None:
    result = convert_cached(which)
    params = result.params
    assert VesselParams.from_json(params.to_json()) == params
    assert VesselParams.from_json(result.params_path.read_text()) == params
    assert params.to_json() == VesselParams.from_json(params.to_json()).to_json()


def test_sidecar_rejects_another_format(vrx1: VesselParams) -> None:
    text = vrx1.to_json().replace('"format": 1', '"format": 99')
    with pytest.raises(DescriptionError, match="unsupported parameter file format 99"):
        VesselParams.from_json(text)


def test_an_elements_numbers_are_read_whole_finite_and_named_in_the_error():
    from usv_mujoco.description.gazebo_names import numbers_of

    assert numbers_of(" 1 2.5\n-3 ", 3, "<point>") == (1.0, 2.5, -3.0)
    assert numbers_of("0.2", 3, "<gaussianNoise>", repeat_one=True) == (0.2, 0.2, 0.2)
    for text, said in [("1 2", "must be 3 finite numbers, got '1 2'"), ("1 two 3", "must be 3 numbers"),
                       ("1 nan 3", "must be 3 finite numbers"), ("0.2", "must be 3 finite numbers")]:  # fmt: skip
        with pytest.raises(DescriptionError, match=f"^plugin x: <point> {said}"):
            numbers_of(text, 3, "plugin x: <point>")
