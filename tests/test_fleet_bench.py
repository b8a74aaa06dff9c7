"""Fleet stepping and the benchmark's plumbing (no timing assertions: figures come from `usv-mujoco bench`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco import fastpath
from usv_mujoco.simulation import Simulation

pytestmark = pytest.mark.skipif(not fastpath.HAVE_LOOP, reason="compiled loop unavailable")


def test_fleet_vessels_match_a_single_simulation():
    from usv_mujoco.fleet import Fleet

    fleet = Fleet(4, "wamv", spacing=20.0)
    commands = [{"left": 0.2 * i, "right": 0.5} for i in range(4)]
    for i, c in enumerate(commands):
        fleet.set_commands(i, c)
    fleet.advance(1000)
    start = fleet.model.body_pos[fleet.bodies]
    for i, c in enumerate(commands):
        single = Simulation("wamv")
        single.thrusters.set_commands(c, None)
        single.advance(1000)
        qa = fleet.qadr[i]
        np.testing.assert_allclose(fleet.data.qpos[qa : qa + 2] - start[i, :2], single.data.qpos[0:2], atol=1e-9)
        np.testing.assert_allclose(fleet.data.qpos[qa + 2 : qa + 7], single.data.qpos[2:7], atol=1e-9)


def test_benchmark_reports_every_figure():
    from usv_mujoco.bench import run_benchmark

    r = run_benchmark(steps=200, repeat=1, fleet=3)
    for key in ("bare_steps_per_s", "full_steps_per_s", "full_over_bare", "realtime_factor",
                "fleet_vessel_steps_per_s", "fleet_over_bare", "fossen3dof_steps_per_s"):  # fmt: skip
        assert r[key] is not None and math.isfinite(r[key]) and r[key] > 0
    assert r["realtime_factor"] == pytest.approx(r["full_steps_per_s"] * r["dt"])
