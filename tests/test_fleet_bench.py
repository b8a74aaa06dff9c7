"""Fleet stepping and the benchmark's plumbing (no timing assertions: figures come from `usv-mujoco bench`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.physics import kernel
from usv_mujoco.physics.simulation import Simulation

pytestmark = pytest.mark.skipif(not kernel.HAVE_LOOP, reason="compiled loop unavailable")


def test_fleet_vessels_match_a_single_simulation():
    from usv_mujoco.physics.fleet import Fleet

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
    from usv_mujoco.bench.measure import run_benchmark

    r = run_benchmark(steps=200, repeat=1, fleet=3)
    for key in ("bare_steps_per_s", "full_steps_per_s", "full_over_bare", "realtime_factor",
                "fleet_vessel_steps_per_s", "fleet_over_bare", "fossen3dof_steps_per_s",
                "fossen3dof_run_steps_per_s"):  # fmt: skip
        assert r[key] is not None and math.isfinite(r[key]) and r[key] > 0
    assert r["realtime_factor"] == pytest.approx(r["full_steps_per_s"] * r["dt"])
    assert r["fleet_scaling"] is None  # only when asked for
    envs = r["single_env"]  # each environment against its own fleet of one stepped raw
    assert set(envs) == {"StationKeeping-v0", "SpeedTracking-v0", "FollowPath-v0"}
    assert all(0 < e["env_over_kernel"] and math.isfinite(e["env_steps_per_s"]) for e in envs.values())
    th = r["fleet_threads"]  # two threads: the machine's own ceiling beside the fleet's, from the same repeat
    assert th["threads"] == 2 and th["machine_two_over_one_range"] == [th["machine_two_over_one"]] * 2
    assert th["threaded_over_machine"] == pytest.approx(th["threaded_over_one"] / th["machine_two_over_one"])


def test_the_thread_ceiling_steps_copies_of_the_fleets_groups_bare_and_leaves_the_fleet_alone():
    """bench's ceiling of the thread scaling: bare mj_step of copies of the fleet's group models, in the
    compiled loop (the same states as MuJoCo's own steps), on one thread then shared over a pool: every copy
    stepped n steps from the fleet's poses in each pass (a timing ratio is bench's to report, not a test's: on
    a loaded machine one worker's ratio read 0.71)."""
    from concurrent.futures import ThreadPoolExecutor

    import mujoco

    from usv_mujoco.bench.ceiling import BareGroups
    from usv_mujoco.bench.measure import _bench_vessel
    from usv_mujoco.physics import kernel
    from usv_mujoco.physics.fleet import Fleet

    vessel, env = _bench_vessel()
    fleet = Fleet(4, vessel, env, threads=2)
    assert len(fleet.groups) == 2
    fleet.advance(3)
    before = [g.data.qpos.copy() for g in fleet.groups]
    model = fleet.groups[0].model
    compiled, python = mujoco.MjData(model), mujoco.MjData(model)
    kernel.bare_steps(kernel.MJ_STEP_ADDRESS, 7, model._address, compiled._address)
    for _ in range(7):
        mujoco.mj_step(model, python)
    assert compiled.time == python.time == pytest.approx(7 * model.opt.timestep)
    np.testing.assert_array_equal(compiled.qpos, python.qpos)
    bare = BareGroups(fleet)
    with ThreadPoolExecutor(2) as pool:
        ratio = bare.two_over_one(pool, 400)
    assert math.isfinite(ratio) and ratio > 0
    for data in bare.datas:  # the last pass (shared out) stepped every copy 400 steps from its start
        assert data.time == pytest.approx(400 * model.opt.timestep)
    for g, q in zip(fleet.groups, before):
        np.testing.assert_array_equal(g.data.qpos, q)


def test_benchmark_fleet_scaling_reports_each_size():
    from usv_mujoco.bench.measure import run_benchmark

    r = run_benchmark(steps=200, repeat=3, fleet=2, fleet_sizes=(2, 5))["fleet_scaling"]
    assert [row["n"] for row in r["sizes"]] == [2, 5]
    for row in r["sizes"]:
        assert row["build_s"] > 0 and row["vessel_steps_per_s"] > 0 and len(row["vessel_steps_per_s_runs"]) == 3
        assert row["build_s_per_vessel"] == pytest.approx(row["build_s"] / row["n"])
    # the ratio is taken within each repeat (both sizes timed back to back), then its median and range
    ratios = [a / b for a, b in zip(*(row["vessel_steps_per_s_runs"] for row in reversed(r["sizes"])))]
    assert r["largest_over_smallest_per_vessel"] == pytest.approx(sorted(ratios)[1])
    assert r["largest_over_smallest_range"] == pytest.approx([min(ratios), max(ratios)])


def test_a_fleet_of_several_models_steps_each_vessel_as_alone_and_gusts_follow_the_vessel_index():
    """Vessels beyond the first model (GROUP_SIZE each) follow a lone Simulation too, and each vessel's gusts
    come from its own generator: vessel i moves the same in fleets of different sizes."""
    from usv_mujoco.physics.fleet import GROUP_SIZE, Fleet
    from usv_mujoco.physics.values import Environment, Wind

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

    gusty = Environment(wind=Wind(speed=8.0, direction=0.5, gust_gain=1.0, gust_tau=2.0), seed=5)
    big, small = Fleet(n, "wamv", gusty), Fleet(GROUP_SIZE + 1, "wamv", gusty)
    for fleet in (big, small):
        fleet.set_commands(GROUP_SIZE, {"left": 0.5, "right": 0.5})
        fleet.advance(3000)
    np.testing.assert_array_equal(big.qpos(GROUP_SIZE), small.qpos(GROUP_SIZE))
    assert not np.allclose(big.qpos(GROUP_SIZE)[3:], big.qpos(GROUP_SIZE - 1)[3:])  # another vessel, other gusts
    with pytest.raises(UsvError, match=rf"vessel index must be in \[0, {n - 1}\], got {n}"):
        big.qpos(n)


@pytest.mark.parametrize("own_clocks", [False, True])
@pytest.mark.parametrize("numba_threads", ["1", "0"])
def test_a_fleet_on_two_threads_follows_the_one_thread_fleet_bit_for_bit(own_clocks: bool, numba_threads: str,
                                                                         monkeypatch):  # fmt: skip
    """Fleet(threads=2) steps its groups' compiled loops in parallel (and makes its groups smaller when there
    would be fewer than threads): with waves, wind and gusts every vessel follows the one-thread fleet's
    trajectory exactly, through a mid-run restart of one vessel; on numba's threads (physics/parallel.py,
    where its layer allows) and on the thread pool (``USV_MUJOCO_PARALLEL=0``) alike."""
    from usv_mujoco.physics.fleet import GROUP_SIZE, Fleet

    monkeypatch.setenv("USV_MUJOCO_PARALLEL", numba_threads)
    from usv_mujoco.physics.values import Environment, Waves, Wind

    env = Environment(wind=Wind(speed=6.0, direction=1.0, gust_gain=1.0, gust_tau=2.0),
                      waves=Waves(period=4.0, gain=0.5), seed=4)  # fmt: skip
    for n in (2 * GROUP_SIZE + 3, 5):
        fleets = [Fleet(n, "wamv", env, threads=k) for k in (1, 2)]
        assert len(fleets[1].groups) >= 2  # something to share out, also for 5 vessels
        for fleet in fleets:
            fleet.own_clocks = own_clocks
            for i in range(n):
                fleet.set_commands(i, {"left": 0.9 * math.sin(i), "right": 0.5 + 0.4 * math.cos(3 * i)})
            fleet.advance(150)
            fleet.reset_vessel(3)  # mid-run restart of one vessel: its own clock starts again when own_clocks
            fleet.advance(150)
        one, two = (f.planar_states() for f in fleets)
        assert np.ptp(one[:, 2]) > 0.3  # the vessels turned differently
        np.testing.assert_array_equal(two, one)
        assert fleets[1].steps == fleets[0].steps == 300 and fleets[1].time == fleets[0].time
    with pytest.raises(UsvError, match=r"fleet threads must be an integer in \[1, 64\], got 0"):
        Fleet(2, "wamv", threads=0)


def test_benchmark_rollout_table_has_a_row_per_size_and_thread_count():
    from usv_mujoco.bench.measure import run_benchmark

    r = run_benchmark(steps=200, repeat=1, fleet=2, rollout_sizes=(128,))["rollout"]
    assert [(row["n"], row["threads"]) for row in r["rows"]] == [(128, 1), (128, 2)]
    for row in r["rows"]:
        assert row["fleet_vessel_steps_per_s"] > 0 and row["rollout_open_loop_vessel_steps_per_s"] > 0
        assert row["feedback_over_fleet"] == pytest.approx(
            row["rollout_feedback_vessel_steps_per_s"] / row["fleet_vessel_steps_per_s"])  # fmt: skip
    assert r["adopted"] in ("the fleet's own loops", "mujoco.rollout on 2 threads")


def test_the_readme_table_is_rendered_from_the_benchmark_result(tmp_path):
    """tools/perf_table.py turns `bench --json` into the README's tables: every figure with its median and
    the repeats' range, the scaling and rollout tables when measured."""
    import importlib.util
    import json
    from pathlib import Path

    from usv_mujoco.bench.measure import run_benchmark

    spec = importlib.util.spec_from_file_location("perf_table", Path(__file__).parents[1] / "tools" / "perf_table.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    r = json.loads(json.dumps(run_benchmark(steps=200, repeat=2, fleet=2, fleet_sizes=(2, 3))))
    text = tool.table(r)
    for figure in ("`full_over_bare`", "`closed_over_open`", "`realtime_factor`", "3-DOF, one `step()`",
                   "3-DOF, compiled `simulate()`", "Per-vessel rate, largest over smallest fleet"):  # fmt: skip
        assert figure in text
    row = next(line for line in text.splitlines() if line.startswith("| `full_over_bare`"))
    low, high = sorted(r["repeats"]["full_over_bare"])
    assert f"{r['full_over_bare']:.2f}" in row and f"{low:.2f} – {high:.2f}" in row
    assert "rollout" not in text  # not measured in this run
    (tmp_path / "b.json").write_text("{}")
    assert tool.main([str(tmp_path / "b.json")]) == 1


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"steps": 10**11}, "--steps must be in [100, 10000000], got 100000000000"),
    ({"repeat": 10**5}, "--repeat must be in [1, 100], got 100000"),
    ({"fleet": 0}, "--fleet must be in [1, 4096], got 0"),
])  # fmt: skip
def test_benchmark_arguments_have_bounds(kwargs: dict, message: str):
    """A huge --steps or --repeat ran for hours (and ignored nothing but a kill) before any figure."""
    from usv_mujoco.bench.measure import run_benchmark

    with pytest.raises(UsvError) as err:
        run_benchmark(**{"dt": 0.004, "steps": 1000, "repeat": 1, "fleet": 4, **kwargs})
    assert str(err.value) == message


def test_a_groups_physics_model_has_no_geoms_and_its_picture_model_poses_the_same_bodies():
    """Geoms cost a pose each per step and move nothing here (contacts off, the description's inertia): the
    physics model goes without them, the picture model has them, the same bodies and joints, posed from the
    physics' positions (the trajectories match a lone Simulation, whose model has its geoms: tests above)."""
    from usv_mujoco.physics.fleet import Fleet

    fleet = Fleet(3, "wamv", spacing=20.0)
    fleet.set_commands(1, {"left": 0.6, "right": 0.2})
    fleet.advance(200)
    group = fleet.groups[0]
    model, data = group.posed()
    lone = Simulation("wamv")
    hull_geoms = int(np.sum(lone.model.geom_bodyid == lone.body))
    assert group.model.ngeom == 0 and hull_geoms > 0
    assert [int(np.sum(model.geom_bodyid == b)) for b in group.bodies] == [hull_geoms] * len(group.bodies)
    assert (model.nbody, model.njnt, model.nq) == (group.model.nbody, group.model.njnt, group.model.nq)
    np.testing.assert_array_equal(data.qpos, group.data.qpos)
    import mujoco

    physics = mujoco.MjData(group.model)
    physics.qpos[:] = group.data.qpos
    mujoco.mj_kinematics(group.model, physics)  # (the physics data's own poses are those before its last step)
    np.testing.assert_array_equal(data.xpos[group.bodies], physics.xpos[group.bodies])
    np.testing.assert_array_equal(data.xquat[group.bodies], physics.xquat[group.bodies])
    np.testing.assert_array_equal(model.body_mass, group.model.body_mass)


@pytest.mark.parametrize("numba_threads", ["1", "0"])
def test_a_fleet_vessel_that_diverges_on_two_threads_is_named_with_its_time_and_step(numba_threads: str, monkeypatch):
    """A vessel whose state is not finite stops its group's loop: the error names it, its group's time and the
    fleet's step, on numba's threads and on the thread pool alike (the other group runs its steps)."""
    from usv_mujoco.physics.fleet import Fleet

    monkeypatch.setenv("USV_MUJOCO_PARALLEL", numba_threads)
    fleet = Fleet(5, "wamv", threads=2)
    assert len(fleet.groups) == 2
    fleet.advance(3)
    fleet.qvel(4)[:] = np.nan
    with pytest.raises(UsvError, match=r"^fleet vessel 4 diverged at t = 0\.012 s \(step 3\)$"):
        fleet.advance(5)
    assert np.isfinite(fleet.qpos(0)).all() and fleet.groups[0].data.time == pytest.approx(0.032)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="fork: POSIX only")
def test_a_process_forked_after_the_fleet_started_numbas_threads_steps_on_the_pool():
    """GNU OpenMP is not fork safe (a parallel region in the child ends it): a child forked after its parent
    ran a fleet on numba's threads steps its fleet on the thread pool instead, to the same states."""
    import os

    from usv_mujoco.physics import parallel
    from usv_mujoco.physics.fleet import Fleet

    fleet = Fleet(5, "wamv", threads=2)
    fleet.advance(10)
    started_here = parallel.available(2)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never back into pytest
        try:
            fleet.advance(10)
            os.write(write, f"{parallel.available(2)} {float(fleet.planar_states()[4, 0])!r}".encode())
        finally:
            os._exit(0)
    os.close(write)
    reply = os.read(read, 200).decode()
    _, status = os.waitpid(pid, 0)
    os.close(read)
    assert status == 0
    available_in_child, x = reply.split()
    assert available_in_child == "False"
    assert parallel.available(2) == started_here  # the parent goes on as before, to the child's states
    fleet.advance(10)
    assert float(x) == fleet.planar_states()[4, 0]
