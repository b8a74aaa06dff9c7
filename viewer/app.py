"""``usv-mujoco view``: run the simulation in real time and watch/steer it in the browser.

Picked up by the program (:mod:`usv_mujoco.__main__`) through :func:`register`. This module imports
only the standard library and the shared option helpers at import time, so other
sub-commands do not pay for viser or MuJoCo.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from usv_mujoco.cli.options import add_environment_args, add_model_args, build_environment, load_from_args, warn
from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_float, decimal_int

__all__ = ["cmd_view", "main", "register"]

EPILOG = """\
examples:
  usv-mujoco view                                  # open http://127.0.0.1:8080
  usv-mujoco view --speed 1.5 --heading 45         # autopilot: 1.5 m/s towards 45 deg
  usv-mujoco view --wind 6,90,1,2 --waves 5,0.5    # wind with gusts and waves
  usv-mujoco view --port 8090 --realtime-factor 4 --status-file status.json
  usv-mujoco view --host 0.0.0.0                   # reachable from the network (warns)

The simulation runs in its own thread whether or not a browser is connected;
any number of browsers may connect, leave and come back. Ctrl-C or SIGTERM
stops it cleanly (exit status 130 / 143, as every command). The GUI offers pause/resume/reset, speed and heading
setpoints (autopilot), open-loop thruster sliders, wind and waves, the
real-time factor, a status line and live plots.
"""


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``view`` sub-command to the ``usv-mujoco`` parser."""
    p = subparsers.add_parser(
        "view",
        help="run the simulation in real time in a viser web viewer",
        description="Simulate the vessel in real time (or a chosen factor) in a background thread and serve "
        "it with viser: 3D scene, water surface, track, thrust and wind arrows, controls and plots.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    add_model_args(p)
    p.add_argument("--host", default="127.0.0.1", help="interface to serve on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=decimal_int, default=8080, help="TCP port (default 8080; 0: any free port)")
    p.add_argument(
        "--speed",
        type=decimal_float,
        default=None,
        metavar="U",
        help="start the autopilot with a surge speed setpoint [m/s]",
    )
    p.add_argument(
        "--heading",
        type=decimal_float,
        default=None,
        metavar="DEG",
        help="start the autopilot with a heading setpoint, yaw in world ENU [deg CCW from +x]",
    )
    add_environment_args(p)
    p.add_argument(
        "--realtime-factor",
        type=decimal_float,
        default=1.0,
        metavar="F",
        help="simulated seconds per wall second (default 1)",
    )
    p.add_argument("--dt", type=decimal_float, default=None, help="time step [s] (default: the model's)")
    p.add_argument("--fps", type=decimal_float, default=20.0, help="scene updates per second (default 20)")
    p.add_argument(
        "--status-file",
        default=None,
        metavar="PATH",
        help="write a JSON status (t, position, u, heading, mode, commands ...) there ~5 times a second",
    )
    p.add_argument("--task", default=None, metavar="TASK",
                   help="a VRX task (station-keeping, wayfinding or a task file): its goal poses drawn, the boat "
                        "at its spawn pose in the conditions of --run (environment flags override them), driven "
                        "by the built-in task controller until you take control (the panel's Task button)")  # fmt: skip
    p.add_argument("--run", type=decimal_int, default=0, metavar="N", help="with --task: VRX 2023 run 0-5 (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON lines (serving, stopped) instead of text")
    p.set_defaults(func=cmd_view)
    return p


def _check_args(args) -> None:
    from usv_mujoco.viewer.realtime import MAX_FACTOR, MIN_FACTOR

    f = args.realtime_factor
    if not math.isfinite(f) or not MIN_FACTOR <= f <= MAX_FACTOR:
        raise UsvError(f"--realtime-factor must be in [{MIN_FACTOR:g}, {MAX_FACTOR:g}], got {f:g}")
    if not 0 <= args.port <= 65535:
        raise UsvError(f"--port must be in [0, 65535], got {args.port}")
    if args.speed is not None and (not math.isfinite(args.speed) or abs(args.speed) > 10):
        raise UsvError(f"--speed must be within ±10 m/s, got {args.speed:g}")
    if args.heading is not None and not math.isfinite(args.heading):
        raise UsvError(f"--heading must be a finite angle in degrees, got {args.heading:g}")
    if not math.isfinite(args.fps) or not 1 <= args.fps <= 60:
        raise UsvError(f"--fps must be in [1, 60], got {args.fps:g}")
    if args.status_file is not None and not Path(args.status_file).parent.is_dir():
        raise UsvError(f"--status-file: folder {Path(args.status_file).parent} does not exist")


def cmd_view(args) -> int:
    from usv_mujoco.viewer.server import ViewerServer, check_port_free, is_loopback

    _check_args(args)
    environment = build_environment(args)
    check_port_free(args.host, args.port)  # fail fast, before loading the model

    goals: tuple[tuple[float, float, float], ...] = ()
    task_label, control = "", None
    if args.task is not None:
        from usv_mujoco.tasks.task import load_task

        spec = load_task(args.task)
        goals = spec.goals_enu(args.run)
        task_label = f"{spec.kind} run {args.run}"
        sim, control = task_simulation(spec, args, environment)
    else:
        from usv_mujoco.physics.simulation import Simulation

        sim = Simulation(load_from_args(args), environment, dt=args.dt)
    viewer = ViewerServer(
        sim,
        host=args.host,
        port=args.port,
        realtime_factor=args.realtime_factor,
        speed=args.speed,
        heading=None if args.heading is None else math.radians(args.heading),
        fps=args.fps,
        status_file=args.status_file,
        goals=goals,
        task_label=task_label,
        task_control=control,
    )
    stop = threading.Event()
    received: list[str] = []
    codes: list[int] = []

    def on_signal(signum, frame) -> None:  # noqa: ARG001
        received.append(signal.Signals(signum).name)
        codes.append(128 + int(signum))  # the first one decides the exit status, as in every command
        stop.set()

    saved = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        viewer.start()
        if not is_loopback(args.host):  # after start: with --port 0 the port is known only now
            warn(
                f"--host {args.host} serves the viewer beyond this machine: anyone who can reach port "
                f"{viewer.port} can watch and control the simulation"
            )
        if args.json:
            print(
                json.dumps({"event": "serving", "url": viewer.url, "host": args.host, "port": viewer.port}), flush=True
            )
        else:
            print(f"usv-mujoco view: serving {viewer.url} (Ctrl-C to stop)", flush=True)
        while not stop.wait(0.5):
            pass
    finally:
        viewer.stop()
        for sig, handler in saved.items():
            signal.signal(sig, handler)
    s = viewer.status(running=False)
    why = received[0] if received else "stop"
    if args.json:
        print(json.dumps({"event": "stopped", "signal": why, "t": s["t"], "steps": s["steps"]}), flush=True)
    else:
        print(f"usv-mujoco view: stopped by {why} at t = {s['t']:.1f} s", flush=True)
    return codes[0] if codes else 0


def task_simulation(spec, args, environment):
    """(simulation, task control) of ``view --task``: the task's run ``args.run`` as ``usv-mujoco task`` prepares
    it (spawn pose, sensors, VRX 2023's conditions unless an environment flag replaces them, the task's dt
    unless --dt), the vessel of ``--model``, driven by the built-in task controller."""
    from usv_mujoco.runs.drivers import Observed
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.runner import (
        CONTROL_PERIOD,
        SensorDrive,
        builtin_controller,
        task_info,
        task_scoring,
        task_sensors,
        with_competitor,
    )
    from usv_mujoco.viewer.pilot import TaskControl

    scenario = spec.run_scenario(args.run)
    if any(getattr(args, flag, None) is not None for flag in ("wind", "waves", "current")):
        scenario = replace(scenario, environment=environment)
    if args.dt is not None:
        scenario = replace(scenario, dt=args.dt)
    prepared = prepare(scenario, vessel=load_from_args(args))
    sim = prepared.simulation
    info = task_info(spec, args.run, sim, task_sensors(prepared, spec, args.run))
    _, label = builtin_controller(info, sim)  # refuses a vessel it cannot drive before anything is served
    control_every = max(1, int(round(CONTROL_PERIOD / sim.dt)))

    def make(simulation):  # the prepared simulation, at its start or after a reset: new sensors and controller
        # the task's own monitor and samplers, as usv-mujoco task wires them: the lidar's scans, the contact
        # sensor, the animals' reports, the moving pinger, the cameras and the reports a controller makes
        sensors = task_sensors(prepared, spec, args.run)
        monitor, samplers, feeds, cameras = task_scoring(spec, args.run, prepared, info, sensors)
        lidar = prepared.lidar_recorder(keep=1)  # the viewer draws the last scan: no run's worth kept
        current["lidar"] = lidar
        told = with_competitor(info, monitor, cameras)
        function, _ = builtin_controller(told, simulation)
        feeds = (*(() if lidar is None else (lidar,)), *feeds)
        drive = SensorDrive(function, sensors, told, label, control_every, prepared.driver, None, feeds)
        periodic = (*(() if lidar is None else (lidar,)), *samplers)
        scoring = getattr(monitor, "observer", monitor)
        # the readings kept as the latest only
        return Observed(drive, (lambda _sim: sensors.poll(), scoring), samplers=periodic)

    current: dict = {}

    def lidar_points():
        lidar = current.get("lidar")
        return None if lidar is None else lidar.latest_world()

    return sim, TaskControl(make, label, lidar_points)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``usv-mujoco view`` with ``argv`` (the options after ``view``)."""
    from usv_mujoco.cli.options import ArgumentParser
    from usv_mujoco.cli.signals import run_command

    parser = ArgumentParser(prog="usv-mujoco")
    register(parser.add_subparsers(dest="command_name", metavar="COMMAND"))
    return run_command(parser, ["view", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
