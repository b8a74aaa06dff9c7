"""Perception: objects shown to the tethered vessel one batch at a time, the landmarks it reports, VRX's score.

A run's object sequence (:class:`Sighting`: VRX's ``<object_sequence>``) is a list of objects in the water,
each parked far away (:data:`PARKING`) until its time: ``time`` s after running starts it is placed at its
pose relative to the vessel (base_link's position and yaw only; at the waterline: VRX drops it from the pose's
height and it floats there) and stays ``duration`` s (5), then goes back. The vessel is not released (VRX's
perception worlds tether it): it gets no thrust.

The competitor reports a landmark by its type (a catalogue kind, e.g. ``mb_marker_buoy_red``) and WGS-84
latitude, longitude (VRX's ``/vrx/perception/landmark``): ``task.report(type, latitude, longitude)`` from a
controller. :class:`PerceptionMonitor` scores as VRX's ``PerceptionScoringPlugin`` does, at every control
period while running (VRX: every step; here at the period's end, where a controller's reports arrive):

1. an object whose time has passed (elapsed > t_i, within its duration) is shown: the attempt balance +1;
   one past t_i + d goes back: the balance −1 (not below 0), its error added to the score;
2. when every object has gone back, the score is the mean error and the task finishes;
3. then each report: with the balance at 0 it is dropped (and the rest of the batch with it); else the
   balance −1 and every shown object of the reported type takes err := min(2, err, e), e the 2-D distance [m]
   from the report (in world ENU) to it; an object's error starts at 10.

Lower is better: an object reported with the right type scores at most 2 however far off, one never reported
10. The log's ``task_state``, ``score`` and ``balance``; task.json every object's placement and error and
every report (accepted or dropped).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.scoring import STATES, TaskClock
from usv_mujoco.world.objects import CATALOGUE, WorldObject

__all__ = ["PARKING", "PerceptionMonitor", "Sighting", "sequence_set"]

#: where an object waits, world ENU [m] (VRX: (−200, 100 ... 132, 1)): the i-th at (x, y0 + dy i)
PARKING = (-200.0, 100.0, 2.0)
#: VRX's error of an object never reported, and the most a report of its type leaves [m]
UNREPORTED, REPORTED_CAP = 10.0, 2.0


@dataclass(frozen=True)
class Sighting:
    """One object of a perception run: its catalogue ``type``, ``name``, ``time`` [s] after running starts,
    ``duration`` [s], and its ``offset`` (x, y) [m] and ``yaw`` [rad] relative to the vessel (yaw only)."""

    type: str
    name: str
    time: float
    offset: tuple[float, float]
    yaw: float = 0.0
    duration: float = 5.0

    def __post_init__(self) -> None:
        if self.type not in CATALOGUE or CATALOGUE[self.type].buoyancy is not None:
            fixed = ", ".join(k for k, v in CATALOGUE.items() if v.buoyancy is None)
            raise UsvError(f"perception object {self.name!r}: type must be one of {fixed}, got {self.type!r}")
        if not (math.isfinite(self.time) and self.time >= 0 and math.isfinite(self.duration) and self.duration > 0):
            raise UsvError(f"perception object {self.name!r}: time >= 0 and duration > 0 [s], got {self.time!r}, "
                           f"{self.duration!r}")  # fmt: skip


def sequence_set(value: Any) -> tuple[tuple[int, ...], tuple[Sighting, ...]]:
    """(runs, sightings) of a ``[[task.sequences]]`` table: runs, objects = [{ type, name, time, x, y,
    yaw_deg, duration }, ...] (x, y [m] relative to the vessel, its bow and port)."""
    if not isinstance(value, Mapping) or set(value) != {"runs", "objects"} or not isinstance(value["objects"], list):
        raise UsvError(f"each [[task.sequences]] needs runs = [...] and objects = [...], got {value!r}")
    keys = {"type", "name", "time", "x", "y", "yaw_deg", "duration"}
    out = []
    for o in value["objects"]:
        if not isinstance(o, Mapping) or not {"type", "name", "time", "x", "y"} <= set(o) or set(o) - keys:
            raise UsvError(f"a perception object is {{ type, name, time, x, y (and yaw_deg, duration) }}, got {o!r}")
        numbers = [o[k] for k in ("time", "x", "y")] + [o.get("yaw_deg", 0.0), o.get("duration", 5.0)]
        if not all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in numbers):
            raise UsvError(f"perception object {o['name']!r}: time, x, y, yaw_deg, duration must be finite numbers")
        out.append(Sighting(str(o["type"]), str(o["name"]), float(o["time"]), (float(o["x"]), float(o["y"])),
                            math.radians(o.get("yaw_deg", 0.0)), float(o.get("duration", 5.0))))  # fmt: skip
    return tuple(value["runs"]), tuple(out)


def sighting_objects(sightings) -> tuple[WorldObject, ...]:
    """The objects of a sequence, movable and parked (module docstring), named ``<i>_<name>``."""
    x0, y0, dy = PARKING
    return tuple(WorldObject(s.type, f"{i}_{s.name}", (x0, y0 + dy * i, 0.0), 0.0, movable=True)
                 for i, s in enumerate(sightings))  # fmt: skip


class StateObserver:
    """The task state of every step into ``probe[0]`` (finished once ``finished[0]`` is set), in Python or
    compiled (:func:`usv_mujoco.tasks.kernels.score.state_step`)."""

    def __init__(self, clock: np.ndarray, finished: np.ndarray, probe: np.ndarray) -> None:
        self.clock, self.finished, self.probe = clock, finished, probe
        self._compiled: Any = None

    def after_step(self, sim) -> None:
        from usv_mujoco.tasks.kernels.score import state_step

        state_step(sim.time, self.clock, self.finished, self.probe)

    def compiled_observer(self, sim, n_steps: int):
        if self._compiled is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.score import state_observer

            self._compiled = CompiledControl.over(state_observer.address, self.clock, self.finished, self.probe)
        return self._compiled

    def collect(self, sim) -> None:
        pass


class PerceptionMonitor:
    """VRX's perception score (module docstring) of ``sightings`` shown to the vessel of ``sim``, reports in
    WGS-84 around ``origin``, on the life cycle ``clock``, ``period`` [s] the control period it acts at.

    A periodic sampler of the step loop (its objects placed, reports scored, at each period's end); its
    :attr:`observer` writes the log's task state every step."""

    columns = ("task_state", "score", "balance")

    def __init__(self, sightings, sim, clock: TaskClock, origin, period: float) -> None:
        from usv_mujoco.runs.log import LogExtras

        self.sightings, self.origin, self.period = tuple(sightings), origin, period
        self.clock = clock
        model = sim.model
        objects = sighting_objects(self.sightings)
        self.mocap = [int(model.body_mocapid[model.body(f"object_{o.name}").id]) for o in objects]
        self.parked = [o.position for o in objects]
        n = len(self.sightings)
        self.active = np.zeros(n, dtype=bool)
        self.done = np.zeros(n, dtype=bool)
        self.error = np.full(n, UNREPORTED)
        #: where each object was shown (x, y [m] world ENU) and when [s]
        self.shown: list[tuple[float, float, float] | None] = [None] * n
        self.balance = 0
        self.total = 0.0
        #: when the last object went back [s] (None: not yet)
        self.finish_time: float | None = None
        self.queue: list[tuple[float, str, float, float]] = []
        #: every report: (t [s], type, latitude, longitude, accepted)
        self.reports: list[tuple[float, str, float, float, bool]] = []
        self._clock = clock.as_array()
        self._finished = np.zeros(1)
        #: the log's columns now: state index, score so far, attempt balance
        self.probe = np.array([0.0, math.nan, 0.0])
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        #: the step observer writing the log's task state
        self.observer = StateObserver(self._clock, self._finished, self.probe)

    @property
    def finished(self) -> bool:
        return self._finished[0] != 0.0

    @property
    def score(self) -> float:
        return float(self.probe[1])

    def competitor(self) -> dict[str, Any]:
        """What a controller is given to act on the task (:class:`~usv_mujoco.tasks.runner.TaskInfo`'s fields)."""
        return {"report": self.report}

    def report(self, kind: str, latitude: float, longitude: float) -> None:
        """A landmark report (VRX's ``/vrx/perception/landmark``): its ``kind`` (an object type) and WGS-84
        ``latitude``, ``longitude`` [deg]; scored at the end of the control period (module docstring)."""
        if not isinstance(kind, str):
            raise UsvError(f"a landmark's type is a string (e.g. mb_marker_buoy_red), got {kind!r}")
        try:
            lat, lon = float(latitude), float(longitude)
        except (TypeError, ValueError):
            raise UsvError(
                f"a landmark's latitude and longitude are numbers [deg], got {latitude!r}, {longitude!r}"
            ) from None
        if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90):
            raise UsvError(f"a landmark's latitude and longitude must be finite degrees, got {lat!r}, {lon!r}")
        self.queue.append((math.nan, kind, lat, lon))

    # -- the sampler: objects shown and taken away, reports scored, at each control period's end
    def steps_to_next(self, sim) -> int:
        return max(1, int(round(self.period / sim.dt)))

    def after_step(self, sim) -> None:
        from usv_mujoco.sim_time import TIME_SLACK
        from usv_mujoco.tasks.kernels.score import state_step

        t = sim.time
        state_step(t, self._clock, self._finished, self.probe)
        periods = t / self.period
        if abs(periods - round(periods)) * self.period > TIME_SLACK or self.finished:
            return
        state = STATES[int(self.probe[0])]
        if state != "running":
            self.queue.clear()  # VRX listens from running on
            return
        self._show_and_hide(sim, t - self.clock.start)
        self._score_reports(sim, t)
        self.probe[2] = self.balance

    def _show_and_hide(self, sim, elapsed: float) -> None:
        from usv_mujoco.sim_time import TIME_SLACK

        x, y, yaw = sim.planar_state()[1:4]
        c, s = math.cos(yaw), math.sin(yaw)
        for i, o in enumerate(self.sightings):
            if not self.active[i] and not self.done[i] and o.time + TIME_SLACK < elapsed < o.time + o.duration:
                self.balance += 1
                self.active[i] = True
                wx, wy = x + c * o.offset[0] - s * o.offset[1], y + s * o.offset[0] + c * o.offset[1]
                sim.data.mocap_pos[self.mocap[i]] = (wx, wy, 0.0)
                sim.data.mocap_quat[self.mocap[i]] = (
                    math.cos((yaw + o.yaw) / 2),
                    0.0,
                    0.0,
                    math.sin((yaw + o.yaw) / 2),
                )
                self.shown[i] = (wx, wy, sim.time)
            if self.active[i] and elapsed > o.time + o.duration + TIME_SLACK:
                self.balance = max(0, self.balance - 1)
                self.active[i], self.done[i] = False, True
                self.total += float(self.error[i])
                sim.data.mocap_pos[self.mocap[i]] = self.parked[i]
        self.probe[1] = self.total
        if self.done.all():
            self.probe[1] = self.total / len(self.sightings)
            self._finished[0] = 1.0
            self.probe[0] = 3
            self.finish_time = float(sim.time)

    def _score_reports(self, sim, t: float) -> None:
        from usv_mujoco.sensors.geodesy import to_enu

        for k, (_, kind, lat, lon) in enumerate(self.queue):
            if self.balance == 0 or self.finished:
                self.reports += [(t, q[1], q[2], q[3], False) for q in self.queue[k:]]
                break
            self.balance -= 1
            self.reports.append((t, kind, lat, lon, True))
            rx, ry, _ = to_enu(lat, lon, 0.0, self.origin)
            for i, o in enumerate(self.sightings):
                if self.active[i] and o.type == kind:
                    ox, oy = sim.data.mocap_pos[self.mocap[i]][:2]
                    self.error[i] = min(REPORTED_CAP, float(self.error[i]), math.hypot(float(rx) - ox, float(ry) - oy))
        self.queue.clear()

    def objects_outcome(self) -> list[dict[str, Any]]:
        """task.json's objects: each one's type, name, time, where it was shown and its error [m]."""
        out = []
        for i, o in enumerate(self.sightings):
            shown = self.shown[i]
            out.append({"type": o.type, "name": o.name, "time": o.time, "duration": o.duration,
                        "error": float(self.error[i]), "x": None if shown is None else shown[0],
                        "y": None if shown is None else shown[1]})  # fmt: skip
        return out
