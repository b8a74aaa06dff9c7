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

Station keeping itself (:class:`WeathervaneKeeper`) weathervanes: with no
sway force the boat can stay put against a steady force only with its hull
along it, so it controls a point P a lever L ahead of base_link (behind it
when the stern goes into the weather) onto the goal plus L along its own
low-passed heading: P's velocity setpoint k_p e_P in body axes is made by
surge and by the yaw rate (P's sideways speed is v + L r), a surge integral
takes up the steady force, and the weather swings the hull round P like a
boat on a mooring, base_link ending on the goal. VRX's score
d + 0.75^d e_ψ then costs the angle between the goal heading and the
weather's line, the least any pose the hull can hold allows (its slope in d
is positive). The weather is read once, from the drift the boat picked up
with its thrusters off through "initial": its speed tells calm from weather,
its direction which end of the hull goes into the weather (the one nearer
the goal heading). In calm water the approach-and-hold drives, and when its
hold comes to rest off the goal (the hull's sideways drift after its last
turn) the look-ahead law with a short lever brings it back (a retry); when it
comes to rest nearer, but still off, a :class:`LineApproach` backs up along
the line through the goal with the goal heading and drives back along it,
turning only at rest (turning under way the hull skids: the sway the u r
coupling drives is hardly damped).

Inputs are :class:`usv_mujoco.controllers.estimation.PlanarEstimate`; units SI, world ENU, body FLU.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from usv_mujoco.controllers.autopilot import Autopilot
from usv_mujoco.controllers.gains import ControllerError, check_positive
from usv_mujoco.controllers.inverse_thrust import thrust_to_command
from usv_mujoco.physics.frames import wrap_angle

__all__ = ["ApproachAndHold", "HoldSettings", "WaypointSequence", "WeathervaneKeeper", "WeathervaneSettings"]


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


class LineApproach:
    """Calm-water final approach along the goal heading's line, for a boat at rest off the goal sideways
    (which it cannot push back). Turning while moving makes the hull skid (the sway the u r coupling drives
    is hardly damped), so it turns only at rest and runs straight legs in between: it turns on the spot
    until its stern points at the run-up point ``run_up`` [m] behind the goal on that line, backs up to it
    in a straight line, turns on the spot towards the goal (from where it stopped: the goal heading give or
    take the lateral error left over the run-up), and drives straight in, the last motion pure surge.
    Speeds are min(``speed``, k · distance to the leg's end) [m/s], k = ``gain`` [1/s]; a turn is done
    within ``aligned`` [rad] and below ``rest`` [rad/s]; :meth:`setpoints` gives None once within
    ``arrive`` [m] of the goal along the last leg (the hold takes over and turns to the goal heading).
    """

    def __init__(self, goal: tuple[float, float, float], start: tuple[float, float], run_up: float,
                 speed: float, gain: float, aligned: float, rest: float, arrive: float) -> None:  # fmt: skip
        self.goal = gx, gy, gyaw = tuple(float(v) for v in goal)
        self.run_up_point = (gx - run_up * math.cos(gyaw), gy - run_up * math.sin(gyaw))
        bearing = math.atan2(self.run_up_point[1] - start[1], self.run_up_point[0] - start[0])
        self.back_heading = wrap_angle(bearing + math.pi)  # stern first, straight to the run-up point
        self.speed, self.gain, self.aligned, self.rest, self.arrive = speed, gain, aligned, rest, arrive
        self.in_heading = gyaw
        self.leg = 0  # 0 turning to back up, 1 backing up, 2 turning to the goal, 3 driving in, 4 arrived

    def setpoints(self, x: float, y: float, yaw: float, r: float) -> tuple[float, float] | None:
        """(surge speed [m/s], heading [rad]) setpoints for base_link at (x, y) with heading yaw [rad] and yaw
        rate r [rad/s], world ENU; None when arrived."""
        gx, gy, gyaw = self.goal
        if self.leg == 2:  # the heading of the last leg: straight at the goal from where the boat stops
            self.in_heading = math.atan2(gy - y, gx - x)
        heading = self.back_heading if self.leg < 2 else self.in_heading
        if self.leg in (0, 2):
            if abs(wrap_angle(heading - yaw)) < self.aligned and abs(r) < self.rest:
                self.leg += 1
            return 0.0, heading
        ex, ey = (self.run_up_point[0] - x, self.run_up_point[1] - y) if self.leg == 1 else (gx - x, gy - y)
        left = abs(ex * math.cos(heading) + ey * math.sin(heading))  # to the leg's end, along it [m]
        if left < self.arrive:
            self.leg += 1
            return None if self.leg > 3 else (0.0, heading)
        return (-1.0 if self.leg == 1 else 1.0) * min(self.speed, self.gain * left), heading


@dataclass(frozen=True)
class WeathervaneSettings:
    """Settings of :class:`WeathervaneKeeper`: distances [m], speeds [m/s], rates [rad/s], times [s], forces [N].

    lever L: the controlled point P sits L ahead of base_link (behind it, −L, stern to the weather);
    calm_lever: L in calm water (the retry; P astern: in run 0 it ends 0.2 off, ahead 0.4);
    position_gain [1/s] and max_speed: P's velocity setpoint k_p e_P, its norm limited; max_yaw_rate: the
    yaw-rate setpoint's limit; surge_time / yaw_time: the velocity loops' time constants λ; integral_time
    T_i and max_integral: the surge integral I (the steady force along the hull), run only within
    integral_zone of the goal; heading_time: the low-pass of the heading that places P's target;
    goal_heading_gain [1/s]: the pull of the yaw-rate setpoint towards the goal heading; calm_drift: the
    drift speed at the first estimate below which the water is calm; settle, rest_speed [m/s and rad/s],
    retries, retry_time: the calm retry (:meth:`WeathervaneKeeper.calm_commands`); line_settle, line_time
    and run_up, line_speed, aligned [rad], arrive: the calm retry by a :class:`LineApproach`.
    """

    lever: float = 1.5
    position_gain: float = 0.3
    max_speed: float = 0.8
    max_yaw_rate: float = 0.4
    surge_time: float = 1.0
    yaw_time: float = 1.0
    integral_time: float = 20.0
    max_integral: float = 120.0
    integral_zone: float = 1.5
    heading_time: float = 10.0
    goal_heading_gain: float = 0.05
    calm_drift: float = 0.05
    calm_lever: float = 0.5
    settle: float = 0.5
    rest_speed: float = 0.02
    retries: int = 3
    retry_time: float = 40.0
    line_settle: float = 0.1
    run_up: float = 1.0
    aligned: float = 0.01
    line_speed: float = 0.4
    arrive: float = 0.15
    line_time: float = 60.0

    def __post_init__(self) -> None:
        for name in ("lever", "position_gain", "max_speed", "max_yaw_rate", "surge_time", "yaw_time",
                     "integral_time", "max_integral", "integral_zone", "heading_time", "calm_drift", "calm_lever",
                     "settle", "rest_speed", "retries", "retry_time", "line_settle", "run_up", "aligned",
                     "line_speed", "arrive", "line_time"):  # fmt: skip
            check_positive("weathervane keeper", name, getattr(self, name))
        if not (math.isfinite(self.goal_heading_gain) and self.goal_heading_gain >= 0):
            raise ControllerError(f"weathervane keeper goal_heading_gain must be >= 0, got {self.goal_heading_gain}")


class WeathervaneKeeper:
    """Station keeping with two fixed stern thrusters by weathervaning (module docstring).

    Args:
        autopilot: the :class:`Autopilot` of the two thrusters: its allocation and thruster names, and the
            speed and heading loops of the calm keeper.
        mappings: command → thrust mapping per thruster name.
        surge_mass, yaw_inertia: rigid plus added mass [kg] and yaw inertia about the CoM [kg m²].
        hydrodynamics: the damping of the feed-forwards (x_u, x_uu, n_r, n_rr; None: none).
        goal: (x [m], y [m], heading [rad]) of base_link, world ENU.
        settings: :class:`WeathervaneSettings`.
    """

    def __init__(self, autopilot: Autopilot, mappings, surge_mass: float, yaw_inertia: float, hydrodynamics,
                 goal: tuple[float, float, float], settings: WeathervaneSettings | None = None) -> None:  # fmt: skip
        self.settings = s = settings or WeathervaneSettings()
        self.goal: tuple[float, float, float] = (float(goal[0]), float(goal[1]), float(goal[2]))
        self.allocation = autopilot.allocation
        self.names = (autopilot.port_thruster, autopilot.starboard_thruster)
        self.mappings = {n: mappings[n] for n in self.names}
        self.calm = ApproachAndHold(autopilot, goal, HoldSettings())
        self.weather: bool | None = None  # decided from the drift speed at the first estimate
        self.enter, self.retries = 0.0, 0  # the calm retry: hold again within enter [m]; retries made
        self.retry_since: float | None = None  # when the retry under way began [s]
        self.line: LineApproach | None = None  # the line approach under way
        self.surge_gain = check_positive("weathervane keeper", "surge_mass", surge_mass) / s.surge_time
        self.yaw_gain = check_positive("weathervane keeper", "yaw_inertia", yaw_inertia) / s.yaw_time
        h = hydrodynamics
        self.damping = (h.x_u, h.x_uu, h.n_r, h.n_rr) if h is not None else (0.0, 0.0, 0.0, 0.0)
        self.integral = 0.0  # I: the steady surge force [N]
        self.sign = 1.0  # +1: P ahead of base_link (bow to the weather), −1: behind (stern to it); see commands
        self.mean_heading: float | None = None
        self.hold_since: float | None = None
        self._t_prev: float | None = None
        self._last: dict[str, float] = dict.fromkeys(self.names, 0.0)

    def reference_heading(self) -> float:
        """The heading [rad] that places P's target: the boat's own, low-passed (base_link's target is the
        goal whatever heading the weather gives the hull)."""
        return self.goal[2] if self.mean_heading is None or not self.weather else self.mean_heading

    def calm_commands(self, e, distance: float) -> dict[str, float] | None:
        """In calm water the calm keeper (an :class:`ApproachAndHold`) drives, except for a retry when its
        hold has come to rest off the goal (the hull's sideways drift after the last turn, which no thruster
        can take back): farther than ``settle`` [m] the look-ahead law drives until within half that
        distance, when the hold takes over again, or for at most ``retry_time`` [s] (None while it drives);
        farther than ``line_settle`` [m] a :class:`LineApproach` drives until it arrives, or for at most
        ``line_time`` [s]. At most ``retries`` retries of either kind."""
        s, calm = self.settings, self.calm
        t = float(e.t)
        if self.retry_since is not None and self.line is None:
            if distance < self.enter or t - self.retry_since > s.retry_time:
                self.retry_since = None
                calm.holding = distance < self.enter
                calm.autopilot.reset()
            else:
                return None
        resting = math.hypot(e.u, e.v) < s.rest_speed and abs(e.r) < s.rest_speed
        if self.line is None and calm.holding and resting and distance > s.line_settle and self.retries < s.retries:
            self.retries += 1
            self.retry_since = t
            if distance > s.settle:
                self.enter = 0.5 * distance
                return None
            self.line = LineApproach(self.goal, (e.x, e.y), s.run_up, s.line_speed, calm.settings.position_gain,
                                     s.aligned, s.rest_speed, s.arrive)  # fmt: skip
        if self.line is not None:
            setpoints = self.line.setpoints(e.x, e.y, e.yaw, e.r)
            if setpoints is not None and self.retry_since is not None and t - self.retry_since <= s.line_time:
                calm.autopilot.set_speed(setpoints[0])
                calm.autopilot.set_heading(setpoints[1])
                return calm.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)
            self.line = self.retry_since = None
            calm.holding = True  # on the goal's line, near it: the hold corrects the rest along the hull
        return calm.commands(e)

    def setpoints(self, e) -> tuple[float, float, float]:
        """(u_d [m/s], r_d [rad/s], distance [m]) for a PlanarEstimate ``e``: P's velocity setpoint k_p e_P
        in body axes, made by surge and by the yaw rate (P's sideways speed is v + L r), plus the pull
        towards the goal heading; and base_link's distance to the goal."""
        s = self.settings
        lever = self.sign * (s.lever if self.weather else s.calm_lever)
        c, sn = math.cos(e.yaw), math.sin(e.yaw)
        ref = self.reference_heading()
        gx, gy, gyaw = self.goal
        ex = gx + lever * math.cos(ref) - (e.x + lever * c)  # P's target minus P, world
        ey = gy + lever * math.sin(ref) - (e.y + lever * sn)
        u_d, w_d = s.position_gain * (c * ex + sn * ey), s.position_gain * (-sn * ex + c * ey)
        norm = math.hypot(u_d, w_d)
        if norm > s.max_speed:
            u_d, w_d = u_d * s.max_speed / norm, w_d * s.max_speed / norm
        r_d = (w_d - e.v) / lever + s.goal_heading_gain * wrap_angle(gyaw - e.yaw)
        return u_d, max(-s.max_yaw_rate, min(s.max_yaw_rate, r_d)), math.hypot(gx - e.x, gy - e.y)

    def commands(self, estimate) -> dict[str, float]:
        """Thruster commands for one control period from a
        :class:`~usv_mujoco.controllers.estimation.PlanarEstimate`. The first one decides the water: the
        boat has drifted with its thrusters off through "initial", so its speed then tells calm from weather
        and its direction the weather's: the end of the hull nearer the goal heading goes into it (in calm
        water P sits astern)."""
        e, s = estimate, self.settings
        t = float(e.t)
        if self._t_prev is not None and t <= self._t_prev:
            return dict(self._last)
        if self.weather is None:
            self.weather = math.hypot(e.u, e.v) > s.calm_drift
            drift = e.yaw + math.atan2(e.v, e.u)  # the direction the weather pushes the boat, world [rad]
            bow = abs(wrap_angle(drift + math.pi - self.goal[2]))  # the heading error, bow into the weather
            self.sign = 1.0 if self.weather and bow <= math.pi / 2 else -1.0  # ... else stern into it
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        if self.mean_heading is None:
            self.mean_heading = e.yaw
        self.mean_heading = wrap_angle(self.mean_heading + min(1.0, dt / s.heading_time)
                                       * wrap_angle(e.yaw - self.mean_heading))  # fmt: skip
        u_d, r_d, distance = self.setpoints(e)
        inside = distance < s.integral_zone
        self.hold_since = (self.hold_since if self.hold_since is not None else t) if inside else None
        if not self.weather:
            commands = self.calm_commands(e, distance)
            if commands is not None:
                self._last = commands
                return dict(commands)
        if inside:
            self.integral += self.surge_gain / s.integral_time * (u_d - e.u) * dt
            self.integral = max(-s.max_integral, min(s.max_integral, self.integral))
        self._last = self._drive(e, u_d, r_d)
        return dict(self._last)

    def _drive(self, e, u_d: float, r_d: float) -> dict[str, float]:
        """Commands that make the surge speed u_d [m/s] and the yaw rate r_d [rad/s]: a proportional loop on
        each (gains mass / λ, inertia / λ) with damping feed-forward, plus the surge integral I."""
        x_u, x_uu, n_r, n_rr = self.damping
        moment = self.yaw_gain * (r_d - e.r) + (n_r + n_rr * abs(r_d)) * r_d
        lo_n, hi_n = self.allocation.yaw_moment_range
        moment = min(hi_n, max(lo_n, moment))
        surge = self.surge_gain * (u_d - e.u) + (x_u + x_uu * abs(u_d)) * u_d + self.integral
        lo, hi = self.allocation.surge_force_range(moment)
        out = self.allocation.allocate(min(hi, max(lo, surge)), moment)
        port, starboard = self.names
        return {port: thrust_to_command(self.mappings[port], out.port_thrust),
                starboard: thrust_to_command(self.mappings[starboard], out.starboard_thrust)}  # fmt: skip
