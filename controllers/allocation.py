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
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from usv_mujoco.controllers.gains import ControllerError, check_finite
from usv_mujoco.physics.jit import buffer, compiled, record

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


#: Record of the compiled allocation (lateral positions [m], thrust limits [N], yaw-moment range [N m]).
ALLOCATION_LAW = np.dtype(
    [(n, "f8") for n in ("port_y", "starboard_y", "port_lo", "port_hi", "starboard_lo", "starboard_hi", "n_lo",
                         "n_hi")],
    align=True,
)  # fmt: skip


@compiled
def x_interval(slope, offset, lo, hi):
    """Interval of X with lo <= slope * X + offset <= hi (may be empty: a > b)."""
    if slope == 0.0:
        return (-math.inf, math.inf) if lo <= offset <= hi else (math.inf, -math.inf)
    a, b = (lo - offset) / slope, (hi - offset) / slope
    return (a, b) if slope > 0 else (b, a)


@compiled
def allocation_forward(al, port_thrust, starboard_thrust):
    """Surge force X [N] and yaw moment N [N m] of the two thrusts [N] (module docstring)."""
    return port_thrust + starboard_thrust, -al.port_y * port_thrust - al.starboard_y * starboard_thrust


@compiled
def allocation_thrusts(al, surge_force, yaw_moment):
    """(T_p, T_s) [N] of a request, unlimited (the module docstring's inverse)."""
    span = al.port_y - al.starboard_y
    return -(yaw_moment + al.starboard_y * surge_force) / span, (yaw_moment + al.port_y * surge_force) / span


@compiled
def surge_interval(al, yaw_moment):
    """Surge forces [N] with both thrusts within their limits at ``yaw_moment`` [N m] (may be empty)."""
    span = al.port_y - al.starboard_y
    # T_p and T_s are affine in X at fixed N (allocation_thrusts).
    ap, bp = x_interval(-al.starboard_y / span, -yaw_moment / span, al.port_lo, al.port_hi)
    as_, bs = x_interval(al.port_y / span, yaw_moment / span, al.starboard_lo, al.starboard_hi)
    return max(ap, as_), min(bp, bs)


@compiled
def surge_range(al, yaw_moment):
    """Feasible surge forces [N] while producing ``yaw_moment`` [N m], first clipped to its range."""
    n = min(max(yaw_moment, al.n_lo), al.n_hi)
    a, b = surge_interval(al, n)
    if a > b:  # only by rounding at the extreme moments
        a = b = 0.5 * (a + b)
    return a, b


@compiled
def allocate_thrusts(al, x_req, n_req):
    """Thrusts for a request, yaw moment first (module docstring): (T_p, T_s, X, N, saturated)."""
    n = min(max(n_req, al.n_lo), al.n_hi)
    x_lo, x_hi = surge_range(al, n)
    x = min(max(x_req, x_lo), x_hi)
    tp, ts = allocation_thrusts(al, x, n)
    # Remove rounding excursions beyond the limits (of order 1e-13 N).
    tp = min(max(tp, al.port_lo), al.port_hi)
    ts = min(max(ts, al.starboard_lo), al.starboard_hi)
    x_out, n_out = allocation_forward(al, tp, ts)
    scale_x = max(abs(x_req), abs(al.port_lo), abs(al.port_hi), abs(al.starboard_lo), abs(al.starboard_hi))
    scale_n = max(abs(n_req), abs(al.n_lo), abs(al.n_hi))
    saturated = abs(x_out - x_req) > _TOL * scale_x or abs(n_out - n_req) > _TOL * scale_n
    return tp, ts, x_out, n_out, saturated


@compiled
def allocate_of(law_buffer, x_req, n_req):
    """:func:`allocate_thrusts` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return allocate_thrusts(law_buffer.view(ALLOCATION_LAW)[0], x_req, n_req)


@compiled
def surge_range_of(law_buffer, yaw_moment):
    """:func:`surge_range` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return surge_range(law_buffer.view(ALLOCATION_LAW)[0], yaw_moment)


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
    if TYPE_CHECKING:  # set by __post_init__, not fields of the dataclass
        law: np.recarray
        _law: np.ndarray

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

        law = record(ALLOCATION_LAW)
        law.port_y, law.starboard_y = self.port_y, self.starboard_y
        (law.port_lo, law.port_hi), (law.starboard_lo, law.starboard_hi) = self.port_limits, self.starboard_limits
        corners = [allocation_forward(law[0], tp, ts)[1] for tp in self.port_limits for ts in self.starboard_limits]
        law.n_lo, law.n_hi = min(corners), max(corners)
        #: the compiled law's record (:data:`ALLOCATION_LAW`)
        object.__setattr__(self, "law", law)
        object.__setattr__(self, "_law", buffer(law))

    @functools.cached_property
    def yaw_moment_range(self) -> tuple[float, float]:
        """Smallest and largest yaw moment the thrusters can produce [N m]."""
        return float(self.law.n_lo[0]), float(self.law.n_hi[0])

    def forward(self, port_thrust: float, starboard_thrust: float) -> tuple[float, float]:
        """Surge force X [N] and yaw moment N [N m] of the two thrusts [N]."""
        return allocation_forward(self.law[0], port_thrust, starboard_thrust)

    def surge_force_range(self, yaw_moment: float) -> tuple[float, float]:
        """Feasible surge forces [N] while producing ``yaw_moment`` [N m].

        A yaw moment outside :attr:`yaw_moment_range` is first clipped to it
        (at the extremes the interval shrinks to a single value).
        """
        return surge_range_of(self._law, check_finite("allocation", "yaw_moment", yaw_moment))

    def allocate(self, surge_force: float, yaw_moment: float) -> AllocationResult:
        """Thrusts for a desired surge force X [N] and yaw moment N [N m].

        Keeps the yaw moment first when a thrust would exceed its limits (see
        the module docstring).

        Raises:
            ControllerError: a non-finite request.
        """
        x_req = check_finite("allocation", "surge_force", surge_force)
        n_req = check_finite("allocation", "yaw_moment", yaw_moment)
        tp, ts, x_out, n_out, saturated = allocate_of(self._law, x_req, n_req)
        return AllocationResult(
            port_thrust=tp,
            starboard_thrust=ts,
            surge_force=x_out,
            yaw_moment=n_out,
            requested_surge_force=x_req,
            requested_yaw_moment=n_req,
            saturated=bool(saturated),
        )
