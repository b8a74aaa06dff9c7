"""Thrust allocation for two fixed thrusters pointing along body +x.

Body frame FLU (x forward, y port, z up), moments about the centre of mass.
With the port thruster at lateral position ``y_port`` and the starboard one
at ``y_stbd`` (both signed, relative to the CoM; normally
``y_port = +y_p > 0 > y_stbd = -y_s``), thrusts T_p, T_s [N] give

    X = T_p + T_s                      surge force [N]
    N = -y_port T_p - y_stbd T_s       yaw moment about body z [N m]
      = y_s T_s - y_p T_p

(PHYSICS.md §1: more starboard thrust turns the boat to port, N > 0.)
The inverse for a feasible request is

    T_p = -(N + y_stbd X) / (y_port - y_stbd),   T_s = (N + y_port X) / (y_port - y_stbd).

Saturation policy (yaw moment first): each thrust is limited to its
[min, max] interval (the mapping's achievable thrust). If the request is not
feasible, the yaw moment is kept and the surge force is moved to the nearest
value that is feasible with that moment; only when the yaw moment itself
cannot be produced is it clipped to the nearest achievable moment (and the
surge force then takes the one value left). Steering authority is therefore
never traded for speed. :attr:`AllocationResult.saturated` reports it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

from usv_mujoco.controllers.pid import ControllerError, check_finite

__all__ = ["AllocationResult", "TwinThrusterAllocation"]

#: Relative tolerance used to decide whether the result differs from the request.
_TOL = 1e-9


class AllocationResult(NamedTuple):
    """Outcome of one allocation (an immutable record; a NamedTuple because it is built every control period).

    Attributes:
        port_thrust: port thruster thrust [N].
        starboard_thrust: starboard thruster thrust [N].
        surge_force: surge force the thrusts produce [N] (body x).
        yaw_moment: yaw moment the thrusts produce [N m] (about body z, at the CoM).
        requested_surge_force: the requested surge force [N].
        requested_yaw_moment: the requested yaw moment [N m].
        saturated: True when a thrust limit forced a change of the request.
    """

    port_thrust: float
    starboard_thrust: float
    surge_force: float
    yaw_moment: float
    requested_surge_force: float
    requested_yaw_moment: float
    saturated: bool


def _x_interval(slope: float, offset: float, lo: float, hi: float) -> tuple[float, float]:
    """Interval of X with lo <= slope * X + offset <= hi (may be empty: a > b)."""
    if slope == 0.0:
        return (-math.inf, math.inf) if lo <= offset <= hi else (math.inf, -math.inf)
    a, b = (lo - offset) / slope, (hi - offset) / slope
    return (a, b) if slope > 0 else (b, a)


@dataclass(frozen=True)
class TwinThrusterAllocation:
    """Allocation of (X, N) to two fixed thrusters (see the module docstring).

    Attributes:
        port_y: lateral position of the port thruster relative to the CoM [m]
            (body y; normally > 0).
        starboard_y: lateral position of the starboard thruster relative to the
            CoM [m] (body y; normally < 0); must be < port_y.
        port_limits: (min, max) thrust of the port thruster [N], min < 0 < max.
        starboard_limits: (min, max) thrust of the starboard thruster [N].
    """

    port_y: float
    starboard_y: float
    port_limits: tuple[float, float]
    starboard_limits: tuple[float, float]

    def __post_init__(self) -> None:
        check_finite("allocation", "port_y", self.port_y)
        check_finite("allocation", "starboard_y", self.starboard_y)
        if not self.port_y > self.starboard_y:
            raise ControllerError(
                f"allocation.port_y must be > starboard_y (port thruster to port of the "
                f"starboard one), got port_y={self.port_y!r}, starboard_y={self.starboard_y!r}"
            )
        for name in ("port_limits", "starboard_limits"):
            lim = getattr(self, name)
            if len(lim) != 2:
                raise ControllerError(f"allocation.{name} must be (min, max), got {lim!r}")
            lo = check_finite("allocation", f"{name}[0]", lim[0])
            hi = check_finite("allocation", f"{name}[1]", lim[1])
            if not lo <= 0.0 <= hi or lo == hi:
                raise ControllerError(f"allocation.{name} must satisfy min <= 0 <= max and min < max, got {lim!r}")
            object.__setattr__(self, name, (lo, hi))

    @functools.cached_property
    def yaw_moment_range(self) -> tuple[float, float]:
        """Smallest and largest yaw moment the thrusters can produce [N m]."""
        values = [self.forward(tp, ts)[1] for tp in self.port_limits for ts in self.starboard_limits]
        return min(values), max(values)

    def forward(self, port_thrust: float, starboard_thrust: float) -> tuple[float, float]:
        """Surge force X [N] and yaw moment N [N m] of the two thrusts [N]."""
        x = port_thrust + starboard_thrust
        n = -self.port_y * port_thrust - self.starboard_y * starboard_thrust
        return x, n

    def _thrusts(self, surge_force: float, yaw_moment: float) -> tuple[float, float]:
        span = self.port_y - self.starboard_y
        tp = -(yaw_moment + self.starboard_y * surge_force) / span
        ts = (yaw_moment + self.port_y * surge_force) / span
        return tp, ts

    def _surge_interval(self, yaw_moment: float) -> tuple[float, float]:
        span = self.port_y - self.starboard_y
        # T_p and T_s are affine in X at fixed N (see _thrusts).
        ap, bp = _x_interval(-self.starboard_y / span, -yaw_moment / span, *self.port_limits)
        as_, bs = _x_interval(self.port_y / span, yaw_moment / span, *self.starboard_limits)
        return max(ap, as_), min(bp, bs)

    def surge_force_range(self, yaw_moment: float) -> tuple[float, float]:
        """Feasible surge forces [N] while producing ``yaw_moment`` [N m].

        A yaw moment outside :attr:`yaw_moment_range` is first clipped to it
        (at the extremes the interval shrinks to a single value).
        """
        n_lo, n_hi = self.yaw_moment_range
        n = min(max(check_finite("allocation", "yaw_moment", yaw_moment), n_lo), n_hi)
        a, b = self._surge_interval(n)
        if a > b:  # only by rounding at the extreme moments
            a = b = 0.5 * (a + b)
        return a, b

    def allocate(self, surge_force: float, yaw_moment: float) -> AllocationResult:
        """Thrusts for a desired surge force X [N] and yaw moment N [N m].

        Keeps the yaw moment first when a thrust would exceed its limits (see
        the module docstring).

        Raises:
            ControllerError: a non-finite request.
        """
        x_req = check_finite("allocation", "surge_force", surge_force)
        n_req = check_finite("allocation", "yaw_moment", yaw_moment)
        n_lo, n_hi = self.yaw_moment_range
        n = min(max(n_req, n_lo), n_hi)
        x_lo, x_hi = self.surge_force_range(n)
        x = min(max(x_req, x_lo), x_hi)
        tp, ts = self._thrusts(x, n)
        # Remove rounding excursions beyond the limits (of order 1e-13 N).
        tp = min(max(tp, self.port_limits[0]), self.port_limits[1])
        ts = min(max(ts, self.starboard_limits[0]), self.starboard_limits[1])
        x_out, n_out = self.forward(tp, ts)
        scale_x = max(abs(x_req), *map(abs, self.port_limits + self.starboard_limits))
        scale_n = max(abs(n_req), abs(n_lo), abs(n_hi))
        saturated = abs(x_out - x_req) > _TOL * scale_x or abs(n_out - n_req) > _TOL * scale_n
        return AllocationResult(
            port_thrust=tp,
            starboard_thrust=ts,
            surge_force=x_out,
            yaw_moment=n_out,
            requested_surge_force=x_req,
            requested_yaw_moment=n_req,
            saturated=saturated,
        )
