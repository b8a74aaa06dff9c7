"""Where each step's thruster commands come from: open-loop sliders or the autopilot.

:class:`Pilot` holds the control mode. Setting a speed or heading setpoint
switches to the autopilot; moving an open-loop thruster slider switches to
open loop. The autopilot is the controller library's
(:func:`usv_mujoco.controllers.fallback.viewer_autopilot`: its Autopilot, or the fallback
P/PD law for a vessel it does not accept), chosen by the server.

The Pilot is not thread-safe by itself: the viewer calls it only under the
simulation lock (see :mod:`usv_mujoco.viewer.realtime`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Protocol

from usv_mujoco.errors import UsvError

__all__ = ["OPEN_LOOP", "AUTOPILOT", "SteeringAutopilot", "Pilot"]

OPEN_LOOP = "open loop"
AUTOPILOT = "autopilot"
#: surge speed of a waypoint clicked with no speed setpoint [m/s] (as run --waypoints)
WAYPOINT_SPEED = 1.5


class SteeringAutopilot(Protocol):
    """What the viewer needs from a speed/heading autopilot (the library's Autopilot or the fallback)."""

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]: ...

    def set_speed(self, speed: float | None) -> None: ...

    def set_heading(self, heading: float | None) -> None: ...


class Pilot:
    """The control mode and the commands it gives each step.

    Args:
        names: thruster names (in the ThrusterBank's order).
        autopilot: the closed-loop controller.
    """

    def __init__(self, names: Sequence[str], autopilot: SteeringAutopilot) -> None:
        self.names = tuple(names)
        self.autopilot = autopilot
        self.mode = OPEN_LOOP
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

    def reset(self) -> None:
        """Forget controller history (after a simulation reset: time restarts at 0)."""
        reset = getattr(self.autopilot, "reset", None)
        if reset is not None:
            reset()

    # ------------------------------------------------------------- commands
    def step_inputs(self, sim) -> tuple[Mapping[str, float], Mapping[str, float]]:
        """(commands, angles) for the next step of ``sim`` (reads its state)."""
        if self.mode == OPEN_LOOP:
            return self.open_loop, self.open_loop_angles
        s = sim.state()
        cmd = self.autopilot.commands(s.t, s.position[0], s.position[1], s.euler[2], s.nu[0], s.nu[1], s.nu[5])
        return cmd, self._zero_angles
