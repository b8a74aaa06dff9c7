"""Where each step's thruster commands come from: open-loop sliders, the autopilot or a task's controller.

:class:`Pilot` holds the control mode. Setting a speed or heading setpoint
switches to the autopilot; moving an open-loop thruster slider switches to
open loop. The autopilot is the controller library's
(:func:`usv_mujoco.controllers.fallback.viewer_autopilot`: its Autopilot, or the fallback
P/PD law for a vessel it does not accept), chosen by the server.

With a task (``view --task``) the pilot starts in :data:`TASK` mode: the task's own controller drives, a
:class:`~usv_mujoco.runs.protocols.Driver` made by :attr:`TaskControl.make` (the built-in one sees only the
sensors, every control period, as ``usv-mujoco task`` runs it). Its sensors are sampled after every step in
every mode, so that it can take over again at once; :meth:`Pilot.take_control` hands control to the user
(open loop at the sliders' commands) and :meth:`Pilot.engage_task` gives it back.

The Pilot is not thread-safe by itself: the viewer calls it only under the
simulation lock (see :mod:`usv_mujoco.viewer.realtime`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from usv_mujoco.errors import UsvError
from usv_mujoco.runs.protocols import Driver

__all__ = ["OPEN_LOOP", "AUTOPILOT", "TASK", "SteeringAutopilot", "Pilot", "TaskControl"]

OPEN_LOOP = "open loop"
AUTOPILOT = "autopilot"
TASK = "task controller"
#: surge speed of a waypoint clicked with no speed setpoint [m/s] (as run --waypoints)
WAYPOINT_SPEED = 1.5


class SteeringAutopilot(Protocol):
    """What the viewer needs from a speed/heading autopilot (the library's Autopilot or the fallback)."""

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]: ...

    def set_speed(self, speed: float | None) -> None: ...

    def set_heading(self, heading: float | None) -> None: ...


@dataclass(frozen=True)
class TaskControl:
    """A task's own controller, as the viewer runs it.

    Attributes:
        make: ``make(sim)`` → a fresh :class:`~usv_mujoco.runs.protocols.Driver` from the simulation's current
            state (its controller and sensors new: called at the start and after every reset, when time
            restarts); its ``after_step`` samples the sensors.
        label: what drives, in words (e.g. "built-in approach-and-hold").
    """

    make: Callable[[Any], Driver]
    label: str
    #: the last lidar scan's hits (n, 3) in world ENU [m] of the driver ``make`` made last (None: no lidar, or
    #: no scan yet)
    lidar_points: Callable[[], Any] | None = None


class Pilot:
    """The control mode and the commands it gives each step.

    Args:
        names: thruster names (in the ThrusterBank's order).
        autopilot: the closed-loop controller.
        task: a task's own controller; the pilot then starts in :data:`TASK` mode (see :meth:`start`).
    """

    def __init__(self, names: Sequence[str], autopilot: SteeringAutopilot, task: TaskControl | None = None) -> None:
        self.names = tuple(names)
        self.autopilot = autopilot
        self.task = task
        self._task_driver: Driver | None = None
        self._task_steps = 0
        self.mode = TASK if task is not None else OPEN_LOOP
        self.open_loop = dict.fromkeys(self.names, 0.0)
        self.open_loop_angles = dict.fromkeys(self.names, 0.0)
        self._zero_angles = dict.fromkeys(self.names, 0.0)
        self.speed_setpoint: float | None = None
        self.heading_setpoint: float | None = None

    # ------------------------------------------------------------ setpoints
    def set_speed(self, speed: float | None) -> None:
        """Surge speed setpoint [m/s]; switches to the autopilot (None: no surge demand)."""
        self.speed_setpoint = None if speed is None else float(speed)
        self.autopilot.set_speed(self.speed_setpoint)
        self.mode = AUTOPILOT

    def set_heading(self, heading: float | None) -> None:
        """Heading setpoint [rad]; switches to the autopilot (None: yaw-rate damping only)."""
        self.heading_setpoint = None if heading is None else float(heading)
        self.autopilot.set_heading(self.heading_setpoint)
        self.mode = AUTOPILOT

    def set_command(self, name: str, value: float) -> None:
        """Open-loop command of one thruster (mapping units); switches to open loop."""
        if name not in self.open_loop:
            raise UsvError(f"unknown thruster {name!r}; this vessel has: {', '.join(self.names)}")
        self.open_loop[name] = float(value)
        self.mode = OPEN_LOOP

    def set_angle(self, name: str, angle: float) -> None:
        """Open-loop engine angle [rad] of one thruster; switches to open loop."""
        if name not in self.open_loop_angles:
            raise UsvError(f"unknown thruster {name!r}; this vessel has: {', '.join(self.names)}")
        self.open_loop_angles[name] = float(angle)
        self.mode = OPEN_LOOP

    def engage_autopilot(self) -> None:
        """Back to the autopilot with the current setpoints."""
        self.mode = AUTOPILOT

    def take_control(self) -> None:
        """The user drives: open loop at the sliders' commands and angles (the task controller stops)."""
        self.mode = OPEN_LOOP

    def engage_task(self) -> None:
        """The task's controller drives again (from its next control period on, engines straight). Raises
        UsvError without a task."""
        if self.task is None:
            raise UsvError("no task controller to hand control to (start the viewer with --task)")
        if self.mode != TASK:
            self._task_steps = 0
        self.mode = TASK

    def start(self, sim) -> None:
        """Make the task's driver for ``sim`` as it is now (its start inputs applied); nothing without a task.
        Called once before the first step and after every reset."""
        if self.task is not None:
            self._task_driver = self.task.make(sim)
            self._task_driver.start(sim)
            self._task_steps = 0

    @property
    def follows_waypoints(self) -> bool:
        """Whether this autopilot can follow waypoints (the built-in one; not the fallback)."""
        return hasattr(self.autopilot, "set_waypoints")

    @property
    def waypoints(self) -> list[tuple[float, float]]:
        """The waypoints still ahead (x, y) [m], world ENU: the active one first."""
        guidance = getattr(self.autopilot, "guidance", None)
        if guidance is None or guidance.finished:
            return []
        return [(float(w[0]), float(w[1])) for w in guidance.waypoints[guidance.active_index :]]

    def add_waypoint(self, x: float, y: float) -> None:
        """Append a waypoint [m] after those still ahead and follow them (the autopilot, heading hold off; the
        speed setpoint, or 1.5 m/s when there is none). Raises UsvError when the autopilot cannot."""
        if not self.follows_waypoints:
            raise UsvError("this vessel's autopilot (the viewer's fallback) does not follow waypoints")
        if not (math.isfinite(x) and math.isfinite(y)):
            raise UsvError(f"waypoint must be finite, got ({x!r}, {y!r})")
        ahead = self.waypoints
        if ahead and ahead[-1] == (x, y):
            return
        if self.speed_setpoint is None:
            self.set_speed(WAYPOINT_SPEED)
        self.set_heading(None)  # no heading hold left behind in the autopilot for when the waypoints end
        self.autopilot.set_waypoints([*ahead, (float(x), float(y))])  # type: ignore[attr-defined]  # follows_waypoints
        self.mode = AUTOPILOT

    def clear_waypoints(self) -> None:
        """Stop following waypoints (the speed setpoint stays; no heading hold)."""
        if self.follows_waypoints:
            self.autopilot.set_waypoints(None)  # type: ignore[attr-defined]  # follows_waypoints

    def reset(self, sim) -> None:
        """Forget controller history after ``sim`` was reset (time restarts at 0): the autopilot's memory, a
        new task driver."""
        reset = getattr(self.autopilot, "reset", None)
        if reset is not None:
            reset()
        self.start(sim)

    # ------------------------------------------------------------- commands
    def before_step(self, sim) -> None:
        """Set the thruster inputs of the next step of ``sim`` (reads its state): the task driver's every
        control period of its own, else :meth:`step_inputs`."""
        if self.mode == TASK and self._task_driver is not None:
            if self._task_steps == 0:  # (re)engaged: the engines straight, as the task's own runs have them
                sim.thrusters.set_commands({}, self._zero_angles)
            if self._task_steps % self._task_driver.control_every == 0:
                self._task_driver.before_period(sim)
            self._task_steps += 1
            return
        commands, angles = self.step_inputs(sim)
        if commands or angles:
            sim.thrusters.set_commands(commands, angles)

    def after_step(self, sim) -> None:
        """After every physics step, in every mode: the task driver's (its sensors sample)."""
        if self._task_driver is not None:
            self._task_driver.after_step(sim)

    def lidar_points(self):
        """The task's last lidar scan's hits (n, 3) in world ENU [m] (its driver scans in every mode), None without
        a task with a lidar or before its first scan."""
        if self.task is None or self.task.lidar_points is None:
            return None
        return self.task.lidar_points()

    def step_inputs(self, sim) -> tuple[Mapping[str, float], Mapping[str, float]]:
        """(commands, angles) of open loop or the autopilot for the next step of ``sim`` (reads its state)."""
        if self.mode == OPEN_LOOP:
            return self.open_loop, self.open_loop_angles
        s = sim.state()
        cmd = self.autopilot.commands(s.t, s.position[0], s.position[1], s.euler[2], s.nu[0], s.nu[1], s.nu[5])
        return cmd, self._zero_angles
