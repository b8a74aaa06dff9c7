"""Cameras: VRX 2's three from the description, a red buoy where the pinhole model puts it, the pixel noise, a
scenario's frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import DescriptionError, UsvError
from usv_mujoco.sensors.camera import VRX2_CAMERAS, Camera, CameraSpec, camera_specs, mujoco_camera


@pytest.fixture(scope="module")
def scene():
    """The WAM-V at rest with a red marker buoy 20 m ahead, 3 m to starboard, and its front left camera."""
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.world.objects import WorldObject
    from usv_mujoco.world.scene import with_objects

    vessel = load_vessel("wamv")
    spec = camera_specs(vessel.params.sensors)[0]
    buoy = WorldObject("mb_marker_buoy_red", "red", (20.0, -3.0, 0.0))
    cameras = (mujoco_camera(spec), mujoco_camera(CameraSpec(name="clean", stddev=0.0)))
    sim = Simulation(with_objects(vessel, (buoy,), cameras), dt=0.004)
    return sim, spec


def _body(sim, point):
    from usv_mujoco.physics.frames import quat_to_mat

    q = sim.data.qpos
    return quat_to_mat(q[3:7]).T @ (np.asarray(point, float) - q[0:3])


def test_our_description_declares_vrx2s_cameras():
    from usv_mujoco.description.load import load_vessel

    ours = camera_specs(load_vessel("wamv").params.sensors)
    for a, b in zip(ours, VRX2_CAMERAS, strict=True):
        assert (a.name, a.rate, a.position, a.width, a.height, a.horizontal_fov, a.near, a.far, a.stddev) == (
            b.name, b.rate, b.position, b.width, b.height, b.horizontal_fov, b.near, b.far, b.stddev)  # fmt: skip
        assert a.rpy == pytest.approx(b.rpy, abs=1e-12)
    front = VRX2_CAMERAS[0]
    assert front.focal == pytest.approx(762.7, abs=0.05)  # 640 / tan 40°
    assert math.degrees(front.vertical_fov) == pytest.approx(50.5, abs=0.05)
    assert VRX2_CAMERAS[2].rpy[2] == pytest.approx(-math.pi / 2)  # middle right: to starboard
    assert camera_specs(()) == VRX2_CAMERAS  # a description without cameras gets VRX 2's


def test_a_red_buoy_has_red_pixels_where_the_pinhole_model_puts_it(scene):
    sim, spec = scene
    clean = Camera(CameraSpec(name="clean", stddev=0.0), sim.model)
    image = clean.image(sim.data).astype(int)
    clean.close()
    red = (image[..., 0] > 120) & (image[..., 1] < 60) & (image[..., 2] < 60)
    rows, cols = np.nonzero(red)
    assert rows.size > 30
    top = spec.project(_body(sim, (20.0, -3.0, 0.575)))  # the cylinder's top and its waterline
    bottom = spec.project(_body(sim, (20.0, -3.0, 0.0)))
    assert top is not None and bottom is not None
    assert float(np.median(cols)) == pytest.approx((top[0] + bottom[0]) / 2, abs=1.5)
    assert rows.min() == pytest.approx(top[1], abs=2.0)
    assert rows.max() == pytest.approx(bottom[1], abs=2.0)
    distance = float(np.linalg.norm(_body(sim, (20.0, -3.0, 0.3)) - np.asarray(spec.position)))
    width = np.count_nonzero(red[int(np.median(rows))])  # 0.3 m across at 20 m: f 0.3 / d pixels
    assert width == pytest.approx(spec.focal * 0.3 / distance, abs=2.0)
    assert spec.project(_body(sim, (-20.0, 0.0, 0.0))) is None  # behind it


def test_the_pixel_noise_is_vrxs(scene):
    sim, spec = scene
    noisy = Camera(spec, sim.model, np.random.default_rng(5))
    clean = Camera(CameraSpec(name="clean", stddev=0.0), sim.model)
    reference = clean.image(sim.data).astype(float)
    delta = (noisy.image(sim.data).astype(float) - reference)[(reference > 10) & (reference < 245)]  # not clipped
    noisy.close()
    clean.close()
    sigma = math.sqrt((0.007 * 255) ** 2 + 1 / 12)  # σ 0.007 on [0, 1], rounded to whole counts
    n = delta.size
    assert abs(delta.mean()) < 4 * sigma / math.sqrt(n)
    assert delta.std() == pytest.approx(sigma, rel=4 * math.sqrt(2 / n) + 0.01)


def test_the_objects_group_is_drawn():
    from usv_mujoco.sensors.camera import OBJECTS_SEEN
    from usv_mujoco.world.scene import OBJECT_GROUP

    assert OBJECTS_SEEN == OBJECT_GROUP


def test_a_camera_from_a_description_and_its_errors():
    import xml.etree.ElementTree as ET

    from usv_mujoco.description.sensor_mounts import _sdf_sensor

    sensor = ET.fromstring(
        '<sensor type="camera" name="c"><update_rate>15</update_rate><pose>1 0 2 0 0.1 0.2</pose>'
        "<camera><horizontal_fov>1.0</horizontal_fov><image><width>640</width><height>480</height>"
        "</image><noise><type>gaussian</type><stddev>0.01</stddev></noise></camera></sensor>"
    )
    (kind, fields), = _sdf_sensor(sensor, "base_link", lambda link: np.eye(4))  # fmt: skip
    assert kind == "camera" and fields["rate"] == 15.0
    assert fields["image"] == {"width": 640.0, "height": 480.0, "horizontal_fov": 1.0, "near": 0.1, "far": 100.0}
    assert fields["noise"]["pixel"]["stddev"] == 0.01
    bad = ET.fromstring('<sensor type="camera"><update_rate>15</update_rate><camera><image><width>64.5</width>'
                        "</image></camera></sensor>")  # fmt: skip
    with pytest.raises(DescriptionError, match="whole number of pixels"):
        _sdf_sensor(bad, "base_link", lambda link: np.eye(4))
    with pytest.raises(UsvError, match="horizontal_fov"):
        CameraSpec(horizontal_fov=4.0)


def test_a_scenario_with_cameras_writes_their_frames(tmp_path):
    from usv_mujoco.runs.outputs import write_run_outputs
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.runs.scenario import Scenario

    with pytest.raises(UsvError, match="camera_rate"):
        Scenario(camera_rate=-1.0)
    import mujoco

    plain = prepare(Scenario(duration=0.1))
    assert plain.camera_recorder() is None  # off by default: no camera in the model either
    assert mujoco.mj_name2id(plain.simulation.model, mujoco.mjtObj.mjOBJ_CAMERA, "camera_camera") < 0
    result = prepare(Scenario(duration=1.0, camera_rate=2.0)).run()
    assert [(t, name) for t, name, _ in result.cameras.frames] == [
        (pytest.approx(t), n) for t in (0.5, 1.0) for n in ("camera", "camera_2", "camera_3")
    ]
    write_run_outputs(result, tmp_path)
    for name in ("camera", "camera_2", "camera_3"):
        assert sorted(p.name for p in (tmp_path / "camera" / name).iterdir()) == [
            "frame_000000.png",
            "frame_000001.png",
        ]
    from PIL import Image

    with Image.open(tmp_path / "camera" / "camera" / "frame_000001.png") as png:
        assert png.size == (1280, 720) and png.mode == "RGB"
    assert "camera_rate = 2.0" in result.scenario.to_toml()
