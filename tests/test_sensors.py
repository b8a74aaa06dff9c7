"""Sensor models: the specific force's closed forms, an IMU at rest reading +g up, the GPS round trip to the
antenna's ENU position within a millimetre, sample rates independent of dt, odometry = the true state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.sensors.geodesy import to_enu
from usv_mujoco.sensors.models import VRX2_SENSORS, GpsSpec, ImuSpec, OdometrySpec, SensorSuite, specific_force

G = 9.81


def test_specific_force_closed_forms():
    eye = np.eye(3)
    np.testing.assert_allclose(specific_force([0, 0, 0], eye, [0, 0, 0], [0, 0, 0], [1, 2, 3], G), [0, 0, G])
    # spinning at 2 rad/s about z, 1.5 m ahead of the axis: centripetal 1.5 · 2² towards the axis
    np.testing.assert_allclose(specific_force([0, 0, 0], eye, [0, 0, 0], [0, 0, 2.0], [1.5, 0, 0], G),
                               [-6.0, 0, G], atol=1e-12)  # fmt: skip
    # angular acceleration 3 rad/s² about z at 1.5 m: tangential 4.5 m/s² along +y
    np.testing.assert_allclose(specific_force([0, 0, 0], eye, [0, 0, 3.0], [0, 0, 0], [1.5, 0, 0], G),
                               [0, 4.5, G], atol=1e-12)  # fmt: skip
    rolled = quat_to_mat(euler_zyx_to_quat(math.pi / 2, 0.0, 0.0))  # on its side: gravity along body +y
    np.testing.assert_allclose(specific_force([0, 0, 0], rolled, [0, 0, 0], [0, 0, 0], [0, 0, 0], G),
                               [0, G, 0], atol=1e-12)  # fmt: skip
    # the body origin accelerating east at 2 m/s², yawed 90°: body -y
    yawed = quat_to_mat(euler_zyx_to_quat(0.0, 0.0, math.pi / 2))
    np.testing.assert_allclose(specific_force([2.0, 0, 0], yawed, [0, 0, 0], [0, 0, 0], [0, 0, 0], G),
                               [0, -2.0, G], atol=1e-12)  # fmt: skip


def quiet(*specs):
    return SensorSuite(Simulation("wamv"), specs)


def test_an_imu_at_rest_reads_gravity_up_and_no_rotation():
    suite = quiet(ImuSpec())
    sim = suite.sim
    readings = []
    for _ in range(500):
        sim.step()
        readings += suite.poll()
    last = readings[-1].values
    g = sim.vessel.gravity
    rot = quat_to_mat(sim.data.qpos[3:7])  # the hull sits at its equilibrium pitch: gravity tilts in body axes
    accel = np.array([last[f"accel_{a}"] for a in "xyz"])
    np.testing.assert_allclose(accel, rot.T @ [0.0, 0.0, g], atol=0.01)
    assert np.linalg.norm(accel) == pytest.approx(g, rel=1e-3)
    assert max(abs(last[f"gyro_{a}"]) for a in "xyz") < 1e-3
    assert len(readings) == 1 + 2.0 * 100  # the first poll, then 100 Hz for 2 s


def test_the_gps_gives_back_the_antenna_position_within_a_millimetre():
    suite = quiet(GpsSpec())
    sim = suite.sim
    sim.step({"left": 1.0, "right": 0.4})
    fixes = []
    for _ in range(2500):
        sim.step()
        fixes += suite.poll()
    fix = fixes[-1].values
    x, y, z = to_enu(fix["latitude"], fix["longitude"], fix["altitude"])
    assert np.hypot(fix["true_x"], fix["true_y"]) > 5.0  # it moved
    assert max(abs(x - fix["true_x"]), abs(y - fix["true_y"]), abs(z - fix["true_z"])) < 1e-3
    rot, pos = quat_to_mat(sim.data.qpos[3:7]), sim.data.qpos[0:3]
    np.testing.assert_allclose([fix["true_x"], fix["true_y"], fix["true_z"]], pos + rot @ [-0.85, 0.0, 1.3],
                               atol=0.02)  # the antenna, 4 ms before the end at most  # fmt: skip


@pytest.mark.parametrize("rate", [30.0, 7.0, 1000.0])
def test_each_sensor_samples_at_its_rate_whatever_dt(rate: float):
    suite = quiet(ImuSpec(rate=rate), OdometrySpec(rate=10.0))
    sim = suite.sim
    times: dict[str, list[float]] = {"imu": [], "odometry": []}
    for _ in range(2500):  # 10 s at 4 ms
        sim.step()
        for r in suite.poll():
            times[r.name].append(r.t)
    period = 1.0 / rate
    expected = 1 + 10.0 * rate if rate < 250.0 else 2500  # the first poll, then the rate; above 1/dt: every step
    assert len(times["imu"]) == expected
    assert len(times["odometry"]) == 101
    if rate < 250:
        lateness = np.array(times["imu"]) - np.arange(len(times["imu"])) * period
        assert lateness.min() >= -1e-9 and lateness.max() < sim.dt + 1e-9  # at most one step late


def test_odometry_is_the_true_state():
    suite = quiet(OdometrySpec())
    sim = suite.sim
    sim.step({"left": 0.8, "right": 0.2})
    for _ in range(1000):
        sim.step()
        readings = suite.poll()
        if readings:
            last, state = readings[-1].values, sim.state()
    assert [last["x"], last["y"], last["yaw"]] == pytest.approx([*state.position[:2], state.euler[2]], abs=1e-9)
    assert [last["u"], last["v"], last["r"]] == pytest.approx([state.nu[0], state.nu[1], state.nu[5]], abs=1e-9)


def test_the_vrx2_sensors_are_seeded():
    a, b = (SensorSuite(Simulation("wamv"), VRX2_SENSORS, np.random.default_rng(3)) for _ in range(2))
    for suite in (a, b):
        for _ in range(100):
            suite.sim.step()
            suite.last = suite.poll() or getattr(suite, "last", [])
    assert a.last == b.last and a.last[0].values["accel_z"] != a.last[0].values["true_accel_z"]


def test_bad_sensor_sets_are_refused():
    with pytest.raises(UsvError, match="sensor names must differ"):
        quiet(ImuSpec(), ImuSpec())
    with pytest.raises(UsvError, match=r"rate must be in \(0, 10000\] Hz"):
        quiet(GpsSpec(rate=0.0))


def test_the_imu_noise_is_applied_with_the_time_since_its_last_sample():
    """The same generator replayed by hand: each channel's noise sees dt = the time since the sensor's
    previous sample (the dynamic bias depends on it), gyro then accelerometer."""
    from usv_mujoco.sensors.noise import GaussianNoise

    spec = VRX2_SENSORS[0]
    suite = SensorSuite(Simulation("wamv"), [spec], np.random.default_rng(11))
    replay = np.random.default_rng(11)
    gyro = GaussianNoise(spec.angular_velocity, replay, (3,))
    accel = GaussianNoise(spec.linear_acceleration, replay, (3,))
    previous = suite.sim.time
    for _ in range(300):
        suite.sim.step()
        for r in suite.poll():
            dt = r.t - previous
            previous = r.t
            v = r.values
            np.testing.assert_array_equal([v[f"gyro_{a}"] for a in "xyz"],
                                          gyro.apply([v[f"true_gyro_{a}"] for a in "xyz"], dt))  # fmt: skip
            np.testing.assert_array_equal([v[f"accel_{a}"] for a in "xyz"],
                                          accel.apply([v[f"true_accel_{a}"] for a in "xyz"], dt))  # fmt: skip
