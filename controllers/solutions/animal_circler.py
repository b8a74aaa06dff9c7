"""Circle the platypuses and turtles, keep away from the crocodiles: the built-in solution of VRX's wildlife
encounter.

VRX reports every animal once a second while the task runs (``readings["animals"]``:
:class:`usv_mujoco.tasks.wildlife.AnimalReport`): its type (crocodile: avoid; platypus: circle clockwise;
turtle: counter-clockwise) and WGS-84 position, turned here into world ENU around the task's origin. The animals
to circle are visited nearest first (from where the vessel is when the previous one is done); each is circled
at :data:`RADIUS` (inside VRX's 10 m engagement distance, outside any contact) by steering for the point of
that circle :data:`LEAD` ahead of the vessel's bearing φ from the animal (φ + s LEAD, s = +1 counter-clockwise,
−1 clockwise), slower near it, and with the heading set :data:`TURN_LEAD` further into the turn, the lag of
the autopilot's heading loop in a steady turn (without it the circle sailed is 9-12 m wide).
An animal is done when the vessel has swept a full turn and a margin around it between :data:`INNER` and
:data:`COUNTED` (VRX counts 8 gates: one turn inside 10 m).

The crocodiles are kept away from: when the heading's ray passes within :data:`KEEP` of a crocodile ahead
(within :data:`LOOK` of it), the heading becomes the tangent to the circle of radius KEEP around it, on the
side nearer the wanted heading (held until that crocodile is clear); inside KEEP, away from it. Headings and
speeds go to the vessel's autopilot; the pose is the GPS/IMU estimate. Plain math on the readings: no MuJoCo,
no true state.

Units SI; world ENU z-up; angles [rad].
"""

from __future__ import annotations

import math

__all__ = ["AnimalCircler"]

#: the circle's radius around an animal [m], the look-ahead on it [rad], the turn swept before moving on [rad]
RADIUS = 5.0
LEAD = 0.9
SWEEP = 2.0 * math.pi + 0.8
#: the distances between which the turn swept counts [m] (inside VRX's 10 m; not across the centre)
INNER, COUNTED = 3.0, 9.0
#: the heading lead while circling [rad]: the heading loop's lag in a turn of that circle at that speed
TURN_LEAD = 0.5
#: the distance kept from a crocodile [m] and how far ahead one is looked for [m]
KEEP = 18.0
LOOK = 40.0
#: the speeds [m/s]: cruising, and near the animal circled (within 14 m)
SPEED, CIRCLING_SPEED = 1.6, 0.7
#: VRX's types of the animals to circle: +1 counter-clockwise, -1 clockwise
DIRECTIONS = {"turtle": 1.0, "platypus": -1.0}


class AnimalCircler:
    """Circle the animals the pose reports name (module docstring) with ``autopilot`` (its speed and heading
    loops), positions around the geodetic ``origin``."""

    def __init__(self, autopilot, origin) -> None:
        self.autopilot, self.origin = autopilot, origin
        self.done: set[int] = set()
        self.target: int | None = None
        self.swept = 0.0
        self._angle: float | None = None  # the vessel's bearing from the target at the last period
        self._side: tuple[int, float] | None = None  # the crocodile being passed and on which side (+1: its left)

    def _positions(self, report) -> dict[int, tuple[str, float, float]]:
        from usv_mujoco.sensors.geodesy import to_enu

        out = {}
        for a in report.animals:
            x, y, _ = to_enu(a.latitude, a.longitude, a.altitude, self.origin)
            out[a.order] = (a.type, float(x), float(y))
        return out

    def commands(self, estimate, readings) -> dict[str, float] | None:
        """Thruster commands for one control period from the pose ``estimate`` (a PlanarEstimate) and the latest
        ``readings`` (no report yet: hold still)."""
        report = readings.get("animals")
        if report is None:
            self.autopilot.set_speed(0.0)
            self.autopilot.set_heading(estimate.yaw)
            return self._step(estimate)
        animals = self._positions(report)
        x, y = estimate.x, estimate.y
        if self.target is None or self.target not in animals:
            left = [i for i, (kind, _, _) in animals.items() if kind in DIRECTIONS and i not in self.done]
            if not left:  # all circled: wait
                self.autopilot.set_speed(0.0)
                self.autopilot.set_heading(estimate.yaw)
                return self._step(estimate)
            self.target = min(left, key=lambda i: math.hypot(animals[i][1] - x, animals[i][2] - y))
            self.swept, self._angle = 0.0, None
        kind, ax, ay = animals[self.target]
        direction = DIRECTIONS[kind]
        angle = math.atan2(y - ay, x - ax)
        if INNER <= math.hypot(x - ax, y - ay) <= COUNTED:  # on the circle: count the turn swept its way
            if self._angle is not None:
                step = math.remainder(angle - self._angle, 2.0 * math.pi)
                self.swept += step * direction
            self._angle = angle
        if self.swept >= SWEEP:
            self.done.add(self.target)
            self.target = None
            return self.commands(estimate, readings)
        rho = math.hypot(x - ax, y - ay)
        aim = angle + direction * LEAD  # a point on the circle ahead of the vessel's bearing from the animal
        heading = math.atan2(ay + RADIUS * math.sin(aim) - y, ax + RADIUS * math.cos(aim) - x)
        if rho < 14.0:  # turning on the circle: lead the heading loop by the lag it has in a steady turn
            heading += direction * TURN_LEAD
        heading = self._around_crocodiles(
            x, y, heading, [(px, py) for k, px, py in animals.values() if k == "crocodile"]
        )
        self.autopilot.set_speed(CIRCLING_SPEED if rho < 14.0 else SPEED)
        self.autopilot.set_heading(heading)
        return self._step(estimate)

    def _around_crocodiles(self, x: float, y: float, heading: float, crocodiles) -> float:
        """``heading``, or the tangent past the nearest crocodile its ray passes within KEEP of (module
        docstring)."""
        ux, uy = math.cos(heading), math.sin(heading)
        nearest = None
        for i, (cx, cy) in enumerate(crocodiles):
            distance = math.hypot(cx - x, cy - y)
            along = (cx - x) * ux + (cy - y) * uy
            across = -(cx - x) * uy + (cy - y) * ux  # > 0: the crocodile left of the ray
            if (distance < KEEP or (0.0 < along < LOOK and abs(across) < KEEP)) and (
                    nearest is None or distance < nearest[0]):  # fmt: skip
                nearest = (distance, i, cx, cy, across)
        if nearest is None:
            self._side = None
            return heading
        distance, i, cx, cy, across = nearest
        if self._side is None or self._side[0] != i:
            self._side = (i, -1.0 if across >= 0.0 else 1.0)  # pass it on the right when it is on the left
        side = self._side[1]
        bearing = math.atan2(cy - y, cx - x)
        if distance <= KEEP:
            return bearing + side * (math.pi / 2.0 + 0.4 * (KEEP - distance) / KEEP * math.pi)
        return bearing + side * math.asin(KEEP / distance)

    def _step(self, e) -> dict[str, float]:
        return self.autopilot.commands(e.t, e.x, e.y, e.yaw, e.u, e.v, e.r)
