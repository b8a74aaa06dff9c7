"""``usv-mujoco compare``: the command line of :mod:`usv_mujoco.analysis.compare` (parses flags, calls the library)."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any

from usv_mujoco.analysis.maneuvers import DEFAULT_DURATION, MANEUVERS
from usv_mujoco.cli.signals import StopFlag
from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_float


def register(sub: argparse._SubParsersAction) -> None:
    from usv_mujoco.cli.options import add_environment_args, add_model_args

    p = sub.add_parser(
        "compare",
        help="MuJoCo 6-DOF vs analytic 3-DOF Fossen model: errors, IMO figures, plots",
        description="Run maneuvers on the MuJoCo 6-DOF model and on the analytic 3-DOF Fossen model and compare "
        "their tracks. Identical thruster commands (and wind) go into both models.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  usv-mujoco compare --maneuver all --out cmp\n"
        "  usv-mujoco compare --model vrx1/wamv.xml --maneuver turning-circle --json\n"
        "  usv-mujoco compare --export-linear --speed 1.5\n\n"
        "outputs: DIR/mujoco.csv, DIR/fossen3dof.csv (per maneuver in DIR/<maneuver>/ with --maneuver all),\n"
        "comparison.png, DIR/metrics.json (max/RMS planar position error, % of path length, max heading\n"
        "and speed errors, IMO turning-circle and zig-zag figures for both models).",
    )
    add_model_args(p)
    p.add_argument("--maneuver", default="all", help=f"{', '.join(MANEUVERS)} or all (default all)")
    p.add_argument(
        "--command",
        action="append",
        metavar="NAME=VALUE",
        help="override one thruster's command for the whole run (repeatable)",
    )
    p.add_argument(
        "--duration",
        type=decimal_float,
        default=None,
        help="seconds per maneuver (default 60 for speed-step, 90 otherwise)",
    )
    p.add_argument(
        "--dt", type=decimal_float, default=None, help="time step [s] for both models (default: the model's)"
    )
    p.add_argument(
        "--form",
        choices=["exact", "simplified"],
        default="exact",
        help="3-DOF model form (default exact: the planar projection about base_link)",
    )
    p.add_argument(
        "--closed-loop",
        action="store_true",
        help="drive both models with their own surge-speed/heading autopilot "
        "(setpoint 1.5 m/s, heading step 90 deg at 20 s)",
    )
    add_environment_args(p)
    p.add_argument(
        "--sensitivity",
        action="store_true",
        help="also run the 3-DOF model at dt/4 and report how far its own track moves (the numerical floor "
        "of each maneuver; slow: Python RK4)",
    )
    p.add_argument(
        "--export-linear",
        action="store_true",
        help="print the 3-DOF M, C(nu0), D(nu0) and linearised A, B at --speed as JSON",
    )
    p.add_argument(
        "--speed", type=decimal_float, default=None, help="surge speed U [m/s] for --export-linear (default 1.5)"
    )
    p.add_argument("--out", default="usv-compare", help="output folder (default ./usv-compare)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_compare)


#: wall time after a stop signal that plots still being drawn may take before they are skipped [s]
PLOTS_AFTER_STOP_S = 1.0


def cmd_compare(args) -> int:
    """``usv-mujoco compare``: each maneuver in MuJoCo and the 3-DOF model, its logs, metrics and plot."""
    from usv_mujoco.cli.options import check_out_dir, info, load_from_args, output_folder
    from usv_mujoco.plots.helper import PlotHelper
    from usv_mujoco.runs.summary import clean_json, write_json

    if args.speed is not None and not args.export_linear:
        raise UsvError("--speed sets the linearisation speed of --export-linear; the maneuvers have their own commands")
    vessel = load_from_args(args)
    if args.export_linear:
        return export_linear(args, vessel)
    maneuvers, overrides, environment = checked_inputs(args, vessel)
    out = check_out_dir(args.out)
    since = time.time_ns()  # what is written from now on is listed at the end
    metrics: dict[str, Any] = {"model": str(args.model), "form": args.form, "maneuvers": {}}
    interrupted = False
    helper = PlotHelper.start()  # draws each maneuver's plot while the next one runs
    with StopFlag() as stop, output_folder(out), helper or nullcontext():
        for i, m in enumerate(maneuvers):
            if not compare_maneuver(args, vessel, m, overrides, environment, out if len(maneuvers) == 1 else out / m,
                                    metrics, stop, helper):  # fmt: skip
                interrupted = True
                metrics["not_run"] = maneuvers[i + 1 :]
                break
        if helper is not None and helper.pending:  # the plots it has not drawn yet; a failed helper's: here
            give_up = lambda: stop.repeated or stop.overdue(PLOTS_AFTER_STOP_S)  # noqa: E731
            helper.finish(give_up)
            if give_up():
                info(f"comparison plots not drawn yet skipped (interrupted); the logs are complete in {out}")
        metrics["interrupted"] = interrupted
        write_json(out / "metrics.json", metrics)  # out exists: output_folder made it
    if args.json:
        print(json.dumps(clean_json(metrics), indent=2))
    else:
        print_metrics(metrics, out, since)
    return (stop.exit_status or 130) if interrupted else 0


def export_linear(args, vessel) -> int:
    """``--export-linear``: the 3-DOF M, C(ν₀), D(ν₀) and the linearised A, B at ``--speed`` as JSON."""
    from usv_mujoco.analysis.fossen3dof import Fossen3DOF
    from usv_mujoco.runs.summary import clean_json

    speed = 1.5 if args.speed is None else args.speed  # [m/s], the linearisation point
    if not math.isfinite(speed) or abs(speed) > 20:
        raise UsvError(f"--speed must be within ±20 m/s, got {speed}")
    model = Fossen3DOF(vessel.params, vessel.mass, float(vessel.inertia_com[2, 2]), tuple(vessel.com[:2]),
                       form=args.form)  # fmt: skip
    print(json.dumps(clean_json(model.linearize(speed)), indent=2))
    return 0


def checked_inputs(args, vessel) -> tuple[list[str], dict[str, float], Any]:
    """(maneuvers, thruster command overrides, environment) of the flags, every one checked."""
    from usv_mujoco.cli.options import build_environment, flag_names, parse_named_values
    from usv_mujoco.runs.prepare import check_thruster_inputs

    maneuvers = list(MANEUVERS) if args.maneuver == "all" else [args.maneuver]
    if args.closed_loop:
        maneuvers = ["closed-loop"]
    for m in maneuvers:
        if m not in MANEUVERS and not args.closed_loop:
            raise UsvError(f"unknown maneuver {m!r}; choose from {', '.join(MANEUVERS)} or all")
    if args.duration is not None and (not math.isfinite(args.duration) or args.duration <= 0):
        raise UsvError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
    if args.duration is not None and args.duration > 4 * 3600:
        raise UsvError(f"--duration must be at most 4 h per maneuver, got {args.duration} s")
    overrides = parse_named_values(args.command, "--command")
    try:  # unknown names refused; out-of-range values are warned about once by the thrusters
        check_thruster_inputs(vessel.params, overrides, {})
    except UsvError as exc:
        raise UsvError(flag_names(str(exc))) from None
    return maneuvers, overrides, build_environment(args)


def compare_maneuver(args, vessel, m: str, overrides, environment, folder: Path, metrics, stop, helper) -> bool:
    """Maneuver ``m`` in both models: its logs in ``folder``, its metrics into ``metrics``, its plot (by the
    helper when there is one); returns False when a stop ended it (nothing more to run)."""
    from usv_mujoco.analysis.compare import pair_metrics, run_pair, step_size_sensitivity
    from usv_mujoco.cli.options import info
    from usv_mujoco.io.output import make_folder
    from usv_mujoco.plots.compare import plot_comparison
    from usv_mujoco.plots.run import model_label

    duration = args.duration or DEFAULT_DURATION.get(m, 60.0)
    created = not folder.exists()
    try:  # a maneuver's folder inside --out: a link planted at its name is refused, never written through
        make_folder(Path(args.out), folder)
    except OSError as exc:
        raise UsvError(f"cannot write {exc.filename}: {exc.strerror}") from None

    def remove_folder() -> None:  # the maneuver's folder made here, when nothing is in it
        if created and folder != Path(args.out):
            with contextlib.suppress(OSError):
                folder.rmdir()

    try:
        pair = run_pair(vessel, m, duration, environment, args.form, overrides, args.dt, stop,
                        progress=not args.no_progress, closed_loop=args.closed_loop,
                        log_path=folder / "mujoco.csv")  # streamed while it runs  # fmt: skip
    except BaseException:  # bad input found by the simulation, a divergence...: no empty folder left
        remove_folder()
        raise
    if pair.interrupted and min(pair.mujoco.n, pair.fossen.n) < 2:  # stopped before anything compared
        (folder / "mujoco.csv").unlink(missing_ok=True)
        remove_folder()
        metrics["maneuvers"][m] = {"interrupted": True, "samples": 0, "written": False}
        return False
    pair.fossen.write_csv(folder / "fossen3dof.csv")
    metrics["maneuvers"][m] = pair_metrics(pair, m)
    if args.sensitivity and not args.closed_loop and not pair.interrupted:
        dt = args.dt or vessel.model.opt.timestep
        sensitivity = step_size_sensitivity(vessel, m, duration, environment, args.form, dt,
                                            should_stop=lambda: stop.requested)  # fmt: skip
        metrics["maneuvers"][m]["fossen3dof_step_size_sensitivity"] = (
            "interrupted" if sensitivity is None else sensitivity
        )
        pair.interrupted = pair.interrupted or sensitivity is None
    if pair.mujoco.n > 1 and not stop.repeated:
        label = model_label(args.model, vessel.params)  # VRX 1, VRX 2 and an identified boat told apart
        if helper is None or not helper.submit(plot_comparison, pair.mujoco, pair.fossen, m, folder, model=label):
            plot_comparison(pair.mujoco, pair.fossen, m, folder, model=label)
    elif stop.repeated:
        info(f"comparison plot skipped (interrupted again); the logs are complete in {folder}")
    pair.interrupted = pair.interrupted or stop.requested
    metrics["maneuvers"][m]["interrupted"] = pair.interrupted
    return not pair.interrupted


def print_metrics(metrics: dict[str, Any], out: Path, since_ns: int) -> None:
    """The comparison's figures, a line per maneuver (and its step-size floor with ``--sensitivity``), and
    every file written in ``out`` since ``since_ns`` (``time.time_ns()``)."""
    from usv_mujoco.cli.options import wrote_line

    for m, v in metrics["maneuvers"].items():
        if "max_position_error" in v:
            print(
                f"{m:15s} path {v['path_length']:7.1f} m  max position error {v['max_position_error']:.3f} m "
                f"({v['max_position_error_percent_of_path']:.3f} % of path)  max heading error "
                f"{v['max_heading_error_deg']:.2f} deg"
            )
        floor = v.get("fossen3dof_step_size_sensitivity")
        if isinstance(floor, dict):
            print(
                f"{'':15s} numerical floor (the 3-DOF track at dt/4 against dt = {floor['dt']:g} s): "
                f"{floor['max_track_difference']:.4f} m ({floor['max_track_difference_percent_of_path']:.4f} % of path)"
            )
        elif floor is not None:
            print(f"{'':15s} step-size sensitivity {floor}")
    print(wrote_line(out, since_ns))
