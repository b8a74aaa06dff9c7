"""``usv-mujoco sweep``: many runs of one scenario on Dask (see :mod:`usv_mujoco.sweep.runner`)."""

from __future__ import annotations

import argparse
import json
import time

from usv_mujoco.errors import UsvError

EPILOG = """\
examples:
  usv-mujoco sweep examples/sweeps/pid_gains.toml --out pid
  usv-mujoco sweep examples/sweeps/monte_carlo.toml --out mc --workers 2
  usv-mujoco sweep SPEC.toml --out mc --resume               # after Ctrl-C: run what is left
  usv-mujoco sweep SPEC.toml --scheduler tcp://head:8786     # an existing Dask cluster

outputs (in --out): sweep.sqlite (one row per finished run, committed as it
finishes: id, varied fields, metrics, status, error, wall_time [s], worker),
results.csv (and results.parquet with pyarrow), metric_vs_<field>.png,
heatmap.png (two grid axes), best.png; the spec's format is in
usv_mujoco/sweep/spec.py and README "Sweeps".

exit status: 0 every run recorded (some may be "error": the table says which),
2 bad input, 130/143 interrupted (finished rows kept: --resume continues).
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="parameter sweeps and Monte Carlo on Dask -> sweep.sqlite, results.csv, plots",
        description="Expand a sweep spec (a base scenario and axes over its fields) to numbered runs, run them on "
        "a Dask cluster (a LocalCluster by default) and keep every finished run's row.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    p.add_argument("spec", help="sweep spec (TOML)")
    p.add_argument("--out", default="sweep-out", help="output folder (default ./sweep-out)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://HOST:8786 (default: a LocalCluster here)")  # fmt: skip
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: one per core)")  # fmt: skip
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out, skipping its finished runs")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args) -> int:
    from usv_mujoco.cli.options import check_out_dir, info, warn, wrote_line
    from usv_mujoco.cli.signals import StopFlag
    from usv_mujoco.plots.sweep import plot_sweep
    from usv_mujoco.sweep.report import best_rows, export_table, summary_lines
    from usv_mujoco.sweep.runner import SPEED_METRICS, run_sweep
    from usv_mujoco.sweep.spec import SweepSpec
    from usv_mujoco.sweep.store import FIXED_COLUMNS, TRAILING_COLUMNS

    spec = SweepSpec.load(args.spec)  # run_sweep builds (and so checks) every run's scenario before anything starts
    if args.workers is not None and args.workers < 1:
        raise UsvError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None and args.workers is not None:
        raise UsvError("--workers sizes the LocalCluster; with --scheduler the cluster has its own workers")
    out = check_out_dir(args.out)
    since = time.time_ns()  # what is written from now on is listed at the end
    with StopFlag() as stop:
        result = run_sweep(spec, out, args.scheduler, args.workers, args.resume, progress=not args.no_progress,
                           should_stop=lambda: stop.requested)  # fmt: skip
        columns = FIXED_COLUMNS + spec.fields + spec.metrics + TRAILING_COLUMNS
        try:
            exported = export_table(result.rows, columns, out)
            if not args.no_plots and not stop.repeated:
                exported += plot_sweep(result.rows, spec, out)
        except OSError as exc:
            raise UsvError(f"cannot write the results in {out}: {exc.strerror or exc}") from None
    ok = [r for r in result.rows if r.get("status") == "ok"]
    for metric in spec.metrics:  # a summary path no run has is likely a typo (speed.* may be undefined)
        if ok and metric not in SPEED_METRICS and all(r.get(metric) is None for r in ok):
            warn(f"metric {metric!r} is empty in every finished run: it is not in the run summary (a typo?); "
                 f"computed metrics are {', '.join(SPEED_METRICS)}")  # fmt: skip
    if result.interrupted:
        info(f"interrupted: {len(result.rows)}/{result.total} runs kept in {out}/sweep.sqlite; --resume continues")
    if args.json:
        from usv_mujoco.runs.summary import clean_json

        print(json.dumps(clean_json({"name": spec.name, "total": result.total, "recorded": len(result.rows),
                                     "ran": result.ran, "interrupted": result.interrupted,
                                     "wall_time": result.wall_time, "best": best_rows(result.rows, spec),
                                     "files": [str(p) for p in exported]}), indent=2))  # fmt: skip
    else:
        for line in summary_lines(result.rows, spec, result.total):
            print(line)
        print(wrote_line(out, since))
    return (stop.exit_status or 130) if result.interrupted else 0
