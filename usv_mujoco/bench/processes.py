"""Whole-process timings of the commands people run: start-up, physics, log, plots, all of it.

    usv-mujoco bench --processes ...                     # with the rest of the benchmark
    python -m usv_mujoco.bench.processes --repeat 5      # a table
    python -m usv_mujoco.bench.processes --repeat 5 --json
    python -m usv_mujoco.bench.processes --baseline OTHER/bin/python   # and another install, interleaved

Each case runs as its own ``usv-mujoco`` process, the cases interleaved repeat after repeat (a noisy
machine spreads them alike), and the median and range of the wall times are reported:

- ``run 600 s``: ``run --speed 1.5 --duration 600 --wind 5,45,1,2 --waves 5,0.3`` with its plots,
  with the plot helper (the default) and without it (``USV_MUJOCO_PLOT_HELPER=0``), and ``--no-plots``;
  its figure is the real-time factor of the whole process, 600 s over the wall time;
- ``compare --sensitivity``: every maneuver with its step-size check, plots and logs;
- ``task station-keeping``: VRX run 1 (wind, gusts, waves; 320 s with sensors, the built-in controller,
  scoring every step) with its plots: real time over the wall time;
- ``run --duration 1`` (a closed-loop second with its plots: start-up and output costs) and ``--version``.

With ``--baseline PYTHON`` the ``run 600 s`` and ``compare --sensitivity`` cases also run under that
interpreter (e.g. a virtual environment with the previous release), interleaved with the others, as
``previous: ...``: a ratio between the two is then measured in one run. The compiled code is loaded from
its cache: a first, unreported run of each command (and interpreter) fills it.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from typing import Any

from usv_mujoco.errors import UsvError

RUN = ["run", "--speed", "1.5", "--duration", "600", "--wind", "5,45,1,2", "--waves", "5,0.3"]
CASES = {
    "run 600 s": (RUN, {}),
    "run 600 s without the plot helper": (RUN, {"USV_MUJOCO_PLOT_HELPER": "0"}),
    "run 600 s --no-plots": ([*RUN, "--no-plots"], {}),
    "compare --sensitivity": (["compare", "--sensitivity"], {}),
    "task station-keeping": (["task", "station-keeping", "--run", "1"], {}),
    "run --duration 1": (["run", "--speed", "1", "--duration", "1"], {}),
    "--version": (["--version"], {}),
}
BASELINE_CASES = ("run 600 s", "compare --sensitivity", "task station-keeping")
SIMULATED = {"run 600 s": 600.0, "run 600 s without the plot helper": 600.0, "run 600 s --no-plots": 600.0,
             "task station-keeping": 320.0}  # fmt: skip
#: the cases ``usv-mujoco bench --processes`` runs (compare's is long and has its own figure elsewhere)
BENCH_CASES = ("run 600 s", "task station-keeping", "run --duration 1", "--version")


def once(args: list[str], env: dict[str, str], folder: str, python: str = sys.executable) -> float:
    """Wall seconds of ``usv-mujoco ARGS --out FOLDER`` under ``python`` (it must succeed).

    It runs in FOLDER's parent: ``python -m`` puts its working directory first on the module path, so run
    from a checkout it would import that checkout's ``usv_mujoco`` instead of the one ``python`` has."""
    start = time.perf_counter()
    outputs = ["--out", folder, "--no-progress"] if args[0] != "--version" else []
    done = subprocess.run([python, "-m", "usv_mujoco", *args, *outputs],
                          env={**os.environ, **env}, cwd=os.path.dirname(os.path.abspath(folder)),
                          capture_output=True, text=True, check=False)  # fmt: skip
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise UsvError(f"usv-mujoco {' '.join(args)} failed ({done.returncode}): {done.stderr.strip()}")
    return wall


def measure(names, repeat: int, baseline: str | None = None) -> dict:
    """Each case of ``names`` ``repeat`` times, interleaved (with ``baseline``: its main cases under that
    interpreter too, as ``previous: ...``); per case the median, range and runs [s], and for a simulated
    duration the real-time factor."""
    runs = [(n, n, sys.executable) for n in names]
    if baseline:
        runs += [(f"previous: {n}", n, baseline) for n in BASELINE_CASES if n in names]
    times: dict[str, list[float]] = {label: [] for label, _, _ in runs}
    with tempfile.TemporaryDirectory() as tmp:
        for label, case, python in runs:  # fill the compiled-code caches
            if CASES[case][1] == {} and "--no-plots" not in CASES[case][0]:
                once(CASES[case][0], {}, os.path.join(tmp, "warm"), python)
        for r in range(repeat):
            for k, (label, case, python) in enumerate(runs):
                args, env = CASES[case]
                times[label].append(once(args, env, os.path.join(tmp, f"{r}-{k}"), python))
    result = {}
    for n, ts in times.items():
        entry: dict[str, Any] = {"median_s": statistics.median(ts), "min_s": min(ts), "max_s": max(ts), "runs_s": ts}
        case = n.removeprefix("previous: ")
        if case in SIMULATED:
            entry["realtime_factor"] = SIMULATED[case] / entry["median_s"]
            entry["realtime_factor_range"] = [SIMULATED[case] / max(ts), SIMULATED[case] / min(ts)]
        result[n] = entry
    return result


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5, help="runs of each case, interleaved (default 5)")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, of: {', '.join(CASES)}")
    p.add_argument("--baseline", metavar="PYTHON", help="also run the main cases under this interpreter")
    p.add_argument("--json", action="store_true", help="print JSON")
    a = p.parse_args()
    names = [c.strip() for c in a.cases.split(",") if c.strip()]
    unknown = [n for n in names if n not in CASES]
    if unknown or a.repeat < 1:
        p.error(f"unknown case {unknown[0]!r}" if unknown else "--repeat must be >= 1")
    result = measure(names, a.repeat, a.baseline)
    if a.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"{'case':44s} {'median':>8s} {'range':>15s} {'real time':>10s}")
    for n, e in result.items():
        rtf = f"{e['realtime_factor']:.0f}x" if "realtime_factor" in e else ""
        print(f"{n:44s} {e['median_s']:7.2f}s {e['min_s']:6.2f}-{e['max_s']:.2f} s {rtf:>10s}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
