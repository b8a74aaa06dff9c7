"""Follow a moving pinger by listening to it: the built-in solution of VRX's acoustic tracking.

The receiver gives, once a second, the range r, bearing β and elevation ε of the pinger in the vessel's frame
(VRX's noise: σ 3 m on the range, 0.01 rad on the angles). VRX places the pinger :data:`HEIGHT` (2 m) above the
receiver's plane, so near it the elevation says the horizontal distance far better than the range does:
d_e = h / tan ε has σ h σ_ε / sin² ε (0.15 m at 5 m), d_r = r cos ε has σ 3 cos ε m; the two are weighted by
their inverse variances. With the vessel's estimated pose (x, y, ψ) (its GPS and IMU:
:mod:`usv_mujoco.controllers.estimation`) a reading places the pinger at (x, y) + d (cos(ψ + β), sin(ψ + β)).

:class:`PingerFilter` smooths those fixes with a constant-velocity α-β filter (α = 0.5, β = 0.2 at 1 Hz).
:class:`PingerTracker` asks for the pinger's estimated velocity plus :data:`GAIN` times the way to where
the pinger will be :data:`LEAD` from now (its heading and, capped, its size): alongside the pinger the
vessel keeps its pace instead of turning round it; the speed and heading loops of the vessel's autopilot do
the rest. The pinger swims through the obstacles (it has no collision); the vessel keeps off
them with its lidar: when the latest scan has points above the water within :data:`CORRIDOR` of the way the
heading points, closer than :data:`LOOK_AHEAD`, it turns :data:`SWERVE` to the side with the fewer of them
and slows; pinned against one (slower than :data:`STUCK_SPEED` for :data:`STUCK_TIME` while asked to go), it
backs off for :data:`BACK_TIME` at :data:`BACK_SPEED`. Plain math on the readings: no MuJoCo, no true state.

Units SI; world ENU z-up; angles [rad].
"""

from __future__ import annotations

import math

__all__ = ["PingerFilter", "PingerTracker", "horizontal_distance"]

#: the pinger's height above the receiver [m] (VRX's pinger_depth, +2.0), and the receiver's noise
HEIGHT = 2.0
RANGE_SIGMA, ANGLE_SIGMA = 3.0, 0.01
#: the α-β filter's gains
ALPHA, BETA = 0.5, 0.2
#: how far ahead the pinger is aimed at [s], the pull to it [1/s], the speed cap [m/s]
LEAD = 1.5
GAIN = 0.5
MAX_SPEED = 3.0
#: the lidar's look: half the width of the way kept clear [m], how far ahead [m], the turn away [rad], the
#: speed then [m/s]
CORRIDOR, LOOK_AHEAD, SWERVE, SWERVE_SPEED = 2.5, 9.0, 0.7, 0.8
#: pinned: slower than this [m/s] for this long [s] while asked for more than twice it; then backing off for
#: this long [s] at this speed [m/s]
STUCK_SPEED, STUCK_TIME, BACK_TIME, BACK_SPEED = 0.2, 2.0, 3.0, -0.8


def horizontal_distance(range_: float, elevation: float, height: float = HEIGHT) -> float:
    """The horizontal distance [m] to the pinger from a reading: d_r = r cos ε and d_e = h / tan ε weighted by
    their inverse variances (module docstring); d_r alone where ε says nothing (ε <= 0.02 rad)."""
    d_range = max(range_ * math.cos(elevation), 0.0)
    if elevation <= 0.02:
        return d_range
    d_elevation = height / math.tan(elevation)
    var_range = (RANGE_SIGMA * math.cos(elevation)) ** 2
    var_elevation = (height * ANGLE_SIGMA / math.sin(elevation) ** 2) ** 2
    return (d_range / var_range + d_elevation / var_elevation) / (1.0 / var_range + 1.0 / var_elevation)


class PingerFilter:
    """The pinger's position and velocity from fixes (module docstring)."""

    def __init__(self) -> None:
        self.position: tuple[float, float] | None = None
        self.velocity = (0.0, 0.0)
        self.t = 0.0

    def add(self, t: float, x: float, y: float) -> None:
        """A fix (x, y) [m] at time ``t`` [s]."""
        if self.position is None:
            self.position, self.t = (x, y), t
            return
        dt = max(t - self.t, 1e-3)
        px, py = self.predict(t)
        rx, ry = x - px, y - py
        self.position = (px + ALPHA * rx, py + ALPHA * ry)
        self.velocity = (self.velocity[0] + BETA / dt * rx, self.velocity[1] + BETA / dt * ry)
        self.t = t

    def predict(self, t: float) -> tuple[float, float]:
        """The position [m] at time ``t`` [s] (the last estimate moved at the estimated velocity)."""
        assert self.position is not None
        return (self.position[0] + self.velocity[0] * (t - self.t),
                self.position[1] + self.velocity[1] * (t - self.t))  # fmt: skip


class PingerTracker:
    """Follow the pinger receiver ``receiver`` hears (module docstring) with ``autopilot`` (its speed and
    heading loops)."""

    def __init__(self, autopilot, receiver: str = "pinger", lidar=None) -> None:
        self.autopilot, self.receiver = autopilot, receiver
        self.filter = PingerFilter()
        self._heard: float | None = None
        self.lidar = lidar  # the lidar's spec (its name and mount), or None: no avoiding
        self._slow_since: float | None = None  # since when it has been pinned
        self._back_until = -math.inf  # backing off until then [s]

    def _clear(self, heading: float, estimate, readings) -> tuple[float, bool]:
        """``heading``, or a turn away from what the lidar sees in the way (module docstring); whether it turned."""
        if self.lidar is None or (scan := readings.get(self.lidar.name)) is None or not len(scan.points):
            return heading, False
        import numpy as np

        points = scan.points + np.asarray(self.lidar.position, float)  # body axes (the mount is level)
        points = points[points[:, 2] > 0.05]  # above the water: buoys, not waves
        turn = heading - estimate.yaw
        c, s = math.cos(turn), math.sin(turn)
        ahead = points[:, 0] * c + points[:, 1] * s
        across = -points[:, 0] * s + points[:, 1] * c
        blocking = (ahead > 0.0) & (ahead < LOOK_AHEAD) & (np.abs(across) < CORRIDOR)
        if not blocking.any():
            return heading, False
        left = int(np.count_nonzero(across[blocking] > 0.0))
        return heading + (-SWERVE if left >= blocking.sum() - left else SWERVE), True

    def _pinned(self, estimate, speed: float) -> bool:
        """Whether to back off now: pinned for STUCK_TIME (module docstring), or already backing off."""
        t = estimate.t
        if t < self._back_until:
            return True
        if estimate.u < STUCK_SPEED and speed > 2.0 * STUCK_SPEED:
            if self._slow_since is None:
                self._slow_since = t
            elif t - self._slow_since > STUCK_TIME:
                self._back_until, self._slow_since = t + BACK_TIME, None
                return True
        else:
            self._slow_since = None
        return False

    def commands(self, estimate, readings) -> dict[str, float] | None:
        """Thruster commands for one control period from the pose ``estimate`` (a PlanarEstimate) and the latest
        ``readings`` (nothing heard yet: hold still)."""
        ping = readings.get(self.receiver)
        if ping is not None and ping.t != self._heard:
            self._heard = ping.t
            v = ping.values
            d = horizontal_distance(v["range"], v["elevation"])
            theta = estimate.yaw + v["bearing"]
            self.filter.add(ping.t, estimate.x + d * math.cos(theta), estimate.y + d * math.sin(theta))
        if self.filter.position is None:
            self.autopilot.set_speed(0.0)
            self.autopilot.set_heading(estimate.yaw)
        else:
            tx, ty = self.filter.predict(estimate.t + LEAD)
            vx = self.filter.velocity[0] + GAIN * (tx - estimate.x)  # the pinger's velocity and a pull to it
            vy = self.filter.velocity[1] + GAIN * (ty - estimate.y)
            heading, swerved = self._clear(math.atan2(vy, vx), estimate, readings)
            speed = min(MAX_SPEED, math.hypot(vx, vy))
            speed = min(speed, SWERVE_SPEED) if swerved else speed
            if self._pinned(estimate, speed):
                speed, heading = BACK_SPEED, estimate.yaw
            self.autopilot.set_speed(speed)
            self.autopilot.set_heading(heading)
        e = estimate
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)
