"""The compiled force kernel reproduces the reference force models (trajectories equal to 1e-9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco import fastpath
from usv_mujoco.forces.current import CurrentParams
from usv_mujoco.forces.waves import WaveParams
from usv_mujoco.forces.wind import WindParams
from usv_mujoco.model import load_vessel
from usv_mujoco.models import MODELS_DIR
from usv_mujoco.simulation import Environment, InitialState, Simulation

pytestmark = pytest.mark.skipif(not fastpath.HAVE_NUMBA, reason="numba not installed")

ENV = Environment(
    wind=WindParams(speed=7.0, direction=1.1, gust_gain=1.5, gust_tau=2.0),
    waves=WaveParams(period=4.0, gain=0.4, direction=0.3),
    current=CurrentParams(speed=0.4, direction=2.0),
    seed=11,
)


def schedule(t: float) -> tuple[dict[str, float], dict[str, float]]:
    return {"left": 0.3 + 0.6 * math.sin(0.3 * t), "right": 0.9}, {"left": 0.2 * math.sin(0.2 * t), "right": -0.1}


@pytest.mark.parametrize(
    "args",
    [{}, {"x_dot_u": "129", "y_dot_v": "258", "n_dot_r": "300"}],
    ids=["vrx1-values", "large-added-mass"],
)
def test_fast_kernel_matches_reference_trajectory(args):
    vessel = load_vessel(MODELS_DIR / "wamv" / "wamv.urdf.xacro", xacro_args=args) if args else load_vessel("wamv")
    init = InitialState(roll=0.1, yaw=0.5, speed=1.0)
    sims = [Simulation(vessel, ENV, initial=init, backend=b) for b in ("python", "fast")]
    for k in range(2500):
        cmd, ang = schedule(k * 0.004)
        for sim in sims:
            sim.step(cmd, ang)
    ref, fast = sims
    np.testing.assert_allclose(fast.data.qpos, ref.data.qpos, atol=1e-9, rtol=0)
    np.testing.assert_allclose(fast.data.qvel, ref.data.qvel, atol=1e-9, rtol=0)
    for name in ref.wrenches:
        np.testing.assert_allclose(fast.wrenches[name], ref.wrenches[name], atol=1e-6, rtol=1e-9)
    np.testing.assert_allclose(fast.thrusters.thrust, ref.thrusters.thrust, atol=1e-9)
    np.testing.assert_allclose(fast.wind_world, ref.wind_world, atol=1e-12)


@pytest.mark.skipif(not fastpath.HAVE_LOOP, reason="compiled step loop unavailable")
def test_compiled_loop_equals_stepping():
    a = Simulation("wamv", ENV, backend="fast")
    b = Simulation("wamv", ENV, backend="python")
    for sim in (a, b):
        sim.thrusters.set_commands({"left": 0.7, "right": 0.5}, None)
    a.advance(5000)  # crosses a batch of pre-drawn gust deviates
    for _ in range(5000):
        b.step()
    assert a.steps == b.steps == 5000
    assert a.time == pytest.approx(b.time, abs=1e-12)
    np.testing.assert_allclose(a.data.qpos, b.data.qpos, atol=1e-9, rtol=0)
    np.testing.assert_allclose(a.data.qvel, b.data.qvel, atol=1e-9, rtol=0)


def test_fast_kernel_reports_divergence():
    from usv_mujoco.errors import DivergenceError

    sim = Simulation("wamv", backend="fast")
    sim.data.qvel[0] = 1e6
    with pytest.raises(DivergenceError, match="diverged at t"):
        sim.step()
