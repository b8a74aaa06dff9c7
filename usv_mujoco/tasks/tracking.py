"""Acoustic tracking: the moving pinger of a run, its score every physics step and the receiver kept on it.

The pinger (:class:`Track`) is VRX's ``pinger`` model: 20 kg, no collision, afloat on a 0.75 x 0.35 x 0.16 m
buoyancy box (:mod:`usv_mujoco.world.objects`), pushed round its waypoint loop by the trajectory follower
(VRX's worlds: 350 N, 1.5 N m: about 1.5 m/s); black round buoys are the obstacles. :class:`TrackingMonitor`
is the step observer of a tracking run (in Python or inside the kernel's compiled loop, through the one
definition :func:`usv_mujoco.tasks.kernels.tracking.tracking_step`); the log gains ``task_state``,
``pinger_x``, ``pinger_y`` [m] (world ENU), ``pinger_distance`` [m] (2-D), ``collisions`` and ``score`` [m].

:class:`PingerMover` is VRX's plugin telling the receiver where the pinger is: while running, from its first
step and every 0.1 s (VRX: every step, throttled to 10 Hz), the pinger's x, y with z := ``depth`` (VRX:
+2.0 m, above the water); before running the receiver listens at the pinger's start at that depth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels.tracking import K_COLLISIONS, K_FINISHED, K_SCORE, tracking_step
from usv_mujoco.tasks.scoring import STATES, TaskClock
from usv_mujoco.world.objects import Follower, WorldObject, follower_from_table

__all__ = ["PINGER_OBJECT", "PingerMover", "Track", "TrackingMonitor", "track_set"]

#: the name of the pinger among a run's objects
PINGER_OBJECT = "pinger"
#: how often the receiver is told where the pinger is [Hz]
POSITION_RATE = 10.0


@dataclass(frozen=True)
class Track:
    """A tracking run's pinger: its ``start`` (x, y) [m] world ENU, its ``follower`` (the loop and the push) and
    the ``obstacles`` (x, y) [m] (black round buoys)."""

    start: tuple[float, float]
    follower: Follower
    obstacles: tuple[tuple[float, float], ...] = ()

    def objects(self) -> tuple[WorldObject, ...]:
        """The pinger and the obstacles as objects in the water."""
        pinger = WorldObject("pinger", PINGER_OBJECT, (*self.start, 0.0), 0.0, self.follower)
        buoys = tuple(WorldObject("mb_round_buoy_black", f"obstacle_{i}", (x, y, 0.0))
                      for i, (x, y) in enumerate(self.obstacles))  # fmt: skip
        return (pinger, *buoys)


def _pair(value: Any, where: str) -> tuple[float, float]:
    if not (isinstance(value, list) and len(value) == 2 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in value)):  # fmt: skip
        raise UsvError(f"{where} must be [x, y] (finite numbers, m world ENU), got {value!r}")
    return float(value[0]), float(value[1])


def track_set(value: Any) -> tuple[tuple[int, ...], Track]:
    """(runs, track) of a ``[[task.tracks]]`` table: runs, start = [x, y], waypoints = [[x, y], ...], force [N],
    torque [N m], loop, obstacles = [[x, y], ...] (m, world ENU)."""
    keys = {"runs", "start", "waypoints", "force", "torque", "loop", "obstacles"}
    if not isinstance(value, Mapping) or not {"runs", "start", "waypoints"} <= set(value) or set(value) - keys:
        raise UsvError(f"each [[task.tracks]] needs runs, start = [x, y] and waypoints (and force, torque, loop, "
                       f"obstacles), got {value!r}")  # fmt: skip
    runs = value["runs"]
    if not isinstance(runs, list):
        raise UsvError(f"task.tracks runs must be a list, got {runs!r}")
    follower = follower_from_table(value, PINGER_OBJECT)
    assert follower is not None  # waypoints are required above
    obstacles = value.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise UsvError(f"task.tracks obstacles must be a list of [x, y] (m), got {obstacles!r}")
    return tuple(runs), Track(_pair(value["start"], "task.tracks start"), follower,
                              tuple(_pair(o, "an obstacle") for o in obstacles))  # fmt: skip


class TrackingMonitor:
    """The score of acoustic tracking (:mod:`usv_mujoco.tasks.kernels.tracking`) of the pinger object in ``sim``,
    ``penalty`` [m] per collision, on the life cycle ``clock``."""

    columns = ("task_state", "pinger_x", "pinger_y", "pinger_distance", "collisions", "score")

    def __init__(self, sim, clock: TaskClock, penalty: float = 1.0) -> None:
        from usv_mujoco.runs.log import LogExtras

        model = sim.model
        joint = int(model.body_jntadr[model.body(f"object_{PINGER_OBJECT}").id])
        #: the pinger's address in ``qpos``
        self.address = int(model.jnt_qposadr[joint])
        self._clock = clock.as_array()
        self._constants = np.array([float(self.address), penalty, float(model.nq)])
        #: [Σ e [m], samples, score (NaN before running), finished, collisions counted]
        self.keeper = np.array([0.0, 0.0, math.nan, 0.0, 0.0])
        self.probe = np.zeros(len(self.columns))
        self.probe[5] = math.nan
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
    def samples(self) -> int:
        return int(self.keeper[1])

    @property
    def task_state(self) -> str:
        return STATES[int(self.probe[0])]

    def after_step(self, sim) -> None:
        tracking_step(sim.time, sim.data.qpos, sim.qpos_address, self.address, self._clock, self._constants[1],
                      self.keeper, self.probe)  # fmt: skip

    def compiled_observer(self, sim, n_steps: int):
        if self._observer is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.tracking import tracking_observer

            self._observer = CompiledControl.over(tracking_observer.address, self._clock, self._constants,
                                                  self.keeper, self.probe)  # fmt: skip
        return self._observer

    def collect(self, sim) -> None:
        pass


class PingerMover:
    """Tells the receiver ``receiver`` of ``suite`` where the pinger (``monitor``'s) is (module docstring): a
    periodic sampler of the step loop (:class:`usv_mujoco.runs.drivers.Observed`), every 0.1 s of running, at
    the height ``depth`` [m]."""

    def __init__(self, monitor: TrackingMonitor, suite, receiver: str, clock: TaskClock, depth: float) -> None:
        from usv_mujoco.sim_time import Ticks

        self.monitor, self.suite, self.receiver, self.depth = monitor, suite, receiver, depth
        self.ticks = Ticks(clock.initial + clock.ready - 1.0 / POSITION_RATE, 1.0 / POSITION_RATE)
        self.running_until = clock.end

    def steps_to_next(self, sim) -> int:
        return self.ticks.steps_to_next(sim.time, sim.dt)

    def after_step(self, sim) -> None:
        from usv_mujoco.sim_time import TIME_SLACK

        if not self.ticks.due(sim.time) or sim.time > self.running_until + TIME_SLACK:
            return
        a = self.monitor.address
        q = sim.data.qpos
        self.suite.set_pinger(self.receiver, (float(q[a]), float(q[a + 1]), self.depth))
