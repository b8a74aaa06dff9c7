"""The ``usv-mujoco`` command line: convert, run, compare, view, bench.

Every failure on bad input is one line on stderr (``usv-mujoco: error: ...``)
and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from usv_mujoco.errors import UsvError
from usv_mujoco.options import (
    ArgumentParser,
    add_environment_args,
    add_model_args,
    build_environment,
    check_out_dir,
    check_thruster_inputs,
    info,
    load_from_args,
    make_out_dir,
    parse_named_values,
    positive_int,
    run_command,
    warn,
)

EPILOG_RUN = """\
examples:
  usv-mujoco run --command left=0.6 --command right=0.6 --duration 60
  usv-mujoco run --command left=0.3 --command right=0.8 --duration 90 --out turn
  usv-mujoco run --speed 1.5 --heading 45 --duration 60 --out hold
  usv-mujoco run --waypoints "30,0;30,30;0,30" --duration 150 --out square
  usv-mujoco run --wind 5,90,1,2 --waves 5,0.3 --duration 120 --seed 7
  usv-mujoco run --initial-z 2 --duration 20 --out drop       # dropped from 2 m
  usv-mujoco run --model path/to/vessel.urdf.xacro --package my_pkg=path/to/my_pkg

commands: --command NAME=VALUE sets one thruster's command for the whole run
(open loop). VRX 1 thrusters take [-maxCmd, maxCmd] (the WAM-V: [-1, 1]);
VRX 2 thrusters take newtons within [maxForceRev, maxForceFwd]. A value outside
that range is clamped, with a warning, and the log shows the clamped value;
an unknown thruster name or a NaN/inf value is refused. --speed, --heading,
--waypoints and --scenario run the closed-loop autopilot instead.

outputs (in --out, created if missing; every file is written to a temporary
file and renamed, so no half-written file is left): log.csv
(t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r, then cmd_<thruster>,thrust_<thruster> per
thruster, then angle_<thruster>,sat_<thruster>), summary.json, track.png,
speeds.png, attitude.png, thrust.png (scope.png in closed loop).
Frames: pose of base_link in world ENU (z up, yaw counter-clockwise from +x,
ZYX Euler angles in rad); velocities of the base_link origin in body FLU axes.

exit status:
  0    completed
  2    bad input (one "usv-mujoco: error:" line, nothing written), or the
       simulation diverged (log.csv up to the divergence, summary.json with
       "error" naming the time, step and likely cause)
  130  interrupted by Ctrl-C (SIGINT), 143 by SIGTERM: log.csv so far and
       summary.json with "interrupted": true are written
"""

#: most rows kept in memory for log.csv when --log-every is not given (about 170 MB)
MAX_LOG_ROWS = 1_000_000


#: autopilot period of closed-loop runs [s] (50 Hz)
DEFAULT_CONTROL_PERIOD = 0.02


# ---------------------------------------------------------------- parsing
# ---------------------------------------------------------------- convert
def cmd_convert(args) -> int:
    from usv_mujoco.convert import convert_description
    from usv_mujoco.packages import parse_package_mappings
    from usv_mujoco.xacro_expand import parse_xacro_args

    if args.check:
        return check_builtin()
    if args.source is None:
        raise UsvError("convert needs a XACRO or URDF file (or --check)")
    source = Path(args.source)
    output = Path(args.output) if args.output else Path.cwd() / (source.name.split(".")[0] + ".xml")
    result = convert_description(
        source,
        output,
        parse_package_mappings(args.package),
        parse_xacro_args(args.arg),
        collada_up_axis=args.collada_up_axis,
    )
    from usv_mujoco.model import vessel_from_mjcf

    vessel = vessel_from_mjcf(result.mjcf_path, result.params)
    summary = conversion_summary(result, vessel)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"wrote {result.mjcf_path} ({summary['total_mass']:.1f} kg, CoM {fmt3(result.com)} m)")
        print(f"wrote {result.params_path}")
        for t in summary["thrusters"]:
            print(
                f"  thruster {t['name']}: site {t['site']} at {fmt3(t['position'])} m, {t['mapping']}, "
                f"{t['max_reverse']:.1f} .. {t['max_forward']:.1f} N"
            )
    return 0


def fmt3(v) -> str:
    return "(" + ", ".join(f"{c:.3f}" for c in v) + ")"


def conversion_summary(result, vessel) -> dict:
    from dataclasses import asdict

    p = result.params
    return {
        "mjcf": str(result.mjcf_path),
        "params": str(result.params_path),
        "total_mass": vessel.mass,
        "com": list(result.com),
        "thrusters": [
            {
                "name": t.name,
                "site": f"thruster_{t.name}",
                "position": list(vessel.site_position(f"thruster_{t.name}")),
                "pivot": list(t.pivot),
                "direction": list(t.direction),
                "mapping": t.mapping.kind,
                "max_forward": t.mapping.max_forward,
                "max_reverse": t.mapping.max_reverse,
                "max_angle": t.max_angle,
            }
            for t in p.thrusters
        ],
        "hydrodynamics": asdict(p.hydrodynamics),
        "buoyancy": asdict(p.buoyancy),
        "wind": asdict(p.wind),
    }


def check_builtin() -> int:
    """Regenerate models/wamv into a temporary folder and compare byte by byte."""
    from usv_mujoco.convert import convert_description
    from usv_mujoco.models import MODELS_DIR

    status = 0
    for name in ("wamv",):
        folder = MODELS_DIR / name
        with tempfile.TemporaryDirectory() as tmp:
            tmp_dir = Path(tmp)
            # the description references its committed assets; copy them so the run is self-contained
            (tmp_dir / "assets").mkdir()
            for f in (folder / "assets").iterdir():
                (tmp_dir / "assets" / f.name).write_bytes(f.read_bytes())
            for f in folder.glob("*.xacro"):
                (tmp_dir / f.name).write_bytes(f.read_bytes())
            convert_description(tmp_dir / f"{name}.urdf.xacro", tmp_dir / f"{name}.xml")
            for rel in (
                f"{name}.xml",
                f"{name}.params.json",
                *[f"assets/{f.name}" for f in (tmp_dir / "assets").iterdir()],
            ):
                a, b = folder / rel, tmp_dir / rel
                if not a.is_file() or a.read_bytes() != b.read_bytes():
                    print(f"models/{name}/{rel} differs from what the pipeline generates")
                    status = 1
    if status == 0:
        print("models/ is up to date with the pipeline")
    return status


# ---------------------------------------------------------------- run
def cmd_run(args) -> int:
    """``usv-mujoco run``: every input is checked before anything is written."""
    from usv_mujoco.runner import StopFlag, run_simulation
    from usv_mujoco.simulation import InitialState, Simulation

    if args.duration is None:
        args.duration = 60.0 if args.scenario else 30.0
    if not math.isfinite(args.duration) or args.duration <= 0:
        raise UsvError(f"--duration must be > 0 s, got {args.duration}")
    if args.duration > 48 * 3600:
        raise UsvError(f"--duration must be at most 48 h (172800 s), got {args.duration} s")
    commands = parse_named_values(args.command, "--command")
    angles = parse_named_values(args.angle, "--angle")
    environment = build_environment(args)
    initial = InitialState(
        z=args.initial_z,
        roll=math.radians(args.initial_roll),
        pitch=None if args.initial_pitch is None else math.radians(args.initial_pitch),
        yaw=math.radians(args.initial_yaw),
        speed=args.initial_speed,
    )
    closed_loop = any(v is not None for v in (args.speed, args.heading, args.waypoints)) or bool(args.scenario)
    if closed_loop:
        from usv_mujoco.scenarios import check_closed_loop_args

        check_closed_loop_args(args)
    vessel = load_from_args(args)
    sim = Simulation(vessel, environment, dt=args.dt, full_submersion=args.full_submersion, initial=initial)
    if sim.compile_time > 2.0:
        info(f"compiled the force laws in {sim.compile_time:.1f} s (a one-time cost: cached for later runs)")
    check_thruster_inputs(sim.params, commands, angles)
    check_gusts(sim)
    n_steps = int(math.floor(args.duration / sim.dt + 0.5))
    record_every = log_every(args.log_every, n_steps, sim.dt)

    extra_cols: tuple[str, ...] = ()
    extra_fn = None
    controller = None
    scenario_info = None
    if closed_loop:
        from usv_mujoco.scenarios import build_closed_loop

        if commands:
            warn("--command is ignored in closed loop (the autopilot sets the commands)")
        controller, extra_cols, extra_fn, scenario_info = build_closed_loop(sim, args)
    out = check_out_dir(Path(args.out))
    period, dt_hint = sim.stability_hint()
    if sim.dt > dt_hint:
        warn(
            f"dt = {sim.dt:g} s is large for the heave natural period {period:.2f} s "
            f"(dt should be at most period/50); suggest --dt {dt_hint:.4f} or less"
        )

    if args.control_period is None:
        args.control_period = max(DEFAULT_CONTROL_PERIOD, sim.dt)
    elif not math.isfinite(args.control_period) or not sim.dt * 0.999 <= args.control_period <= 1.0:
        raise UsvError(f"--control-period must be in [dt = {sim.dt:g}, 1] s, got {args.control_period}")
    control_every = max(1, int(round(args.control_period / sim.dt)))

    # Output is written with the StopFlag still installed: a signal arriving
    # while log.csv and summary.json are written cannot lose them.
    with StopFlag() as stop:
        result = run_simulation(
            sim,
            args.duration,
            commands,
            angles,
            controller=controller,
            extra_columns=extra_cols,
            extra_values=extra_fn,
            stop=stop,
            progress=not args.no_progress,
            record_every=record_every,
            control_every=control_every,
        )
        summary = write_run_outputs(args, sim, result, out, scenario_info, record_every)
    if not args.no_plots and result.recorder.n > 1:
        from usv_mujoco.reports import plot_run

        try:
            plot_run(result.recorder, sim.thrusters.names, out)
            if scenario_info is not None and hasattr(scenario_info, "plot"):
                scenario_info.plot(result.recorder, out)
        except OSError as exc:
            raise UsvError(f"cannot write the plots in {out}: {exc.strerror or exc}") from None
    if args.json:
        from usv_mujoco.reports import clean_json

        print(json.dumps(clean_json(summary), indent=2))
    else:
        f = summary["final"]
        wrote = "log.csv, summary.json" + ("" if args.no_plots or result.recorder.n < 2 else " and plots")
        print(
            f"{result.stop_reason}: t = {f['t']:.2f} s, position ({f['x']:.2f}, {f['y']:.2f}) m, "
            f"u = {f['u']:.3f} m/s, yaw = {math.degrees(f['yaw']):.1f} deg, "
            f"{summary['realtime_factor']:.3g}x real time; wrote {wrote} in {out}"
        )
    if result.error:
        raise UsvError(result.error)
    return result.exit_status


def check_gusts(sim) -> None:
    """The gust process needs its correlation time resolved by the time step (TAU >= 2 dt)."""
    wind = sim.environment.wind
    if wind is not None and wind.gust_gain > 0 and wind.gust_tau < 2 * sim.dt:
        raise UsvError(
            f"--wind: gust correlation time TAU = {wind.gust_tau:g} s must be at least 2 dt = {2 * sim.dt:g} s"
        )


def log_every(requested: int | None, n_steps: int, dt: float) -> int:
    """Steps between logged rows: ``--log-every`` or, for very long runs, enough to keep MAX_LOG_ROWS."""
    if requested is not None:
        return requested
    every = max(1, -(-n_steps // MAX_LOG_ROWS))
    if every > 1:
        warn(
            f"{n_steps} steps: logging every {every}th step ({every * dt:g} s) to keep log.csv under "
            f"{MAX_LOG_ROWS} rows; set --log-every to choose"
        )
    return every


def write_run_outputs(args, sim, result, out: Path, scenario_info, record_every: int) -> dict:
    """Write log.csv and summary.json (atomically) and return the summary."""
    from usv_mujoco.reports import run_summary, write_json

    rec = result.recorder
    summary = run_summary(rec, sim.thrusters.names)
    t_end = float(rec.column("t")[-1])
    summary.update(
        {
            "model": str(args.model),
            "dt": sim.dt,
            "log_every": record_every,
            "duration": t_end,
            "requested_duration": args.duration,
            "control_period": getattr(args, "control_period", None),
            "steps": sim.steps,
            "wall_time": result.wall_time,
            "realtime_factor": t_end / max(result.wall_time, 1e-9),
            "interrupted": result.interrupted,
            "stop_reason": result.stop_reason,
            "error": result.error,
            "exit_status": result.exit_status,
            "seed": args.seed,
            "equilibrium": {"z": sim.equilibrium.z, "pitch": sim.equilibrium.pitch},
            "environment": {"wind": args.wind, "waves": args.waves, "current": args.current},
            "full_submersion": bool(args.full_submersion),
        }
    )
    if scenario_info is not None:
        summary.update(scenario_info(rec))
    make_out_dir(out)
    try:
        rec.write_csv(out / "log.csv")
        write_json(out / "summary.json", summary)
    except OSError as exc:
        raise UsvError(f"cannot write the results in {out}: {exc.strerror or exc}") from None
    return summary


# ---------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="usv-mujoco",
        description="WAM-V USV simulator on MuJoCo: VRX hydrodynamics, controllers, 3-DOF comparison, web viewer.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run 'usv-mujoco COMMAND --help' for each command's options.",
    )
    sub = parser.add_subparsers(dest="command_name", metavar="COMMAND")

    p = sub.add_parser(
        "convert",
        help="xacro/URDF description -> MJCF + parameters",
        description="Expand a xacro (or read a URDF), fuse the links into one hull body, write MJCF, "
        "its parameter sidecar (X.params.json) and mesh assets.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  usv-mujoco convert models/wamv/wamv.urdf.xacro -o models/wamv/wamv.xml\n"
        "  usv-mujoco convert ../shared/vrx_wamv/vrx2_jazzy/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro \\\n"
        "      -o vrx2/wamv.xml --json\n"
        "  usv-mujoco convert --check   # is models/ what the pipeline generates?",
    )
    p.add_argument("source", nargs="?", help="the .xacro or .urdf description")
    p.add_argument("-o", "--output", help="output MJCF path (default: ./<name>.xml)")
    p.add_argument(
        "--package", action="append", default=[], metavar="NAME=DIR", help="ROS package location (repeatable)"
    )
    p.add_argument("--arg", action="append", default=[], metavar="K=V", help="xacro argument (repeatable)")
    p.add_argument("--json", action="store_true", help="print the conversion summary as JSON")
    p.add_argument(
        "--check",
        action="store_true",
        help="regenerate the built-in models into a temp folder; exit 1 if the committed files differ",
    )
    p.add_argument(
        "--collada-up-axis",
        action="store_true",
        help="rotate Collada meshes by their <up_axis> (Y_UP/X_UP -> z up). Off by default: Gazebo ignores the "
        "tag and the VRX Y_UP meshes (sensor posts) are laid out for that; <unit meter> is always applied",
    )
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser(
        "run",
        help="simulate a scenario -> log.csv, summary.json, plots",
        description="Simulate the vessel with open-loop thruster commands or closed-loop speed/heading/\n"
        "waypoint control, and write the log, a summary and plots. Every input is checked\n"
        "before the run starts: bad input gives one error line, exit status 2 and no output.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG_RUN,
    )
    add_model_args(p)
    p.add_argument(
        "--command",
        action="append",
        metavar="NAME=VALUE",
        help="open-loop thruster command, e.g. left=0.5 (VRX 1: [-maxCmd, maxCmd], the WAM-V's [-1, 1]; VRX 2: "
        "newtons); outside the range it is clamped with a warning; repeatable, one per thruster",
    )
    p.add_argument(
        "--angle",
        action="append",
        metavar="NAME=RAD",
        help="engine angle [rad], e.g. left=0.2; beyond the thruster's max angle it is clamped with a warning; "
        "repeatable",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        metavar="S",
        help="simulated time [s], > 0 and at most 48 h (default 30; 60 for --scenario)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        metavar="S",
        help="time step [s], 1e-5 to 0.05 (default: the model's, 0.004); a warning suggests a smaller one when "
        "dt exceeds 1/50 of the heave natural period",
    )
    add_environment_args(p)
    p.add_argument(
        "--speed", type=float, default=None, metavar="U", help="closed loop: surge speed setpoint [m/s], within ±10"
    )
    p.add_argument(
        "--heading",
        type=float,
        default=None,
        metavar="DEG",
        help="closed loop: heading setpoint, yaw in world ENU [deg CCW from +x]",
    )
    p.add_argument(
        "--waypoints",
        default=None,
        metavar="x1,y1;x2,y2;...",
        help="closed loop: line-of-sight waypoint following (world ENU metres; quote the list for the shell; "
        "speed 1.5 m/s unless --speed)",
    )
    p.add_argument(
        "--control-period",
        type=float,
        default=None,
        metavar="S",
        help="closed loop: autopilot period [s] (default 0.02 = 50 Hz, or dt if larger; commands are held "
        "between updates; "
        "rounded to whole time steps)",
    )
    p.add_argument(
        "--scenario",
        choices=["speed-steps", "heading-step"],
        default=None,
        help="predefined closed-loop experiment: speed-steps (0.5, 1, 2 m/s at t = 0, 20, 40 s) or heading-step "
        "(1.5 m/s, heading 0 then 90 deg at t = 20 s; --speed/--heading change them)",
    )
    p.add_argument(
        "--initial-z",
        type=float,
        default=None,
        metavar="M",
        help="initial base_link height [m], -5 to 50 (default: hydrostatic equilibrium); e.g. 2 drops the boat",
    )
    p.add_argument("--initial-roll", type=float, default=0.0, metavar="DEG", help="initial roll [deg] (180: capsized)")
    p.add_argument(
        "--initial-pitch",
        type=float,
        default=None,
        metavar="DEG",
        help="initial pitch [deg] (default: equilibrium trim)",
    )
    p.add_argument("--initial-yaw", type=float, default=0.0, metavar="DEG", help="initial yaw [deg]")
    p.add_argument(
        "--initial-speed", type=float, default=0.0, metavar="U", help="initial surge speed [m/s], within ±20"
    )
    p.add_argument(
        "--full-submersion", action="store_true", help="let buoyancy slices submerge up to 2R (VRX clamps at R)"
    )
    p.add_argument(
        "--out", default="usv-run", metavar="DIR", help="output folder, created if missing (default ./usv-run)"
    )
    p.add_argument(
        "--log-every",
        type=positive_int,
        default=None,
        metavar="N",
        help="log every N-th step (default 1; runs of more than 1e6 steps are thinned to 1e6 rows with a warning)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress on stderr (shown for runs over 2 s of wall time: a bar on a terminal, "
        "a line every 30 s otherwise)",
    )
    p.set_defaults(func=cmd_run)

    for register in _extra_commands():
        register(sub)
    return parser


def _extra_commands():
    """Sub-commands living in their own modules: compare, view, bench."""
    from usv_mujoco import bench, compare
    from usv_mujoco.viewer import app

    return [compare.register, app.register, bench.register]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: returns the exit status (0 done, 1 internal error, 2 bad input, 130/143 interrupted).

    Bad input and usage errors print one ``usv-mujoco: error:`` line on
    stderr, never a traceback (:func:`usv_mujoco.options.run_command`).
    """
    return run_command(build_parser(), sys.argv[1:] if argv is None else list(argv))


if __name__ == "__main__":
    sys.exit(main())
