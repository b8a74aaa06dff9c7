"""``usv-mujoco bench``: full physics against bare ``mj_step``, in one process, on one MJCF.

Measured, each as the median of K repeats of N steps:

(a) ``bare``: ``mujoco.mj_step`` in a Python loop, zero applied force;
(b) ``full``: the whole model — strip buoyancy on PM waves, damping, exact
    added mass (the bench vessel carries X_u̇ = 0.05 m, Y_v̇ = 0.5 m,
    N_ṙ = 0.1 I_z so that term is really computed), wind 5 m/s with OU gusts
    (K = 1 m/s, τ = 2 s), GLF thrusters, and the speed + heading autopilot
    (1.5 m/s, 45°) running at 10 Hz (every ``control_every`` steps);
(c) ``fossen3dof``: the 3-DOF model's RK4 step, called once per step from Python (``step``) and as a
    whole compiled run of a command schedule (``simulate`` of one row per step: ``fossen3dof_run``);
(d) ``fleet``: N vessels (MuJoCo models of GROUP_SIZE each), open-loop commands, vessel-steps/s and the build time;
(e) ``vector_env``: ``usv_mujoco/StationKeeping-v0`` vectorised over the same N (VRX run 1: wind, gusts,
    waves; constant actions; observation and reward every control step, the VRX score every physics step),
    vessel-steps/s against its own fleet advanced raw, back to back in each repeat (needs gymnasium);
(f) ``fleet_scaling`` (``--fleet-sizes 64,512,4096``): for each size the build time [s] and the
    per-vessel steps/s (median of K), and the per-vessel rate at the largest size over that at the smallest
    (all sizes timed back to back in each repeat: the median of the per-repeat ratios, and their range);
(g) ``single_env``: one ``StationKeeping-v0`` (VRX run 1), one ``SpeedTracking-v0`` and one ``FollowPath-v0``
    (course 0, its lidar scans), env steps/s against
    their own fleet of one advanced raw by the same physics steps (``env_over_kernel``; needs gymnasium);
(h) ``fleet_threads``: the fleet of N on 2 threads against the same fleet on one (``threaded_over_one``), and
    what two threads give bare ``mj_step`` of the same group models at the same moment (``machine_two_over_one``:
    the ceiling, :mod:`usv_mujoco.bench.ceiling`) with the fleet's ratio over it (``threaded_over_machine``).

Ratios ``full/bare`` and ``fleet/bare`` are medians of per-repeat ratios,
bare and full measured back to back in each repeat (robust to a busy
machine); the real-time factor is ``full_steps_per_s · dt``. JIT warm-up (numba
compile or cache load) is measured separately and excluded.

``--rollout`` (:func:`rollout_table`): MuJoCo's own batching (``mujoco.rollout``) against the fleet, for N
vessels and 1-2 threads.

``mujoco.rollout`` steps a batch of models (here the fleet's groups of GROUP_SIZE WAM-Vs, one MuJoCo
model each) in C over a thread pool, open loop: its inputs are fixed before the call. The hydrodynamics
depend on the state at every step, so rollout can carry them only one step per call. Three rates are
measured, each in vessel-steps/s, median of the repeats:

* ``fleet``: :meth:`usv_mujoco.physics.fleet.Fleet.advance`, the full force model, its groups' own compiled
  loops on the same k threads (what ships);
* ``rollout_open_loop``: rollout of the same group models for the whole block, no applied forces at all
  (the hulls fall freely: contacts are off). The upper bound of what rollout could give, physics aside;
* ``rollout_feedback``: the full force model through rollout (:mod:`usv_mujoco.bench.rollout`): per step, the
  compiled kernel writes every vessel's wrench, rollout steps all groups one step with those wrenches as its
  control (``mjSTATE_XFRC_APPLIED``) on k threads, and the states come back into the groups' data for the next
  step.

Rollout wins only where ``rollout_feedback`` beats ``fleet``: with more than one thread and more than
one full group.
"""

from __future__ import annotations

import math
import platform
import statistics
import time
from typing import Any

import mujoco
import numpy as np

from usv_mujoco.errors import UsvError

BENCH_ADDED_MASS = {"x_dot_u": "12.9", "y_dot_v": "129", "n_dot_r": "68"}


def _median_rate(fn, steps: int, repeat: int) -> tuple[float, list[float]]:
    rates = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(steps)
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates), rates


def run_benchmark(
    dt: float = 0.004,
    steps: int = 20000,
    repeat: int = 5,
    fleet: int = 64,
    control_every: int = 25,
    fleet_sizes: tuple[int, ...] = (),
    rollout_sizes: tuple[int, ...] = (),
) -> dict[str, Any]:
    """All the measurements of the module docstring; returns the JSON-ready result."""
    from usv_mujoco.physics import kernel

    if not math.isfinite(dt) or not 1e-4 <= dt <= 0.02:
        raise UsvError(f"--dt must be in [0.0001, 0.02] s, got {dt}")
    bounds = (("--steps", steps, 100, 10**7), ("--repeat", repeat, 1, 100), ("--fleet", fleet, 1, 4096),
              ("--control-every", control_every, 1, 10**6))  # fmt: skip
    for flag, value, low, high in bounds:
        if not low <= value <= high:  # beyond: hours of benchmark for one figure
            raise UsvError(f"{flag} must be in [{low}, {high}], got {value}")
    warm = kernel.warm_up() if kernel.HAVE_NUMBA else 0.0
    vessel, env = _bench_vessel()
    bare = _bare_stepper(vessel, dt)
    full = _full_against_bare(vessel, env, dt, control_every, bare, steps, repeat)
    closed = _closed_against_open(vessel, env, dt, steps, repeat)
    fossen = _fossen_rates(full["sim"], dt, steps, repeat)
    fleets = _fleet_against_bare(vessel, env, fleet, bare, steps, repeat) if kernel.HAVE_LOOP else _NO_FLEET
    vec = _vector_env_rates(fleet, repeat) if kernel.HAVE_LOOP else None
    single = _single_env_rates(repeat) if kernel.HAVE_LOOP else None
    threaded = _thread_scaling(vessel, env, max(fleet, 2), steps, repeat) if kernel.HAVE_LOOP else None
    scaling = _fleet_scaling(fleet_sizes, vessel, env, steps, repeat) if fleet_sizes and kernel.HAVE_LOOP else None
    batching = None
    if rollout_sizes and kernel.HAVE_LOOP:
        batching = rollout_table(vessel, env, rollout_sizes, steps=max(steps // 100, 20), repeat=repeat)
    return {
        "dt": dt,
        "steps": steps,
        "repeat": repeat,
        "fleet_size": fleet,
        "control_every": control_every,
        "control_rate_hz": 1.0 / (control_every * dt),
        "bare_steps_per_s": statistics.median(full["bare"]),
        "full_steps_per_s": statistics.median(full["full"]),
        "full_over_bare": statistics.median(full["ratios"]),
        "closed_loop_control_every": closed["every"],
        "closed_over_open": statistics.median(closed["ratios"]),
        "realtime_factor": statistics.median(full["full"]) * dt,
        "fleet_vessel_steps_per_s": fleets["rate"],
        "fleet_over_bare": None if fleets["rate"] is None else statistics.median(fleets["ratios"]),
        "fleet_build_s": fleets["build"],
        "fossen3dof_steps_per_s": fossen["step"],
        "fossen3dof_run_steps_per_s": fossen["run"],
        "vector_env": vec,
        "single_env": single,
        "fleet_threads": threaded,
        "fleet_scaling": scaling,
        "rollout": batching,
        "repeats": {
            "bare": full["bare"],
            "full": full["full"],
            "fleet": fleets["rates"],
            "full_over_bare": full["ratios"],
            "fleet_over_bare": fleets["ratios"],
            "closed_over_open": closed["ratios"],
        },  # fmt: skip
        "jit_warmup_s": warm,
        "loop_warmup_s": full["loop_warm"],
        "backend": full["sim"].backend,
        "compiled_loop": kernel.HAVE_LOOP,
        "check_final_speed": full["final_speed"],
        "machine": {
            "python": platform.python_version(),
            "mujoco": mujoco.__version__,
            "processor": platform.processor() or platform.machine(),
            "system": platform.system(),
        },  # fmt: skip
    }


def _bench_vessel():
    """(the bench's vessel, its environment): the WAM-V with added mass really computed (BENCH_ADDED_MASS), in
    5 m/s of gusty wind over PM waves."""
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.models import MODELS_DIR
    from usv_mujoco.physics.values import Environment, Waves, Wind

    vessel = load_vessel(MODELS_DIR / "wamv" / "wamv.urdf.xacro", xacro_args=BENCH_ADDED_MASS)
    env = Environment(wind=Wind(speed=5.0, direction=math.radians(30), gust_gain=1.0, gust_tau=2.0),
                      waves=Waves(period=5.0, gain=0.3), seed=1)  # fmt: skip
    return vessel, env


def _bare_stepper(vessel, dt: float):
    """(a) ``bare(n)``: n bare ``mj_step`` of the same compiled model, zero applied force (warmed up)."""
    model = vessel.model
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    data.qpos[2] = -0.1

    def bare(n: int) -> None:
        step = mujoco.mj_step
        for _ in range(n):
            step(model, data)

    bare(200)
    return bare


def _full_against_bare(vessel, env, dt: float, control_every: int, bare, steps: int, repeat: int) -> dict[str, Any]:
    """(b) full physics with the autopilot every ``control_every`` steps in the compiled loop, alternating with
    the bare steps within each repeat (a busy machine slows both alike)."""
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.physics.simulation import Simulation

    sim = Simulation(vessel, env, dt=dt)
    pilot = Autopilot.from_params(sim.params, sim.com, speed=1.5, heading=math.radians(45))
    loop_start = time.perf_counter()
    sim.advance(10)
    loop_warm = time.perf_counter() - loop_start

    def full(n: int) -> None:
        sim.advance(n, control=pilot, control_every=control_every)

    out: dict[str, Any] = {"bare": [], "full": [], "ratios": [], "sim": sim, "loop_warm": loop_warm}
    for _ in range(repeat):
        b, _runs = _median_rate(bare, steps, 1)
        f, _runs = _median_rate(full, steps, 1)
        out["bare"].append(b)
        out["full"].append(f)
        out["ratios"].append(f / b)
    out["final_speed"] = sim.surge_speed()
    return out


def _closed_against_open(vessel, env, dt: float, steps: int, repeat: int) -> dict[str, Any]:
    """The same vessel, environment and autopilot at the default control period (50 Hz) against open loop."""
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.runs.prepare import DEFAULT_CONTROL_PERIOD

    loop_sim = Simulation(vessel, env, dt=dt)
    loop_pilot = Autopilot.from_params(loop_sim.params, loop_sim.com, speed=1.5, heading=math.radians(45))
    every = max(1, int(round(DEFAULT_CONTROL_PERIOD / dt)))
    loop_sim.advance(10, control=loop_pilot, control_every=every)

    def closed(n: int) -> None:
        loop_sim.advance(n, control=loop_pilot, control_every=every)

    def open_loop(n: int) -> None:
        loop_sim.advance(n)

    ratios = []
    for _ in range(repeat):
        c, _runs = _median_rate(closed, steps, 1)
        o, _runs = _median_rate(open_loop, steps, 1)
        ratios.append(c / o)
    return {"every": every, "ratios": ratios}


def _fossen_rates(sim, dt: float, steps: int, repeat: int) -> dict[str, float]:
    """(c) the 3-DOF model of ``sim``'s vessel: one ``step()`` call per step, and a whole compiled run of a
    command schedule (a row per step)."""
    from usv_mujoco.analysis.fossen3dof import Fossen3DOF

    f3 = Fossen3DOF(sim.params, sim.mass, float(sim.vessel.inertia_com[2, 2]), tuple(sim.com[:2]), form="exact")
    cmds = np.array([0.6, 0.7])

    def fossen(n: int) -> None:
        for _ in range(n):
            f3.step(dt, cmds)

    step_rate, _ = _median_rate(fossen, max(steps // 10, 100), repeat)
    run_steps = max(steps * 5, 1000)
    schedule = np.tile(cmds, (run_steps + 1, 1))
    f3.simulate(10 * dt, dt, schedule[:11])  # compile (or load) its specialisation before timing
    run_rate, _ = _median_rate(lambda n: f3.simulate(n * dt, dt, schedule), run_steps, repeat)
    return {"step": step_rate, "run": run_rate}


#: the fleet figures without a compiled loop
_NO_FLEET: dict[str, Any] = {"rate": None, "build": None, "rates": [], "ratios": []}


def _set_bench_commands(fleet) -> None:
    """Vessel i of the fleet's n on a left command of 0.3 + 0.5 i / n and a right one of 0.6."""
    for i in range(fleet.n):
        fleet.set_commands(i, {"left": 0.3 + 0.5 * i / fleet.n, "right": 0.6})


def _fleet_against_bare(vessel, env, fleet: int, bare, steps: int, repeat: int) -> dict[str, Any]:
    """(d) a fleet of ``fleet`` vessels (groups of GROUP_SIZE per model) against the bare steps, per repeat."""
    from usv_mujoco.physics.fleet import Fleet

    start = time.perf_counter()
    fl = Fleet(fleet, vessel, env)
    build = time.perf_counter() - start
    _set_bench_commands(fl)
    fl.advance(10)
    fleet_steps = max(steps // fleet * 4, 200)
    rates, ratios = [], []
    for _ in range(repeat):
        b, _runs = _median_rate(bare, steps, 1)
        f, _runs = _median_rate(fl.advance, fleet_steps, 1)
        rates.append(f * fleet)
        ratios.append(f * fleet / b)
    return {"rate": statistics.median(rates), "build": build, "rates": rates, "ratios": ratios}


def _fleet_scaling(sizes, vessel, env, steps: int, repeat: int) -> dict[str, Any]:
    """(f): build time and per-vessel rate of a fleet of each size (the same vessel and environment). Every
    fleet is built first, then each repeat times them all back to back, so a ratio is taken within one repeat
    (a noisy machine slows the sizes alike); the ratio's median and its range over the repeats."""
    from usv_mujoco.physics.fleet import Fleet

    fleets: list[tuple[int, Any, float, int, list[float]]] = []
    for n in sizes:
        start = time.perf_counter()
        fl = Fleet(n, vessel, env)
        build = time.perf_counter() - start
        fl.advance(10)
        fleets.append((n, fl, build, max(steps // n * 4, 20), []))
    for _ in range(repeat):
        for n, fl, _build, n_steps, rates in fleets:
            start = time.perf_counter()
            fl.advance(n_steps)
            rates.append(n_steps * n / (time.perf_counter() - start))
    rows: list[dict[str, Any]] = [
        {"n": n, "build_s": build, "build_s_per_vessel": build / n, "vessel_steps_per_s": statistics.median(r),
         "vessel_steps_per_s_runs": r}
        for n, _fl, build, _steps, r in fleets
    ]  # fmt: skip
    small, large = min(fleets, key=lambda f: f[0])[4], max(fleets, key=lambda f: f[0])[4]
    del fleets
    ratios = [a / b for a, b in zip(large, small)]
    return {
        "sizes": rows,
        "largest_over_smallest_per_vessel": statistics.median(ratios),
        "largest_over_smallest_range": [min(ratios), max(ratios)],
    }


def _vector_env_rates(n: int, repeat: int) -> dict[str, Any] | None:
    """(e): vessel-steps/s of the vector environment and of its fleet stepped raw, medians of ``repeat``."""
    try:
        import gymnasium as gym
    except ImportError:
        return None
    import usv_mujoco.envs  # noqa: F401 - registers the ids

    env = gym.make_vec("usv_mujoco/StationKeeping-v0", num_envs=n, vectorization_mode="vector_entry_point", run=1)
    env.reset(seed=0)
    batch = env.unwrapped.batch  # type: ignore[attr-defined]  # UsvVectorEnv's
    actions = np.tile(np.linspace(0.2, 0.4, batch.commands.shape[1]), (n, 1))
    control_steps = 250  # 1250 physics steps of N vessels per repeat (about 0.1-0.2 s)
    physics = control_steps * batch.control_every
    env.step(actions)
    env_rates, raw_rates, ratios = [], [], []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(control_steps):
            env.step(actions)
        e = n * physics / (time.perf_counter() - start)
        start = time.perf_counter()
        batch.fleet.advance(physics)
        r = n * physics / (time.perf_counter() - start)
        env_rates.append(e)
        raw_rates.append(r)
        ratios.append(e / r)
    env.close()
    return {"num_envs": n, "control_period_s": batch.control_period,
            "env_vessel_steps_per_s": statistics.median(env_rates),
            "raw_fleet_vessel_steps_per_s": statistics.median(raw_rates), "env_over_raw": statistics.median(ratios),
            "env_over_raw_range": [min(ratios), max(ratios)]}  # fmt: skip


def _single_env_rates(repeat: int) -> dict[str, Any] | None:
    """(g): env steps/s of one ``StationKeeping-v0`` (VRX run 1), one ``SpeedTracking-v0`` and one
    ``FollowPath-v0`` (course 0: its lidar scans and contacts; ``gymnasium.make``, constant actions) against
    their own fleet of one advanced raw by the same physics steps (the kernel's env step rate), back to back in
    each repeat; medians (needs gymnasium)."""
    try:
        import gymnasium as gym
    except ImportError:
        return None
    import usv_mujoco.envs  # noqa: F401 - registers the ids

    out: dict[str, Any] = {}
    cases: tuple[tuple[str, dict[str, Any]], ...] = (("usv_mujoco/StationKeeping-v0", {"run": 1}),
                                                    ("usv_mujoco/SpeedTracking-v0", {}),
                                                    ("usv_mujoco/FollowPath-v0", {}))  # fmt: skip
    for env_id, options in cases:
        env = gym.make(env_id, **options)
        env.reset(seed=0)
        batch = env.unwrapped.batch  # type: ignore[attr-defined]  # UsvEnv's
        action = np.linspace(0.2, 0.4, batch.commands.shape[1]).astype(np.float32)
        control_steps = 400
        for _ in range(20):
            env.step(action)
        env_rates, kernel_rates, ratios = [], [], []
        for _ in range(repeat):
            start = time.perf_counter()
            for _ in range(control_steps):
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset()
            e = control_steps / (time.perf_counter() - start)
            start = time.perf_counter()
            batch.fleet.advance(control_steps * batch.control_every)
            k = control_steps / (time.perf_counter() - start)
            env_rates.append(e)
            kernel_rates.append(k)
            ratios.append(e / k)
        env.close()
        out[env_id.split("/")[1]] = {
            "control_period_s": batch.control_period, "env_steps_per_s": statistics.median(env_rates),
            "kernel_env_steps_per_s": statistics.median(kernel_rates), "env_over_kernel": statistics.median(ratios),
            "env_over_kernel_range": [min(ratios), max(ratios)],
        }  # fmt: skip
    return out


def _thread_scaling(vessel, env, n: int, steps: int, repeat: int, threads: int = 2) -> dict[str, Any]:
    """(h): a fleet of ``n`` on ``threads`` threads against the same fleet on one, back to back per repeat
    (vessel-steps/s; the same trajectory either way); with two threads, what two threads give bare ``mj_step`` of
    the same group models then too (:mod:`usv_mujoco.bench.ceiling`), and the fleet's ratio over it."""
    from concurrent.futures import ThreadPoolExecutor

    from usv_mujoco.bench.ceiling import BareGroups
    from usv_mujoco.physics.fleet import Fleet

    fleet = Fleet(n, vessel, env, threads=threads)
    _set_bench_commands(fleet)
    block = max(20, steps * 16 // n)
    fleet.advance(5)
    bare = BareGroups(fleet)
    one, many, ratios, machine = [], [], [], []
    with ThreadPoolExecutor(2, thread_name_prefix="ceiling") as pool:
        for _ in range(repeat):
            fleet.threads = 1
            a = n * _median_rate(fleet.advance, block, 1)[0]
            fleet.threads = threads
            b = n * _median_rate(fleet.advance, block, 1)[0]
            one.append(a)
            many.append(b)
            ratios.append(b / a)
            if threads == 2 and len(fleet.groups) >= 2:
                machine.append(bare.two_over_one(pool, block))
    out = {"n": n, "threads": threads, "groups": len(fleet.groups),
           "one_thread_vessel_steps_per_s": statistics.median(one),
           "threaded_vessel_steps_per_s": statistics.median(many), "threaded_over_one": statistics.median(ratios),
           "threaded_over_one_range": [min(ratios), max(ratios)]}  # fmt: skip
    if machine:
        over = [r / m for r, m in zip(ratios, machine)]
        out.update({"machine_two_over_one": statistics.median(machine),
                    "machine_two_over_one_range": [min(machine), max(machine)],
                    "threaded_over_machine": statistics.median(over)})  # fmt: skip
    return out


# ------------------------------------------------------------------ bench --rollout
#: threaded rollout is called faster only beyond this ratio to the one-thread fleet
ADOPT_MARGIN = 1.05


def rollout_table(vessel, environment, sizes, threads=(1, 2), steps: int = 200, repeat: int = 3) -> dict[str, Any]:
    """One row per (N, threads): the three rates of the module docstring and feedback over fleet."""
    from mujoco import rollout

    from usv_mujoco.bench.rollout import RolloutFeedback
    from usv_mujoco.physics.fleet import GROUP_SIZE, Fleet

    rows = []
    for n in sizes:
        fleet = Fleet(n, vessel, environment, threads=1)
        _set_bench_commands(fleet)
        block = max(20, steps * 64 // n)
        fleet.advance(5)
        models = [g.model for g in fleet.groups]
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        initial = np.array([_state_of(g, spec) for g in fleet.groups])
        for k in threads:
            datas = [mujoco.MjData(models[0]) for _ in range(k)]
            rollout.rollout(models, datas, initial, nstep=2)

            def open_loop(m: int, datas=datas) -> None:
                rollout.rollout(models, datas, initial, nstep=m, skip_checks=True)

            carried = RolloutFeedback(fleet.groups, k)

            def feedback(m: int, carried=carried, fleet=fleet) -> None:
                carried.advance(fleet, m)

            feedback(2)
            fleet.threads = k  # the fleet's own loops on as many threads
            fleet.advance(2)
            fleet_rate = n * _median_rate(fleet.advance, block, repeat)[0]
            open_rate = n * _median_rate(open_loop, block, repeat)[0]
            feedback_rate = n * _median_rate(feedback, block, repeat)[0]
            rows.append({"n": n, "threads": k, "fleet_vessel_steps_per_s": fleet_rate,
                         "rollout_open_loop_vessel_steps_per_s": open_rate,
                         "rollout_feedback_vessel_steps_per_s": feedback_rate,
                         "feedback_over_fleet": feedback_rate / fleet_rate})  # fmt: skip
        del fleet
    threaded = [r for r in rows if r["threads"] > 1 and r["n"] > GROUP_SIZE] or rows
    best = max(threaded, key=lambda r: r["feedback_over_fleet"])
    # at one thread (or one group) the fleet runs its own loop either way: only threaded rows decide, and
    # by more than the noise between two timings of the same code (a few per cent)
    faster = best["feedback_over_fleet"] > ADOPT_MARGIN and best["threads"] > 1
    adopted = f"mujoco.rollout on {best['threads']} threads" if faster else "the fleet's own loops"
    return {"rows": rows, "best_feedback_over_fleet": best["feedback_over_fleet"], "best_threads": best["threads"],
            "best_n": best["n"], "adopted": adopted}  # fmt: skip


def _state_of(group, spec) -> np.ndarray:
    out = np.empty(mujoco.mj_stateSize(group.model, spec))
    mujoco.mj_getState(group.model, group.data, out, spec)
    return out
