"""``usv-mujoco bench``: the command line of :mod:`usv_mujoco.bench.measure` (parses flags, prints the table)."""

from __future__ import annotations

import argparse
import json

from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_float, decimal_int

__all__ = ["cmd_bench", "register"]

#: the command's description
#: (usv_mujoco/bench/measure.py says what each figure measures)
DESCRIPTION = "Full physics against bare mj_step, in one process, on one MJCF: the closed loop, the 3-DOF model, fleets"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "bench",
        help="speed: full physics vs bare mj_step, 3-DOF, fleet",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  usv-mujoco bench --repeat 7 --json\n\n"
        "Ratios are measured in one process; absolute rates depend on the machine.",
    )
    p.add_argument("--dt", type=decimal_float, default=0.004, help="time step [s] (default 0.004)")
    p.add_argument("--steps", type=decimal_int, default=20000, help="steps per repeat (default 20000)")
    p.add_argument("--repeat", type=decimal_int, default=5, help="repeats, the median is reported (default 5)")
    p.add_argument("--fleet", type=decimal_int, default=64, help="fleet size N (default 64)")
    p.add_argument(
        "--control-every", type=decimal_int, default=25, help="autopilot period in steps (default 25 = 10 Hz at 4 ms)"
    )
    p.add_argument("--fleet-sizes", default="", metavar="N,N,...",
                   help="also build and step fleets of these sizes: build time and per-vessel rate of each "
                        "(e.g. 64,512,4096; off by default: 4096 vessels take about 10 s to build)")  # fmt: skip
    p.add_argument("--rollout", default="", metavar="N,N,...",
                   help="also measure mujoco.rollout against the fleet for these sizes (multiples of 64), 1 and 2 "
                        "threads: open loop and with the force model fed back at each step (e.g. 64,512)")  # fmt: skip
    p.add_argument("--processes", type=decimal_int, default=0, metavar="K",
                   help="also time whole processes K times each, interleaved: the 600 s closed-loop run and "
                        "station keeping run 1 with their plots (real time over wall time), run --duration 1 "
                        "and --version [s] (off by default: about a minute per repeat)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    from usv_mujoco.bench.measure import run_benchmark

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
    if not 0 <= args.processes <= 100:
        raise UsvError(f"--processes must be in [0, 100], got {args.processes}")
    r = run_benchmark(args.dt, args.steps, args.repeat, args.fleet, args.control_every, sizes, rollout_sizes)
    if args.processes:
        from usv_mujoco.bench.processes import BENCH_CASES, measure

        r["processes"] = measure(BENCH_CASES, args.processes)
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
    for name, e in (r.get("single_env") or {}).items():
        print(f"one {name:<16s}{e['env_steps_per_s']:10,.0f} env steps/s   env/kernel = {e['env_over_kernel']:.2f} "
              f"(its fleet of one raw: {e['kernel_env_steps_per_s']:,.0f})")  # fmt: skip
    th = r.get("fleet_threads")
    if th is not None:
        print(f"fleet of {th['n']:<4d} on {th['threads']} threads {th['threaded_vessel_steps_per_s']:10,.0f} "
              f"vessel-steps/s   over 1 thread = {th['threaded_over_one']:.2f} ({th['groups']} groups)")  # fmt: skip
        if "machine_two_over_one" in th:
            print(f"  bare mj_step of its groups now: 2 threads over 1 = {th['machine_two_over_one']:.2f}; "
                  f"the fleet's gain over the machine's = {th['threaded_over_machine']:.2f}")  # fmt: skip
    for name, e in (r.get("processes") or {}).items():
        rtf = f"   {e['realtime_factor']:.0f}x real time" if "realtime_factor" in e else ""
        print(f"process: {name:<24s} {e['median_s']:7.2f} s (median; {e['min_s']:.2f}-{e['max_s']:.2f}){rtf}")
    if r["fleet_scaling"] is not None:
        print_fleet_scaling(r["fleet_scaling"])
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


def print_fleet_scaling(scaling: dict) -> None:
    """The fleet sizes' rates and build times, and the per-vessel ratio of the largest over the smallest."""
    for row in scaling["sizes"]:
        per_vessel = 1000 * row["build_s_per_vessel"]
        print(f"fleet of {row['n']:<5d}      {row['vessel_steps_per_s']:12,.0f} vessel-steps/s   "
              f"built in {row['build_s']:.2f} s ({per_vessel:.2f} ms per vessel)")  # fmt: skip
    lo, hi = scaling["largest_over_smallest_range"]
    print(f"per-vessel rate, largest over smallest fleet: {scaling['largest_over_smallest_per_vessel']:.2f} "
          f"(median; {lo:.2f}-{hi:.2f} over the repeats)")  # fmt: skip
