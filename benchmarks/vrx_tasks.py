"""The built-in task controllers' VRX scores on VRX 2023's runs 0-5 (the README's table).

    python benchmarks/vrx_tasks.py [--model wamv] [--runs 0 1 2 3 4 5]
    usv-mujoco convert ../shared/vrx_wamv/vrx2_jazzy/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro \
        --arg thruster_config:=X -o vrx2x/wamv.xml && python benchmarks/vrx_tasks.py --model vrx2x/wamv.xml

Prints a Markdown table: per task and run, the score (VRX's current metric, head error on), the same run
under VRX 2019's heading term, and the per-waypoint minima. The built-in controller follows the layout:
approach-and-hold on two fixed stern thrusters, the holonomic pose keeper on the X layout. Each run is
320 s of simulated time at 4 ms. Then acoustic perception: per run the score (running seconds until within
3 m of the pinger) and when the run finished.
"""

from __future__ import annotations

import argparse
import time

from usv_mujoco.tasks.runner import run_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default=None, help="vessel (default: the tasks' built-in WAM-V)")
    parser.add_argument("--runs", type=int, nargs="+", default=list(range(6)))
    args = parser.parse_args()
    print("| task | run | score | 2019 metric | per-goal minima | wall [s] |")
    print("|---|---|---|---|---|---|")
    for task in ("station-keeping", "wayfinding"):
        for run in args.runs:
            start = time.perf_counter()
            o = run_task(task, run=run, model=args.model)
            minima = ", ".join(f"{m:.2f}" for m in o.minima)
            print(f"| {task} | {run} | {o.score:.3f} | {o.score_2019:.3f} | {minima} | "
                  f"{time.perf_counter() - start:.0f} |", flush=True)  # fmt: skip
    print("\n| task | run | score [s] | within 3 m at t [s] | wall [s] |")
    print("|---|---|---|---|---|")
    for run in args.runs:
        start = time.perf_counter()
        o = run_task("acoustic-perception", run=run, model=args.model)
        reached = "never" if o.finish_time is None else f"{o.finish_time:.3f}"
        print(f"| acoustic-perception | {run} | {o.score:.3f} | {reached} | {time.perf_counter() - start:.1f} |",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
