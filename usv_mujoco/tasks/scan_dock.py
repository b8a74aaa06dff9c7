"""Scan-dock-deliver: the light buoy's colours reported, a bay docked in, balls shot through a placard's holes.

A run's world (:class:`DockWorld`, from VRX 2023's worlds) is a light buoy whose three panels cycle through its
three colours and two dark steps, 1 s each from t = 0 (VRX's ``LightBuoyPlugin``), and VRX's ``dock_2022`` at a
pose: three bays 4 m wide, each with a placard (a red, green, blue or yellow circle, cross, rectangle or
triangle; one bay the correct one), and the ball shooter's projectile parked afloat far away.

The competitor (:class:`usv_mujoco.tasks.runner.TaskInfo`) calls ``task.report_colours([c1, c2, c3])`` (VRX's
``/vrx/scan_dock_deliver/color_sequence``: only the first submission of three strings while running counts,
case-insensitive) and ``task.fire()`` (VRX's ``/wamv/shooters/ball_shooter/fire``: 4 shots). A shot (VRX's
``BallShooterPlugin``) puts the projectile 0.14 m along the launcher's axis from its joint (base_link frame: the
joint at (0.5196, 0.30, 1.4039) m, the axis pitched up 1.04 rad) with the velocity 65 N x 4 ms / 0.04 kg = 6.5
m/s along the axis in the world frame (VRX zeroes the ball's velocity for a step, then pushes it for one: this
one step earlier), no spin. Requests are served at the end of the control period that made them.

:class:`ScanDockMonitor` scores every physics step (in Python or in the kernel's compiled loop, through the one
definition :func:`usv_mujoco.tasks.kernels.scan_dock.scan_dock_step`): +10 for the right colours, +15 for a
bay docked in (10 s in its internal zone, then at its entrance: the task finishes), +5 if it is the correct
one, +5 per entry of the projectile into a big hole and +10 into a small one. The log gains ``task_state``,
``score``, ``docked`` (the bay, 1-3; 0 none), ``projectile_x``, ``_y``, ``_z`` [m] (world ENU) and
``collisions`` (VRX's count; not scored here).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels.scan_dock import (
    COLOUR_RIGHT,
    COLOUR_WRONG,
    K_COLLISIONS,
    K_COLOUR,
    K_CORRECT,
    K_DOCKED,
    K_FINISHED,
    K_SCORE,
    NO_COLOUR,
    PROBE_SIZE,
    scan_dock_step,
)
from usv_mujoco.tasks.scoring import STATES, TaskClock
from usv_mujoco.world.objects import (
    BAY_Y,
    HOLES,
    PLACARD_X,
    PROJECTILE,
    SIGNAL_COLOURS,
    SYMBOL_AT,
    SYMBOL_SHAPES,
    WorldObject,
)

__all__ = ["BALL_SHOTS", "Bay", "DockWorld", "ScanDockMonitor", "dock_world_set", "launcher"]

#: the light buoy's cycle: its three colours, then two steps dark, each :data:`LIGHT_STEP` s
LIGHT_STEP, DARK_STEPS = 1.0, 2
#: the detectors in the dock frame (VRX's ``dock_2022``): a bay's internal and external zone, centre x [m] and
#: sizes (x, y, z) [m], centred 0.25 m up on the bay's centre line; a hole's sizes and points
INTERNAL, EXTERNAL = (1.5, (1.5, 4.0, 2.0)), (-3.5, (5.5, 1.5, 2.0))
ZONE_Z = 0.25
HOLE_SIZES = {"big": (0.5, 0.5, 0.5), "small": (0.25, 0.5, 0.25)}
HOLE_POINTS = {"big": 5.0, "small": 10.0}
#: VRX's points: the right colours, a dock, the correct dock; the time [s] in a bay that docks
COLOUR_POINTS, DOCK_POINTS, CORRECT_POINTS, MIN_DOCK_TIME = 10.0, 15.0, 5.0, 10.0
#: the shots a run has, the projectile's mass [kg], the shooter's push [N] over one step [s]
BALL_SHOTS, BALL_MASS, SHOT_FORCE, SHOT_STEP = 4, 0.04, 65.0, 0.004
#: the launcher (base_link frame): its joint [m], its axis's elevation [rad], the muzzle's distance along it [m]
LAUNCHER_JOINT, LAUNCHER_PITCH, MUZZLE = (0.54 - 0.0204, 0.30, 1.296 + 0.1079), 1.04, 0.14
#: where the projectile waits, world ENU [m] (VRX's world)
PROJECTILE_PARKED = (-545.0, 60.0, 0.03)


def launcher() -> tuple[np.ndarray, np.ndarray]:
    """(the muzzle [m], the unit axis) in the base_link frame (FLU)."""
    axis = np.array([math.cos(LAUNCHER_PITCH), 0.0, math.sin(LAUNCHER_PITCH)])
    return np.asarray(LAUNCHER_JOINT) + MUZZLE * axis, axis


@dataclass(frozen=True)
class Bay:
    """A bay's placard: its ``colour`` (red, green, blue, yellow) and ``shape`` (circle, cross, rectangle,
    triangle), and whether it is the ``correct`` bay."""

    colour: str
    shape: str
    correct: bool = False

    def __post_init__(self) -> None:
        if self.colour not in SIGNAL_COLOURS or self.shape not in SYMBOL_SHAPES:
            raise UsvError(f"a bay's symbol is <colour>_<shape>, colour one of {', '.join(SIGNAL_COLOURS)} and shape "
                           f"one of {', '.join(SYMBOL_SHAPES)}, got {self.colour}_{self.shape}")  # fmt: skip


@dataclass(frozen=True)
class DockWorld:
    """A scan-dock-deliver world: the light buoy at ``light`` (x, y, z) [m] world ENU showing ``colours``, the
    dock at ``dock`` (x, y [m] world ENU, yaw [rad]) with its three ``bays`` (1 to 3: dock frame y = 3, 9, 15 m)."""

    light: tuple[float, float, float]
    colours: tuple[str, str, str]
    dock: tuple[float, float, float]
    bays: tuple[Bay, Bay, Bay]

    def __post_init__(self) -> None:
        if len(self.colours) != 3 or any(c not in SIGNAL_COLOURS for c in self.colours):
            raise UsvError(f"the light buoy shows three colours of {', '.join(SIGNAL_COLOURS)}, got {self.colours!r}")
        if len(self.bays) != len(BAY_Y) or sum(b.correct for b in self.bays) != 1:
            raise UsvError(f"a dock has {len(BAY_Y)} bays, one of them correct, got {self.bays!r}")

    def to_world(self, x: float, y: float) -> tuple[float, float]:
        """A dock-frame point (x, y) [m] in world ENU."""
        c, s = math.cos(self.dock[2]), math.sin(self.dock[2])
        return self.dock[0] + c * x - s * y, self.dock[1] + s * x + c * y

    def objects(self) -> tuple[WorldObject, ...]:
        """The dock, its placards, the light buoy and the parked projectile."""
        yaw = self.dock[2]
        placards = tuple(WorldObject(f"dock_2022_placard_{b.colour}_{b.shape}", f"placard{i + 1}",
                                     (*self.to_world(PLACARD_X, BAY_Y[i]), 0.0), yaw)
                         for i, b in enumerate(self.bays))  # fmt: skip
        return (WorldObject("dock_2022", "dock", (self.dock[0], self.dock[1], 0.0), yaw), *placards,
                WorldObject("robotx_light_buoy", "light_buoy", self.light, 0.0),
                WorldObject(PROJECTILE, "projectile", PROJECTILE_PARKED, 0.0))  # fmt: skip

    def zones(self) -> np.ndarray:
        """(3, 2, 6) each bay's internal and external zone: centre (x, y, z) and half sizes [m], world axes."""
        out = np.zeros((len(BAY_Y), 2, 6))
        for b, yc in enumerate(BAY_Y):
            for k, (x, size) in enumerate((INTERNAL, EXTERNAL)):
                out[b, k] = (*self.to_world(x, yc), ZONE_Z, *(0.5 * s for s in size))
        return out

    def holes(self) -> tuple[np.ndarray, np.ndarray]:
        """(6, 6) the hole detectors (per bay big then small: centre and half sizes [m], world axes) and their
        points."""
        rows, points = [], []
        for yc in BAY_Y:
            for name, (hx, hy, hz) in HOLES.items():
                rows.append((*self.to_world(PLACARD_X + hx, yc + hy), hz, *(0.5 * s for s in HOLE_SIZES[name])))
                points.append(HOLE_POINTS[name])
        return np.array(rows), np.array(points)

    def symbol_world(self, bay: int) -> tuple[float, float, float]:
        """The centre of bay ``bay``'s (0-2) symbol, world ENU [m]."""
        return (*self.to_world(PLACARD_X + SYMBOL_AT[0], BAY_Y[bay] + SYMBOL_AT[1]), SYMBOL_AT[2])

    def light_colour(self, t: float) -> str:
        """The panels' colour at time ``t`` [s] (``off`` in the dark steps)."""
        from usv_mujoco.sim_time import TIME_SLACK

        step = int(math.floor((t + TIME_SLACK) / LIGHT_STEP)) % (len(self.colours) + DARK_STEPS)
        return self.colours[step] if step < len(self.colours) else "off"


class ScanDockMonitor:
    """The score of scan-dock-deliver (module docstring) of ``world`` in ``sim`` on the life cycle ``clock``, requests
    served every ``period`` [s]: the step observer (its :attr:`observer`: :func:`scan_dock_step` every step) and a
    periodic sampler (the light's colour, the colours reported, the shots fired, at each period's end)."""

    columns = ("task_state", "score", "docked", "projectile_x", "projectile_y", "projectile_z", "collisions")

    def __init__(self, world: DockWorld, sim, clock: TaskClock, period: float) -> None:
        from usv_mujoco.runs.log import LogExtras

        self.world, self.clock, self.period = world, clock, period
        model = sim.model
        body = model.body("object_projectile").id
        joint = int(model.body_jntadr[body])
        self.ball_qpos, self.ball_qvel = int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint])
        light = model.body("object_light_buoy").id
        self.panels = [g for g in range(model.ngeom) if model.geom_bodyid[g] == light and model.geom_contype[g] == 0]
        self._clock = clock.as_array()
        self.zones = np.ascontiguousarray(world.zones())
        holes, points = world.holes()
        self.holes, self.points = np.ascontiguousarray(holes), np.ascontiguousarray(points)
        self.constants = np.array([MIN_DOCK_TIME, COLOUR_POINTS, DOCK_POINTS, CORRECT_POINTS, float(model.nq)])
        self.bays = np.zeros((len(BAY_Y), 4))
        self.bays[:, 0] = math.inf
        self.inside = np.zeros(len(self.points))
        correct = next(i for i, b in enumerate(world.bays) if b.correct)
        #: [score (NaN before running), finished, colour state, docked bay, pending shot bonus, correct bay,
        #: collisions]
        self.keeper = np.array([math.nan, 0.0, NO_COLOUR, 0.0, 0.0, correct + 1.0, 0.0])
        self.probe = np.zeros(PROBE_SIZE)
        self.probe[1] = math.nan
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        #: every colour report: (t [s], colours, "scored" / "before running" / "not three" / "after the first")
        self.colour_reports: list[tuple[float, tuple[str, ...], str]] = []
        #: every shot: (t [s], muzzle x, y, z [m] world)
        self.shots: list[tuple[float, float, float, float]] = []
        self._colours: list[tuple[str, ...]] = []
        self._fire = 0
        self._submitted = False
        self._shown = ""
        self.observer = _Observer(self, sim)
        self._light(sim)

    #: where the collision counter writes its count (VRX counts them; this task scores none)
    collision_slot = K_COLLISIONS

    @property
    def finished(self) -> bool:
        return self.keeper[K_FINISHED] != 0.0

    @property
    def score(self) -> float:
        return float(self.keeper[K_SCORE])

    @property
    def docked_bay(self) -> int | None:
        """The bay docked in (1-3; None: none)."""
        return int(self.keeper[K_DOCKED]) or None

    @property
    def colours_correct(self) -> bool | None:
        """Whether the scored colour report was right (None: none scored)."""
        scored = [c for _, c, how in self.colour_reports if how == "scored"]
        return None if not scored else [s.lower() for s in scored[0]] == list(self.world.colours)

    def report_colours(self, colours) -> None:
        """The light buoy's colour sequence as the competitor reads it (VRX's ``color_sequence``): a list of
        strings, scored at the end of the control period (module docstring)."""
        if isinstance(colours, str) or not all(isinstance(c, str) for c in colours):
            raise UsvError(f"the colour sequence is a list of strings (e.g. ['red', 'green', 'blue']), got {colours!r}")
        self._colours.append(tuple(colours))

    def competitor(self) -> dict[str, Any]:
        """What a controller is given to act on the task (:class:`~usv_mujoco.tasks.runner.TaskInfo`'s fields)."""
        return {"report_colours": self.report_colours, "fire": self.fire}

    def fire(self) -> None:
        """One shot of the ball shooter (VRX's ``fire``), at the end of the control period."""
        self._fire += 1

    # -- the sampler: the light, the colour reports and the shots at each control period's end
    def steps_to_next(self, sim) -> int:
        return max(1, int(round(self.period / sim.dt)))

    def after_step(self, sim) -> None:
        from usv_mujoco.sim_time import TIME_SLACK

        t = sim.time
        periods = t / self.period
        if abs(periods - round(periods)) * self.period > TIME_SLACK:
            return
        self._light(sim)
        state = STATES[int(self.probe[0])]
        for colours in self._colours:
            how = "before running" if state != "running" else "after the first" if self._submitted else (
                "not three" if len(colours) != 3 else "scored")  # fmt: skip
            if how == "scored":
                self._submitted = True
                right = [c.lower() for c in colours] == list(self.world.colours)
                self.keeper[K_COLOUR] = COLOUR_RIGHT if right else COLOUR_WRONG
            self.colour_reports.append((t, colours, how))
        self._colours.clear()
        for _ in range(self._fire):
            if len(self.shots) < BALL_SHOTS:
                self._shoot(sim, t)
        self._fire = 0

    def _light(self, sim) -> None:
        colour = self.world.light_colour(sim.time)
        if colour != self._shown:
            rgba = (*SIGNAL_COLOURS.get(colour, (0.0, 0.0, 0.0)), 1.0)
            for g in self.panels:
                sim.model.geom_rgba[g] = rgba
            self._shown = colour

    def _shoot(self, sim, t: float) -> None:
        from usv_mujoco.physics.frames import quat_to_mat

        q = sim.data.qpos
        a = sim.qpos_address
        rotation = quat_to_mat(q[a + 3 : a + 7])
        muzzle, axis = launcher()
        position = q[a : a + 3] + rotation @ muzzle
        q[self.ball_qpos : self.ball_qpos + 3] = position
        q[self.ball_qpos + 3 : self.ball_qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        v = sim.data.qvel
        v[self.ball_qvel : self.ball_qvel + 3] = SHOT_FORCE * SHOT_STEP / BALL_MASS * (rotation @ axis)
        v[self.ball_qvel + 3 : self.ball_qvel + 6] = 0.0
        self.shots.append((t, float(position[0]), float(position[1]), float(position[2])))

    def outcome(self) -> dict[str, Any]:
        """task.json's part: the world, the reports, the shots, the dock."""
        w = self.world
        return {"colours": list(w.colours), "colours_correct": self.colours_correct,
                "colour_reports": [{"t": t, "colours": list(c), "outcome": how} for t, c, how in self.colour_reports],
                "docked_bay": self.docked_bay, "correct_bay": int(self.keeper[K_CORRECT]),
                "bays": [{"bay": i + 1, "symbol": f"{b.colour}_{b.shape}", "correct": b.correct}
                         for i, b in enumerate(w.bays)],
                "shots": [{"t": t, "x": x, "y": y, "z": z} for t, x, y, z in self.shots],
                "light": list(w.light), "dock": {"x": w.dock[0], "y": w.dock[1], "yaw": w.dock[2]}}  # fmt: skip


class _Observer:
    """The monitor's step observer: :func:`scan_dock_step` after every step, in Python or compiled."""

    def __init__(self, monitor: ScanDockMonitor, sim) -> None:
        self.m = monitor
        self._compiled: Any = None

    def after_step(self, sim) -> None:
        m = self.m
        scan_dock_step(sim.time, sim.data.qpos, sim.qpos_address, m.ball_qpos, m._clock, m.zones, m.holes, m.points,
                       m.constants, m.bays, m.inside, m.keeper, m.probe)  # fmt: skip

    def compiled_observer(self, sim, n_steps: int):
        if self._compiled is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.scan_dock import scan_dock_observer

            m = self.m
            self._compiled = CompiledControl.over(scan_dock_observer.address, m._clock, m.zones, len(m.zones),
                                                  m.holes, len(m.holes), m.points, m.constants, m.bays, m.inside,
                                                  m.keeper, m.probe, m.ball_qpos)  # fmt: skip
        return self._compiled

    def collect(self, sim) -> None:
        pass


def dock_world_set(value: Any) -> tuple[tuple[int, ...], DockWorld]:
    """(runs, world) of a ``[[task.docks]]`` table: runs = [...], light = { x, y, z, colours = [c1, c2, c3] },
    dock = { x, y, yaw } (yaw [rad], as VRX's worlds give it), bays = ["<colour>_<shape>", ...] (bay 1 to 3),
    correct = the correct bay (1-3)."""
    keys = {"runs", "light", "dock", "bays", "correct"}
    if not isinstance(value, Mapping) or set(value) != keys:
        raise UsvError(f"each [[task.docks]] needs {', '.join(sorted(keys))}, got {value!r}")
    light, dock, bays, correct = value["light"], value["dock"], value["bays"], value["correct"]
    if not isinstance(light, Mapping) or set(light) != {"x", "y", "z", "colours"}:
        raise UsvError(f"task.docks light is {{ x, y, z, colours = [c1, c2, c3] }}, got {light!r}")
    if not isinstance(dock, Mapping) or set(dock) != {"x", "y", "yaw"}:
        raise UsvError(f"task.docks dock is {{ x, y, yaw }} (m, rad), got {dock!r}")
    numbers = [light[k] for k in ("x", "y", "z")] + [dock[k] for k in ("x", "y", "yaw")]
    if not all(isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in numbers):
        raise UsvError("task.docks: the light's and the dock's x, y, z, yaw must be finite numbers (m, rad)")
    if not isinstance(bays, list) or not all(isinstance(b, str) and "_" in b for b in bays):
        raise UsvError(f'task.docks bays are ["<colour>_<shape>", ...], got {bays!r}')
    if isinstance(correct, bool) or correct not in range(1, len(bays) + 1):
        raise UsvError(f"task.docks correct is the correct bay's number (1-{len(bays)}), got {correct!r}")
    if not isinstance(light["colours"], list):
        raise UsvError(f"task.docks light colours is a list of three colours, got {light['colours']!r}")
    symbols = [b.split("_", 1) for b in bays]
    placards = tuple(Bay(colour, shape, i + 1 == correct) for i, (colour, shape) in enumerate(symbols))
    world = DockWorld((float(light["x"]), float(light["y"]), float(light["z"])), tuple(light["colours"]),
                      (float(dock["x"]), float(dock["y"]), float(dock["yaw"])), placards)  # type: ignore[arg-type]  # fmt: skip
    return tuple(value["runs"]), world
