"""A VRX task written down: a scenario file with a ``[task]`` table (station keeping, wayfinding, acoustic
perception).

The file is a scenario (:mod:`usv_mujoco.runs.scenario`: spawn pose, time step,
vessel...) plus::

    [task]
    kind = "station-keeping"        # or "wayfinding"
    head_error = true               # VRX's default scoring (usv_mujoco/tasks/scoring.py)
    initial = 10.0                  # life-cycle durations [s]
    ready = 10.0
    running = 300.0
    origin = { latitude = -33.724223, longitude = 150.679736, altitude = 0.0 }
    [[task.goals]]                  # the goal poses of some runs
    runs = [0, 1, 2]
    poses = [{ latitude = ..., longitude = ..., heading = 0.5 }]   # [deg], [deg], [rad] ENU

Goals are WGS-84 latitude/longitude, as VRX gives them to competitors, and
become world ENU around ``origin`` (:func:`usv_mujoco.sensors.geodesy.to_enu`). A
run's scenario (:meth:`TaskSpec.run_scenario`) takes the environment of VRX
2023's run N (:func:`usv_mujoco.tasks.scoring.competition_environment`), the
whole life cycle as its duration, sensors on and every step logged.

Acoustic perception has no goals: a pinger per run, in world ENU as VRX's worlds place it (the competitor is
not told where: it listens), and the distance that finishes the task::

    [task]
    kind = "acoustic-perception"
    goal_tolerance = 3.0            # [m], 3-D, base_link's origin to the pinger
    [[task.pingers]]
    runs = [0]
    position = [-560.0, 185.0, -2.0]    # [m] world ENU

Wildlife encounter has animals per run (:class:`usv_mujoco.tasks.wildlife.Animal`: their kind, name, goal,
start, waypoint loop and push), VRX's engagement distance and time bonus::

    [task]
    kind = "wildlife"
    engagement_distance = 10.0      # [m]
    time_bonus = 30.0               # [s] per animal avoided or circled
    [[task.animals]]
    runs = [0]
    animals = [{ kind = "crocodile", name = "crocodile", goal = "avoid", x = -520.0, y = 180.0,
                 waypoints = [[-523.0, 179.0], [-520.0, 180.0]], force = 18.0, torque = 1.5 }]

Acoustic tracking has a moving pinger per run (:class:`usv_mujoco.tasks.tracking.Track`: its start, waypoint
loop and push, the obstacles), the height the receiver hears it at and VRX's collision penalty::

    [task]
    kind = "acoustic-tracking"
    pinger_depth = 2.0              # [m] z of the pinger the receiver hears (VRX: above the water)
    obstacle_penalty = 1.0          # [m] added to the mean distance per collision
    [[task.tracks]]
    runs = [0]
    start = [-525.0, 167.0]
    waypoints = [[-526.0, 170.0], [-530.0, 210.0], [-502.0, 201.0]]
    force = 350.0
    torque = 1.5
    obstacles = [[-527.0, 200.0], [-523.0, 180.0]]

Perception has an object sequence per run (:class:`usv_mujoco.tasks.perception.Sighting`: each object's
type, name, time after running starts and pose relative to the vessel)::

    [task]
    kind = "perception"
    [[task.sequences]]
    runs = [0]
    objects = [{ type = "mb_marker_buoy_red", name = "red_0", time = 5.0, x = 7.8, y = 2.1 }]

Scan-dock-deliver has a light buoy and a dock per run (:class:`usv_mujoco.tasks.scan_dock.DockWorld`)::

    [task]
    kind = "scan-dock-deliver"
    [[task.docks]]
    runs = [0]
    light = { x = -532.0, y = 175.0, z = 0.32, colours = ["red", "green", "yellow"] }
    dock = { x = -480.0, y = 190.0, yaw = 1.0 }
    bays = ["red_rectangle", "blue_triangle", "yellow_circle"]
    correct = 1

Shipped tasks: ``station-keeping``, ``wayfinding``, ``acoustic-perception``, ``follow-path``, ``wildlife``,
``acoustic-tracking``, ``perception`` and ``scan-dock-deliver`` (``usv_mujoco/tasks/task_files``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

from usv_mujoco.errors import UsvError
from usv_mujoco.io.toml_file import read_toml
from usv_mujoco.runs.scenario import Scenario, VesselSpec
from usv_mujoco.sensors.geodesy import VRX_ORIGIN, Geodetic, to_enu
from usv_mujoco.tasks.course import Course, course_from_dict
from usv_mujoco.tasks.scoring import TaskClock, competition_environment

__all__ = ["BUILTIN_TASKS", "TASK_DIR", "GoalPose", "TaskSpec", "load_task"]

TASK_DIR = Path(__file__).resolve().parent / "task_files"
BUILTIN_TASKS = ("station-keeping", "wayfinding", "acoustic-perception", "follow-path", "wildlife",
                 "acoustic-tracking", "perception", "scan-dock-deliver")  # fmt: skip
KINDS = BUILTIN_TASKS
#: the kinds scored on goal poses (the others place something to find)
POSE_KINDS = ("station-keeping", "wayfinding")
#: the kinds that place per run what is to be found (acoustic perception's pingers apart), and the words of their
#: errors: the TaskSpec field holding it, what a task without it lacks, what the kind has, the runs' sets, the keys
#: of its file table
PLACED = {
    "follow-path": ("courses", "courses", "courses", "courses", "runs, pose and gates"),
    "wildlife": ("animals", "animals", "animals", "animal sets", "runs and animals"),
    "acoustic-tracking": ("tracks", "moving pinger", "tracks (a moving pinger)", "tracks", "runs, start and waypoints"),
    "perception": ("sequences", "object sequence", "object sequences", "sequences", "runs and objects"),
    "scan-dock-deliver": ("docks", "dock", "docks (a light buoy and a dock)", "docks",
                          "runs, light, dock, bays and correct"),
}  # fmt: skip
RUNS = range(6)


class GoalPose(NamedTuple):
    """A goal as VRX gives it: WGS-84 ``latitude``, ``longitude`` [deg] and ``heading`` [rad] (ENU, CCW from east)."""

    latitude: float
    longitude: float
    heading: float

    def enu(self, origin: Geodetic) -> tuple[float, float, float]:
        """(x, y [m] world ENU around ``origin``, heading [rad])."""
        x, y, _ = to_enu(self.latitude, self.longitude, origin.altitude, origin)
        return float(x), float(y), self.heading


@dataclass(frozen=True)
class TaskSpec:
    """A task (module docstring): its ``kind``, the base ``scenario``, the life ``clock``, the scoring and goals.

    Attributes:
        goals: (runs, poses) pairs: the goal poses of each listed run (station keeping, wayfinding).
        pingers: (runs, position) pairs: the pinger of each listed run, world ENU [m] (acoustic perception).
        goal_tolerance: the distance to the pinger that finishes acoustic perception [m].
        courses: (runs, course) pairs: the course of each listed run (follow the path:
            :class:`~usv_mujoco.tasks.course.Course`); points, bonus, penalty: VRX's P, B, C.
        animals: (runs, animals) pairs: the animals of each listed run (wildlife:
            :class:`~usv_mujoco.tasks.wildlife.Animal`); engagement_distance [m], time_bonus [s]: VRX's r, b.
        tracks: (runs, track) pairs: the moving pinger of each listed run (acoustic tracking:
            :class:`~usv_mujoco.tasks.tracking.Track`); pinger_depth [m]: its z as the receiver hears it;
            obstacle_penalty: VRX's p per collision.
    """

    name: str
    kind: str
    scenario: Scenario
    clock: TaskClock = TaskClock()
    head_error: bool = True
    origin: Geodetic = VRX_ORIGIN
    goals: tuple[tuple[tuple[int, ...], tuple[GoalPose, ...]], ...] = ()
    pingers: tuple[tuple[tuple[int, ...], tuple[float, float, float]], ...] = ()
    goal_tolerance: float = 3.0
    courses: tuple[tuple[tuple[int, ...], Course], ...] = ()
    points: float = 10.0
    bonus: float = 1.0
    penalty: float = 3.0
    animals: tuple[tuple[tuple[int, ...], tuple[Any, ...]], ...] = ()
    engagement_distance: float = 10.0
    time_bonus: float = 30.0
    tracks: tuple[tuple[tuple[int, ...], Any], ...] = ()
    pinger_depth: float = 2.0
    obstacle_penalty: float = 1.0
    sequences: tuple[tuple[tuple[int, ...], tuple[Any, ...]], ...] = ()
    docks: tuple[tuple[tuple[int, ...], Any], ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise UsvError(f"task.kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if not isinstance(self.head_error, bool):
            raise UsvError(f"task.head_error must be true or false, got {self.head_error!r}")
        for owner, (field, absent, _, _, _) in PLACED.items():
            if getattr(self, field) and self.kind != owner:
                raise UsvError(f"task.{field}: {self.kind} has no {absent} ({owner} has)")
        if self.kind in POSE_KINDS:
            if self.pingers:
                raise UsvError(f"task.pingers: {self.kind} has goals, not pingers")
            for runs, poses in self.goals:
                if not poses:
                    raise UsvError(f"task.goals for runs {list(runs)}: no poses")
                if self.kind == "station-keeping" and len(poses) != 1:
                    raise UsvError(f"task.goals for runs {list(runs)}: station keeping has one goal, got "
                                   f"{len(poses)}")  # fmt: skip
            _check_runs(self.goals, "task.goals", "goal sets", "no goals given (a [[task.goals]] table with runs and "
                        "poses)")  # fmt: skip
        elif self.kind in PLACED:
            field, _, has, sets, table = PLACED[self.kind]
            if self.goals or self.pingers:
                raise UsvError(f"task: {self.kind} has {has}, not goals or pingers")
            _check_runs(getattr(self, field), f"task.{field}", sets, f"no {field} given (a [[task.{field}]] table "
                        f"with {table})")  # fmt: skip
            for runs, animals in self.animals:
                names = [a.name for a in animals]
                if not animals or len(set(names)) != len(names):
                    raise UsvError(f"task.animals for runs {list(runs)}: one or more animals, each its own name, got "
                                   f"{names}")  # fmt: skip
        else:
            if self.goals:
                raise UsvError(f"task.goals: {self.kind} has pingers, not goals")
            _check_runs(self.pingers, "task.pingers", "pingers", "no pingers given (a [[task.pingers]] table with "
                        "runs and position)")  # fmt: skip
            if not (isinstance(self.goal_tolerance, (int, float)) and math.isfinite(self.goal_tolerance)
                    and self.goal_tolerance > 0):  # fmt: skip
                raise UsvError(f"task.goal_tolerance must be a distance > 0 m, got {self.goal_tolerance!r}")

    def runs(self) -> tuple[int, ...]:
        """The runs that have goals (or pingers)."""
        sets = (*self.goals, *self.pingers, *self.courses, *self.animals, *self.tracks, *self.sequences, *self.docks)
        return tuple(sorted(r for runs, _ in sets for r in runs))

    def check_run(self, run: int) -> None:
        """Raise a UsvError naming the runs there are when ``run`` is not one of them."""
        if run not in self.runs():
            what = {
                "follow-path": "course",
                "acoustic-perception": "pinger",
                "wildlife": "animals",
                "scan-dock-deliver": "dock",
            }.get(self.kind, "goals")
            raise UsvError(f"task {self.name} has no {what} for run {run!r}; it has runs {list(self.runs())}")

    def goal_poses(self, run: int) -> tuple[GoalPose, ...]:
        """The goals of ``run`` as given (latitude/longitude/heading); none for a task without goals."""
        self.check_run(run)
        for runs, poses in self.goals:
            if run in runs:
                return poses
        return ()

    def course(self, run: int) -> Course | None:
        """The course of ``run`` (None: a task without one)."""
        self.check_run(run)
        return next((course for runs, course in self.courses if run in runs), None)

    def animals_of(self, run: int) -> tuple:
        """The animals of ``run`` (none for a task without animals)."""
        self.check_run(run)
        return next((animals for runs, animals in self.animals if run in runs), ())

    def sequence(self, run: int) -> tuple:
        """The object sequence of ``run`` (none for a task without one)."""
        self.check_run(run)
        return next((sightings for runs, sightings in self.sequences if run in runs), ())

    def dock_world(self, run: int):
        """The light buoy and dock of ``run`` (a :class:`~usv_mujoco.tasks.scan_dock.DockWorld`; None: a task
        without)."""
        self.check_run(run)
        return next((world for runs, world in self.docks if run in runs), None)

    def track(self, run: int):
        """The moving pinger of ``run`` (a :class:`~usv_mujoco.tasks.tracking.Track`; None: a task without one)."""
        self.check_run(run)
        return next((track for runs, track in self.tracks if run in runs), None)

    def pinger(self, run: int) -> tuple[float, float, float] | None:
        """The pinger of ``run``, world ENU [m] (a moving one's start, at ``pinger_depth``; None: a task without
        one)."""
        self.check_run(run)
        track = self.track(run)
        if track is not None:
            return track.start[0], track.start[1], self.pinger_depth
        return next((position for runs, position in self.pingers if run in runs), None)

    def goals_enu(self, run: int) -> tuple[tuple[float, float, float], ...]:
        """The goals of ``run`` in world ENU: (x [m], y [m], heading [rad])."""
        return tuple(g.enu(self.origin) for g in self.goal_poses(run))

    def run_scenario(self, run: int, model: str | None = None) -> Scenario:
        """The scenario of ``run`` (0–5): VRX 2023's environment, the life cycle as duration, sensors on,
        every step logged; ``model`` replaces the vessel (a built-in name or a path)."""
        self.check_run(run)  # a run without goals (or pinger) is refused before anything runs
        sc = self.scenario_base(model)
        course = self.course(run)
        if course is not None:  # its buoys in the water, the lidar to see them
            sc = replace(sc, objects=course.objects(), lidar=True)
        animals = self.animals_of(run)
        if animals:
            sc = replace(sc, objects=tuple(a.world_object() for a in animals))
        track = self.track(run)
        if track is not None:  # the pinger and its obstacles, the lidar to see the obstacles
            sc = replace(sc, objects=track.objects(), lidar=True)
        sequence = self.sequence(run)
        if sequence:  # the objects parked, the lidar and the cameras (when asked) to see them
            from usv_mujoco.tasks.perception import sighting_objects

            sc = replace(sc, objects=sighting_objects(sequence), lidar=True, camera_trigger=True)
        world = self.dock_world(run)
        if world is not None:  # the light, the dock and the projectile; the lidar and the cameras to see them
            sc = replace(sc, objects=world.objects(), lidar=True, camera_trigger=True)
        return replace(sc, name=f"{self.name} run {run}", environment=competition_environment(self.kind, run))

    def scenario_base(self, model: str | None = None) -> Scenario:
        sc = self.scenario
        vessel = sc.vessel if model is None else VesselSpec(model=model)
        return replace(sc, vessel=vessel, duration=self.clock.end, sensors=True, log_every=1)


def load_task(source: str | Path) -> TaskSpec:
    """A task by built-in name (:data:`BUILTIN_TASKS`) or from a TOML file; errors name the file and field."""
    path = TASK_DIR / f"{source}.toml" if str(source) in BUILTIN_TASKS else Path(source)
    if str(source) not in BUILTIN_TASKS and not path.suffix:
        raise UsvError(f"unknown task {source!r}; built-in: {', '.join(BUILTIN_TASKS)}, or a .toml task file")
    data = read_toml(path, "task file")
    try:
        return task_from_dict(data)
    except UsvError as exc:
        raise UsvError(f"{path}: {exc}") from None


_TASK_KEYS = ("kind", "head_error", "initial", "ready", "running", "origin", "goals", "pingers", "goal_tolerance",
              "courses", "points", "bonus", "penalty", "animals", "engagement_distance", "time_bonus", "tracks",
              "pinger_depth", "obstacle_penalty", "sequences", "docks")  # fmt: skip


def task_from_dict(data: Mapping[str, Any]) -> TaskSpec:
    """The task of a nested dict (the TOML layout)."""
    data = dict(data)
    table = data.pop("task", None)
    if not isinstance(table, Mapping):
        raise UsvError("a task file needs a [task] table (kind, goals, ...)")
    unknown = sorted(set(table) - set(_TASK_KEYS))
    if unknown:
        raise UsvError(f"task: unknown key(s) {', '.join(unknown)}; valid: {', '.join(_TASK_KEYS)}")
    if "duration" in data:
        raise UsvError("duration: a task's duration is its life cycle (task.initial + ready + running)")
    scenario = Scenario.from_dict({**data, "duration": 1.0})
    clock_values = {k: table[k] for k in ("initial", "ready", "running") if k in table}
    clock = TaskClock(**clock_values)
    origin = _origin(table.get("origin"))
    goals = tuple(_goal_set(g) for g in _list(table.get("goals", []), "task.goals"))
    pingers = tuple(_pinger(p) for p in _list(table.get("pingers", []), "task.pingers"))
    tolerance = _number(table.get("goal_tolerance", 3.0), "task.goal_tolerance", 0.0)
    courses = tuple(course_from_dict(c) for c in _list(table.get("courses", []), "task.courses"))
    bounds = {
        "points": (0.0, 1000.0),
        "bonus": (0.0, 1000.0),
        "penalty": (0.0, 1000.0),
        "time_bonus": (0.0, 1000.0),
        "engagement_distance": (0.1, 1000.0),
        "obstacle_penalty": (0.0, 1000.0),
        "pinger_depth": (-100.0, 100.0),
    }
    constants = {k: _number(table[k], f"task.{k}", *bounds[k]) for k in bounds if k in table}
    from usv_mujoco.tasks.tracking import track_set
    from usv_mujoco.tasks.wildlife import animal_set

    animals = tuple(animal_set(a) for a in _list(table.get("animals", []), "task.animals"))
    tracks = tuple(track_set(t) for t in _list(table.get("tracks", []), "task.tracks"))
    from usv_mujoco.tasks.perception import sequence_set

    sequences = tuple(sequence_set(q) for q in _list(table.get("sequences", []), "task.sequences"))
    from usv_mujoco.tasks.scan_dock import dock_world_set

    docks = tuple(dock_world_set(d) for d in _list(table.get("docks", []), "task.docks"))
    return TaskSpec(name=scenario.name or str(table.get("kind")), kind=table.get("kind", ""), scenario=scenario,
                    clock=clock, head_error=table.get("head_error", True), origin=origin, goals=goals,
                    pingers=pingers, goal_tolerance=tolerance, courses=courses, animals=animals, tracks=tracks,
                    sequences=sequences, docks=docks, **constants)  # fmt: skip


def _check_runs(sets, where: str, what: str, empty: str) -> None:
    """Every run of the (runs, value) ``sets`` an integer in 0..5, listed once; at least one (else ``empty``)."""
    seen: set[int] = set()
    for runs, _ in sets:
        for run in runs:
            if isinstance(run, bool) or not isinstance(run, int) or run not in RUNS:
                raise UsvError(f"{where} runs must be integers in [0, 5], got {run!r}")
            if run in seen:
                raise UsvError(f"{where}: run {run} has two {what}")
            seen.add(run)
    if not seen:
        raise UsvError(f"{where}: {empty}")


def _list(value: Any, where: str) -> list:
    if not isinstance(value, list):
        raise UsvError(f"{where} must be a list, got {value!r}")
    return value


def _number(value: Any, where: str, low: float = -math.inf, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise UsvError(f"{where} must be a finite number, got {value!r}")
    if not low <= value <= high:
        raise UsvError(f"{where} must be in [{low:g}, {high:g}], got {value!r}")
    return float(value)


def _origin(value: Any) -> Geodetic:
    if value is None:
        return VRX_ORIGIN
    if not isinstance(value, Mapping) or not {"latitude", "longitude"} <= set(value) or set(value) - {
        "latitude", "longitude", "altitude"}:  # fmt: skip
        raise UsvError(f"task.origin must be {{ latitude = ..., longitude = ..., altitude = ... }}, got {value!r}")
    return Geodetic(_number(value["latitude"], "task.origin.latitude", -90, 90),
                    _number(value["longitude"], "task.origin.longitude", -180, 360),
                    _number(value.get("altitude", 0.0), "task.origin.altitude"))  # fmt: skip


def _pinger(value: Any) -> tuple[tuple[int, ...], tuple[float, float, float]]:
    if not isinstance(value, Mapping) or set(value) != {"runs", "position"}:
        raise UsvError(f"each [[task.pingers]] needs runs = [...] and position = [x, y, z] (m, world ENU), got "
                       f"{value!r}")  # fmt: skip
    runs = tuple(_list(value["runs"], "task.pingers runs"))
    position = _list(value["position"], "task.pingers position")
    if len(position) != 3:
        raise UsvError(f"task.pingers position must be [x, y, z] (m, world ENU), got {position!r}")
    x, y, z = (_number(c, "task.pingers position") for c in position)
    return runs, (x, y, z)


def _goal_set(value: Any) -> tuple[tuple[int, ...], tuple[GoalPose, ...]]:
    if not isinstance(value, Mapping) or set(value) != {"runs", "poses"}:
        raise UsvError(f"each [[task.goals]] needs runs = [...] and poses = [...], got {value!r}")
    runs = tuple(_list(value["runs"], "task.goals runs"))
    poses = []
    for p in _list(value["poses"], "task.goals poses"):
        if not isinstance(p, Mapping) or set(p) != {"latitude", "longitude", "heading"}:
            raise UsvError(f"a goal pose is {{ latitude = ..., longitude = ..., heading = ... }}, got {p!r}")
        poses.append(GoalPose(_number(p["latitude"], "goal latitude", -90, 90),
                              _number(p["longitude"], "goal longitude", -180, 360),
                              _number(p["heading"], "goal heading [rad]", -2 * math.pi, 2 * math.pi)))  # fmt: skip
    return runs, tuple(poses)
