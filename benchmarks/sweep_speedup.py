"""Speed-up of a sweep on 2 workers over 1, and Dask's per-run overhead (one process, the same sweep).

    python benchmarks/sweep_speedup.py [--runs 24] [--json]

The sweep: ``runs`` copies (replicates: each its own gusts) of the speed-steps scenario (60 s at 4 ms,
closed loop, wind with gusts), on a LocalCluster of 1 and then 2 worker processes, alternating
``--repeat`` times; medians are reported. ``execute`` is the time from the first submission to the
last committed row (cluster start-up and each worker's loading of the compiled laws excluded,
reported apart); the overhead per run is the workers'
busy time not spent inside runs: (workers × execute − Σ run wall time) / runs, as a fraction of the
median run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile

from usv_mujoco.sweep.runner import run_sweep
from usv_mujoco.sweep.spec import SweepSpec


def spec(runs: int) -> SweepSpec:
    return SweepSpec.from_dict({
        "name": "speedup", "seed": 1, "replicates": runs, "metrics": ["speed.itae", "final.u"],
        "scenario": {"base": "speed-steps",
                     "environment": {"wind": {"speed": 5.0, "direction_deg": 90.0, "gust_gain": 1.0}}},
    })  # fmt: skip


def measure(s: SweepSpec, workers: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as out:
        r = run_sweep(s, out, workers=workers)
    runs = [row["wall_time"] for row in r.rows]
    overhead = (workers * r.execute_time - sum(runs)) / len(runs)
    return {"execute_s": r.execute_time, "startup_s": r.startup_time, "median_run_s": statistics.median(runs),
            "overhead_fraction": overhead / statistics.median(runs)}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    s = spec(args.runs)
    one, two = [], []
    for _ in range(args.repeat):
        one.append(measure(s, 1))
        two.append(measure(s, 2))
    med = lambda rows, k: statistics.median(r[k] for r in rows)  # noqa: E731
    result = {
        "runs": args.runs,
        "speedup_2_over_1": statistics.median(a["execute_s"] / b["execute_s"] for a, b in zip(one, two)),
        "execute_s": {"1": med(one, "execute_s"), "2": med(two, "execute_s")},
        "startup_s": {"1": med(one, "startup_s"), "2": med(two, "startup_s")},
        "median_run_s": med(one, "median_run_s"),
        "overhead_per_run_fraction": {"1": med(one, "overhead_fraction"), "2": med(two, "overhead_fraction")},
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        ex, st, ov = result["execute_s"], result["startup_s"], result["overhead_per_run_fraction"]
        print(
            f"{args.runs} runs of {result['median_run_s']:.2f} s: 2 workers / 1 = {result['speedup_2_over_1']:.2f}x "
            f"(execute {ex['1']:.1f} s -> {ex['2']:.1f} s; start-up {st['1']:.1f} / {st['2']:.1f} s); "
            f"overhead per run {100 * ov['1']:.1f} % / {100 * ov['2']:.1f} %"
        )


if __name__ == "__main__":
    main()
