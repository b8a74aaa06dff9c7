"""The ``usv-mujoco`` command line: convert, run, compare, view, bench.

Every failure on bad input is one line on stderr (``usv-mujoco: error: ...``)
and exit status 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from usv_mujoco.errors import UsvError

EPILOG_RUN = """\
examples:
  usv-mujoco run --command left=0.6 --command right=0.6 --duration 60
  usv-mujoco run --command left=0.3 --command right=0.8 --duration 90 --out turn
  usv-mujoco run --wind 5,90,1,2 --waves 5,0.3 --duration 120 --seed 7
  usv-mujoco run --model path/to/vessel.urdf.xacro --package my_pkg=path/to/my_pkg

outputs (in --out): log.csv (t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r, then
cmd_<thruster>,thrust_<thruster> per thruster, then angle_<thruster>,sat_<thruster>),
summary.json, track.png, speeds.png, attitude.png, thrust.png.
Frames: pose of base_link in world ENU (z up, yaw counter-clockwise from +x, ZYX
Euler angles in rad); velocities of the base_link origin in body FLU axes.
"""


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
    """Create ``path`` if needed and make sure it is writable (before any work)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsvError(f"cannot create output folder {path}: {exc.strerror}") from None
    if not path.is_dir():
        raise UsvError(f"--out {path} is not a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise UsvError(f"output folder {path} is not writable: {exc.strerror}") from None
    return path


def warn(msg: str) -> None:
    sys.stderr.write(f"usv-mujoco: warning: {msg}\n")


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
        help="mean wind [m/s] blowing towards DIR_DEG (ENU, deg from +x), optional OU gust std GAIN [m/s] and correlation time TAU [s]",
    )
    p.add_argument(
        "--waves",
        metavar="PERIOD,GAIN[,DIR_DEG]",
        help="Pierson-Moskowitz waves: peak period [s], gain [-], travel direction [deg]",
    )
    p.add_argument("--current", metavar="SPEED,DIR_DEG", help="uniform current [m/s] flowing towards DIR_DEG")
    p.add_argument("--seed", type=int, default=0, help="seed for gusts and wave phases (default 0)")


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
    result = convert_description(source, output, parse_package_mappings(args.package), parse_xacro_args(args.arg))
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
    from usv_mujoco.reports import plot_run, run_summary, write_json
    from usv_mujoco.runner import StopFlag, run_simulation
    from usv_mujoco.simulation import InitialState, Simulation

    if args.duration is None:
        args.duration = 60.0 if args.scenario else 30.0
    if not math.isfinite(args.duration) or args.duration <= 0:
        raise UsvError(f"--duration must be > 0 s, got {args.duration}")
    if args.duration > 48 * 3600:
        raise UsvError(f"--duration must be at most 48 h, got {args.duration} s")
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
    vessel = load_from_args(args)
    sim = Simulation(vessel, environment, dt=args.dt, full_submersion=args.full_submersion, initial=initial)
    for name in list(commands) + list(angles):
        if name not in sim.thrusters.names:
            raise UsvError(f"unknown thruster {name!r}; this vessel has: {', '.join(sim.thrusters.names)}")
    for name, value in commands.items():
        lo, hi = sim.params.thruster(name).mapping.command_range
        if not lo <= value <= hi:
            warn(f"command {name}={value:g} is outside [{lo:g}, {hi:g}]; clamped to {min(max(value, lo), hi):g}")
    out = check_out_dir(Path(args.out))
    period, dt_hint = sim.stability_hint()
    if sim.dt > dt_hint:
        warn(
            f"dt = {sim.dt:g} s is large for the heave natural period {period:.2f} s; suggest --dt {dt_hint:.4f} or less"
        )

    extra_cols: tuple[str, ...] = ()
    extra_fn = None
    controller = None
    scenario_info = None
    if any(v is not None for v in (args.speed, args.heading, args.waypoints)) or args.scenario:
        from usv_mujoco.scenarios import build_closed_loop

        controller, extra_cols, extra_fn, scenario_info = build_closed_loop(sim, args)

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
        )
    rec = result.recorder
    rec.write_csv(out / "log.csv")
    summary = run_summary(rec, sim.thrusters.names)
    summary.update(
        {
            "model": str(args.model),
            "dt": sim.dt,
            "duration": float(rec.column("t")[-1]),
            "requested_duration": args.duration,
            "steps": sim.steps,
            "wall_time": result.wall_time,
            "realtime_factor": float(rec.column("t")[-1]) / max(result.wall_time, 1e-9),
            "interrupted": result.interrupted,
            "stop_reason": result.stop_reason,
            "error": result.error,
            "seed": args.seed,
            "equilibrium": {"z": sim.equilibrium.z, "pitch": sim.equilibrium.pitch},
            "environment": {"wind": args.wind, "waves": args.waves, "current": args.current},
        }
    )
    if scenario_info is not None:
        summary.update(scenario_info(rec))
    write_json(out / "summary.json", summary)
    if not args.no_plots and rec.n > 1:
        plot_run(rec, sim.thrusters.names, out)
        if scenario_info is not None and hasattr(scenario_info, "plot"):
            scenario_info.plot(rec, out)
    if args.json:
        from usv_mujoco.reports import clean_json

        print(json.dumps(clean_json(summary), indent=2))
    else:
        f = summary["final"]
        print(
            f"{result.stop_reason}: t = {f['t']:.2f} s, position ({f['x']:.2f}, {f['y']:.2f}) m, "
            f"u = {f['u']:.3f} m/s, yaw = {math.degrees(f['yaw']):.1f} deg, "
            f"{summary['realtime_factor']:.0f}x real time; wrote {out}/log.csv, summary.json and plots"
        )
    if result.error:
        raise UsvError(result.error)
    return 130 if result.interrupted else 0


# ---------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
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
        "  usv-mujoco convert ../shared/vrx_wamv/vrx2_jazzy/wamv_gazebo/urdf/wamv_gazebo.urdf.xacro -o vrx2/wamv.xml --json\n"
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
    p.set_defaults(func=cmd_convert)

    p = sub.add_parser(
        "run",
        help="simulate a scenario -> log.csv, summary.json, plots",
        description="Simulate the vessel with open-loop thruster commands or closed-loop speed/heading/waypoint "
        "control, and write the log, a summary and plots.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG_RUN,
    )
    add_model_args(p)
    p.add_argument(
        "--command",
        action="append",
        metavar="NAME=VALUE",
        help="thruster command (e.g. left=0.5; range [-1, 1] for VRX 1 thrusters, newtons for VRX 2); repeatable",
    )
    p.add_argument(
        "--angle",
        action="append",
        metavar="NAME=RAD",
        help="engine angle [rad], clamped to the thruster's max angle; repeatable",
    )
    p.add_argument("--duration", type=float, default=None, help="simulated time [s] (default 30; 60 for --scenario)")
    p.add_argument("--dt", type=float, default=None, help="time step [s] (default: the model's, 0.004)")
    add_environment_args(p)
    p.add_argument("--speed", type=float, default=None, help="closed loop: surge speed setpoint [m/s]")
    p.add_argument(
        "--heading", type=float, default=None, help="closed loop: heading setpoint, yaw in world ENU [deg CCW from +x]"
    )
    p.add_argument(
        "--waypoints",
        default=None,
        metavar="x1,y1;x2,y2;...",
        help="closed loop: line-of-sight waypoint following (world metres)",
    )
    p.add_argument(
        "--scenario", choices=["speed-steps", "heading-step"], default=None, help="predefined closed-loop experiment"
    )
    p.add_argument(
        "--initial-z", type=float, default=None, help="initial base_link height [m] (default: hydrostatic equilibrium)"
    )
    p.add_argument("--initial-roll", type=float, default=0.0, help="initial roll [deg]")
    p.add_argument("--initial-pitch", type=float, default=None, help="initial pitch [deg] (default: equilibrium trim)")
    p.add_argument("--initial-yaw", type=float, default=0.0, help="initial yaw [deg]")
    p.add_argument("--initial-speed", type=float, default=0.0, help="initial surge speed [m/s]")
    p.add_argument(
        "--full-submersion", action="store_true", help="let buoyancy slices submerge up to 2R (VRX clamps at R)"
    )
    p.add_argument("--out", default="usv-run", help="output folder (default ./usv-run)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    for register in _extra_commands():
        register(sub)
    return parser


def _extra_commands():
    """Sub-commands living in their own modules (compare, view, bench), if present."""
    regs = []
    for mod_name in ("usv_mujoco.compare", "usv_mujoco.viewer.app", "usv_mujoco.bench"):
        try:
            mod = __import__(mod_name, fromlist=["register"])
        except ImportError:
            continue
        reg = getattr(mod, "register", None)
        if reg is not None:
            regs.append(reg)
    return regs


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except UsvError as exc:
        sys.stderr.write(f"usv-mujoco: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("usv-mujoco: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0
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
