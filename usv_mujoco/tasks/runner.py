"""Run a VRX task: the vessel driven by a controller that sees only its sensors, scored every physics step.

    from usv_mujoco.tasks.runner import run_task
    outcome = run_task("station-keeping", run=1)            # the built-in controller
    outcome.score, outcome.samples                          # VRX's score, 75 000 running samples
    run_task("wayfinding", run=0, controller=my_controller) # yours: my_controller(t, readings, task)

A **controller** is a callable ``f(t, readings, task) -> commands`` called
every control period (50 Hz): ``t`` [s] the simulation time, ``readings``
the latest sample of every sensor by name (:class:`usv_mujoco.sensors.models.Reading`:
``.t``, ``.kind``, ``.values``, e.g. ``readings["gps"].values["latitude"]``),
``task`` the :class:`TaskInfo` (the goals as VRX gives them and in world
ENU, the life cycle, the thruster names and the sensor mounts); it returns a
command per thruster name (the vessel's command units; thrusters not named
keep their command). It never sees the true state. A class given as
controller is instantiated once with the TaskInfo.

Scoring (:mod:`usv_mujoco.tasks.scoring`): after every physics step whose end
time is in ``running``, the vessel's base_link pose (x, y, ZYX yaw) updates
the :class:`ScoreKeeper`. The log gains ``task_state`` (0 initial, 1 ready,
2 running, 3 finished), ``pose_error`` (station keeping) or
``pose_error_<i>`` per waypoint (wayfinding) with the task's head-error
setting, and ``score`` (so far; NaN before running); every step is logged
with 17 significant digits, so the score recomputed from log.csv
(:func:`usv_mujoco.tasks.scoring.score_from_log`) is the reported one.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from usv_mujoco.errors import UsvError
from usv_mujoco.runs.protocols import Driver
from usv_mujoco.sensors.geodesy import Geodetic
from usv_mujoco.tasks.acoustic import AcousticMonitor, finish_time
from usv_mujoco.tasks.kernels.score import monitor_step
from usv_mujoco.tasks.scoring import STATES, ScoreKeeper, TaskClock, pose_error, pose_error_2019
from usv_mujoco.tasks.task import POSE_KINDS, GoalPose, TaskSpec, load_task

__all__ = [
    "SensorDrive",
    "TaskInfo",
    "TaskMonitor",
    "TaskOutcome",
    "builtin_controller",
    "load_controller",
    "run_task",
    "task_info",
    "task_scoring",
    "task_sensors",
    "with_competitor",
]

#: the controller's period [s] (50 Hz, like the autopilot)
CONTROL_PERIOD = 0.02
#: every double of the task's log written exactly
TASK_LOG_FORMAT = "%.17g"


@dataclass(frozen=True)
class TaskInfo:
    """What a controller knows about its task.

    Attributes:
        kind: ``"station-keeping"``, ``"wayfinding"`` or ``"acoustic-perception"``; run: VRX 2023 run 0–5.
        goals: as VRX gives them (latitude, longitude [deg], heading [rad]); goals_enu: (x, y [m], heading [rad]);
            none in acoustic perception (the pinger is to be found: the receiver hears it).
        origin: the geodetic origin of world ENU; clock: the life cycle; head_error: the scoring variant.
        thrusters: the vessel's thruster names; sensors: the sensor specs (mounts, rates, noise).
        goal_tolerance: acoustic perception's finishing distance to the pinger [m] (None: another task).
    """

    kind: str
    run: int
    goals: tuple[GoalPose, ...]
    goals_enu: tuple[tuple[float, float, float], ...]
    origin: Geodetic
    clock: TaskClock
    head_error: bool
    thrusters: tuple[str, ...]
    sensors: tuple = ()
    goal_tolerance: float | None = None
    #: perception: ``report(type, latitude, longitude)`` a landmark; ``capture(name)`` a camera's image (the
    #: next period's readings[name], a :class:`~usv_mujoco.sensors.camera.CameraFrame`); None: another task
    report: Callable | None = None
    capture: Callable | None = None
    #: scan-dock-deliver: ``report_colours([c1, c2, c3])`` the light buoy's colours; ``fire()`` one shot of the
    #: ball shooter (and ``capture`` as above); None: another task
    report_colours: Callable | None = None
    fire: Callable | None = None

    def state(self, t: float) -> str:
        """The task state at time ``t`` [s]."""
        return self.clock.state(t)


class TaskMonitor:
    """Scores the vessel after every physics step and gives the log's task columns: a step observer
    (:class:`~usv_mujoco.physics.simulation.StepObserver`) of a Python loop (``after_step``) or of the compiled
    loop (``compiled_observer``), through the one definition (:func:`usv_mujoco.tasks.kernels.score.monitor_step`)."""

    def __init__(self, info: TaskInfo) -> None:
        import numpy as np

        from usv_mujoco.runs.log import LogExtras

        self.info = info
        self.keeper = ScoreKeeper(info.goals_enu, info.kind, info.head_error)
        n = len(info.goals_enu)
        names = ("pose_error",) if info.kind == "station-keeping" else tuple(f"pose_error_{i + 1}" for i in range(n))
        self.columns = ("task_state", *names, "score")
        self._clock = info.clock.as_array()
        #: the task columns now (what a log row samples): state index, pose errors, score
        self.probe = np.zeros(len(self.columns))
        self.probe[1:] = math.nan
        #: the log's task columns, sampled from :attr:`probe`
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        self._observer: Any = None  # its compiled form (a CompiledControl), made once

    @property
    def state(self) -> str:
        """The task state of the last step scored."""
        return STATES[int(self.probe[0])]

    def after_step(self, sim) -> None:
        t, x, y, yaw, *_ = sim.planar_state()
        monitor_step(t, x, y, yaw, self._clock, self.keeper.goal_array, bool(self.info.head_error),
                     self.info.kind == "station-keeping", self.keeper.keeper, self.probe)  # fmt: skip

    def compiled_observer(self, sim, n_steps: int):
        if self._observer is not None:  # asked every control period: the one made first
            return self._observer

        from usv_mujoco.physics.callbacks import CompiledControl
        from usv_mujoco.tasks.kernels.score import monitor_observer

        k = self.keeper  # the arrays the context points into are the monitor's own, for its whole life
        self._observer = CompiledControl.over(monitor_observer.address, self._clock, k.goal_array, len(k.goal_array),
                                              k.keeper, self.probe, int(bool(self.info.head_error)),
                                              int(self.info.kind == "station-keeping"))  # fmt: skip
        return self._observer

    def collect(self, sim) -> None:
        pass


class SensorDrive:
    """The driver of a task run (:class:`usv_mujoco.runs.loop.Driver`): every control period a
    ``f(t, readings, task)`` controller gets the sensors' latest samples, never the true state; what it returns
    is checked and set."""

    def __init__(self, function: Callable, suite, info: TaskInfo, label: str, control_every: int,
                 scenario_drive: Driver, until=None, feeds=()) -> None:  # fmt: skip
        self.function, self.suite, self.info, self.label = function, suite, info, label
        self.control_every = control_every
        self.scenario_drive = scenario_drive  # the task scenario's own (open-loop commands and angles at the start)
        self.until = until  # the task's end condition (its monitor's ``finished``): a block stops there
        self.feeds = tuple(feeds)  # their latest samples are among the readings (the lidar's scans, animal reports)
        self.last: dict[str, float] = {}

    def start(self, sim) -> None:
        self.scenario_drive.start(sim)

    def before_period(self, sim) -> None:
        commands = self.commands(sim.time)
        if commands:
            sim.thrusters.set_commands(commands, None)

    def after_step(self, sim) -> None:
        pass

    @property
    def compiled(self):
        """This driver itself (:meth:`block`): the controller between the kernel's calls, one per period."""
        return self

    def block(self, sim, n: int, log, log_every: int, log_phase: int, observers=()) -> int:
        """``n`` steps: every control period the controller's commands (:meth:`before_period`), then the
        period's steps in the kernel's loop with the ``observers`` (the sensors: what the next period reads);
        fewer when the task finishes (the end of that period)."""
        done = 0
        while done < n:
            if self.until is not None and self.until.finished:
                break
            self.before_period(sim)
            k = min(self.control_every, n - done)
            sim.advance(k, log=log, log_every=log_every, log_phase=log_phase + done, observers=observers)
            done += k
        return done

    def commands(self, t: float) -> dict[str, float]:
        """The controller's commands at ``t`` [s] (the last ones when it returns None), checked."""
        readings: dict[str, Any] = dict(self.suite.latest)
        for feed in self.feeds:
            if (sample := feed.latest()) is not None:
                readings[sample.name] = sample
        try:
            out = self.function(t, readings, self.info)
        except UsvError:
            raise
        except Exception as exc:  # noqa: BLE001 - the user's code failed: one line naming it, the run's log kept
            raise UsvError(f"controller {self.label} raised {type(exc).__name__}: {exc} at t = {t:.3f} s") from None
        if out is None:
            return dict(self.last)
        if not isinstance(out, Mapping):
            raise UsvError(f"controller {self.label} returned {type(out).__name__}, expected a dict of "
                           f"thruster name -> command")  # fmt: skip
        commands = {}
        for name, value in out.items():
            if name not in self.info.thrusters:
                raise UsvError(f"controller {self.label}: unknown thruster {name!r}; this vessel has: "
                               f"{', '.join(self.info.thrusters)}")  # fmt: skip
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise UsvError(f"controller {self.label}: command for {name!r} is not a number: {value!r}") from None
            if not math.isfinite(value):
                raise UsvError(f"controller {self.label}: command for {name!r} is {value} at t = {t:.3f} s")
            commands[name] = value
        self.last = {**self.last, **commands}
        return commands


@dataclass
class TaskOutcome:
    """A finished (or interrupted) task run.

    Attributes:
        result: the run (:class:`usv_mujoco.runs.prepare.Result`: log, sensors, summary).
        info: the task as the controller saw it.
        score: VRX's score (NaN when no running sample); samples: running samples scored.
        minima: per goal, the smallest pose error while running (wayfinding's terms).
        score_2019: the same run scored with VRX 2019's heading term (for the published 2019 results).
        controller: which controller drove.
        pinger: acoustic perception's pinger, world ENU [m] (None: another task); finish_time: the time [s] of
            the step that brought the vessel within the tolerance (None: it never did).
    """

    result: Any
    info: TaskInfo
    score: float
    samples: int
    minima: list[float]
    score_2019: float
    controller: str
    pinger: tuple[float, float, float] | None = None
    finish_time: float | None = None
    gates: int | None = None
    collisions: tuple[float, ...] = ()
    course: Any = None
    animals: tuple[dict[str, Any], ...] | None = None
    track: Any = None
    perception: dict[str, Any] | None = None
    scan_dock: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """task.json's content."""
        info = self.info
        if self.track is not None:
            return self._tracking_dict()
        if self.perception is not None or self.scan_dock is not None:
            return self._framed({"finished": self.finish_time is not None, "finish_time": self.finish_time,
                                 **(self.perception or self.scan_dock or {})})  # fmt: skip
        if self.pinger is not None:
            return self._acoustic_dict()
        if self.gates is not None:
            return self._path_dict()
        if self.animals is not None:
            return self._wildlife_dict()
        return self._framed({
            "head_error": info.head_error,
            "samples": self.samples,
            "minimum_pose_errors": self.minima,
            "score_2019_metric": self.score_2019,
            "complete": self.samples == expected_samples(info.clock, self.result.simulation.dt),
        }, {"goals": [{"latitude": g.latitude, "longitude": g.longitude, "heading": g.heading, "x": e[0], "y": e[1]}
                      for g, e in zip(info.goals, info.goals_enu)]})  # fmt: skip

    def _framed(self, middle: dict[str, Any], after: dict[str, Any] | None = None) -> dict[str, Any]:
        """task.json of every task: its name, run and score, the task's own ``middle`` keys, the controller and
        the model, the task's ``after`` keys, then the life cycle and how the run ended."""
        clock = self.info.clock
        return {"task": self.info.kind, "run": self.info.run, "score": self.score, **middle,
                "controller": self.controller, "model": self.result.scenario.vessel.model, **(after or {}),
                "clock": {"initial": clock.initial, "ready": clock.ready, "running": clock.running},
                "interrupted": self.result.interrupted, "stop_reason": self.result.stop_reason}  # fmt: skip

    def _path_dict(self) -> dict[str, Any]:
        return self._framed({"gates_crossed": self.gates, "collisions": len(self.collisions),
                             "collision_times": list(self.collisions), "finished": self.finish_time is not None,
                             "finish_time": self.finish_time})  # fmt: skip

    def _wildlife_dict(self) -> dict[str, Any]:
        return self._framed({"finished": self.finish_time is not None, "finish_time": self.finish_time,
                             "animals": list(self.animals or ()), "collisions": len(self.collisions),
                             "collision_times": list(self.collisions)})  # fmt: skip

    def _tracking_dict(self) -> dict[str, Any]:
        import numpy as np

        distance = self.result["pinger_distance"][self.info.clock.scored(self.result["t"])]
        return self._framed({"mean_distance": float(np.mean(distance)) if distance.size else math.nan,
                             "samples": self.samples,
                             "complete": self.samples == expected_samples(self.info.clock, self.result.simulation.dt),
                             "collisions": len(self.collisions), "collision_times": list(self.collisions)},
                            {"pinger_start": list(self.track.start), "pinger_waypoints": [
                                list(w) for w in self.track.follower.waypoints]})  # fmt: skip

    def _acoustic_dict(self) -> dict[str, Any]:
        info, pinger = self.info, self.pinger
        assert pinger is not None
        ended = float(self.result.recorder.column("t")[-1])
        complete = self.finish_time is not None or ended >= info.clock.end - 0.5 * self.result.simulation.dt
        return self._framed({"finished": self.finish_time is not None, "finish_time": self.finish_time,
                             "complete": complete, "samples": self.samples},
                            {"pinger": {"x": pinger[0], "y": pinger[1], "z": pinger[2]},
                             "goal_tolerance": info.goal_tolerance})  # fmt: skip


def expected_samples(clock: TaskClock, dt: float) -> int:
    """Physics steps whose end lies in running: running / dt."""
    return int(round(clock.running / dt))


def builtin_controller(info: TaskInfo, simulation) -> tuple[Callable, str]:
    """The built-in controller for the task on this vessel, and its label: with two fixed stern thrusters
    a weathervaning station keeper and an approach-and-hold per waypoint
    (usv_mujoco/controllers/station_keeping.py), with a layout that can
    push sideways (the X layout) a holonomic pose keeper (usv_mujoco/controllers/holonomic.py). In wayfinding its
    commands go through a slew-rate limit (usv_mujoco/controllers/command_rate.py), as a real ESC would take
    them (station keeping's are not limited yet: the limit made the twin-thruster hold park farther off)."""
    from usv_mujoco.controllers.command_rate import CommandRateLimit
    from usv_mujoco.controllers.estimation import GpsImuEstimator
    from usv_mujoco.controllers.station_keeping import HoldSettings, WaypointSequence

    gps = next((s for s in info.sensors if s.kind == "gps"), None)
    imu = next((s for s in info.sensors if s.kind == "imu"), None)
    if gps is None or imu is None:
        raise UsvError("the built-in task controller needs a GPS and an IMU among the vessel's sensors")
    estimator = GpsImuEstimator(gps, imu, info.origin)
    if info.kind == "acoustic-perception":
        return _pinger_homing(info, simulation, estimator)
    if info.kind == "follow-path":
        return _gate_runner(info, simulation, estimator)
    if info.kind == "wildlife":
        return _wildlife_runner(info, simulation, estimator)
    if info.kind == "acoustic-tracking":
        return _pinger_tracker(info, simulation, estimator)
    if info.kind == "perception":
        return _landmark_reporter(info, estimator)
    if info.kind == "scan-dock-deliver":
        return _dock_deliverer(info, simulation, estimator)
    make_keeper, strategy = _keeper_factory(simulation, info.kind)
    if info.kind == "station-keeping":
        law = make_keeper(info.goals_enu[0])
        label = f"built-in {strategy}"
    else:
        settings = HoldSettings()
        law = WaypointSequence([make_keeper(g) for g in info.goals_enu],
                               lambda x, y, yaw, g: float(pose_error(x, y, yaw, g, info.head_error)),
                               settings.reached, settings.dwell, settings.patience)  # fmt: skip
        label = f"built-in waypoint sequence ({strategy} per waypoint)"
    limit = None
    if info.kind == "wayfinding":
        limit = CommandRateLimit({t.name: t.mapping.command_range for t in simulation.params.thrusters},
                                 period=CONTROL_PERIOD)  # fmt: skip

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        if estimate is None or task.state(t) == "initial":  # VRX: the vessel waits through "initial"
            return None
        commands = law.commands(estimate)
        return commands if limit is None else limit(t, commands)

    return control, label


def _pinger_homing(info: TaskInfo, simulation, estimator) -> tuple[Callable, str]:
    """Acoustic perception's built-in controller: the pinger located from the receiver's bearings and approached
    (usv_mujoco/controllers/solutions/pinger_homing.py); it starts at "ready", when VRX releases the vessel."""
    from usv_mujoco.controllers.solutions.pinger_homing import PingerHoming

    receiver = next((s.name for s in info.sensors if s.kind == "pinger"), None)
    if receiver is None:
        raise UsvError("the built-in acoustic perception controller needs a pinger receiver among the sensors")
    make_keeper, _ = _keeper_factory(simulation, "wayfinding")
    homing = PingerHoming(make_keeper((0.0, 0.0, 0.0)), receiver)

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        if estimate is None or task.state(t) == "initial":
            return None
        return homing.commands(estimate, readings)

    return control, "built-in pinger homing (bearing lines, approach)"


def _gate_runner(info: TaskInfo, simulation, estimator) -> tuple[Callable, str]:
    """Follow the path's built-in controller: the gates found in the lidar's scans and run
    (usv_mujoco/controllers/solutions/gate_runner.py); it starts when the task runs (a gate crossed before is not
    scored, and is behind the vessel then)."""
    from usv_mujoco.controllers.solutions.gate_runner import GateRunner

    lidar = next((s for s in info.sensors if s.kind == "lidar"), None)
    if lidar is None:
        raise UsvError("the built-in follow-the-path controller needs the lidar among the sensors")
    make_keeper, _ = _keeper_factory(simulation, "wayfinding")
    runner = GateRunner(make_keeper((0.0, 0.0, 0.0)).autopilot, lidar)

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        if estimate is None:
            return None
        if task.state(t) != "running":
            runner.commands(estimate, readings)  # it maps the buoys meanwhile; the vessel waits
            return {name: 0.0 for name in task.thrusters}
        return runner.commands(estimate, readings)

    return control, "built-in gate runner (lidar buoys, gates by shape)"


def _when_running(estimator, solution) -> Callable:
    """The controller of a solution that acts from the moment the task runs: ``solution.commands(estimate,
    readings)`` while running, the thrusters at 0 before (and without a pose estimate yet)."""

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        if estimate is None or task.state(t) != "running":
            return {name: 0.0 for name in task.thrusters}
        return solution.commands(estimate, readings)

    return control


def _landmark_reporter(info: TaskInfo, estimator) -> tuple[Callable, str]:
    """Perception's built-in controller: objects found in the lidar's scans, typed by their shape and by the
    colour the cameras see there, reported (usv_mujoco/controllers/solutions/landmark_reporter.py); the vessel
    stays where it is (VRX tethers it)."""
    from usv_mujoco.controllers.solutions.landmark_reporter import LandmarkReporter

    lidar = next((s for s in info.sensors if s.kind == "lidar"), None)
    cameras = tuple(s for s in info.sensors if s.kind == "camera")
    if lidar is None or not cameras:
        raise UsvError("the built-in perception controller needs the lidar and the cameras among the sensors")
    gps = next((s for s in info.sensors if s.kind == "gps"), None)
    reporter = LandmarkReporter(lidar, cameras, info.origin, gps)

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        if estimate is not None and task.state(t) == "running":
            reporter.look(estimate, readings, task.report, task.capture)
        return {name: 0.0 for name in task.thrusters}

    return control, "built-in landmark reporter (lidar shapes, camera colours)"


def _dock_deliverer(info: TaskInfo, simulation, estimator) -> tuple[Callable, str]:
    """Scan-dock-deliver's built-in controller: the light's colours read from the cameras while the vessel waits,
    the dock found in the lidar's scans, the bay of the first colour docked in, the ball shot through its big hole
    (usv_mujoco/controllers/solutions/dock_deliverer.py)."""
    from usv_mujoco.controllers.solutions.dock_deliverer import DockDeliverer
    from usv_mujoco.tasks.scan_dock import BALL_MASS, SHOT_FORCE, SHOT_STEP, launcher

    lidar = next((s for s in info.sensors if s.kind == "lidar"), None)
    cameras = tuple(s for s in info.sensors if s.kind == "camera")
    if lidar is None or not cameras:
        raise UsvError("the built-in scan-dock-deliver controller needs the lidar and the cameras among the sensors")
    gps = next(s for s in info.sensors if s.kind == "gps")
    imu = next(s for s in info.sensors if s.kind == "imu")
    make_keeper, _ = _keeper_factory(simulation, "wayfinding")
    deliverer = DockDeliverer(make_keeper((0.0, 0.0, 0.0)).autopilot, lidar, cameras, launcher(),
                              SHOT_FORCE * SHOT_STEP / BALL_MASS, gps, imu)  # fmt: skip

    def control(t: float, readings, task: TaskInfo):
        estimate = estimator.update(readings)
        return None if estimate is None else deliverer.commands(estimate, readings, task)

    control.deliverer = deliverer  # type: ignore[attr-defined]
    return control, "built-in dock deliverer (light by camera, dock by lidar, bay by colour)"


def _pinger_tracker(info: TaskInfo, simulation, estimator) -> tuple[Callable, str]:
    """Acoustic tracking's built-in controller: the pinger placed from the receiver's readings, filtered, and
    followed (usv_mujoco/controllers/solutions/pinger_tracker.py); it starts when the task runs (VRX tells the
    receiver where the pinger is only then)."""
    from usv_mujoco.controllers.solutions.pinger_tracker import PingerTracker

    receiver = next((s.name for s in info.sensors if s.kind == "pinger"), None)
    if receiver is None:
        raise UsvError("the built-in acoustic tracking controller needs a pinger receiver among the sensors")
    make_keeper, _ = _keeper_factory(simulation, "wayfinding")
    lidar = next((s for s in info.sensors if s.kind == "lidar"), None)
    tracker = PingerTracker(make_keeper((0.0, 0.0, 0.0)).autopilot, receiver, lidar)
    label = "built-in pinger tracker (range, bearing and elevation filtered; the lidar for the buoys)"
    return _when_running(estimator, tracker), label


def _wildlife_runner(info: TaskInfo, simulation, estimator) -> tuple[Callable, str]:
    """Wildlife's built-in controller: the animals' pose reports, the crocodiles kept away from, each platypus
    and turtle circled its way (usv_mujoco/controllers/solutions/animal_circler.py); it starts when the task runs
    (the reports come only then)."""
    from usv_mujoco.controllers.solutions.animal_circler import AnimalCircler

    make_keeper, _ = _keeper_factory(simulation, "wayfinding")
    circler = AnimalCircler(make_keeper((0.0, 0.0, 0.0)).autopilot, info.origin)
    return _when_running(estimator, circler), "built-in animal circler (pose reports, 5 m circles aimed at)"


def _keeper_factory(simulation, kind: str) -> tuple[Callable, str]:
    """goal → pose keeper for this vessel's thruster layout and the task ``kind``, and the strategy's name."""
    from usv_mujoco.controllers.autopilot import Autopilot, AutopilotGains
    from usv_mujoco.controllers.gains import ControllerError
    from usv_mujoco.controllers.holonomic import PoseKeeper
    from usv_mujoco.controllers.speed import SpeedGains
    from usv_mujoco.controllers.station_keeping import ApproachAndHold, WeathervaneKeeper

    gains = AutopilotGains(speed=SpeedGains(reference_time_constant=None))  # the position loop shapes the speed
    try:
        autopilot = Autopilot.from_params(simulation.params, simulation.com, gains)
    except ControllerError as twin:
        yaw_inertia = float(simulation.vessel.inertia_com[2][2])
        try:
            PoseKeeper.from_params(simulation.params, simulation.com, simulation.mass, yaw_inertia, (0.0, 0.0, 0.0))
        except ControllerError as holonomic:
            raise UsvError(f"the built-in task controller needs two fixed stern thrusters ({twin}) or a layout "
                           f"that can push sideways ({holonomic}); give your own with "
                           "--controller module:function") from None  # fmt: skip
        return (lambda goal: PoseKeeper.from_params(simulation.params, simulation.com, simulation.mass,
                                                    yaw_inertia, goal)), "holonomic pose keeper"  # fmt: skip
    if kind == "station-keeping":
        params = simulation.params
        mappings = {t.name: t.mapping for t in params.thrusters}
        hydro = params.hydrodynamics
        surge_mass = simulation.mass + hydro.x_dot_u
        yaw_inertia = float(simulation.vessel.inertia_com[2][2]) + hydro.n_dot_r
        return (lambda goal: WeathervaneKeeper(autopilot, mappings, surge_mass, yaw_inertia, hydro, goal)), \
            "weathervaning keeper"  # fmt: skip
    return (lambda goal: ApproachAndHold(autopilot, goal)), "approach-and-hold"


def load_controller(ref: str, info: TaskInfo) -> tuple[Callable, str]:
    """``module:function`` or ``path/to/file.py:function`` → the controller callable (a class is instantiated
    with the TaskInfo); one clear error for each way it can be wrong."""
    module_name, sep, attr = ref.rpartition(":")
    if not sep or not module_name or not attr:
        raise UsvError(f"--controller must be module:function or path/to/file.py:function, got {ref!r}")
    try:
        if module_name.endswith(".py"):
            path = Path(module_name)
            if not path.is_file():
                raise UsvError(f"--controller: no file {path}")
            spec = importlib.util.spec_from_file_location(path.stem, path)
            module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
            spec.loader.exec_module(module)  # type: ignore[union-attr]
        else:
            module = importlib.import_module(module_name)
    except UsvError:
        raise
    except ImportError as exc:
        raise UsvError(f"--controller: cannot import {module_name}: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - the user's module failed while loading: say so in one line
        raise UsvError(f"--controller: importing {module_name} failed: {type(exc).__name__}: {exc}") from None
    target = getattr(module, attr, None)
    if target is None:
        raise UsvError(f"--controller: {module_name} has no {attr!r}")
    if isinstance(target, type):
        try:
            target = target(info)
        except Exception as exc:  # noqa: BLE001 - the user's constructor failed: say so in one line
            raise UsvError(f"--controller: {attr}(task) failed: {type(exc).__name__}: {exc}") from None
    if not callable(target):
        raise UsvError(f"--controller: {ref} is not callable")
    return target, ref


def task_sensors(prepared, spec: TaskSpec, run: int):
    """The sensors of a task's run: the vessel's navigation sensors and, where the task places a pinger, the
    description's receiver (else VRX 2's) listening to it there."""
    from usv_mujoco.sensors.models import SensorSuite, pinger_spec

    pinger = spec.pinger(run)
    receiver = pinger_spec(prepared.simulation.params.sensors) if pinger is not None else None
    suite = prepared.sensor_suite(() if receiver is None else (receiver,))
    if not isinstance(suite, SensorSuite):
        raise UsvError("a task's scenario needs its sensors on (sensors = true)")
    if receiver is not None:
        suite.set_pinger(receiver.name, pinger)
    return suite


def task_info(spec: TaskSpec, run: int, sim, suite) -> TaskInfo:
    """What a controller of ``spec``'s run ``run`` is told (the goals, never a pinger's position)."""
    from usv_mujoco.sensors.lidar import lidar_spec

    tolerance = spec.goal_tolerance if spec.kind == "acoustic-perception" else None
    scans = (
        spec.course(run) is not None
        or spec.track(run) is not None
        or bool(spec.sequence(run))
        or (spec.dock_world(run) is not None)
    )  # objects to see
    lidar: tuple = (lidar_spec(sim.params.sensors, spec.scenario.lidar_beams),) if scans else ()
    if spec.sequence(run) or spec.dock_world(run) is not None:  # and the cameras it asks for images
        from usv_mujoco.sensors.camera import camera_specs

        lidar = (*lidar, *camera_specs(sim.params.sensors))
    return TaskInfo(spec.kind, run, spec.goal_poses(run), spec.goals_enu(run), spec.origin, spec.clock,
                    spec.head_error, tuple(sim.thrusters.names), (*suite.specs, *lidar), tolerance)  # fmt: skip


def run_task(task: str | Path | TaskSpec, run: int = 0, controller: Callable | str | None = None,
             model: str | None = None, head_error: bool | None = None, stop=None, progress: bool = False,
             log_path: str | Path | None = None, helper=None) -> TaskOutcome:  # fmt: skip
    """Run ``task`` (a built-in name, a task file or a TaskSpec) in VRX 2023's conditions of ``run`` (0–5).

    Args:
        controller: ``f(t, readings, task)`` (module docstring), ``"module:function"``, or None: the built-in one.
        model: the vessel (a built-in name or a path); None: the task file's.
        head_error: override the task's scoring variant.
        stop / progress / log_path / helper: as :meth:`usv_mujoco.runs.prepare.Prepared.run`.
    """
    from usv_mujoco.runs.prepare import prepare

    spec = task if isinstance(task, TaskSpec) else load_task(task)
    if head_error is not None:
        spec = replace(spec, head_error=head_error)
    prepared = prepare(spec.run_scenario(run, model))
    sim = prepared.simulation
    suite = task_sensors(prepared, spec, run)
    info = task_info(spec, run, sim, suite)
    monitor, samplers, feeds, cameras = task_scoring(spec, run, prepared, info, suite)
    info = with_competitor(info, monitor, cameras)
    if controller is None:
        function, label = builtin_controller(info, sim)
    elif isinstance(controller, str):
        function, label = load_controller(controller, info)
    else:
        function, label = controller, getattr(controller, "__name__", type(controller).__name__)
    until = None if spec.kind in POSE_KINDS else monitor
    lidar = prepared.lidar_recorder()
    if lidar is not None:
        feeds = (lidar, *feeds)
    control_every = max(1, int(round(CONTROL_PERIOD / sim.dt)))
    drive = SensorDrive(function, suite, info, label, control_every, prepared.driver, until, feeds)
    prepared = replace(prepared, driver=drive, closed_loop=True, log_extras=monitor.log_extras, report=None,
                       scenario=replace(prepared.scenario, control_period=control_every * sim.dt))  # fmt: skip
    result = prepared.run(stop=stop, progress=progress, log_path=log_path, sensors=suite,
                          after_step=getattr(monitor, "observer", monitor), log_format=TASK_LOG_FORMAT, helper=helper,
                          until=until, samplers=samplers, lidar=lidar, cameras=cameras)  # fmt: skip
    told = replace(info, report=None, capture=None, report_colours=None, fire=None)  # the outcome without them
    return _outcome(spec, run, result, told, label, monitor, samplers)


def with_competitor(info: TaskInfo, monitor, cameras) -> TaskInfo:
    """``info`` with what a controller acts on the task through: the cameras' ``capture`` and the monitor's
    reports (perception's ``report``, scan-dock-deliver's ``report_colours`` and ``fire``); ``info`` itself for a
    task without cameras."""
    if cameras is None:
        return info
    return replace(info, capture=cameras.capture, **monitor.competitor())


def task_scoring(spec: TaskSpec, run: int, prepared, info: TaskInfo, suite) -> tuple[Any, tuple, tuple, Any]:
    """The task's monitor (its score every step and its end condition; its ``observer`` the step observer where
    it has one apart), the periodic samplers it needs (VRX's contact sensor, the animals' pose reports, the
    moving pinger's position to the receiver of ``suite``, the cameras asked for images), the feeds among them a
    controller reads and the cameras' recorder (perception; else None)."""
    from usv_mujoco.world.contacts import CollisionCounter

    sim = prepared.simulation
    animals, course, pinger = spec.animals_of(run), spec.course(run), spec.pinger(run)
    monitor: Any
    if spec.dock_world(run) is not None:
        from usv_mujoco.tasks.scan_dock import ScanDockMonitor

        cameras = prepared.camera_recorder()
        monitor = ScanDockMonitor(spec.dock_world(run), sim, spec.clock, CONTROL_PERIOD)
        counter = CollisionCounter(sim, monitor.keeper, monitor.collision_slot)
        return monitor, (monitor, counter, cameras), cameras.feeds(), cameras
    if spec.sequence(run):
        from usv_mujoco.tasks.perception import PerceptionMonitor

        cameras = prepared.camera_recorder()
        monitor = PerceptionMonitor(spec.sequence(run), sim, spec.clock, spec.origin, CONTROL_PERIOD)
        return monitor, (monitor, cameras), cameras.feeds(), cameras
    if spec.track(run) is not None:
        from usv_mujoco.tasks.tracking import PingerMover, TrackingMonitor

        monitor = TrackingMonitor(sim, spec.clock, spec.obstacle_penalty)
        receiver = next(s.name for s in suite.specs if s.kind == "pinger")
        mover = PingerMover(monitor, suite, receiver, spec.clock, spec.pinger_depth)
        return monitor, (CollisionCounter(sim, monitor.keeper, monitor.collision_slot), mover), (), None
    if animals:
        from usv_mujoco.tasks.wildlife import AnimalReporter, WildlifeMonitor

        monitor = WildlifeMonitor(animals, sim, spec.clock, spec.engagement_distance, spec.time_bonus)
        reporter = AnimalReporter(monitor, spec.clock, spec.origin)
        return monitor, (CollisionCounter(sim, monitor.keeper, monitor.collision_slot), reporter), (reporter,), None
    if course is not None:
        from usv_mujoco.tasks.path import PathMonitor

        monitor = PathMonitor(course, spec.clock, spec.points, spec.bonus, spec.penalty)
        return monitor, (CollisionCounter(sim, monitor.keeper, monitor.collision_slot),), (), None
    if pinger is not None:
        return AcousticMonitor(pinger, spec.goal_tolerance, spec.clock), (), (), None
    return TaskMonitor(info), (), (), None


def _outcome(spec: TaskSpec, run: int, result, info: TaskInfo, label: str, monitor, samplers) -> TaskOutcome:
    """The :class:`TaskOutcome` of a finished run scored by ``monitor``."""
    animals, course, pinger = spec.animals_of(run), spec.course(run), spec.pinger(run)
    if spec.dock_world(run) is not None:
        early = _finished_early(result, spec.clock)
        return TaskOutcome(result, info, monitor.score, 0, [], math.nan, label,
                           finish_time=finish_time(result["t"], result["task_state"]) if early else None,
                           collisions=tuple(samplers[1].times),
                           scan_dock={**monitor.outcome(), "collisions": len(samplers[1].times),
                                      "collision_times": list(samplers[1].times)})  # fmt: skip
    if spec.sequence(run):
        return TaskOutcome(result, info, monitor.score, 0, [], math.nan, label, finish_time=monitor.finish_time,
                           perception={"objects": monitor.objects_outcome(), "reports": [
                               {"t": t, "type": k, "latitude": la, "longitude": lo, "accepted": a}
                               for t, k, la, lo, a in monitor.reports]})  # fmt: skip
    if spec.track(run) is not None:
        return TaskOutcome(result, info, monitor.score, monitor.samples, [], math.nan, label,
                           collisions=tuple(samplers[0].times), track=spec.track(run))  # fmt: skip
    if animals:
        outcomes = tuple({"name": a.name, "kind": a.kind, "goal": a.goal, "done": done,
                          "state": ("never engaged", "engaged", "not engaged", "circled")[int(st[0])]}
                         for a, done, st in zip(animals, monitor.circled(), monitor.status))  # fmt: skip
        early = _finished_early(result, spec.clock)
        return TaskOutcome(result, info, monitor.score, 0, [], math.nan, label,
                           finish_time=finish_time(result["t"], result["task_state"]) if early else None,
                           collisions=tuple(samplers[0].times), animals=outcomes)  # fmt: skip
    if course is not None:
        return TaskOutcome(result, info, monitor.score, 0, [], math.nan, label,
                           finish_time=finish_time(result["t"], result["task_state"]),
                           gates=monitor.gates_crossed, collisions=tuple(samplers[0].times),
                           course=course)  # fmt: skip
    if pinger is not None:
        import numpy as np

        t = result["t"]
        samples = int(np.count_nonzero(result["task_state"] == STATES.index("running")))
        return TaskOutcome(result, info, monitor.score, samples, [], math.nan, label, pinger,
                           finish_time(t, result["task_state"]))  # fmt: skip
    score_2019 = _score_2019(result, info)
    keeper = monitor.keeper
    return TaskOutcome(result, info, keeper.score, keeper.samples, [float(m) for m in keeper.minima], score_2019,
                       label)  # fmt: skip


def _finished_early(result, clock: TaskClock) -> bool:
    """Whether the task finished before its running time ran out (the log's first ``finished`` row)."""
    done = finish_time(result["t"], result["task_state"])
    return done is not None and done < clock.end - 1e-9


def _score_2019(result, info: TaskInfo) -> float:
    """The run scored with VRX 2019's heading term, from the (every-step) log."""
    import numpy as np

    t = result["t"]
    keep = info.clock.scored(t)
    if not keep.any():
        return math.nan
    x, y, yaw = result["x"][keep], result["y"][keep], result["yaw"][keep]
    errors = np.array([pose_error_2019(x, y, yaw, g) for g in info.goals_enu])
    if info.kind == "station-keeping":
        return float(np.mean(errors[0]))
    return float(np.mean(errors.min(axis=1)))
