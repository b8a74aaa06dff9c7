"""``usv-mujoco run``: flags (and ``--config``) → a :class:`~usv_mujoco.runs.scenario.Scenario` → the library
(:func:`usv_mujoco.runs.prepare.prepare`); writes the log, the summary, the resolved scenario and the plots."""

from __future__ import annotations

import argparse
import json
import math
import time
from contextlib import nullcontext
from pathlib import Path

from usv_mujoco.cli.options import (
    add_environment_args,
    add_model_args,
    check_out_dir,
    flag_names,
    info,
    output_folder,
    parse_current,
    parse_named_values,
    parse_waves,
    parse_wind,
    positive_int,
    write_outputs_and_plots,
    wrote_line,
)
from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_float
from usv_mujoco.runs.outputs import write_run_outputs
from usv_mujoco.runs.scenario import BUILTIN_SCENARIOS

__all__ = ["cmd_run", "register", "scenario_from_args"]

EPILOG_RUN = """\
examples:
  usv-mujoco run --command left=0.6 --command right=0.6 --duration 60
  usv-mujoco run --command left=0.3 --command right=0.8 --duration 90 --out turn
  usv-mujoco run --speed 1.5 --heading 45 --duration 60 --out hold
  usv-mujoco run --waypoints "30,0;30,30;0,30" --duration 150 --out square
  usv-mujoco run --wind 5,90,1,2 --waves 5,0.3 --duration 120 --seed 7
  usv-mujoco run --initial-z 2 --duration 20 --out drop       # dropped from 2 m
  usv-mujoco run --model path/to/vessel.urdf.xacro --package my_pkg=path/to/my_pkg
  usv-mujoco run --config my-scenario.toml --seed 3             # a scenario file, one value overridden
  usv-mujoco run --config usv-run/scenario.toml --out again     # repeat a run exactly

scenarios: a run is a scenario (usv_mujoco/runs/scenario_file.py documents every key):
--config FILE.toml reads one, --scenario NAME a shipped one, and the flags
given override its values. Every run writes the resolved scenario.toml.

commands: --command NAME=VALUE sets one thruster's command for the whole run
(open loop). VRX 1 thrusters take [-maxCmd, maxCmd] (the WAM-V: [-1, 1]);
VRX 2 thrusters take newtons within [maxForceRev, maxForceFwd]. A value outside
that range is clamped, with a warning, and the log shows the clamped value;
an unknown thruster name or a NaN/inf value is refused. --speed, --heading,
--waypoints and --scenario run the closed-loop autopilot instead.

steering: --waypoints are followed by line-of-sight guidance, which sets the
heading (so --heading with --waypoints is refused: give one); else --heading
is held; with neither, the heading the boat starts at (--initial-yaw) is held,
so --speed alone goes straight on in wind instead of drifting off course.

outputs (in --out, created if missing; every file is written to a temporary
file and renamed, so no half-written file is left; log.csv is written while
the run goes, so an interrupted run keeps every row): scenario.toml, log.csv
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

#: output folder of ``run`` when --out is not given
DEFAULT_OUT = "usv-run"


def register(sub: argparse._SubParsersAction) -> None:
    """The ``run`` command's options, in the order ``--help`` lists them."""
    # Over 80 lines on purpose: a flat list of option declarations reads like the --help it writes; split into
    # groups it would only add indirection (one of the three long functions the layout allows).
    p = sub.add_parser(
        "run",
        help="simulate a scenario -> log.csv, summary.json, plots",
        description="Simulate the vessel with open-loop thruster commands or closed-loop speed/heading/\n"
        "waypoint control, and write the log, a summary and plots. Every input is checked\n"
        "before the run starts: bad input gives one error line, exit status 2 and no output.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG_RUN,
    )
    p.add_argument(
        "--config",
        metavar="FILE.toml",
        help="scenario file (TOML, see usv_mujoco/runs/scenario_file.py); the flags below override its values. "
        "Every run writes its resolved scenario.toml: --config OUT/scenario.toml repeats it exactly",
    )
    add_model_args(p, default=None)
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
        metavar="NAME=DEG",
        help="engine angle [deg, positive turns the thrust to port], e.g. left=10; beyond the thruster's max "
        "angle it is clamped with a warning; repeatable",
    )
    p.add_argument(
        "--duration",
        type=decimal_float,
        default=None,
        metavar="S",
        help="simulated time [s], > 0 and at most 48 h (default 30; 60 for --scenario)",
    )
    p.add_argument(
        "--dt",
        type=decimal_float,
        default=None,
        metavar="S",
        help="time step [s], 1e-5 to 0.05 (default: the model's, 0.004); a warning suggests a smaller one when "
        "dt exceeds 1/50 of the heave natural period",
    )
    add_environment_args(p, seed_default=None)
    p.add_argument(
        "--speed",
        type=decimal_float,
        default=None,
        metavar="U",
        help="closed loop: surge speed setpoint [m/s], within ±10; without --heading or --waypoints the heading "
        "the boat starts at (--initial-yaw, default 0) is held",
    )
    p.add_argument(
        "--heading",
        type=decimal_float,
        default=None,
        metavar="DEG",
        help="closed loop: heading setpoint, yaw in world ENU [deg CCW from +x]; not with --waypoints (their "
        "guidance sets the heading: refused)",
    )
    p.add_argument(
        "--waypoints",
        default=None,
        metavar="x1,y1;x2,y2;...",
        help="closed loop: line-of-sight waypoint following (world ENU metres; quote the list for the shell; "
        "speed 1.5 m/s unless --speed; the heading follows the path, so --heading is refused with them)",
    )
    p.add_argument(
        "--control-period",
        type=decimal_float,
        default=None,
        metavar="S",
        help="closed loop: autopilot period [s] (default 0.02 = 50 Hz, or dt if larger; commands are held "
        "between updates; "
        "rounded to whole time steps)",
    )
    p.add_argument(
        "--scenario",
        choices=list(BUILTIN_SCENARIOS),
        default=None,
        help="shipped scenario file: speed-steps (0.5, 1, 2 m/s at t = 0, 20, 40 s), heading-step "
        "(1.5 m/s, heading 0 then 90 deg at t = 20 s) or sysid (180 s of open-loop speed steps, astern, "
        "turns and a zig-zag that excite every coefficient usv-mujoco identify fits); --speed sets every "
        "speed step, --heading the last heading step",
    )
    p.add_argument(
        "--initial-z",
        type=decimal_float,
        default=None,
        metavar="M",
        help="initial base_link height [m], -5 to 50 (default: hydrostatic equilibrium); e.g. 2 drops the boat",
    )
    p.add_argument(
        "--initial-roll", type=decimal_float, default=None, metavar="DEG", help="initial roll [deg] (180: capsized)"
    )
    p.add_argument(
        "--initial-pitch",
        type=decimal_float,
        default=None,
        metavar="DEG",
        help="initial pitch [deg] (default: equilibrium trim)",
    )
    p.add_argument("--initial-yaw", type=decimal_float, default=None, metavar="DEG", help="initial yaw [deg]")
    p.add_argument(
        "--initial-speed", type=decimal_float, default=None, metavar="U", help="initial surge speed [m/s], within ±20"
    )
    p.add_argument(
        "--full-submersion", action="store_true", help="let buoyancy slices submerge up to 2R (VRX clamps at R)"
    )
    p.add_argument(
        "--out", default=None, metavar="DIR", help=f"output folder, created if missing (default ./{DEFAULT_OUT})"
    )
    p.add_argument(
        "--log-every",
        type=positive_int,
        default=None,
        metavar="N",
        help="log every N-th step (default: a row per control period, 0.02 s = every 5th 4 ms step, what the "
        "autopilot sees and a plot needs; 1 for every physics step; runs of more than 1e6 rows are thinned with a "
        "warning)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--sensors", action="store_true",
                   help="sample the VRX 2 IMU (100 Hz), GPS (20 Hz) and odometry (10 Hz) with their noise -> "
                        "sensors.csv, sensors.png")  # fmt: skip
    p.add_argument("--video", action="store_true",
                   help="also write OUT/run.mp4: the run replayed through MuJoCo's offscreen renderer (chase "
                        "camera, 30 fps; usv-mujoco render OUT for other cameras and sizes)")  # fmt: skip
    p.add_argument("--rosbag", action="store_true",
                   help="also write the run as a ROS 2 bag in OUT/rosbag/ with VRX's topics (GPS NavSatFix, IMU, "
                        "ground-truth odometry, thruster commands and angles; turns --sensors on; the lidar's "
                        "PointCloud2 and the cameras' Image where the scenario has them), for ROS 2 tools and "
                        "usv-mujoco identify")  # fmt: skip
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress on stderr (shown for runs over 2 s of wall time: a bar on a terminal, "
        "a line every 30 s otherwise)",
    )
    p.set_defaults(func=cmd_run)


def cmd_run(args) -> int:
    """``usv-mujoco run``: flags (and ``--config``) → a Scenario → the library; nothing written on bad input."""
    from usv_mujoco.plots.helper import PlotHelper
    from usv_mujoco.runs.outputs import PLOT_MODULES

    # part of the plots on a second core, forked first: it loads matplotlib and the plots' modules while this
    # process imports the run's machinery (numba, MuJoCo) and runs; ended on every path
    helper = None if args.no_plots else PlotHelper.start(preload=PLOT_MODULES)
    with helper or nullcontext():
        return run_scenario(args, scenario_from_args(args), helper)


def run_scenario(args, scenario, helper) -> int:
    """``run`` of a Scenario: prepare, run, write the outputs (``helper``: see cmd_run)."""
    from usv_mujoco.cli.signals import StopFlag
    from usv_mujoco.runs.prepare import prepare

    try:
        prepared = prepare(scenario)
    except UsvError as exc:
        raise UsvError(flag_names(str(exc))) from None
    report_compile(prepared.simulation.compile_time)
    out = check_out_dir(args.out if args.out is not None else DEFAULT_OUT)
    since = time.time_ns()  # what is written from now on is listed at the end
    # log.csv is streamed while the run goes (a prefix of whole rows at any moment).
    # The StopFlag stays installed to the end: the first signal ends the run and decides the exit status;
    # later ones never cut a write short: they skip the plots not yet drawn.
    with StopFlag() as stop:
        with output_folder(out):  # log.csv could not be written (its temporary file is gone): no empty folder
            # (no matplotlib import in a thread beside the loop: each time the loop's thread came back from
            # compiled code it waited for the GIL behind the import, which lengthened the loop by about the
            # import's own time; the helper draws while this process imports it, after the run)
            result = prepared.run(
                stop=stop, progress=not args.no_progress, log_path=out / "log.csv", helper=helper
            )  # the log's formatting on the helper's core
        rec = result.recorder

        def write_outputs() -> None:  # summary, scenario (sensors.csv, the bag): while the helper draws
            write_run_outputs(result, out)
            if args.rosbag:
                write_run_bag(result, out / "rosbag")

        write_outputs_and_plots(result, out, stop, helper, write_outputs, plots=not args.no_plots and rec.n > 1)
        if helper is not None:  # ended while the StopFlag still decides what a signal means
            helper.close()
        if args.video and not stop.repeated and rec.n > 1:
            from usv_mujoco.plots.video import write_video

            write_video(out, progress=not args.no_progress)
        report_run(result, out, as_json=args.json, since_ns=since)
        status = result.exit_status or stop.exit_status  # a signal during the final writes still counts
    if result.error:
        raise UsvError(result.error)
    return status


def report_compile(seconds: float) -> None:
    """One line when this run's warm-up (``seconds`` of it; 0 when the process was warm already) compiled the
    force laws (a cache miss), never when it loaded them, and once per process."""
    from usv_mujoco.physics import jit, kernel

    if seconds > 0 and kernel.compiled_from_source():
        info(f"compiled the force laws in {seconds:.1f} s (a one-time cost: cached in {jit.CACHE_DIR})")


def write_run_bag(result, folder: Path) -> None:
    """The run as a ROS 2 bag (:func:`usv_mujoco.io.rosbag.write_bag`)."""
    from usv_mujoco.io.rosbag import write_bag

    rec = result.recorder
    names = result.simulation.thrusters.names
    log = {c: rec.column(c) for c in ("t", *(f"{k}_{n}" for n in names for k in ("cmd", "angle")))}
    scans = () if result.lidar is None else result.lidar.clouds()
    images = () if result.cameras is None else result.cameras.frames
    try:
        write_bag(folder, log, names, result.readings, scans=scans, images=images)
    except OSError as exc:
        raise UsvError(f"cannot write the bag {folder}: {exc.strerror or exc}") from None


def report_run(result, out: Path, as_json: bool, since_ns: int) -> None:
    """The run's summary on stdout: JSON, or a line of what it found and one of every file it wrote (in ``out``
    since ``since_ns``, ``time.time_ns()``)."""
    summary = result.summary
    if as_json:
        from usv_mujoco.runs.summary import clean_json

        print(json.dumps(clean_json(summary), indent=2))
        return
    f = summary["final"]
    print(
        f"{result.stop_reason}: t = {f['t']:.2f} s, position ({f['x']:.2f}, {f['y']:.2f}) m, "
        f"u = {f['u']:.3f} m/s, yaw = {f['yaw_deg']:.1f} deg, "
        f"{summary['realtime_factor']:.3g}x real time"
    )
    print(wrote_line(out, since_ns))


def scenario_from_args(args):
    """The Scenario of ``run``'s flags: ``--config`` / ``--scenario`` file (or defaults), then each flag given."""
    from dataclasses import replace

    from usv_mujoco.runs.scenario import Scenario, builtin_scenario

    if args.config is not None and args.scenario is not None:
        raise UsvError("--config and --scenario both name a scenario; give one")
    if args.config is not None:
        base = Scenario.load(args.config)
    else:
        base = builtin_scenario(args.scenario) if args.scenario else Scenario()
    check_flags(args)
    parsed = parsed_drive_flags(args)  # before the vessel's and the environment's flags: errors in that order
    changes = {"vessel": vessel_of(args, base.vessel), "environment": environment_of(args, base.environment),
               "initial": initial_of(args, base.initial), "drive": drive_of(args, base.drive, parsed)}  # fmt: skip
    if args.sensors or args.rosbag:
        changes["sensors"] = True
    for flag in ("duration", "dt", "control_period", "log_every"):
        if getattr(args, flag) is not None:
            changes[flag] = getattr(args, flag)
    return replace(base, **changes)


def check_flags(args) -> None:
    """The checks of the flags whose errors name the flag (the scenario's own name its field)."""
    if args.duration is not None:
        if not math.isfinite(args.duration) or args.duration <= 0:
            raise UsvError(f"--duration must be a finite number of seconds > 0, got {args.duration}")
        if args.duration > 48 * 3600:
            raise UsvError(f"--duration must be at most 48 h (172800 s), got {args.duration} s")
    if args.speed is not None and (not math.isfinite(args.speed) or abs(args.speed) > 10):
        raise UsvError(f"--speed must be within ±10 m/s, got {args.speed}")
    if args.heading is not None and not math.isfinite(args.heading):
        raise UsvError(f"--heading must be finite, got {args.heading}")


def vessel_of(args, vessel):
    """``vessel`` (a VesselSpec) with ``--model``, ``--arg``, ``--package`` and ``--full-submersion`` applied."""
    from dataclasses import replace

    from usv_mujoco.description.packages import parse_package_mappings
    from usv_mujoco.description.xacro_expand import parse_xacro_args

    if args.model is not None:
        vessel = replace(vessel, model=args.model)
    if args.arg:
        vessel = replace(vessel, args=tuple({**dict(vessel.args), **parse_xacro_args(args.arg)}.items()))
    if args.package:
        packages = {k: str(v) for k, v in parse_package_mappings(args.package).items()}
        vessel = replace(vessel, packages=tuple({**dict(vessel.packages), **packages}.items()))
    if args.full_submersion:
        vessel = replace(vessel, full_submersion=True)
    return vessel


def environment_of(args, env):
    """``env`` with ``--wind``, ``--waves``, ``--current`` and ``--seed`` applied (directions converted)."""
    from dataclasses import replace

    if args.wind is not None:
        env = replace(env, wind=parse_wind(args.wind))
    if args.waves is not None:
        env = replace(env, waves=parse_waves(args.waves))
    if args.current is not None:
        env = replace(env, current=parse_current(args.current))
    if args.seed is not None:
        env = replace(env, seed=args.seed)
    return env


def initial_of(args, initial):
    """``initial`` with the ``--initial-*`` flags applied (their angles are degrees)."""
    from dataclasses import replace

    for flag, name, angle in (("initial_z", "z", False), ("initial_roll", "roll", True),
                              ("initial_pitch", "pitch", True), ("initial_yaw", "yaw", True),
                              ("initial_speed", "speed", False)):  # fmt: skip
        value = getattr(args, flag)
        if value is not None:
            initial = replace(initial, **{name: math.radians(value) if angle else value})
    return initial


def parsed_drive_flags(args):
    """(waypoints, commands, angles [deg]) of ``--waypoints``, ``--command`` and ``--angle`` (None: not given)."""
    from usv_mujoco.runs.setpoints import parse_waypoints

    waypoints = parse_waypoints(args.waypoints) if args.waypoints is not None else None
    commands = parse_named_values(args.command, "--command") if args.command is not None else None
    angles = parse_named_values(args.angle, "--angle") if args.angle is not None else None
    return waypoints, commands, angles


def drive_of(args, drive, parsed):
    """``drive`` with ``--command``, ``--angle``, ``--waypoints`` (``parsed``: :func:`parsed_drive_flags`),
    ``--speed`` and ``--heading`` applied: in a schedule of setpoint steps ``--speed`` sets every speed step
    and ``--heading`` the last heading step."""
    from dataclasses import replace

    from usv_mujoco.runs.scenario_parts import to_radians

    waypoints, commands, angles = parsed
    if commands is not None:
        drive = replace(drive, commands=tuple(commands.items()))
    if angles is not None:
        drive = replace(drive, angles=to_radians(tuple(angles.items())))
    if waypoints is not None:
        drive = replace(drive, waypoints=tuple(waypoints))
    if args.speed is not None:
        if any(s.speed is not None for s in drive.steps):  # a schedule: every speed step takes the new speed
            drive = replace(drive, steps=tuple(replace(s, speed=args.speed) if s.speed is not None else s
                                               for s in drive.steps))  # fmt: skip
        else:
            drive = replace(drive, speed=args.speed)
    if args.heading is not None:
        heading = math.radians(args.heading)
        turns = [i for i, s in enumerate(drive.steps) if s.heading is not None]
        if turns:  # a schedule: its last heading step goes to the new heading
            steps = list(drive.steps)
            steps[turns[-1]] = replace(steps[turns[-1]], heading=heading)
            drive = replace(drive, steps=tuple(steps))
        else:
            drive = replace(drive, heading=heading)
    return drive
