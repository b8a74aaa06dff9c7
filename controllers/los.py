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

from usv_mujoco.controllers.pid import ControllerError, check_finite, check_positive
from usv_mujoco.frames import rotate_inverse, rotation_z, wrap_angle

__all__ = ["LineOfSightGuidance"]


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
        self._lookahead = check_positive("los", "lookahead", lookahead)
        self._radius = check_positive("los", "acceptance_radius", acceptance_radius)
        self._leg_start: tuple[float, float] | None = None
        if start is not None:
            self._leg_start = (
                check_finite("los", "start.x", start[0]),
                check_finite("los", "start.y", start[1]),
            )
        self._index = 0
        self._leg_angle = 0.0
        self._cross_track = 0.0
        self._distance = math.inf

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
        return self._index

    @property
    def finished(self) -> bool:
        """True once the last waypoint has been reached."""
        return self._index >= len(self._waypoints)

    @property
    def cross_track_error(self) -> float:
        """Cross-track error of the last update [m] (positive: left of the leg)."""
        return self._cross_track

    @property
    def distance_to_waypoint(self) -> float:
        """Distance from the last update's position to the active waypoint [m] (0 when finished)."""
        return self._distance

    @property
    def turn_at_waypoint(self) -> float:
        """How much the path turns at the active waypoint [rad], in [0, π]: π at the last (the vessel stops)."""
        k = self._index
        if k + 1 >= len(self._waypoints) or self._leg_start is None:
            return math.pi
        (sx, sy), (wx, wy), (nx, ny) = self._leg_start, self._waypoints[k], self._waypoints[k + 1]
        return abs(wrap_angle(math.atan2(ny - wy, nx - wx) - math.atan2(wy - sy, wx - sx)))

    @property
    def leg_start(self) -> tuple[float, float] | None:
        """Where the active leg starts (x, y) [m]: the previous waypoint, or the first position."""
        return self._leg_start

    def update(self, x: float, y: float) -> float:
        """Desired heading ψ_d [rad] in [-π, π) for the vessel at (x, y) [m] (world)."""
        x = check_finite("los.update", "x", x)
        y = check_finite("los.update", "y", y)
        if self._leg_start is None:
            self._leg_start = (x, y)
        while not self.finished:
            wx, wy = self._waypoints[self._index]
            sx, sy = self._leg_start
            leg = math.hypot(wx - sx, wy - sy)
            # passed the waypoint along the leg (missed the circle on a wide turn)
            along = ((x - sx) * (wx - sx) + (y - sy) * (wy - sy)) / leg if leg > 0 else 0.0
            if math.hypot(wx - x, wy - y) >= self._radius and along < leg:
                break
            self._leg_angle = math.atan2(wy - sy, wx - sx)
            self._leg_start = (wx, wy)
            self._index += 1
        if self.finished:
            self._cross_track = 0.0
            self._distance = 0.0
            return wrap_angle(self._leg_angle)
        sx, sy = self._leg_start
        wx, wy = self._waypoints[self._index]
        alpha = math.atan2(wy - sy, wx - sx)
        _, e, _ = rotate_inverse(rotation_z(alpha), x - sx, y - sy, 0.0)  # cross-track: left of the leg > 0
        self._leg_angle = alpha
        self._cross_track = e
        self._distance = math.hypot(wx - x, wy - y)
        return wrap_angle(alpha - math.atan(e / self._lookahead))
