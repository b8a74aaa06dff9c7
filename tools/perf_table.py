#!/usr/bin/env python3
"""The README's performance table, from ``usv-mujoco bench --json`` output.

    usv-mujoco bench --repeat 7 --processes 5 --fleet-sizes 64,512,4096 --rollout 64,512,4096 --json > bench.json
    python tools/perf_table.py bench.json

Prints Markdown: each figure's median and, where the bench keeps the repeats, their range; then the
fleet scaling and the rollout tables when the run measured them.
"""

from __future__ import annotations

import json
import sys


def _k(value: float) -> str:
    return f"{value / 1e6:.2f} M" if value >= 1e6 else f"{value / 1e3:.0f} k"


def _spread(values, fmt) -> str:
    return f"{fmt(min(values))} – {fmt(max(values))}" if values else ""


def table(r: dict) -> str:
    reps = r.get("repeats", {})
    ratio = lambda v: f"{v:.2f}"  # noqa: E731
    rows = [
        ("bare `mj_step` [steps/s]", _k(r["bare_steps_per_s"]), _spread(reps.get("bare", []), _k), ""),
        ("full physics + autopilot at 10 Hz [steps/s]", _k(r["full_steps_per_s"]),
         _spread(reps.get("full", []), _k), ""),
        ("`full_over_bare`", ratio(r["full_over_bare"]), _spread(reps.get("full_over_bare", []), ratio), "≥ 0.85"),
        (f"`closed_over_open` (autopilot every {r['closed_loop_control_every']} steps, in the loop)",
         ratio(r["closed_over_open"]), _spread(reps.get("closed_over_open", []), ratio), "≥ 0.9"),
        ("`realtime_factor` (dt = 4 ms, one core)", f"{r['realtime_factor']:.0f}×", "", ""),
        (f"fleet of {r['fleet_size']} [vessel-steps/s]", _k(r["fleet_vessel_steps_per_s"]),
         _spread(reps.get("fleet", []), _k), ""),
        ("`fleet_over_bare`", ratio(r["fleet_over_bare"]), _spread(reps.get("fleet_over_bare", []), ratio), ""),
        ("3-DOF, one `step()` per step [steps/s]", _k(r["fossen3dof_steps_per_s"]), "", ""),
        ("3-DOF, compiled `simulate()` of a schedule [steps/s]", _k(r["fossen3dof_run_steps_per_s"]), "", ""),
    ]  # fmt: skip
    vec = r.get("vector_env")
    if vec:
        rows.append((f"vector env of {vec['num_envs']} over its raw fleet", ratio(vec["env_over_raw"]),
                     _spread(vec["env_over_raw_range"], ratio), ""))  # fmt: skip
    for name, e in (r.get("single_env") or {}).items():
        goal = {"StationKeeping-v0": "≥ 0.33", "SpeedTracking-v0": "≥ 0.67"}.get(name, "")
        rows.append((f"one `{name}` over its kernel ({_k(e['env_steps_per_s'])} env steps/s)",
                     ratio(e["env_over_kernel"]), _spread(e["env_over_kernel_range"], ratio), goal))  # fmt: skip
    th = r.get("fleet_threads")
    if th:
        rows.append((f"fleet of {th['n']} on {th['threads']} threads over 1 thread", ratio(th["threaded_over_one"]),
                     _spread(th["threaded_over_one_range"], ratio), "≥ 1.8"))  # fmt: skip
        if "machine_two_over_one" in th:
            machine = th["machine_two_over_one"]
            spread = _spread(th["machine_two_over_one_range"], ratio)
            rows.append(("bare `mj_step` of its groups then: 2 threads over 1 (ceiling)", ratio(machine), spread, ""))
            rows.append(("fleet's 2-thread gain over the machine's", ratio(th["threaded_over_machine"]), "", ""))
    goals = {"run 600 s": "≥ 250×", "task station-keeping": "≥ 100×", "run --duration 1": "≤ 1.5 s",
             "--version": "≤ 0.3 s"}  # fmt: skip
    for name, e in (r.get("processes") or {}).items():
        seconds = lambda v: f"{v:.2f} s"  # noqa: E731
        if "realtime_factor" in e:
            times = lambda v: f"{v:.0f}×"  # noqa: E731
            rows.append((f"whole process: `{name}` with plots, real time over wall time", times(e["realtime_factor"]),
                         _spread(e["realtime_factor_range"], times), goals.get(name, "")))  # fmt: skip
        else:
            rows.append((f"whole process: `{name}` [s]", seconds(e["median_s"]), _spread(e["runs_s"], seconds),
                         goals.get(name, "")))  # fmt: skip
    out = ["| figure | median | range over repeats | goal |", "|---|---|---|---|"]
    out += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    scaling = r.get("fleet_scaling")
    if scaling:
        out += ["", "| fleet N | build [s] | per vessel [ms] | vessel-steps/s |", "|---|---|---|---|"]
        out += [f"| {s['n']} | {s['build_s']:.2f} | {1000 * s['build_s_per_vessel']:.2f} | "
                f"{_k(s['vessel_steps_per_s'])} |" for s in scaling["sizes"]]  # fmt: skip
        ratio_n = scaling["largest_over_smallest_per_vessel"]
        spread = scaling.get("largest_over_smallest_range")
        within = f", {spread[0]:.2f} – {spread[1]:.2f} over the repeats" if spread else ""
        out.append(f"\nPer-vessel rate, largest over smallest fleet: **{ratio_n:.2f}**{within} (goal ≥ 0.9 every "
                   f"time).")  # fmt: skip
    batching = r.get("rollout")
    if batching:
        out += ["", "| N | threads | fleet | rollout, open loop | rollout + force model | over fleet |",
                "|---|---|---|---|---|---|"]  # fmt: skip
        out += [f"| {b['n']} | {b['threads']} | {_k(b['fleet_vessel_steps_per_s'])} | "
                f"{_k(b['rollout_open_loop_vessel_steps_per_s'])} | {_k(b['rollout_feedback_vessel_steps_per_s'])} | "
                f"{b['feedback_over_fleet']:.2f} |" for b in batching["rows"]]  # fmt: skip
        out.append(f"\nFaster here: `{batching['adopted']}`.")
    m = r.get("machine", {})
    out.append(f"\nPython {m.get('python')}, MuJoCo {m.get('mujoco')}, {m.get('processor')}; "
               f"K = {r['repeat']} repeats of {r['steps']} steps.")  # fmt: skip
    return "\n".join(out)


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        with open(argv[0], encoding="utf-8") as fh:
            result = json.load(fh)
        print(table(result))
    except (OSError, ValueError, KeyError) as exc:
        print(f"perf_table: {argv[0]}: not a usv-mujoco bench --json result ({exc})", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
