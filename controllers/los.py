"""Waypoint following by lookahead-based line-of-sight (LOS) guidance.

World frame ENU, positions (x, y) [m], headings [rad] counter-clockwise from
world +x. The active leg runs from the previous waypoint p_(k-1) (for the
first leg: the vessel position at the first update, or ``start``) to the
active waypoint p_k. With the leg's direction α_k = atan2(Δy, Δx), the
cross-track error (positive when the vessel is to the left of the leg) is

    e = -(x - x_(k-1)) sin α_k + (y - y_(k-1)) cos α_k

and the desired heading aims at a point the lookahead distance Δ ahead on
the leg (Fossen, *Handbook of Marine Craft Hydrodynamics and Motion
Control*, 2011, §10.3.2):

    ψ_d = α_k - atan(e / Δ)

The vessel switches to the next waypoint once it is inside the acceptance
radius of the active one. After the last waypoint :attr:`finished` is True
and the desired heading stays the last leg's direction.

For the speed loop the guidance also tells how far the active waypoint is
(:attr:`distance_to_waypoint` [m]) and how much the path turns there
(:attr:`turn_at_waypoint` [rad]: the angle between the active leg and the
next one, π at the last waypoint, where the vessel stops).
A lookahead of about 1.5-3 boat lengths gives smooth convergence.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from usv_mujoco.controllers.gains import ControllerError, check_finite, check_positive
from usv_mujoco.physics.frames import rotate_inverse, rotation_z, wrap_angle
from usv_mujoco.physics.jit import compiled

__all__ = ["LineOfSightGuidance"]


#: Slots of the guidance state: active waypoint index, start of the active leg (and whether there is one),
#: the last leg direction [rad], cross-track error [m] and distance to the active waypoint [m].
LOS_INDEX, LOS_START_X, LOS_START_Y, LOS_HAS_START, LOS_LEG_ANGLE, LOS_CROSS_TRACK, LOS_DISTANCE = range(7)
LOS_STATE_SIZE = 7


@compiled
def los_step(waypoints, s, lookahead, radius, x, y):
    """Desired heading ψ_d [rad] in [-π, π) at (x, y) [m]: the guidance law of the module docstring on the
    (m, 2) ``waypoints`` [m] with state ``s`` (LOS_* slots), which it advances."""
    if s[LOS_HAS_START] == 0.0:
        s[LOS_START_X] = x
        s[LOS_START_Y] = y
        s[LOS_HAS_START] = 1.0
    n = waypoints.shape[0]
    while int(s[LOS_INDEX]) < n:
        k = int(s[LOS_INDEX])
        wx, wy = waypoints[k, 0], waypoints[k, 1]
        sx, sy = s[LOS_START_X], s[LOS_START_Y]
        leg = math.hypot(wx - sx, wy - sy)
        # passed the waypoint along the leg (missed the circle on a wide turn)
        along = ((x - sx) * (wx - sx) + (y - sy) * (wy - sy)) / leg if leg > 0 else 0.0
        if math.hypot(wx - x, wy - y) >= radius and along < leg:
            break
        s[LOS_LEG_ANGLE] = math.atan2(wy - sy, wx - sx)
        s[LOS_START_X] = wx
        s[LOS_START_Y] = wy
        s[LOS_INDEX] += 1.0
    if int(s[LOS_INDEX]) >= n:
        s[LOS_CROSS_TRACK] = 0.0
        s[LOS_DISTANCE] = 0.0
        return wrap_angle(s[LOS_LEG_ANGLE])
    sx, sy = s[LOS_START_X], s[LOS_START_Y]
    k = int(s[LOS_INDEX])
    wx, wy = waypoints[k, 0], waypoints[k, 1]
    alpha = math.atan2(wy - sy, wx - sx)
    _, e, _ = rotate_inverse(rotation_z(alpha), x - sx, y - sy, 0.0)  # cross-track: left of the leg > 0
    s[LOS_LEG_ANGLE] = alpha
    s[LOS_CROSS_TRACK] = e
    s[LOS_DISTANCE] = math.hypot(wx - x, wy - y)
    return wrap_angle(alpha - math.atan(e / lookahead))


@compiled
def los_turn(waypoints, s):
    """How much the path turns at the active waypoint [rad], in [0, π]: π at the last (the vessel stops)."""
    k = int(s[LOS_INDEX])
    if k + 1 >= waypoints.shape[0] or s[LOS_HAS_START] == 0.0:
        return math.pi
    sx, sy = s[LOS_START_X], s[LOS_START_Y]
    wx, wy = waypoints[k, 0], waypoints[k, 1]
    nx, ny = waypoints[k + 1, 0], waypoints[k + 1, 1]
    return abs(wrap_angle(math.atan2(ny - wy, nx - wx) - math.atan2(wy - sy, wx - sx)))


class LineOfSightGuidance:
    """Lookahead LOS guidance along a list of waypoints (see the module docstring).

    Args:
        waypoints: (x, y) world positions [m], at least one; consecutive
            waypoints must differ.
        lookahead: lookahead distance Δ [m], > 0.
        acceptance_radius: switching distance to the active waypoint [m], > 0.
        start: start of the first leg (x, y) [m]; None: the position at the
            first update.

    Raises:
        ControllerError: an empty list, a non-finite coordinate, repeated
            consecutive waypoints, or a non-positive distance.
    """

    def __init__(
        self,
        waypoints: Sequence[tuple[float, float]],
        lookahead: float,
        acceptance_radius: float,
        start: tuple[float, float] | None = None,
    ) -> None:
        pts = []
        for i, p in enumerate(waypoints):
            if len(p) != 2:
                raise ControllerError(f"los.waypoints[{i}] must be (x, y), got {p!r}")
            pts.append(
                (
                    check_finite("los", f"waypoints[{i}].x", p[0]),
                    check_finite("los", f"waypoints[{i}].y", p[1]),
                )
            )
        if not pts:
            raise ControllerError("los.waypoints must hold at least one (x, y) waypoint")
        for i in range(1, len(pts)):
            if pts[i] == pts[i - 1]:
                raise ControllerError(f"los.waypoints[{i}] repeats waypoints[{i - 1}] {pts[i]!r}: legs need a length")
        self._waypoints = tuple(pts)
        #: the waypoints as an (m, 2) array [m] (what the compiled law reads)
        self.points = np.array(pts, dtype=float).reshape(-1, 2)
        self._lookahead = check_positive("los", "lookahead", lookahead)
        self._radius = check_positive("los", "acceptance_radius", acceptance_radius)
        #: the guidance state (LOS_* slots), which the compiled law advances
        self.state = np.zeros(LOS_STATE_SIZE)
        self.state[LOS_DISTANCE] = math.inf
        if start is not None:
            self.state[LOS_START_X] = check_finite("los", "start.x", start[0])
            self.state[LOS_START_Y] = check_finite("los", "start.y", start[1])
            self.state[LOS_HAS_START] = 1.0

    @property
    def waypoints(self) -> tuple[tuple[float, float], ...]:
        """The waypoints (x, y) [m]."""
        return self._waypoints

    @property
    def lookahead(self) -> float:
        """Lookahead distance Δ [m]."""
        return self._lookahead

    @property
    def acceptance_radius(self) -> float:
        """Switching radius [m]."""
        return self._radius

    @property
    def active_index(self) -> int:
        """Index of the waypoint being approached (== len(waypoints) when finished)."""
        return int(self.state[LOS_INDEX])

    @property
    def finished(self) -> bool:
        """True once the last waypoint has been reached."""
        return self.active_index >= len(self._waypoints)

    @property
    def cross_track_error(self) -> float:
        """Cross-track error of the last update [m] (positive: left of the leg)."""
        return float(self.state[LOS_CROSS_TRACK])

    @property
    def distance_to_waypoint(self) -> float:
        """Distance from the last update's position to the active waypoint [m] (0 when finished)."""
        return float(self.state[LOS_DISTANCE])

    @property
    def turn_at_waypoint(self) -> float:
        """How much the path turns at the active waypoint [rad], in [0, π]: π at the last (the vessel stops)."""
        return float(los_turn(self.points, self.state))

    @property
    def leg_start(self) -> tuple[float, float] | None:
        """Where the active leg starts (x, y) [m]: the previous waypoint, or the first position."""
        s = self.state
        return (float(s[LOS_START_X]), float(s[LOS_START_Y])) if s[LOS_HAS_START] else None

    def update(self, x: float, y: float) -> float:
        """Desired heading ψ_d [rad] in [-π, π) for the vessel at (x, y) [m] (world)."""
        x = check_finite("los.update", "x", x)
        y = check_finite("los.update", "y", y)
        return float(los_step(self.points, self.state, self._lookahead, self._radius, x, y))
