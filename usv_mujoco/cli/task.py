"""``usv-mujoco task``: a VRX task (the eight of VRX 2023, or a task file) run and scored as VRX scores it."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import decimal_int

EPILOG = """\
examples:
  usv-mujoco task station-keeping                        # run 0 (calm), built-in controller
  usv-mujoco task wayfinding --run 2 --out wf2           # VRX 2023 run 2: 8 m/s wind, waves
  usv-mujoco task station-keeping --model path/to/wamv.xml
  usv-mujoco task wayfinding --controller my_pkg.boat:control
  usv-mujoco task station-keeping --controller ./mine.py:Controller   # a class: built with the TaskInfo
  usv-mujoco task acoustic-perception --run 1            # find the pinger by ear: score = seconds taken
  usv-mujoco task follow-path --run 0                    # through VRX's buoy gates, seen by the lidar
  usv-mujoco task wildlife --run 0                       # circle the platypus and the turtle, avoid the crocodile
  usv-mujoco task acoustic-tracking --run 0              # follow a swimming pinger by ear: score = mean distance
  usv-mujoco task perception --run 1                     # name and place the buoys shown (lidar and cameras)
  usv-mujoco task scan-dock-deliver --run 0              # read the light, dock in its bay, shoot the placard

runs (VRX 2023, see usv_mujoco/tasks/scoring.py): 0/3 calm; 1/4 waves gain 0.6 and
5 m/s (station keeping) / 4 m/s (wayfinding) wind with gusts; 2/5 waves gain
0.8 and 7 / 8 m/s wind. Runs 3-5 have other goals. The life cycle is
initial 10 s, ready 10 s, running 300 s; the score is updated every 4 ms
physics step while running (75 000 samples): station keeping the mean of
d + 0.75^d e_psi, wayfinding the mean over waypoints of each one's minimum
(lower is better; --no-head-error: d only). Acoustic perception (VRX 2023's
acoustic perception worlds; runs 3-5 move the pinger) scores the running
seconds until base_link comes within 3 m (3-D) of a pinger 2 m under the
water, 300 if never; the run ends there. The pinger is not given: the
receiver's readings (pinger: range [m], bearing, elevation [rad], 1 Hz,
noise 3 m / 0.01 rad) say where it is. Follow the path (VRX 2023's
practice courses 0-2, phase 2's course 3 as run 3) scores +10 a gate
crossed, +1 for a gate right after the last, +1 for the last gate, -3 a
collision (VRX's count: a hull contact at the 5 Hz contact sensor, at most
one per 3 s), higher is better; the course's buoys are in the water and
the lidar (readings["lidar"].points, sensor frame) sees them. Wildlife
(VRX 2023's wildlife worlds; runs 3-5 phase 2's) scores the running seconds
less 30 per crocodile never within 10 m and per platypus (clockwise) or
turtle (counter-clockwise) circled within 10 m (8 gates crossed its way;
a collision or leaving 10 m resets the count), lower is better; the
animals float and swim, their poses come once a second while running
(readings["animals"].animals: type, latitude, longitude). Acoustic tracking
(VRX 2023's acoustic tracking worlds) scores the mean 2-D distance to a
pinger that swims a loop at about 1.3 m/s over every running step, plus 1 m
per collision with the black buoys in the way, lower is better; the receiver
hears the pinger 2 m above the water, the lidar sees the buoys. Perception
(VRX 2023's practice perception worlds 0-2) shows buoys near the tethered
vessel 5 s each; task.report(type, latitude, longitude) names one; an
object's error is min(2, the best report's distance) [m] when reported with
its type, else 10; the score is the mean, lower is better; the cameras
render when asked (task.capture(name), the next period's readings[name]).
Scan-dock-deliver (VRX 2023's worlds) scores +10 for the light buoy's three
colours reported right (task.report_colours([c1, c2, c3]): the first report
of three while running), +15 for docking (10 s in a bay, then out through
its entrance: the task ends), +5 more in the correct bay, +5 / +10 per ball
through a placard's big / small hole (task.fire(): 4 shots); higher is
better.

a controller (--controller module:function or file.py:function) is called
every 20 ms as f(t, readings, task) -> {thruster: command}: readings is the
latest sample of each sensor by name (.t, .kind, .values: gps latitude,
longitude, altitude; imu gyro_x..z [rad/s], accel_x..z [m/s^2], qw..qz;
odometry x, y, yaw, u, v, r ...), task the TaskInfo (goals as
latitude/longitude/heading and in world ENU, clock, thrusters, sensors).
See usv_mujoco/tasks/runner.py.

outputs (in --out): task.json (score, samples, per-waypoint minima, the
2019 metric, goals; acoustic perception: finish time, the pinger), log.csv
(every step, 17 digits, with task_state, pose_error[_i] or pinger_distance,
and score columns), sensors.csv, pinger.csv (acoustic perception),
lidar/ (a scan per file, the tasks with objects to see), camera/ (the
images a controller asked for), summary.json, scenario.toml, task.png
(track with the goal poses, the pinger, the course, the animals or the
dock, and the score over time) and the run's other plots.

exit status: 0 done, 2 bad input or a controller error, 130/143 interrupted
(the outputs so far are written, task.json says "interrupted").
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "task",
        help="a VRX 2023 task (station keeping ... scan-dock-deliver) scored as VRX does",
        description="Run a VRX task with the built-in controller or yours, in the conditions of VRX 2023's run N, "
        "and print its score.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=EPILOG,
    )
    p.add_argument("task", help="station-keeping, wayfinding, acoustic-perception, follow-path, wildlife, "
                   "acoustic-tracking, perception, scan-dock-deliver, or a task file (TOML)")  # fmt: skip
    p.add_argument("--run", type=decimal_int, default=0, metavar="N", help="VRX 2023 run 0-5 (default 0)")
    p.add_argument("--model", default=None, help="vessel: built-in name, MJCF or description (default: the task's)")
    p.add_argument("--controller", default=None, metavar="MODULE:FUNCTION",
                   help="your controller f(t, readings, task) (default: the built-in one)")  # fmt: skip
    p.add_argument("--no-head-error", action="store_true", help="score the distance only (VRX's head error off)")
    p.add_argument("--out", default=None, help="output folder (default ./task-<task>-run<N>)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress line on stderr")
    p.add_argument("--json", action="store_true", help="print task.json on stdout")
    p.set_defaults(func=cmd_task)


def cmd_task(args) -> int:
    """``usv-mujoco task``: the task file and run checked, then run and scored, its outputs written."""
    from contextlib import nullcontext

    from usv_mujoco.plots.helper import PlotHelper
    from usv_mujoco.runs.outputs import PLOT_MODULES

    # part of the plots on a second core, forked first (as run's): it loads matplotlib and the modules of the
    # task's figures and readings while this process loads the task and its machinery; ended on every path
    modules = (*PLOT_MODULES, "usv_mujoco.plots.task", "usv_mujoco.sensors.log", "usv_mujoco.sensors.models")
    helper = None if args.no_plots else PlotHelper.start(preload=modules)
    with helper or nullcontext():
        spec, out = checked_task(args)
        return run_and_report(args, spec, out, helper)


def checked_task(args):
    """The task of ``args`` (its file and run checked) and its output folder (checked, not made)."""
    from usv_mujoco.cli.options import check_out_dir
    from usv_mujoco.tasks.task import POSE_KINDS, load_task

    spec = load_task(args.task)
    if not 0 <= args.run <= 5:
        raise UsvError(f"--run must be in 0..5 (VRX 2023's runs), got {args.run}")
    spec.check_run(args.run)
    if args.no_head_error and spec.kind not in POSE_KINDS:  # a flag that would change nothing is refused
        raise UsvError(f"--no-head-error: {spec.kind} is not scored on a pose error (station-keeping and "
                       "wayfinding are)")  # fmt: skip
    return spec, check_out_dir(args.out if args.out is not None else f"task-{Path(spec.name).stem}-run{args.run}")


def run_and_report(args, spec, out: Path, helper) -> int:
    """The task run into ``out``, its outputs written (the plots shared with ``helper``), its score printed."""
    from usv_mujoco.cli.options import output_folder, write_outputs_and_plots, wrote_line
    from usv_mujoco.cli.signals import StopFlag
    from usv_mujoco.plots.task import TaskFigure, draw_task
    from usv_mujoco.runs.outputs import write_run_outputs
    from usv_mujoco.runs.summary import clean_json, write_json
    from usv_mujoco.tasks.runner import run_task

    head_error = False if args.no_head_error else None
    since = time.time_ns()  # what is written from now on is listed at the end
    with StopFlag() as stop:
        with output_folder(out):
            outcome = run_task(spec, args.run, controller=args.controller, model=args.model, head_error=head_error,
                               stop=stop, progress=not args.no_progress, log_path=out / "log.csv",
                               helper=helper)  # fmt: skip
        result = outcome.result
        report = clean_json(outcome.to_dict())

        def write_outputs() -> None:  # summary, sensors.csv, scenario and task.json: while the helper draws
            write_run_outputs(result, out)
            try:
                write_json(out / "task.json", report)
            except OSError as exc:
                raise UsvError(f"cannot write {out / 'task.json'}: {exc.strerror or exc}") from None

        plots = not args.no_plots and result.recorder.n > 1
        write_outputs_and_plots(
            result,
            out,
            stop,
            helper,
            write_outputs,
            plots,
            {"task.png": (draw_task, (TaskFigure.of(outcome), out), {})} if plots else None,
        )
        if helper is not None:  # ended while the StopFlag still decides what a signal means
            helper.close()
        status = result.exit_status or stop.exit_status
    if result.error:
        raise UsvError(result.error)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        state = "" if not result.interrupted else f" ({result.stop_reason}: partial)"
        print(outcome_line(spec.kind, args.run, outcome, state, spec.obstacle_penalty))
        print(wrote_line(out, since))
    return status


def outcome_line(kind: str, run: int, outcome, state: str, obstacle_penalty: float = 1.0) -> str:
    """The one line that says how a task run went (its score, what it did, how it ended, the controller)."""
    if outcome.gates is not None:
        end = "all gates dealt with" if outcome.finish_time is not None else "timed out"
        return (f"{kind} run {run}: score {outcome.score:.1f}{state} [{outcome.gates} gates crossed, "
                f"{len(outcome.collisions)} collisions; {end}]; {outcome.controller}")  # fmt: skip
    if outcome.scan_dock is not None:
        d = outcome.scan_dock
        colours = {None: "no colours reported", True: "colours right", False: "colours wrong"}[d["colours_correct"]]
        right = "correct" if d["docked_bay"] == d["correct_bay"] else "wrong"
        bay = "not docked" if d["docked_bay"] is None else f"docked in bay {d['docked_bay']} ({right})"
        end = f"finished at t = {outcome.finish_time:.3f} s" if outcome.finish_time is not None else "timed out"
        return (f"{kind} run {run}: score {outcome.score:.1f}{state} [{colours}, {bay}, "
                f"{len(d['shots'])} shots; {end}]; {outcome.controller}")  # fmt: skip
    if outcome.perception is not None:
        objects = outcome.perception["objects"]
        typed = sum(o["error"] <= 2.0 for o in objects)
        end = f"finished at t = {outcome.finish_time:.3f} s" if outcome.finish_time is not None else "timed out"
        return (f"{kind} run {run}: score {outcome.score:.4f} m{state} [mean error of {len(objects)} "
                f"objects, {typed} reported with their type, {len(outcome.perception['reports'])} reports; "
                f"{end}]; {outcome.controller}")  # fmt: skip
    if outcome.track is not None:
        mean = outcome.to_dict()["mean_distance"]
        return (f"{kind} run {run}: score {outcome.score:.4f} m{state} [mean 2-D distance {mean:.4f} m "
                f"over {outcome.samples} samples, {len(outcome.collisions)} collisions at "
                f"{obstacle_penalty:g} m each]; {outcome.controller}")  # fmt: skip
    if outcome.animals is not None:
        done = sum(a["done"] for a in outcome.animals)
        end = f"finished at t = {outcome.finish_time:.3f} s" if outcome.finish_time is not None else "timed out"
        return (f"{kind} run {run}: score {outcome.score:.4f} s{state} [{done} of {len(outcome.animals)} "
                f"animals avoided or circled, {len(outcome.collisions)} collisions; {end}]; "
                f"{outcome.controller}")  # fmt: skip
    if outcome.pinger is not None:
        how = (f"within {outcome.info.goal_tolerance:g} m of the pinger at t = {outcome.finish_time:.3f} s"
               if outcome.finish_time is not None else "never within reach of the pinger")  # fmt: skip
        return (f"{kind} run {run}: score {outcome.score:.4f} s{state} [running time; {how}]; "
                f"{outcome.controller}")  # fmt: skip
    terms = "d + 0.75^d e_psi" if outcome.info.head_error else "d only (head error off)"
    return (f"{kind} run {run}: score {outcome.score:.4f}{state} [{terms}; {outcome.samples} "
            f"samples; VRX 2019 metric {outcome.score_2019:.4f}]; {outcome.controller}")  # fmt: skip
