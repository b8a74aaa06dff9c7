"""Wildlife encounter: the animals of a run, its score every physics step and the animals' pose reports.

The animals (:class:`Animal`) float and swim their waypoint loops (:mod:`usv_mujoco.world.objects`: a
crocodile, a platypus or a turtle with VRX's buoyancy, drag and trajectory follower). :class:`WildlifeMonitor`
is the step observer of a wildlife run (in Python or inside the kernel's compiled loop, through the one
definition :func:`usv_mujoco.tasks.kernels.wildlife.wildlife_step`) and its end condition; the log gains
``task_state``, ``score`` [s], ``collisions`` and per animal ``<name>_x``, ``_y``, ``_z`` [m] (world ENU, its
origin), ``_state`` (0 never engaged, 1 engaged, 2 not engaged, 3 circled) and ``_gates`` (its gate count).

:class:`AnimalReporter` is what VRX publishes on ``/vrx/wildlife/animal{i}/pose``: while running, from its
first step and then every second, each animal's WGS-84 latitude and longitude [deg], altitude [m] and world
orientation, its type named by its goal (avoid: ``crocodile``, clockwise: ``platypus``, counter-clockwise:
``turtle``), in VRX's order. A controller reads the latest as ``readings["animals"]`` (:class:`AnimalReport`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels.wildlife import (
    AVOID,
    CLOCKWISE,
    COUNTER_CLOCKWISE,
    GATES,
    K_COLLISIONS,
    K_FINISHED,
    K_SCORE,
    PROBE_HEAD,
    PROBE_PER_ANIMAL,
    virtual_gates,
    wildlife_step,
)
from usv_mujoco.tasks.scoring import STATES, TaskClock
from usv_mujoco.world.objects import Buoyancy, Follower, WorldObject

__all__ = ["GOALS", "Animal", "AnimalPose", "AnimalReport", "AnimalReporter", "WildlifeMonitor"]

#: VRX's goals, by name, and the type its pose reports give an animal of each goal
GOALS = {"avoid": AVOID, "circumnavigate_clockwise": CLOCKWISE, "circumnavigate_counterclockwise": COUNTER_CLOCKWISE}
REPORTED_TYPE = {AVOID: "crocodile", CLOCKWISE: "platypus", COUNTER_CLOCKWISE: "turtle"}
#: the animals' kinds
ANIMAL_KINDS = ("crocodile", "platypus", "turtle")
#: VRX's pose report rate [Hz]
REPORT_RATE = 1.0


@dataclass(frozen=True)
class Animal:
    """An animal of a wildlife run: its ``kind`` (crocodile, platypus, turtle), ``name``, ``goal`` (a
    :data:`GOALS` name), start ``position`` (x, y) [m] world ENU, ``follower`` (its waypoint loop) and, where
    the world gives it another than its kind's, its ``buoyancy``."""

    kind: str
    name: str
    goal: str
    position: tuple[float, float]
    follower: Follower
    buoyancy: Buoyancy | None = None

    def __post_init__(self) -> None:
        if self.kind not in ANIMAL_KINDS:
            raise UsvError(f"animal {self.name!r}: kind must be one of {', '.join(ANIMAL_KINDS)}, got {self.kind!r}")
        if self.goal not in GOALS:
            raise UsvError(f"animal {self.name!r}: goal must be one of {', '.join(GOALS)}, got {self.goal!r}")

    def world_object(self) -> WorldObject:
        """The animal as an object in the water."""
        return WorldObject(self.kind, self.name, (*self.position, 0.0), 0.0, self.follower, self.buoyancy)


class WildlifeMonitor:
    """The score of wildlife encounter (:mod:`usv_mujoco.tasks.kernels.wildlife`) of ``animals`` in ``sim``,
    engaged within ``radius`` [m], ``bonus`` [s] per animal avoided or circled, on the life cycle ``clock``."""

    def __init__(self, animals, sim, clock: TaskClock, radius: float = 10.0, bonus: float = 30.0) -> None:
        from usv_mujoco.runs.log import LogExtras

        self.animals = tuple(animals)
        model = sim.model
        joints = [int(model.body_jntadr[model.body(f"object_{a.name}").id]) for a in self.animals]
        self.addresses = np.array([model.jnt_qposadr[j] for j in joints], dtype=np.int64)
        self.goals = np.array([GOALS[a.goal] for a in self.animals], dtype=float)
        self.gates = virtual_gates(radius)
        self._clock = clock.as_array()
        self._constants = np.array([radius, bonus, float(model.nq)])
        #: per animal: state, gate count, its 8 gates' states
        self.status = np.zeros((len(self.animals), 2 + GATES))
        #: [score (NaN before running), finished, collisions counted, collisions seen]
        self.keeper = np.array([math.nan, 0.0, 0.0, 0.0])
        self.probe = np.zeros(PROBE_HEAD + PROBE_PER_ANIMAL * len(self.animals))
        self.probe[1] = math.nan
        names = [f"{a.name}_{c}" for a in self.animals for c in ("x", "y", "z", "state", "gates")]
        self.columns = ("task_state", "score", "collisions", *names)
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        self._observer: Any = None

    #: where the collision counter writes its count
    collision_slot = K_COLLISIONS

    @property
    def finished(self) -> bool:
        return self.keeper[K_FINISHED] != 0.0

    @property
    def score(self) -> float:
        return float(self.keeper[K_SCORE])

    @property
    def task_state(self) -> str:
        return STATES[int(self.probe[0])]

    def circled(self) -> list[bool]:
        """Per animal: whether it was circled (the animals to avoid: whether it was never engaged)."""
        from usv_mujoco.tasks.kernels.wildlife import CIRCLED, NEVER_ENGAGED

        return [bool(s[0] == (NEVER_ENGAGED if g == AVOID else CIRCLED)) for s, g in zip(self.status, self.goals)]

    def after_step(self, sim) -> None:
        c = self._constants
        wildlife_step(sim.time, sim.data.qpos, sim.qpos_address, self._clock, self.addresses, self.goals, self.gates,
                      c[0], c[1], self.status, self.keeper, self.probe)  # fmt: skip

    def compiled_observer(self, sim, n_steps: int):
        if self._observer is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.wildlife import wildlife_observer

            self._observer = CompiledControl.over(wildlife_observer.address, self._clock, self.addresses,
                                                  len(self.addresses), self.goals, self.gates, self._constants,
                                                  self.status, self.keeper, self.probe)  # fmt: skip
        return self._observer

    def collect(self, sim) -> None:
        pass


class AnimalPose(NamedTuple):
    """One animal in a pose report: its ``order`` (VRX's: its topic's number), ``type`` (crocodile, platypus,
    turtle: by its goal), WGS-84 ``latitude``, ``longitude`` [deg], ``altitude`` [m] and world ``orientation``
    (x, y, z, w)."""

    order: int
    type: str
    latitude: float
    longitude: float
    altitude: float
    orientation: tuple[float, float, float, float]


class AnimalReport(NamedTuple):
    """The animals' poses at time ``t`` [s] (``name`` "animals", ``kind`` "animals")."""

    t: float
    name: str
    kind: str
    animals: tuple[AnimalPose, ...]


class AnimalReporter:
    """VRX's animal pose reports (module docstring) of ``monitor``'s animals around the geodetic ``origin``: a
    periodic sampler of the step loop (:class:`usv_mujoco.runs.drivers.Observed`), every second of running."""

    def __init__(self, monitor: WildlifeMonitor, clock: TaskClock, origin) -> None:
        from usv_mujoco.sim_time import Ticks

        self.monitor, self.origin = monitor, origin
        self.ticks = Ticks(clock.initial + clock.ready - 1.0 / REPORT_RATE, 1.0 / REPORT_RATE)
        self.running_until = clock.end
        self.reports: list[AnimalReport] = []

    def steps_to_next(self, sim) -> int:
        return self.ticks.steps_to_next(sim.time, sim.dt)

    def after_step(self, sim) -> None:
        from usv_mujoco.sensors.geodesy import to_geodetic
        from usv_mujoco.sim_time import TIME_SLACK

        if not self.ticks.due(sim.time) or sim.time >= self.running_until - TIME_SLACK:
            return
        q = sim.data.qpos
        poses = []
        for i, (a, goal) in enumerate(zip(self.monitor.addresses, self.monitor.goals)):
            lat, lon, alt = to_geodetic(float(q[a]), float(q[a + 1]), float(q[a + 2]), self.origin)
            w, x, y, z = (float(c) for c in q[a + 3 : a + 7])
            poses.append(AnimalPose(i, REPORTED_TYPE[int(goal)], float(lat), float(lon), float(alt), (x, y, z, w)))
        self.reports.append(AnimalReport(float(sim.time), "animals", "animals", tuple(poses)))

    def latest(self) -> AnimalReport | None:
        """The last report (None before the first)."""
        return self.reports[-1] if self.reports else None


_ANIMAL_KEYS = ("kind", "name", "goal", "x", "y", "waypoints", "force", "torque", "loop", "buoyancy")


def animal_set(value: Any) -> tuple[tuple[int, ...], tuple[Animal, ...]]:
    """(runs, animals) of a ``[[task.animals]]`` table: runs = [...], animals = [{ kind, name, goal, x, y,
    waypoints = [[x, y], ...], force [N], torque [N m], loop (default true), buoyancy (default the kind's:
    :func:`usv_mujoco.world.objects.buoyancy_from_table`) }, ...]."""
    from collections.abc import Mapping

    from usv_mujoco.world.objects import buoyancy_from_table, follower_from_table

    if not isinstance(value, Mapping) or set(value) != {"runs", "animals"}:
        raise UsvError(f"each [[task.animals]] needs runs = [...] and animals = [...], got {value!r}")
    runs, animals = value["runs"], value["animals"]
    if not isinstance(runs, list) or not isinstance(animals, list):
        raise UsvError(f"task.animals runs and animals must be lists, got {runs!r} and {animals!r}")
    out = []
    for a in animals:
        if not isinstance(a, Mapping) or not {"kind", "name", "goal", "x", "y", "waypoints"} <= set(a):
            raise UsvError(f"an animal needs kind, name, goal, x, y and waypoints, got {a!r}")
        unknown = sorted(set(a) - set(_ANIMAL_KEYS))
        if unknown:
            raise UsvError(
                f"animal {a['name']!r}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(_ANIMAL_KEYS)}"
            )
        follower = follower_from_table(a, str(a["name"]))
        assert follower is not None  # waypoints are required above
        x, y = a["x"], a["y"]
        if not all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in (x, y)):
            raise UsvError(f"animal {a['name']!r}: x and y must be finite numbers (m), got {x!r}, {y!r}")
        buoyancy = buoyancy_from_table(a["buoyancy"], str(a["name"])) if "buoyancy" in a else None
        out.append(Animal(a["kind"], str(a["name"]), a["goal"], (float(x), float(y)), follower, buoyancy))
    return tuple(runs), tuple(out)
