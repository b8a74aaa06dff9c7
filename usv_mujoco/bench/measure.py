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
    per-vessel steps/s (median of K), and the per-vessel rate at the largest size over that at the smallest.

Ratios ``full/bare`` and ``fleet/bare`` are medians of per-repeat ratios,
bare and full measured back to back in each repeat (robust to a busy
machine); the real-time factor is ``full_steps_per_s · dt``. JIT warm-up (numba
compile or cache load) is measured separately and excluded.
"""

from __future__ import annotations

import argparse
import json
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
    """All four measurements; returns the JSON-ready result."""
    from usv_mujoco.analysis.fossen3dof import Fossen3DOF
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.description.model import load_vessel
    from usv_mujoco.models import MODELS_DIR
    from usv_mujoco.physics import kernel
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.physics.values import Environment, Waves, Wind
    from usv_mujoco.runs.prepare import DEFAULT_CONTROL_PERIOD

    if not math.isfinite(dt) or not 1e-4 <= dt <= 0.02:
        raise UsvError(f"--dt must be in [0.0001, 0.02] s, got {dt}")
    if steps < 100 or repeat < 1 or fleet < 1:
        raise UsvError("--steps must be >= 100, --repeat >= 1, --fleet >= 1")
    warm = kernel.warm_up() if kernel.HAVE_NUMBA else 0.0
    vessel = load_vessel(MODELS_DIR / "wamv" / "wamv.urdf.xacro", xacro_args=BENCH_ADDED_MASS)
    env = Environment(
        wind=Wind(speed=5.0, direction=math.radians(30), gust_gain=1.0, gust_tau=2.0),
        waves=Waves(period=5.0, gain=0.3),
        seed=1,
    )

    # (a) bare mj_step on the same compiled model
    model = vessel.model
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    data.qpos[2] = -0.1

    def bare(n: int) -> None:
        step = mujoco.mj_step
        for _ in range(n):
            step(model, data)

    bare(200)

    # (b) full physics + autopilot at a control period
    sim = Simulation(vessel, env, dt=dt)
    pilot = Autopilot.from_params(sim.params, sim.com, speed=1.5, heading=math.radians(45))
    loop_start = time.perf_counter()
    sim.advance(10)
    loop_warm = time.perf_counter() - loop_start

    def full(n: int) -> None:  # the closed loop in compiled code: the autopilot every control_every steps
        sim.advance(n, control=pilot, control_every=control_every)

    # the same vessel, environment and autopilot at the default control period (50 Hz) against open loop
    loop_sim = Simulation(vessel, env, dt=dt)
    loop_pilot = Autopilot.from_params(loop_sim.params, loop_sim.com, speed=1.5, heading=math.radians(45))
    default_every = max(1, int(round(DEFAULT_CONTROL_PERIOD / dt)))
    loop_sim.advance(10, control=loop_pilot, control_every=default_every)

    def closed(n: int) -> None:
        loop_sim.advance(n, control=loop_pilot, control_every=default_every)

    def open_loop(n: int) -> None:
        loop_sim.advance(n)

    # bare and full alternate within each repeat, so a busy machine slows both alike
    bare_all: list[float] = []
    full_all: list[float] = []
    ratios: list[float] = []
    for _ in range(repeat):
        b, _runs = _median_rate(bare, steps, 1)
        f, _runs = _median_rate(full, steps, 1)
        bare_all.append(b)
        full_all.append(f)
        ratios.append(f / b)
    closed_ratios = []
    for _ in range(repeat):
        c, _runs = _median_rate(closed, steps, 1)
        o, _runs = _median_rate(open_loop, steps, 1)
        closed_ratios.append(c / o)
    bare_rate = statistics.median(bare_all)
    full_rate = statistics.median(full_all)
    final_speed = sim.surge_speed()

    # (c) the 3-DOF model
    f3 = Fossen3DOF(sim.params, sim.mass, float(sim.vessel.inertia_com[2, 2]), tuple(sim.com[:2]), form="exact")
    cmds = np.array([0.6, 0.7])

    def fossen(n: int) -> None:
        for _ in range(n):
            f3.step(dt, cmds)

    fossen_rate, _ = _median_rate(fossen, max(steps // 10, 100), repeat)
    run_steps = max(steps * 5, 1000)  # a whole compiled run of the 3-DOF model with a command row per step
    schedule = np.tile(cmds, (run_steps + 1, 1))
    f3.simulate(10 * dt, dt, schedule[:11])  # compile (or load) its specialisation before timing
    fossen_run_rate, _ = _median_rate(lambda n: f3.simulate(n * dt, dt, schedule), run_steps, repeat)

    # (d) a fleet (groups of GROUP_SIZE vessels per model)
    fleet_rate = fleet_build = None
    fleet_all: list[float] = []
    fleet_ratios: list[float] = []
    if kernel.HAVE_LOOP:
        from usv_mujoco.physics.fleet import Fleet

        start = time.perf_counter()
        fl = Fleet(fleet, vessel, env)
        fleet_build = time.perf_counter() - start
        for i in range(fleet):
            fl.set_commands(i, {"left": 0.3 + 0.5 * i / fleet, "right": 0.6})
        fl.advance(10)
        fleet_steps = max(steps // fleet * 4, 200)
        fleet_ratios = []
        for _ in range(repeat):
            b, _runs = _median_rate(bare, steps, 1)
            f, _runs = _median_rate(fl.advance, fleet_steps, 1)
            fleet_all.append(f * fleet)
            fleet_ratios.append(f * fleet / b)
        fleet_rate = statistics.median(fleet_all)

    # (e) the vectorised Gymnasium environment against its own fleet stepped raw
    vec = _vector_env_rates(fleet, repeat) if kernel.HAVE_LOOP else None
    scaling = _fleet_scaling(fleet_sizes, vessel, env, steps, repeat) if fleet_sizes and kernel.HAVE_LOOP else None
    batching = None
    if rollout_sizes and kernel.HAVE_LOOP:
        from usv_mujoco.bench.rollout import rollout_table

        batching = rollout_table(vessel, env, rollout_sizes, steps=max(steps // 100, 20), repeat=repeat)

    return {
        "dt": dt,
        "steps": steps,
        "repeat": repeat,
        "fleet_size": fleet,
        "control_every": control_every,
        "control_rate_hz": 1.0 / (control_every * dt),
        "bare_steps_per_s": bare_rate,
        "full_steps_per_s": full_rate,
        "full_over_bare": statistics.median(ratios),
        "closed_loop_control_every": default_every,
        "closed_over_open": statistics.median(closed_ratios),
        "realtime_factor": full_rate * dt,
        "fleet_vessel_steps_per_s": fleet_rate,
        "fleet_over_bare": None if fleet_rate is None else statistics.median(fleet_ratios),
        "fleet_build_s": fleet_build,
        "fossen3dof_steps_per_s": fossen_rate,
        "fossen3dof_run_steps_per_s": fossen_run_rate,
        "vector_env": vec,
        "fleet_scaling": scaling,
        "rollout": batching,
        "repeats": {
            "bare": bare_all,
            "full": full_all,
            "fleet": fleet_all,
            "full_over_bare": ratios,
            "fleet_over_bare": fleet_ratios,
            "closed_over_open": closed_ratios,
        },  # fmt: skip
        "jit_warmup_s": warm,
        "loop_warmup_s": loop_warm,
        "backend": sim.backend,
        "compiled_loop": kernel.HAVE_LOOP,
        "check_final_speed": final_speed,
        "machine": {
            "python": platform.python_version(),
            "mujoco": mujoco.__version__,
            "processor": platform.processor() or platform.machine(),
            "system": platform.system(),
        },
    }


def _fleet_scaling(sizes, vessel, env, steps: int, repeat: int) -> dict[str, Any]:
    """(f): build time and per-vessel rate of a fleet of each size (the same vessel and environment)."""
    from usv_mujoco.physics.fleet import Fleet

    rows = []
    for n in sizes:
        start = time.perf_counter()
        fl = Fleet(n, vessel, env)
        build = time.perf_counter() - start
        fl.advance(10)
        n_steps = max(steps // n * 4, 20)
        rates, _runs = _median_rate(fl.advance, n_steps, repeat)
        rows.append({"n": n, "build_s": build, "build_s_per_vessel": build / n, "vessel_steps_per_s": rates * n})
        del fl
    small, large = min(rows, key=lambda r: r["n"]), max(rows, key=lambda r: r["n"])
    return {
        "sizes": rows,
        "largest_over_smallest_per_vessel": large["vessel_steps_per_s"] / small["vessel_steps_per_s"],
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
    batch = env.unwrapped.batch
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


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="speed: full physics vs bare mj_step, 3-DOF, fleet",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  usv-mujoco bench --repeat 7 --json\n\n"
        "Ratios are measured in one process; absolute rates depend on the machine.",
    )
    p.add_argument("--dt", type=float, default=0.004, help="time step [s] (default 0.004)")
    p.add_argument("--steps", type=int, default=20000, help="steps per repeat (default 20000)")
    p.add_argument("--repeat", type=int, default=5, help="repeats, the median is reported (default 5)")
    p.add_argument("--fleet", type=int, default=64, help="fleet size N (default 64)")
    p.add_argument(
        "--control-every", type=int, default=25, help="autopilot period in steps (default 25 = 10 Hz at 4 ms)"
    )
    p.add_argument("--fleet-sizes", default="", metavar="N,N,...",
                   help="also build and step fleets of these sizes: build time and per-vessel rate of each "
                        "(e.g. 64,512,4096; off by default: 4096 vessels take about 10 s to build)")  # fmt: skip
    p.add_argument("--rollout", default="", metavar="N,N,...",
                   help="also measure mujoco.rollout against the fleet for these sizes (multiples of 64), 1 and 2 "
                        "threads: open loop and with the force model fed back at each step (e.g. 64,512)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    if args.control_every < 1:
        raise UsvError("--control-every must be >= 1")
    try:
        sizes = tuple(int(v) for v in args.fleet_sizes.split(",") if v.strip())
    except ValueError:
        raise UsvError(f"--fleet-sizes expects integers like 64,512,4096, got {args.fleet_sizes!r}") from None
    from usv_mujoco.physics.fleet import MAX_FLEET

    if any(not 1 <= n <= MAX_FLEET for n in sizes):
        raise UsvError(f"--fleet-sizes must be in [1, {MAX_FLEET}], got {args.fleet_sizes!r}")
    try:
        rollout_sizes = tuple(int(v) for v in args.rollout.split(",") if v.strip())
    except ValueError:
        raise UsvError(f"--rollout expects integers like 64,512,4096, got {args.rollout!r}") from None
    from usv_mujoco.physics.fleet import GROUP_SIZE

    if any(n < 1 or n > MAX_FLEET or n % GROUP_SIZE for n in rollout_sizes):
        raise UsvError(f"--rollout sizes must be multiples of {GROUP_SIZE} up to {MAX_FLEET}, got {args.rollout!r}")
    r = run_benchmark(args.dt, args.steps, args.repeat, args.fleet, args.control_every, sizes, rollout_sizes)
    if args.json:
        print(json.dumps({k: v for k, v in r.items()}, indent=2))
        return 0
    print(f"bare mj_step        {r['bare_steps_per_s']:12,.0f} steps/s")
    print(f"full physics + PID  {r['full_steps_per_s']:12,.0f} steps/s   full/bare = {r['full_over_bare']:.2f}")
    print(f"closed / open loop  {r['closed_over_open']:12.2f}     autopilot every {r['closed_loop_control_every']} "
          "steps, compiled in the loop")  # fmt: skip
    print(
        f"real-time factor    {r['realtime_factor']:12,.0f} x  "
        f"(dt = {r['dt']:g} s, autopilot at {r['control_rate_hz']:g} Hz)"
    )
    if r["fleet_vessel_steps_per_s"] is not None:
        print(
            f"fleet of {r['fleet_size']:<4d}       {r['fleet_vessel_steps_per_s']:12,.0f} vessel-steps/s   "
            f"fleet/bare = {r['fleet_over_bare']:.2f}, built in {r['fleet_build_s']:.2f} s"
        )
    print(f"3-DOF model (RK4)   {r['fossen3dof_steps_per_s']:12,.0f} steps/s   one step() call per step")
    print(f"3-DOF whole run     {r['fossen3dof_run_steps_per_s']:12,.0f} steps/s   simulate() of a command schedule")
    vec = r["vector_env"]
    if vec is not None:
        print(f"vector env of {vec['num_envs']:<4d} {vec['env_vessel_steps_per_s']:12,.0f} vessel-steps/s   "
              f"env/raw fleet = {vec['env_over_raw']:.2f} (control every {vec['control_period_s']:g} s)")  # fmt: skip
    scaling = r["fleet_scaling"]
    if scaling is not None:
        for row in scaling["sizes"]:
            per_vessel = 1000 * row["build_s_per_vessel"]
            print(f"fleet of {row['n']:<5d}      {row['vessel_steps_per_s']:12,.0f} vessel-steps/s   "
                  f"built in {row['build_s']:.2f} s ({per_vessel:.2f} ms per vessel)")  # fmt: skip
        print(f"per-vessel rate, largest over smallest fleet: {scaling['largest_over_smallest_per_vessel']:.2f}")
    batching = r["rollout"]
    if batching is not None:
        print("mujoco.rollout against the fleet [vessel-steps/s]:")
        print("      N threads        fleet   rollout open loop   rollout + force model   over fleet")
        for row in batching["rows"]:
            rates = (row["fleet_vessel_steps_per_s"], row["rollout_open_loop_vessel_steps_per_s"],
                     row["rollout_feedback_vessel_steps_per_s"])  # fmt: skip
            print(f"  {row['n']:5d} {row['threads']:7d} {rates[0]:12,.0f} {rates[1]:19,.0f} {rates[2]:23,.0f} "
                  f"{row['feedback_over_fleet']:12.2f}")  # fmt: skip
        print(f"  faster here: {batching['adopted']} (best threaded rollout over the fleet: "
              f"{batching['best_feedback_over_fleet']:.2f})")  # fmt: skip
    print(f"JIT warm-up {r['jit_warmup_s']:.2f} s (excluded); backend {r['backend']}")
    return 0
