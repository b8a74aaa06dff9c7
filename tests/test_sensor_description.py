"""Sensors read from the description (usv_mujoco.description.sensor_mounts): rate, mount, every noise parameter.

Expected values are VRX 2's wamv_imu.xacro / wamv_gps.xacro / wamv_p3d.xacro as listed in VRX_TASKS.md §4
(VRX 1: hector plugins at 15 Hz, all noise 0), never earlier output of the code.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest
from conftest import SHARED, VRX_ENTRY, VRX_LINES
from test_description import frames_stub, vrx1_urdf

from usv_mujoco.description.gazebo import parse_vessel_params
from usv_mujoco.description.mjcf import UrdfModel
from usv_mujoco.description.sensor_mounts import parse_sensors
from usv_mujoco.errors import DescriptionError, UsvWarning
from usv_mujoco.sensors.models import VRX2_SENSORS, ImuSpec, specs_from_mounts
from usv_mujoco.sensors.noise import NoiseParams

SENSOR_ARGS = {"imu_enabled": "true", "gps_enabled": "true", "ground_truth_enabled": "true"}
GYRO = NoiseParams(stddev=0.009, bias_mean=0.00075, bias_stddev=0.005, dynamic_bias_stddev=2e-5,
                   dynamic_bias_correlation_time=400.0, precision=0.00025)  # fmt: skip
ACCEL = NoiseParams(stddev=0.021, bias_mean=0.05, bias_stddev=0.0075, dynamic_bias_stddev=3.75e-4,
                    dynamic_bias_correlation_time=175.0, precision=0.005)  # fmt: skip


def by_name(specs) -> dict:
    return {s.name: s for s in specs}


def check_vrx2_suite(specs) -> None:
    s = by_name(specs)
    assert set(s) == {"imu", "gps", "odometry"}
    imu, gps, odo = s["imu"], s["gps"], s["odometry"]
    assert (imu.rate, gps.rate, odo.rate) == (100.0, 20.0, 10.0)
    np.testing.assert_allclose(imu.position, (0.3, -0.2, 1.3), atol=1e-12)  # instantiated at y = -0.2
    np.testing.assert_allclose(gps.position, (-0.85, 0.0, 1.3), atol=1e-12)
    np.testing.assert_allclose(odo.position, (0.0, 0.0, 0.0), atol=1e-12)
    assert imu.angular_velocity == GYRO and imu.linear_acceleration == ACCEL
    assert gps.horizontal == NoiseParams() and gps.vertical == NoiseParams()  # VRX 2 declares no GPS noise


@pytest.fixture(scope="module")
def vrx2_with_sensors(tmp_path_factory):
    from usv_mujoco.description.convert import convert_description

    source = SHARED / "vrx_wamv" / VRX_LINES["vrx2"] / VRX_ENTRY
    if not source.is_file():
        pytest.skip(f"VRX reference description {source} is missing")
    return convert_description(source, tmp_path_factory.mktemp("v2s") / "wamv.xml", args=SENSOR_ARGS)


def test_the_vrx2_description_gives_vrx2s_sensors(vrx2_with_sensors) -> None:
    check_vrx2_suite(specs_from_mounts(vrx2_with_sensors.params.sensors))
    model = mujoco.MjModel.from_xml_path(str(vrx2_with_sensors.mjcf_path))
    np.testing.assert_allclose(model.site("sensor_imu").pos, (0.3, -0.2, 1.3), atol=1e-9)
    np.testing.assert_allclose(model.site("sensor_gps").pos, (-0.85, 0.0, 1.3), atol=1e-9)


def test_our_wamv_carries_vrx2s_imu_gps_and_odometry() -> None:
    from usv_mujoco.description.load import load_vessel

    vessel = load_vessel("wamv")
    check_vrx2_suite(specs_from_mounts(vessel.params.sensors))
    assert by_name(specs_from_mounts(vessel.params.sensors)) == by_name(VRX2_SENSORS)  # the fallback set agrees
    model = vessel.model
    np.testing.assert_allclose(model.site("sensor_imu").pos, (0.3, -0.2, 1.3), atol=1e-9)


def test_vrx1_hector_plugins_are_read_at_their_rate_without_noise(tmp_path) -> None:
    from usv_mujoco.description.convert import convert_description

    source = SHARED / "vrx_wamv" / VRX_LINES["vrx1"] / VRX_ENTRY
    if not source.is_file():
        pytest.skip(f"VRX reference description {source} is missing")
    result = convert_description(source, tmp_path / "wamv.xml", args=SENSOR_ARGS)
    s = by_name(specs_from_mounts(result.params.sensors))
    assert (s["imu"].rate, s["gps"].rate, s["odometry"].rate) == (15.0, 15.0, 10.0)  # VRX 1: 15 Hz hector
    assert s["imu"].angular_velocity == NoiseParams() and s["imu"].linear_acceleration == NoiseParams()
    np.testing.assert_allclose(s["gps"].position, (-0.85, 0.0, 1.3), atol=1e-12)


def urdf(sensors: str, links: str = "") -> str:
    """vrx1_urdf's vessel with a sensor link 'mast' (at x = 1, z = 2, yawed 90°) and the given blocks."""
    base = vrx1_urdf("")
    extra = (
        '<link name="mast"/><joint name="mast_joint" type="fixed"><parent link="base_link"/><child link="mast"/>'
        f'<origin xyz="1 0 2" rpy="0 0 {math.pi / 2}"/></joint>{links}{sensors}'
    )
    return base.replace("</robot>", extra + "</robot>")


def parse(text: str):
    model = UrdfModel(text)
    parse_vessel_params(text, "t", frames_stub)  # the description's plugin blocks are well formed too
    return parse_sensors(ET.fromstring(text), model.link_pose, model.root)


def gz_imu(x: str, y: str | None = None, pose: str = "0.5 0 0 0 0 0", rate: str = "50") -> str:
    axes = "".join(f"<{a}>{y if (y is not None and a == 'y') else x}</{a}>" for a in "xyz")
    return (f'<gazebo reference="mast"><sensor type="imu" name="i"><update_rate>{rate}</update_rate>'
            f"<pose>{pose}</pose><imu><angular_velocity>{axes}</angular_velocity></imu></sensor></gazebo>")  # fmt: skip


NOISE = '<noise type="gaussian"><stddev>0.1</stddev><bias_mean>0.2</bias_mean><precision>0.01</precision></noise>'


def test_the_mount_composes_the_links_pose_and_the_sensors_pose() -> None:
    (imu,) = parse(urdf(gz_imu(NOISE, pose="0.5 0 0 0 0 0.25")))
    # 0.5 m along the mast's x, which points along base_link +y (yaw 90°)
    np.testing.assert_allclose(imu.position, (1.0, 0.5, 2.0), atol=1e-12)
    np.testing.assert_allclose(imu.rpy, (0.0, 0.0, math.pi / 2 + 0.25), atol=1e-12)
    assert imu.rate == 50.0 and imu.link == "mast"
    assert imu.noise["angular_velocity"] == {"stddev": 0.1, "bias_mean": 0.2, "precision": 0.01}
    assert imu.noise["linear_acceleration"] == {}
    spec = specs_from_mounts([imu])[0]
    assert isinstance(spec, ImuSpec) and spec.angular_velocity == NoiseParams(stddev=0.1, bias_mean=0.2, precision=0.01)


def test_second_sensors_of_a_kind_are_numbered() -> None:
    names = [s.name for s in parse(urdf(gz_imu(NOISE) + gz_imu("")))]
    assert names == ["imu", "imu_2"]


@pytest.mark.parametrize(
    ("blocks", "message"),
    [
        (gz_imu(NOISE, y=""), "x, y and z noise blocks differ"),
        (gz_imu('<noise type="custom"/>'), "noise type 'custom' is not supported"),
        (gz_imu(NOISE.replace("0.1", "abc")), "<stddev> must be a number"),
        (gz_imu(NOISE, pose="1 2 3"), "<pose> must be 6 finite numbers"),
        ('<gazebo><plugin filename="libhector_gazebo_ros_imu.so"><updateRate>15</updateRate>'
         "<accelDrift>0.1 0 0</accelDrift></plugin></gazebo>", "<accelDrift> is not modelled"),
        ('<gazebo reference="nowhere"><sensor type="imu" name="i"><update_rate>5</update_rate></sensor></gazebo>',
         "link 'nowhere' (named by a sensor) is not in the URDF"),
    ],
)  # fmt: skip
def test_bad_sensor_blocks_are_refused_with_the_reason(blocks: str, message: str) -> None:
    with pytest.raises(DescriptionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse(urdf(blocks))


def test_a_sensor_without_a_rate_is_left_out_with_a_warning() -> None:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert parse(urdf(gz_imu(NOISE, rate="0"))) == ()
    assert any(issubclass(w.category, UsvWarning) and "no update rate" in str(w.message) for w in caught)


def test_depth_cameras_and_contact_sensors_are_not_sensors_we_simulate() -> None:
    block = ('<gazebo reference="mast"><sensor type="depth_camera" name="d"><update_rate>30</update_rate></sensor>'
             '<sensor type="contact" name="c"><update_rate>5</update_rate></sensor></gazebo>')  # fmt: skip
    assert parse(urdf(block)) == ()


def test_a_camera_is_read_with_gz_sensors_defaults() -> None:
    block = '<gazebo reference="mast"><sensor type="camera" name="c"><update_rate>30</update_rate></sensor></gazebo>'
    (camera,) = parse(urdf(block))
    assert (camera.kind, camera.name, camera.rate) == ("camera", "camera", 30.0)
    assert camera.image == {"width": 320.0, "height": 240.0, "horizontal_fov": 1.047, "near": 0.1, "far": 100.0}


def test_a_description_without_sensors_runs_with_vrx2s_and_says_so(convert_cached) -> None:
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.runs.scenario import Scenario, VesselSpec

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        prepared = prepare(Scenario(vessel=VesselSpec(model=str(convert_cached("vrx2").mjcf_path)), duration=0.1,
                                    sensors=True))  # fmt: skip
        suite = prepared.sensor_suite()
    assert suite.specs == VRX2_SENSORS
    assert any("declares no sensors" in str(w.message) for w in caught)
