"""The sensors and a task's scoring inside the kernel's compiled loop (step observers) record exactly what they
record after Python steps; the compiled score's sums and pose error are NumPy's to the last bit."""

from __future__ import annotations

import math
import textwrap
from dataclasses import replace

import numpy as np
import pytest

from usv_mujoco.physics import jit, kernel
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment, Waves, Wind
from usv_mujoco.sensors.models import VRX2_SENSORS, SensorSuite
from usv_mujoco.tasks.kernels.score import MAX_GOALS, numpy_sum, pose_error_of, score_of
from usv_mujoco.tasks.runner import TaskMonitor, run_task
from usv_mujoco.tasks.scoring import TaskClock, pose_error
from usv_mujoco.tasks.task import load_task

#: gusts and waves: every force law and every sensor's noise at work
WEATHER = Environment(wind=Wind(speed=6.0, direction=1.0, gust_gain=2.0, gust_tau=2.0),
                      waves=Waves(period=5.0, gain=0.5, direction=0.4), seed=4)  # fmt: skip


def _observed(compiled: bool, steps: int = 900):
    """A boat with the VRX 2 sensors and a station-keeping monitor, stepped ``steps`` steps."""
    from usv_mujoco.sensors.geodesy import VRX_ORIGIN
    from usv_mujoco.tasks.runner import TaskInfo

    sim = Simulation("wamv", WEATHER)
    sim.thrusters.set_commands({"left": 0.7, "right": 0.3}, None)
    suite = SensorSuite(sim, VRX2_SENSORS, np.random.default_rng(11))
    clock = TaskClock(initial=0.5, ready=0.5, running=2.0)
    info = TaskInfo("station-keeping", 0, (), ((2.0, 1.0, 0.3),), VRX_ORIGIN, clock, True, ("left", "right"))
    monitor = TaskMonitor(info)
    probes = []
    if compiled:
        for _ in range(steps // 7):  # calls of uneven length
            sim.advance(7, observers=(suite, monitor))
            probes.append(monitor.probe.copy())
    else:
        for k in range(steps // 7 * 7):
            sim.step()
            suite.after_step(sim)
            monitor.after_step(sim)
            if (k + 1) % 7 == 0:
                probes.append(monitor.probe.copy())
    return sim, suite, monitor, np.array(probes)


@pytest.mark.skipif(not kernel.HAVE_LOOP, reason="needs the compiled loop")
def test_sensors_and_scoring_in_the_compiled_loop_record_what_python_steps_record():
    sim_a, suite_a, monitor_a, probes_a = _observed(compiled=False)
    sim_b, suite_b, monitor_b, probes_b = _observed(compiled=True)
    np.testing.assert_array_equal(sim_a.data.qpos, sim_b.data.qpos)
    assert len(suite_a.readings) == len(suite_b.readings) > 100
    assert {r.kind for r in suite_b.readings} == {"imu", "gps", "odometry"}
    for a, b in zip(suite_a.readings, suite_b.readings):
        assert (a.t, a.name, a.kind) == (b.t, b.name, b.kind)
        assert a.values == b.values  # every channel, bit for bit (noise included)
    np.testing.assert_array_equal(probes_a, probes_b)
    np.testing.assert_array_equal(monitor_a.keeper.keeper, monitor_b.keeper.keeper)
    assert monitor_b.keeper.samples == 500  # the 2 s of running at 4 ms
    assert {int(p) for p in probes_b[:, 0]} == {0, 1, 2, 3}  # every state crossed


@pytest.mark.skipif(not kernel.HAVE_LOOP, reason="needs the compiled loop")
def test_a_task_run_compiled_logs_what_the_python_loop_logs(monkeypatch):
    """``run_task`` (sensors, the controller between the kernel's calls, scoring in the loop) gives the log and
    the samples of the step-by-step Python loop."""
    from usv_mujoco.tasks import runner

    spec = load_task("station-keeping")
    short = replace(spec, clock=TaskClock(initial=1.0, ready=1.0, running=2.0))
    compiled = run_task(short, run=1)
    monkeypatch.setattr(runner.SensorDrive, "compiled", property(lambda self: None))  # step by step
    stepped = run_task(short, run=1)
    assert compiled.samples == stepped.samples == 500
    assert compiled.score == stepped.score
    for column in ("x", "y", "yaw", "pose_error", "score", "task_state", "cmd_left", "thrust_right"):
        np.testing.assert_array_equal(compiled.result[column], stepped.result[column])
    a, b = compiled.result.readings, stepped.result.readings
    assert len(a) == len(b) > 100 and all(r.values == s.values for r, s in zip(a, b))


def test_numpy_sum_adds_in_numpys_order():
    rng = np.random.default_rng(5)
    for n in range(1, MAX_GOALS + 1):
        for _ in range(5):
            values = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, n)
            assert numpy_sum(values, 0, n) == np.sum(values)
            keeper = np.concatenate([[1.0, 0.0], values])  # one sample, these minima
            assert score_of(keeper, False) == np.mean(values)


def test_compiled_pose_error_is_vrxs_formula():
    """d + 0.75^d e_ψ with e_ψ = π − | |g_ψ − ψ| − π | of headings in (−π, π] (VRX's own form), bit for bit
    where the two forms round alike, and to 1e-15 everywhere."""
    rng = np.random.default_rng(6)
    x, y = rng.uniform(-30, 30, 2000), rng.uniform(-30, 30, 2000)
    yaw = rng.uniform(-math.pi, math.pi, 2000)
    goal = (3.0, -2.0, 2.9)
    d = np.hypot(goal[0] - x, goal[1] - y)
    e = math.pi - np.abs(np.abs(goal[2] - yaw) - math.pi)
    np.testing.assert_allclose(pose_error(x, y, yaw, goal), d + 0.75**d * e, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(pose_error(x, y, yaw, goal, head_error=False), d)
    assert pose_error(1.0, 2.0, 0.5, goal) == pose_error_of(1.0, 2.0, 0.5, *goal, True)
    assert isinstance(pose_error(1.0, 2.0, 0.5, goal), float)


SUITE_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from usv_mujoco.physics import jit
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.physics.values import Environment, Wind
    from usv_mujoco.sensors.models import SensorSuite
    sim = Simulation("wamv", Environment(wind=Wind(speed=5.0, direction=0.5, gust_gain=1.0, gust_tau=2.0), seed=3))
    sim.thrusters.set_commands({"left": 0.8, "right": 0.1}, None)
    suite = SensorSuite(sim, rng=np.random.default_rng(2))
    for _ in range(300):
        sim.step()
        suite.after_step(sim)
    print(json.dumps({"compiled": jit.ENABLED, "values": [sorted(r.values.items()) for r in suite.readings]}))
    """
)


@pytest.mark.skipif(not jit.ENABLED, reason="needs numba to compare compiled with uncompiled")
def test_sensor_laws_compiled_and_uncompiled_agree(tmp_path, with_and_without_numba):
    """The sensor laws run by numba and as plain Python (USV_MUJOCO_NO_NUMBA=1) give the same samples."""
    results = {k: r["values"] for k, r in with_and_without_numba(SUITE_SCRIPT, tmp_path).items()}
    assert results[True] == results[False] and len(results[True]) > 100


def _episode(env_id: str, steps: int = 400) -> np.ndarray:
    """Observations and rewards of ``steps`` random control steps of ``env_id`` (seeded), resets included."""
    import gymnasium as gym

    import usv_mujoco.envs  # noqa: F401 - registers the environments

    env = gym.make(env_id, episode_length=6.0)
    env.reset(seed=3)
    actions = np.random.default_rng(4).uniform(-1.0, 1.0, (steps, *env.action_space.shape))
    out = []
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a.astype(np.float32))
        out.append(np.concatenate([obs.astype(float), [reward]]))
        if terminated or truncated:
            env.reset()
    return np.array(out)


@pytest.mark.skipif(not kernel.HAVE_LOOP, reason="needs the compiled loop")
@pytest.mark.parametrize("env_id", ["usv_mujoco/StationKeeping-v0", "usv_mujoco/Wayfinding-v0",
                                    "usv_mujoco/SpeedTracking-v0"])  # fmt: skip
def test_an_environment_stepped_compiled_gives_the_python_loops_episodes(env_id, monkeypatch):
    """The batch's bookkeeping observing the fleet's compiled loop (one call per control step) gives the
    observations and rewards of the Python step loop, bit for bit, through several episode ends."""
    from usv_mujoco.envs.core import EpisodeBatch

    compiled = _episode(env_id)
    monkeypatch.setattr(EpisodeBatch, "compiled", property(lambda self: None))
    stepped = _episode(env_id)
    np.testing.assert_array_equal(compiled, stepped)
    assert np.any(compiled[:, -1] != 0.0)  # rewards were earned
