"""Fleet stepping and the benchmark's plumbing (no timing assertions: figures come from `usv-mujoco bench`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco import fastpath
from usv_mujoco.errors import UsvError
from usv_mujoco.simulation import Simulation

pytestmark = pytest.mark.skipif(not fastpath.HAVE_LOOP, reason="compiled loop unavailable")


def test_fleet_vessels_match_a_single_simulation():
    from usv_mujoco.fleet import Fleet

    fleet = Fleet(4, "wamv", spacing=20.0)
    commands = [{"left": 0.2 * i, "right": 0.5} for i in range(4)]
    for i, c in enumerate(commands):
        fleet.set_commands(i, c)
    fleet.advance(1000)
    for i, c in enumerate(commands):
        single = Simulation("wamv")
        single.thrusters.set_commands(c, None)
        single.advance(1000)
        np.testing.assert_allclose(fleet.qpos(i)[:2] - fleet.origins[i, :2], single.data.qpos[0:2], atol=1e-9)
        np.testing.assert_allclose(fleet.qpos(i)[2:], single.data.qpos[2:7], atol=1e-9)
        np.testing.assert_allclose(fleet.positions()[i], fleet.origins[i] + single.data.qpos[0:3], atol=1e-9)


def test_benchmark_reports_every_figure():
    from usv_mujoco.bench import run_benchmark

    r = run_benchmark(steps=200, repeat=1, fleet=3)
    for key in ("bare_steps_per_s", "full_steps_per_s", "full_over_bare", "realtime_factor",
                "fleet_vessel_steps_per_s", "fleet_over_bare", "fossen3dof_steps_per_s",
                "fossen3dof_run_steps_per_s"):  # fmt: skip
        assert r[key] is not None and math.isfinite(r[key]) and r[key] > 0
    assert r["realtime_factor"] == pytest.approx(r["full_steps_per_s"] * r["dt"])
    assert r["fleet_scaling"] is None  # only when asked for


def test_benchmark_fleet_scaling_reports_each_size():
    from usv_mujoco.bench import run_benchmark

    r = run_benchmark(steps=200, repeat=1, fleet=2, fleet_sizes=(2, 5))["fleet_scaling"]
    assert [row["n"] for row in r["sizes"]] == [2, 5]
    for row in r["sizes"]:
        assert row["build_s"] > 0 and row["vessel_steps_per_s"] > 0
        assert row["build_s_per_vessel"] == pytest.approx(row["build_s"] / row["n"])
    assert r["largest_over_smallest_per_vessel"] == pytest.approx(
        r["sizes"][1]["vessel_steps_per_s"] / r["sizes"][0]["vessel_steps_per_s"])  # fmt: skip


def test_a_fleet_of_several_models_steps_each_vessel_as_alone_and_gusts_follow_the_vessel_index():
    """Vessels beyond the first model (GROUP_SIZE each) follow a lone Simulation too, and each vessel's gusts
    come from its own generator: vessel i moves the same in fleets of different sizes."""
    from usv_mujoco.fleet import GROUP_SIZE, Fleet
    from usv_mujoco.simulation import Environment, WindParams

    n = GROUP_SIZE + 3
    calm = Fleet(n, "wamv", spacing=20.0)
    assert [(g.start, g.stop) for g in calm.groups] == [(0, GROUP_SIZE), (GROUP_SIZE, n)]
    last = n - 1
    calm.set_commands(last, {"left": 0.7, "right": 0.3})
    calm.advance(800)
    lone = Simulation("wamv")
    lone.thrusters.set_commands({"left": 0.7, "right": 0.3}, None)
    lone.advance(800)
    np.testing.assert_allclose(calm.qpos(last)[2:], lone.data.qpos[2:7], atol=1e-9)
    np.testing.assert_allclose(calm.positions()[last, :2] - calm.origins[last, :2], lone.data.qpos[:2], atol=1e-9)

    gusty = Environment(wind=WindParams(speed=8.0, direction=0.5, gust_gain=1.0, gust_tau=2.0), seed=5)
    big, small = Fleet(n, "wamv", gusty), Fleet(GROUP_SIZE + 1, "wamv", gusty)
    for fleet in (big, small):
        fleet.set_commands(GROUP_SIZE, {"left": 0.5, "right": 0.5})
        fleet.advance(3000)
    np.testing.assert_array_equal(big.qpos(GROUP_SIZE), small.qpos(GROUP_SIZE))
    assert not np.allclose(big.qpos(GROUP_SIZE)[3:], big.qpos(GROUP_SIZE - 1)[3:])  # another vessel, other gusts
    with pytest.raises(UsvError, match=rf"vessel index must be in \[0, {n - 1}\], got {n}"):
        big.qpos(n)
