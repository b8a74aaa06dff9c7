"""Holding a pose with two fixed stern thrusters, and visiting waypoint poses one after the other.

A WAM-V with two fixed stern thrusters is underactuated: it makes a surge
force X and a yaw moment N, never a sway force, so it cannot hold a position
*and* a heading against a disturbance with a sideways part. The
approach-and-hold strategy (:class:`ApproachAndHold`) accepts that:

- **approach** (farther than ``hold_exit`` [m] from the goal): point the bow
  at the goal (or the stern, backing up, when the goal is behind and within
  ``reverse_range``) and run at u_d = min(u_max, k d) times cos of the
  heading error (no speed while still turning towards it);
- **hold** (within ``hold_enter`` [m]): steer the goal heading and correct
  only the position error along the hull, u_d = clip(k e_x, ±u_hold) with
  e_x the goal's offset along body x; the sideways error is left to drift
  until it passes ``hold_exit``, when the boat approaches again.

In both modes the boat first turns on the spot (u_d = 0, the thrusters
opposed) while its heading error exceeds ``turn_first`` [rad]: moving while
turning, the hull skids sideways (the WAM-V has little sway damping) and
would circle the goal instead of reaching it.

Both modes give the speed and heading setpoints to the :class:`Autopilot`
(speed PI with feed-forward on the raw setpoint, heading pole placement,
yaw-first allocation, inverse thrust curve), so the loops are the ones the
rest of the package verifies. VRX's score d + 0.75^d e_ψ weighs the heading
fully only at the goal, which is where the hold mode turns to it.

:class:`WaypointSequence` visits the goals in the order given, each with
its own keeper (an :class:`ApproachAndHold` here, a holonomic
:class:`~usv_mujoco.controllers.holonomic.PoseKeeper` for the X layout),
and moves on when the pose error to the current goal falls below
``reached``, after ``dwell`` [s] holding, or when the error has not
improved on its best for ``patience`` [s] (circling the goal): the score
keeps each waypoint's best error, so one good pass is enough.

Inputs are :class:`usv_mujoco.controllers.estimation.PlanarEstimate`; units SI, world ENU, body FLU.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from usv_mujoco.controllers.autopilot import Autopilot
from usv_mujoco.controllers.gains import ControllerError, check_positive
from usv_mujoco.physics.frames import wrap_angle

__all__ = ["ApproachAndHold", "HoldSettings", "WaypointSequence"]


@dataclass(frozen=True)
class HoldSettings:
    """Approach-and-hold settings (module docstring); distances [m], speeds [m/s], gain k [1/s], dwell and
    patience [s]."""

    hold_enter: float = 2.0
    hold_exit: float = 4.0
    turn_first: float = 0.6
    reverse_range: float = 0.0
    approach_speed: float = 1.5
    hold_speed: float = 0.6
    position_gain: float = 0.25
    reached: float = 0.25
    dwell: float = 20.0
    patience: float = 30.0

    def __post_init__(self) -> None:
        for name in (
            "hold_enter",
            "hold_exit",
            "turn_first",
            "approach_speed",
            "hold_speed",
            "position_gain",
            "reached",
            "dwell",
            "patience",
        ):
            check_positive("station keeping", name, getattr(self, name))
        if self.hold_exit <= self.hold_enter:
            raise ControllerError(f"hold_exit ({self.hold_exit}) must exceed hold_enter ({self.hold_enter})")


class ApproachAndHold:
    """Underactuated station keeping on ``goal`` = (x [m], y [m], heading [rad]) with ``autopilot``."""

    def __init__(self, autopilot: Autopilot, goal: tuple[float, float, float],
                 settings: HoldSettings | None = None) -> None:  # fmt: skip
        self.autopilot = autopilot
        self.settings = settings or HoldSettings()
        self.goal = tuple(float(v) for v in goal)
        self.holding = False
        self.hold_since: float | None = None

    def setpoints(self, x: float, y: float, yaw: float, u: float = 0.0, v: float = 0.0) -> tuple[float, float]:
        """(surge speed [m/s], heading [rad]) setpoints for the pose (x, y, yaw) and body velocity (u, v);
        switches the mode."""
        s = self.settings
        gx, gy, gyaw = self.goal
        ex, ey = gx - x, gy - y
        d = math.hypot(ex, ey)
        if self.holding and d > s.hold_exit:
            self.holding = False
        elif not self.holding and d < s.hold_enter:
            self.holding = True
        if self.holding:  # pivot to the goal heading first, then correct the error along the hull
            if abs(wrap_angle(gyaw - yaw)) > s.turn_first:
                return 0.0, gyaw
            along = ex * math.cos(yaw) + ey * math.sin(yaw)
            return max(-s.hold_speed, min(s.hold_speed, s.position_gain * along)), gyaw
        bearing = math.atan2(ey, ex)
        backwards = abs(wrap_angle(bearing - yaw)) > math.pi / 2 and d < s.reverse_range
        heading = wrap_angle(bearing + math.pi) if backwards else bearing
        error = abs(wrap_angle(heading - yaw))
        speed = 0.0 if error > s.turn_first else min(s.approach_speed, s.position_gain * d) * math.cos(error) ** 4
        return (-speed if backwards else speed), heading

    def commands(self, estimate) -> dict[str, float]:
        """Thruster commands for one control period from a PlanarEstimate."""
        speed, heading = self.setpoints(estimate.x, estimate.y, estimate.yaw, estimate.u, estimate.v)
        if self.holding and self.hold_since is None:
            self.hold_since = estimate.t
        elif not self.holding:
            self.hold_since = None
        self.autopilot.set_speed(speed)
        self.autopilot.set_heading(heading)
        e = estimate
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)


class WaypointSequence:
    """Visit goals in order, one keeper each (module docstring).

    Args:
        keepers: one pose keeper per goal, in the order to visit: anything with a ``goal`` (x, y, heading),
            ``hold_since`` (time [s] it started holding, or None) and ``commands(estimate)``: an
            :class:`ApproachAndHold`, or a :class:`~usv_mujoco.controllers.holonomic.PoseKeeper`.
        error: ``error(x, y, yaw, goal)``, the pose error that decides when a goal is reached (the task's).
        reached: move on when the error falls below this;
        dwell: ... or after this long holding [s];
        patience: ... or when the error has not improved on its best for this long [s] (the boat is
            circling the goal: a better pass is not coming, the next goals are waiting).
    """

    def __init__(self, keepers: Sequence, error, reached: float = HoldSettings.reached,
                 dwell: float = HoldSettings.dwell, patience: float = HoldSettings.patience) -> None:  # fmt: skip
        if not keepers:
            raise ControllerError("WaypointSequence needs at least one goal")
        self.keepers = list(keepers)
        self.error = error
        self.reached = check_positive("waypoint sequence", "reached", reached)
        self.dwell = check_positive("waypoint sequence", "dwell", dwell)
        self.patience = check_positive("waypoint sequence", "patience", patience)
        self.index = 0
        self._best = (math.inf, -math.inf)  # (best error, when) for the current goal

    @property
    def current(self):
        """The keeper of the goal being visited."""
        return self.keepers[self.index]

    def commands(self, estimate) -> dict[str, float]:
        """Thruster commands for one control period from a PlanarEstimate; moves on to the next goal."""
        keeper = self.current
        if self.index < len(self.keepers) - 1:
            error = self.error(estimate.x, estimate.y, estimate.yaw, keeper.goal)
            if error < self._best[0]:
                self._best = (error, estimate.t)
            dwelt = keeper.hold_since is not None and estimate.t - keeper.hold_since >= self.dwell
            stalled = estimate.t - self._best[1] >= self.patience
            if error < self.reached or dwelt or stalled:
                self.index += 1
                self._best = (math.inf, -math.inf)
        return self.current.commands(estimate)
