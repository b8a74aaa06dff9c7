"""``usv-mujoco sweep``: many runs of one scenario on Dask (see :mod:`usv_mujoco.sweep.runner`)."""

from __future__ import annotations

import argparse
import json
import re
import time

from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_int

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
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", type=scheduler_address,
                   help="Dask scheduler address, [tcp://]HOST:PORT, an IPv6 host in brackets (tcp://[::1]:8786); "
                        "default: a LocalCluster here. The scheduler runs what it is sent: connect only to one "
                        "you trust")  # fmt: skip
    p.add_argument("--workers", type=decimal_int, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: one per core)")  # fmt: skip
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out, skipping its finished runs")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_sweep)


_ADDRESS = re.compile(r"(?:(tcp|tls)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):([0-9]{1,5})", re.ASCII)


def scheduler_address(text: str) -> str:
    """argparse ``type=`` of ``--scheduler``: ``[tcp://|tls://]HOST:PORT`` with a port in 1..65535, refused
    at once otherwise (Dask's own parser failed late with an internal error, or waited 20 s on a port that
    cannot exist)."""
    match = _ADDRESS.fullmatch(text.strip())
    if match is None:
        raise argparse.ArgumentTypeError(f"expected [tcp://]HOST:PORT (an IPv6 host in brackets), got {text!r}")
    if not 1 <= int(match.group(3)) <= 65535:
        raise argparse.ArgumentTypeError(f"the port must be in 1..65535, got {match.group(3)} in {text!r}")
    return text.strip() if match.group(1) else f"tcp://{text.strip()}"


def cmd_sweep(args) -> int:
    from usv_mujoco.cli.options import check_out_dir, info, warn, wrote_line
    from usv_mujoco.cli.signals import StopFlag
    from usv_mujoco.plots.sweep import plot_sweep
    from usv_mujoco.sweep.report import best_rows, export_table, summary_lines
    from usv_mujoco.sweep.runner import run_sweep
    from usv_mujoco.sweep.spec import SPEED_METRICS, SweepSpec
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
            warn(f"metric {metric!r} is empty in every finished run: no run's summary has it (a figure of "
                 "something these runs do not do, such as a heading step or a waypoint)")  # fmt: skip
    if result.interrupted:
        info(f"interrupted: {len(result.rows)}/{result.total} runs kept in {out}/sweep.sqlite; --resume continues")
    elif stop.requested:  # while the cluster shut down: the runs are all in, the status still says it
        info(f"{stop.signal_name} as the sweep ended: all {len(result.rows)} runs are in {out}/sweep.sqlite")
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
    return (stop.exit_status or 130) if result.interrupted or stop.requested else 0
