"""The ``usv-mujoco`` command line: convert, run, compare, view, bench.

Every failure on bad input is one line on stderr (``usv-mujoco: error: ...``)
and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from usv_mujoco.errors import UsvError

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
def parse_floats(text: str, what: str, n_min: int, n_max: int) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    if not n_min <= len(parts) <= n_max:
        raise UsvError(
            f"{what} expects {n_min}{'-' + str(n_max) if n_max != n_min else ''} comma-separated numbers, got {text!r}"
        )
    values = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise UsvError(f"{what}: {p!r} is not a number (in {text!r})") from None
        if not math.isfinite(v):
            raise UsvError(f"{what}: values must be finite, got {p!r}")
        values.append(v)
    return values


def parse_named_values(items: Sequence[str] | None, what: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UsvError(f"{what} expects NAME=VALUE, got {item!r}")
        try:
            v = float(value)
        except ValueError:
            raise UsvError(f"{what} {name}: {value!r} is not a number") from None
        if not math.isfinite(v):
            raise UsvError(f"{what} {name}: value must be finite, got {value!r}")
        out[name.strip()] = v
    return out


def parse_wind(text: str | None):
    from usv_mujoco.forces.wind import WindParams

    if text is None:
        return None
    v = parse_floats(text, "--wind SPEED,DIR_DEG[,GAIN,TAU]", 2, 4)
    if len(v) == 3:
        raise UsvError("--wind expects SPEED,DIR_DEG or SPEED,DIR_DEG,GAIN,TAU")
    return WindParams(
        speed=v[0],
        direction=math.radians(v[1]),
        gust_gain=v[2] if len(v) > 2 else 0.0,
        gust_tau=v[3] if len(v) > 3 else 2.0,
    )


def parse_waves(text: str | None):
    from usv_mujoco.forces.waves import WaveParams

    if text is None:
        return None
    v = parse_floats(text, "--waves PERIOD,GAIN[,DIR_DEG]", 2, 3)
    return WaveParams(period=v[0], gain=v[1], direction=math.radians(v[2]) if len(v) > 2 else 0.0)


def parse_current(text: str | None):
    from usv_mujoco.forces.current import CurrentParams

    if text is None:
        return None
    v = parse_floats(text, "--current SPEED,DIR_DEG", 2, 2)
    return CurrentParams(speed=v[0], direction=math.radians(v[1]))


def check_out_dir(path: Path) -> Path:
    """Make sure ``path`` is, or can be created as, a writable folder (before any work).

    Leaves the file system as it was: folders created for the check are
    removed again, so bad input rejected later leaves no output behind. The
    command creates the folder when it writes (:func:`make_out_dir`).
    """
    path = Path(path)
    missing = []
    probe = path
    while not probe.exists() and not probe.is_symlink() and probe != probe.parent:
        missing.append(probe)
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        if probe == path:
            raise UsvError(f"--out {path} is a file, not a folder")
        raise UsvError(f"cannot create output folder {path}: {probe} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsvError(f"cannot create output folder {path}: {exc.strerror}") from None
    try:
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UsvError(f"output folder {path} is not writable: {exc.strerror}") from None
    finally:
        for folder in missing:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break
    return path


def make_out_dir(path: Path) -> Path:
    """Create the output folder (checked before by :func:`check_out_dir`)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsvError(f"cannot create output folder {path}: {exc.strerror}") from None
    return path


def warn(msg: str) -> None:
    sys.stderr.write(f"usv-mujoco: warning: {msg}\n")


def info(msg: str) -> None:
    """A progress note on stderr (not a warning: nothing is wrong)."""
    sys.stderr.write(f"usv-mujoco: {msg}\n")


class ArgumentParser(argparse.ArgumentParser):
    """argparse with usage errors as one ``usv-mujoco: error:`` line (exit status 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"usv-mujoco: error: {message} (see '{self.prog} --help')\n")


def int_at_least(minimum: int):
    """argparse type: an integer >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return value

    return parse


positive_int = int_at_least(1)
seed_int = int_at_least(0)


def add_model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model",
        default="wamv",
        help="built-in model name (wamv) or a path to an MJCF .xml written by 'convert' or a .xacro/.urdf "
        "description (converted on the fly); default: wamv",
    )
    p.add_argument(
        "--package",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="ROS package location for $(find NAME) and package://NAME (repeatable)",
    )
    p.add_argument("--arg", action="append", default=[], metavar="K=V", help="xacro argument (repeatable)")


def add_environment_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--wind",
        metavar="SPEED,DIR_DEG[,GAIN,TAU]",
        help="mean wind SPEED [m/s, 0-60] blowing towards DIR_DEG [deg, ENU from +x], optional gusts: "
        "Ornstein-Uhlenbeck standard deviation GAIN [m/s, 0-30] and correlation time TAU [s, > 0]; "
        "e.g. 5,90 or 5,90,1,2",
    )
    p.add_argument(
        "--waves",
        metavar="PERIOD,GAIN[,DIR_DEG]",
        help="Pierson-Moskowitz waves: peak PERIOD [s, 0.1-60], amplitude GAIN [-, 0-20; 1 = the spectrum's "
        "amplitudes], travel direction DIR_DEG [deg, default 0]; e.g. 5,0.3",
    )
    p.add_argument(
        "--current", metavar="SPEED,DIR_DEG", help="uniform current SPEED [m/s, 0-10] flowing towards DIR_DEG [deg]"
    )
    p.add_argument(
        "--seed",
        type=seed_int,
        default=0,
        help="seed (integer >= 0) of the gusts and wave phases: the same seed gives the same run (default 0)",
    )


def build_environment(args):
    from usv_mujoco.simulation import Environment

    return Environment(
        wind=parse_wind(args.wind), waves=parse_waves(args.waves), current=parse_current(args.current), seed=args.seed
    )


def load_from_args(args):
    from usv_mujoco.model import load_vessel
    from usv_mujoco.packages import parse_package_mappings
    from usv_mujoco.xacro_expand import parse_xacro_args

    return load_vessel(args.model, parse_package_mappings(args.package), parse_xacro_args(args.arg))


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


def check_thruster_inputs(params, commands: dict[str, float], angles: dict[str, float]) -> None:
    """Refuse unknown thruster names; warn about commands/angles that will be clamped.

    Args:
        params: the vessel's VesselParams.
        commands / angles: by thruster name, as parsed from ``--command`` / ``--angle``.
    """
    names = tuple(params.thruster_names)
    for option, values in (("--command", commands), ("--angle", angles)):
        for name in values:
            if name not in names:
                raise UsvError(f"{option}: unknown thruster {name!r}; this vessel has: {', '.join(names)}")
    for name, value in commands.items():
        lo, hi = params.thruster(name).mapping.command_range
        if not lo <= value <= hi:
            warn(f"command {name}={value:g} is outside [{lo:g}, {hi:g}]; clamped to {min(max(value, lo), hi):g}")
    for name, value in angles.items():
        lim = params.thruster(name).max_angle
        if abs(value) > lim:
            warn(f"angle {name}={value:g} rad is outside ±{lim:g} rad; clamped to {math.copysign(lim, value):g}")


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


#: a value that argparse would take for an option: "-1,0", "-10,5;20,5", "-.5,3"
_NEGATIVE_LIST = re.compile(r"^-\.?\d[^=]*[,;]")


def attach_negative_lists(argv: list[str]) -> list[str]:
    """``--wind -1,0`` → ``--wind=-1,0``: argparse reads a value starting with ``-`` as an option.

    Plain negative numbers (``--initial-roll -10``) already work; comma or
    semicolon lists (``--waypoints -10,5;0,0``) need this.
    """
    out: list[str] = []
    for item in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_LIST.match(item):
            out[-1] = f"{out[-1]}={item}"
        else:
            out.append(item)
    return out


def route_mujoco_warnings() -> None:
    """MuJoCo's own warnings (printed raw by default) become ``usv-mujoco: warning: MuJoCo: ...`` lines."""
    import mujoco

    mujoco.set_mju_user_warning(lambda message: warn(f"MuJoCo: {one_line(message)}"))


def one_line(text: str) -> str:
    """Collapse a message to one line (the CLI's error contract)."""
    return " ".join(text.split()) or "(no message)"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: returns the exit status (0 done, 1 internal error, 2 bad input, 130/143 interrupted).

    Bad input and usage errors print one ``usv-mujoco: error:`` line on
    stderr, never a traceback; an unexpected exception prints one
    ``usv-mujoco: internal error:`` line (``USV_MUJOCO_DEBUG=1`` re-raises it).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(attach_negative_lists(sys.argv[1:] if argv is None else list(argv)))
    except SystemExit as exc:  # --help (0) or a usage error (2, already printed as one line)
        return 0 if exc.code is None else exc.code if isinstance(exc.code, int) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        route_mujoco_warnings()
        return int(args.func(args) or 0)
    except UsvError as exc:
        sys.stderr.write(f"usv-mujoco: error: {one_line(str(exc))}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("usv-mujoco: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:  # the environment (disk full, permissions), not a bug
        where = f": {exc.filename}" if exc.filename else ""
        sys.stderr.write(f"usv-mujoco: error: {one_line(exc.strerror or str(exc))}{where}\n")
        return 2
    except Exception as exc:  # a bug: say so in one line, keep the traceback on request
        if os.environ.get("USV_MUJOCO_DEBUG"):
            raise
        sys.stderr.write(
            f"usv-mujoco: internal error: {type(exc).__name__}: {exc} "
            "(please report it; set USV_MUJOCO_DEBUG=1 to see the traceback)\n"
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
