"""The acoustic pinger receiver: range, bearing and elevation against the geometry at known poses, the noise's
statistics against its σ, its description read from VRX's plugins and ours, and its own CSV file."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SHARED, VRX_ENTRY, VRX_LINES

from usv_mujoco.errors import DescriptionError, UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.sensors.models import VRX2_PINGER, PingerSpec, SensorSuite, pinger_spec, specs_from_mounts
from usv_mujoco.sensors.noise import NoiseParams


def posed_suite(spec: PingerSpec, position, rpy) -> SensorSuite:
    """A receiver on a WAM-V placed at ``position`` [m] with attitude ``rpy`` [rad] (nothing stepped)."""
    sim = Simulation("wamv")
    sim.data.qpos[0:3] = position
    sim.data.qpos[3:7] = euler_zyx_to_quat(*rpy)
    return SensorSuite(sim, (spec,))


def expected(position, rpy, pinger, lever=(0.0, 0.0, 0.0)) -> tuple[float, float, float]:
    """Range, bearing, elevation of ``pinger`` from a receiver at ``lever`` on base_link: d = Rᵀ (p − o − R l)."""
    rot = quat_to_mat(euler_zyx_to_quat(*rpy))
    d = rot.T @ (np.asarray(pinger) - np.asarray(position) - rot @ np.asarray(lever))
    return float(np.linalg.norm(d)), math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))


@pytest.mark.parametrize(("position", "rpy", "pinger", "lever"), [
    ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (10.0, 0.0, -2.0), (0.0, 0.0, 0.0)),  # dead ahead, 2 m down
    ((-532.0, 162.0, 0.1), (0.0, 0.0, 1.0), (-560.0, 185.0, -2.0), (0.0, 0.0, 0.0)),  # VRX's spawn, ap0's pinger
    ((5.0, -3.0, 0.2), (0.1, -0.05, -2.5), (-4.0, 6.0, -2.0), (0.5, -0.2, 0.3)),  # rolled, pitched, off-centre
    ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), (0.0, -7.0, 1.0), (0.0, 0.0, 0.0)),  # facing north: starboard
])  # fmt: skip
def test_range_bearing_and_elevation_are_the_geometry_of_the_pinger_in_the_receiver_frame(position, rpy, pinger,
                                                                                          lever):  # fmt: skip
    suite = posed_suite(PingerSpec(position=lever, pinger=pinger), position, rpy)
    (reading,) = suite.poll()
    v = reading.values
    r, b, e = expected(position, rpy, pinger, lever)
    assert reading.kind == "pinger" and reading.name == "pinger"
    assert (v["range"], v["bearing"], v["elevation"]) == pytest.approx((r, b, e), abs=1e-12)
    assert (v["true_range"], v["true_bearing"], v["true_elevation"]) == pytest.approx((r, b, e), abs=1e-12)
    assert (v["pinger_x"], v["pinger_y"], v["pinger_z"]) == tuple(pinger)


def test_a_pinger_moved_by_the_task_is_measured_where_it_went():
    suite = posed_suite(PingerSpec(rate=250.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    suite.poll()
    suite.set_pinger("pinger", (0.0, 12.0, -2.0))
    suite.sim.step()
    (reading,) = suite.poll()
    x, y, z = suite.sim.data.qpos[0:3]
    assert reading.values["bearing"] == pytest.approx(math.atan2(12.0 - y, -x), abs=0.01)  # to port: +90°
    assert reading.values["bearing"] == pytest.approx(math.pi / 2, abs=0.02)
    with pytest.raises(UsvError, match="no pinger receiver 'gps'"):
        suite.set_pinger("gps", (0.0, 0.0, 0.0))
    for bad in ((0.0, math.nan, 0.0), ("a", 1, 2), 5, (1.0, 2.0)):
        with pytest.raises(UsvError, match="3 finite numbers"):
            suite.set_pinger("pinger", bad)


def test_the_noise_has_vrxs_standard_deviations_and_no_bias():
    """VRX: σ 3 m on the range, 0.01 rad on bearing and elevation; 4000 samples (one per step) of a drifting
    hull, the error (measured − true) within three sampling errors of zero mean and of σ."""
    spec = PingerSpec(rate=250.0, range=VRX2_PINGER.range, angles=VRX2_PINGER.angles, pinger=(40.0, 30.0, -2.0))
    suite = SensorSuite(Simulation("wamv"), (spec,), np.random.default_rng(7))
    readings = suite.poll()
    for _ in range(3999):
        suite.sim.step({"left": 0.3, "right": 0.5})
        readings += suite.poll()
    assert len(readings) == 4000
    for channel, sigma in (("range", 3.0), ("bearing", 0.01), ("elevation", 0.01)):
        error = np.array([r.values[channel] - r.values[f"true_{channel}"] for r in readings])
        n = error.size
        assert abs(error.mean()) < 3 * sigma / math.sqrt(n)
        assert error.std(ddof=1) == pytest.approx(sigma, abs=3 * sigma / math.sqrt(2 * n))
    bearings = np.array([r.values["true_bearing"] for r in readings])
    assert np.ptp(bearings) > 0.05  # the true geometry moved under the noise


def test_vrx_descriptions_declare_the_receiver_and_runs_sample_only_the_navigation_sensors(tmp_path):
    from usv_mujoco.description.convert import convert_description
    from usv_mujoco.description.load import load_vessel

    for line in ("vrx2", "vrx1"):
        source = SHARED / "vrx_wamv" / VRX_LINES[line] / VRX_ENTRY
        if not source.is_file():
            pytest.skip(f"VRX reference description {source} is missing")
        result = convert_description(source, tmp_path / line / "wamv.xml", args={"pinger_enabled": "true"})
        assert [m.kind for m in result.params.sensors] == ["pinger"]
        assert pinger_spec(result.params.sensors) == VRX2_PINGER  # σ 3 m / 0.01 rad, 1 Hz, at base_link's origin
        assert specs_from_mounts(result.params.sensors) == ()  # a plain run listens to no pinger
    ours = load_vessel("wamv").params.sensors
    assert pinger_spec(ours) == VRX2_PINGER
    assert [s.kind for s in specs_from_mounts(ours)] == ["imu", "gps", "odometry"]
    assert VRX2_PINGER.pinger == (-528.0, 191.0, -2.0)  # wamv_gazebo.urdf.xacro's default position


def test_differing_bearing_and_elevation_noise_is_refused_in_words():
    import xml.etree.ElementTree as ET

    from usv_mujoco.description.sensor_mounts import parse_sensors

    def block(tag: str, sigma: float) -> str:
        return f"<{tag}><noise><type>gaussian</type><stddev>{sigma}</stddev></noise></{tag}>"

    text = ('<robot name="r"><link name="base_link"/><gazebo><plugin filename="libAcousticPingerPlugin.so" '
            f'name="p"><position>1 2 -3</position>{block("range_noise", 2.0)}{block("bearing_noise", 0.01)}'
            f'{block("elevation_noise", 0.02)}</plugin></gazebo></robot>')  # fmt: skip
    with pytest.raises(DescriptionError, match="bearing and elevation noise blocks differ"):
        parse_sensors(ET.fromstring(text), lambda link: np.eye(4), "base_link")
    (mount,) = parse_sensors(ET.fromstring(text.replace("0.02", "0.01").replace("</position>", "</position>"
                             "<update_rate>4</update_rate>")), lambda link: np.eye(4), "base_link")  # fmt: skip
    assert (mount.kind, mount.rate, mount.target) == ("pinger", 4.0, (1.0, 2.0, -3.0))
    assert pinger_spec((mount,)).range == NoiseParams(stddev=2.0)


def test_pinger_samples_go_to_pinger_csv_not_sensors_csv(tmp_path):
    from usv_mujoco.sensors.log import sensor_csv_lines, write_pinger_csv
    from usv_mujoco.sensors.models import ImuSpec

    suite = SensorSuite(Simulation("wamv"), (ImuSpec(rate=10.0), PingerSpec(rate=5.0)))
    readings = suite.poll()
    for _ in range(250):
        suite.sim.step()
        readings += suite.poll()
    pings = [r for r in readings if r.kind == "pinger"]
    assert len(pings) == 6 and len(readings) == 6 + 11
    assert sensor_csv_lines(readings).count("\n") == 11  # the IMU's only
    path = write_pinger_csv(tmp_path / "pinger.csv", readings)
    lines = path.read_text().splitlines()
    assert lines[0] == ("t,sensor,range,bearing,elevation,true_range,true_bearing,true_elevation,pinger_x,"
                        "pinger_y,pinger_z")  # fmt: skip
    assert len(lines) == 7
    cells = lines[-1].split(",")
    assert float(cells[0]) == pytest.approx(pings[-1].t) and cells[1] == "pinger"
    assert float(cells[2]) == pytest.approx(pings[-1].values["range"], rel=1e-11)
    assert write_pinger_csv(tmp_path / "none.csv", [r for r in readings if r.kind != "pinger"]) is None
    assert not (tmp_path / "none.csv").exists()
    assert write_pinger_csv(path, [r for r in readings if r.kind != "pinger"]) is None  # the folder written again
    assert not path.exists()  # by a run without a pinger: the earlier run's pinger.csv does not stay


def test_a_pinger_plugin_without_a_rate_is_left_out_with_a_warning():
    import xml.etree.ElementTree as ET

    from usv_mujoco.description.sensor_mounts import parse_sensors
    from usv_mujoco.errors import UsvWarning

    text = ('<robot name="r"><link name="base_link"/><gazebo><plugin filename="libAcousticPingerPlugin.so" '
            'name="p"><update_rate>0</update_rate></plugin></gazebo></robot>')  # fmt: skip
    with pytest.warns(UsvWarning, match="no update rate"):
        assert parse_sensors(ET.fromstring(text), lambda link: np.eye(4), "base_link") == ()
