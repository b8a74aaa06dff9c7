"""Holding a pose with thrusters that can push sideways: the WAM-V's X layout (4 angled thrusters).

With three or more thrusters (held at engine angle 0) whose directions and lever arms span the
plane (the X layout: two bow and two stern thrusters at ±45°), the hull is
fully actuated in surge, sway and yaw, so it can hold a position *and* a
heading against any disturbance it has the thrust for. Body FLU, moments
about the centre of mass (CoM); world ENU; SI units.

**Allocation** (:class:`MatrixAllocation`). Thruster i at (x_i, y_i)
relative to the CoM, pointing (c_i, s_i), with thrust T_i [N], gives the
body force τ = B T (the 3-DOF model's eq. (7) at engine angle 0):

    X = Σ c_i T_i,   Y = Σ s_i T_i,   N = Σ (x_i s_i − y_i c_i) T_i.

B (3 × n) must have rank 3. A request τ is met by the least-norm thrusts
T₀ = Bᵀ(B Bᵀ)⁻¹ τ; with one redundant thruster (n = 4) the thrusts
T₀ + λ k along B's null vector k give the same τ, and λ is chosen, closest
to 0, to keep every T_i inside its [min, max] (the reverse thrust of a
propeller is smaller than the forward). When no λ does, the request is
scaled by the largest s ≤ 1 for which one does (bisection), so the force
keeps its direction: a station keeper asking too much gets less of the
same, never a sideways error traded for a heading one.

**Control** (:class:`PoseKeeper`), a cascade per body axis:

- outer, position and heading → velocity: the goal's offset in body axes
  e_b [m] gives the velocity setpoint (u_d, v_d) = k_p e_b, its norm
  limited to ``max_speed``; the heading error e_ψ gives r_d = k_ψ e_ψ,
  limited to ``max_yaw_rate``;
- inner, velocity → force: a PI per axis, tuned like the surge loop
  (lambda tuning on m_i ν̇_i = F_i − d_i ν_i: kp = m_i/λ, ki = d_i/λ, with
  m_i the rigid plus added mass and d_i the damping's secant at
  ``design_speed``), plus the damping feed-forward D(ν_d) ν_d. Both come
  from the vessel's 3-DOF model (:class:`usv_mujoco.analysis.fossen3dof.Fossen3DOF`),
  as does B: one definition of the thruster geometry and the damping.
  The integrals take up the steady wind, wave drift and current, so at
  rest (ν = 0, hence ν_d = 0) the position and heading errors are zero.

λ = 1 s, k_p = 0.3 1/s and k_ψ = 0.4 1/s keep the outer loops ≥ 2.5× slower
than the inner ones. :class:`WaypointSequence
<usv_mujoco.controllers.station_keeping.WaypointSequence>` visits wayfinding
goals with one keeper each.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from usv_mujoco.controllers.gains import ControllerError, PidGains, check_finite, check_positive
from usv_mujoco.controllers.inverse_thrust import achievable_thrust_range, thrust_to_command
from usv_mujoco.controllers.pid import Pid
from usv_mujoco.physics.frames import wrap_angle

if TYPE_CHECKING:
    from usv_mujoco.description.params import VesselParams

__all__ = ["HolonomicGains", "MatrixAllocation", "PoseKeeper", "WrenchAllocation"]

#: Bisection steps for the scale of an infeasible request (2⁻⁴⁰ of the request).
_SCALE_STEPS = 40


class WrenchAllocation(NamedTuple):
    """One allocation: ``thrusts`` [N] per thruster (in the allocation's order), the body force they make
    ``achieved`` = (X [N], Y [N], N [N m]), the ``scale`` applied to the request (1: met), ``saturated``."""

    thrusts: tuple[float, ...]
    achieved: tuple[float, float, float]
    scale: float
    saturated: bool


class MatrixAllocation:
    """(X, Y, N) → thrusts of fixed thrusters (module docstring).

    Args:
        matrix: B, 3 × n: column i is the body force (X [N], Y [N], N [N m] about the CoM) of 1 N of
            thruster i at engine angle 0 (:meth:`usv_mujoco.analysis.fossen3dof.Fossen3DOF.allocation_matrix`).
        limits: (min, max) thrust of each thruster [N], min <= 0 < max.

    Raises:
        ControllerError: a matrix that is not 3 × n, non-finite entries, bad limits, or thrusters that
            cannot make every body force (rank of B below 3: e.g. all along body x).
    """

    def __init__(self, matrix, limits: Sequence[tuple[float, float]]) -> None:
        b = np.array(matrix, dtype=float)
        if b.ndim != 2 or b.shape[0] != 3 or b.shape[1] != len(limits) or not np.all(np.isfinite(b)):
            raise ControllerError(f"allocation needs a finite 3 x n matrix and n limits, got shape {b.shape} "
                                  f"and {len(limits)} limits")  # fmt: skip
        n = b.shape[1]
        lim = np.array([(check_finite("allocation", "min", lo), check_finite("allocation", "max", hi))
                        for lo, hi in limits], float).reshape(n, 2)  # fmt: skip
        if n and not (np.all(lim[:, 0] <= 0.0) and np.all(lim[:, 1] > 0.0)):
            raise ControllerError(f"allocation limits must satisfy min <= 0 < max, got {lim.tolist()}")
        if n < 3 or np.linalg.matrix_rank(b, tol=1e-6 * max(1.0, float(np.abs(b).max()))) < 3:
            raise ControllerError("these thrusters cannot make a sway force, a surge force and a yaw moment "
                                  "independently (thrust matrix of rank < 3): no holonomic allocation")  # fmt: skip
        self.matrix = b
        self.limits = lim
        self.pseudo_inverse = b.T @ np.linalg.inv(b @ b.T)
        null = np.linalg.svd(b)[2][3:]  # rows spanning B's null space
        self.null = null[0] if len(null) == 1 else None  # only one redundant thruster is used for the limits

    def allocate(self, surge_force: float, sway_force: float, yaw_moment: float) -> WrenchAllocation:
        """Thrusts for the body force (X [N], Y [N], N [N m]); scaled down, direction kept, when infeasible."""
        tau = np.array([check_finite("allocation", "surge_force", surge_force),
                        check_finite("allocation", "sway_force", sway_force),
                        check_finite("allocation", "yaw_moment", yaw_moment)])  # fmt: skip
        base = self.pseudo_inverse @ tau
        thrusts = self._fit(base)
        scale = 1.0
        if thrusts is None:
            lo, hi, thrusts = 0.0, 1.0, np.zeros_like(base)  # s = 0 (no thrust) is feasible; lo stays so
            for _ in range(_SCALE_STEPS):
                mid = 0.5 * (lo + hi)
                fit = self._fit(mid * base)
                if fit is None:
                    hi = mid
                else:
                    lo, thrusts = mid, fit
            scale = lo
        achieved = self.matrix @ thrusts
        return WrenchAllocation(tuple(float(t) for t in thrusts), (float(achieved[0]), float(achieved[1]),
                                float(achieved[2])), scale, scale < 1.0)  # fmt: skip

    def _fit(self, base: np.ndarray) -> np.ndarray | None:
        """base + λ k inside the limits with the λ closest to 0; None if there is none."""
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        if self.null is None:
            return base if np.all(base >= lo - 1e-9) and np.all(base <= hi + 1e-9) else None
        k = self.null
        lam_lo, lam_hi = -math.inf, math.inf
        for t, ki, a, b in zip(base, k, lo, hi):
            if abs(ki) < 1e-12:
                if not a - 1e-9 <= t <= b + 1e-9:
                    return None
                continue
            first, second = (a - t) / ki, (b - t) / ki
            lam_lo, lam_hi = max(lam_lo, min(first, second)), min(lam_hi, max(first, second))
        if lam_lo > lam_hi + 1e-12:
            return None
        lam = min(max(0.0, lam_lo), lam_hi)
        return np.clip(base + lam * k, lo, hi)


@dataclass(frozen=True)
class HolonomicGains:
    """Pose keeping settings (module docstring): inner closed-loop time constant λ [s], outer gains
    k_p [1/s] and k_ψ [1/s], speed and yaw-rate limits [m/s, rad/s], the speed the damping is linearised
    at [m/s], and ``hold_radius`` [m]: within it the keeper counts as holding (for waypoint dwell)."""

    velocity_time_constant: float = 1.0
    position_gain: float = 0.3
    heading_gain: float = 0.4
    max_speed: float = 1.5
    max_yaw_rate: float = 0.4
    design_speed: float = 0.5
    hold_radius: float = 2.0

    def __post_init__(self) -> None:
        for name in ("velocity_time_constant", "position_gain", "heading_gain", "max_speed", "max_yaw_rate",
                     "design_speed", "hold_radius"):  # fmt: skip
            check_positive("holonomic keeper", name, getattr(self, name))


class PoseKeeper:
    """Hold ``goal`` = (x [m], y [m], heading [rad]) with a fully actuated thruster layout (module docstring).

    Args:
        names: thruster names, in the allocation's order.
        mappings: command → thrust mapping per name (for the inverse thrust curve).
        allocation: the :class:`MatrixAllocation` of those thrusters.
        plant: the vessel's 3-DOF model about its CoM (:class:`usv_mujoco.analysis.fossen3dof.Fossen3DOF`, simplified
            form): its inertia M (rigid + added) tunes the loops, its damping D(ν) ν is the feed-forward.
        goal: the pose to hold.
        gains: :class:`HolonomicGains`.
    """

    def __init__(self, names: Sequence[str], mappings: Mapping, allocation: MatrixAllocation, plant,
                 goal: tuple[float, float, float], gains: HolonomicGains | None = None) -> None:  # fmt: skip
        self.names = list(names)
        self.mappings = {n: mappings[n] for n in self.names}
        self.allocation = allocation
        self.plant = plant
        self.gains = gains or HolonomicGains()
        self.goal = tuple(float(v) for v in goal)
        lam, speed = self.gains.velocity_time_constant, self.gains.design_speed
        masses = np.diag(plant.M())
        self.loops = []
        for i, mass in enumerate(masses):  # damping per axis: the secant of D(ν) ν at the design speed
            probe = np.zeros(3)
            probe[i] = speed
            d = float((plant.D(probe) @ probe)[i]) / speed
            if not mass > 0 or not d > 0:
                raise ControllerError(f"holonomic keeper needs positive inertia and damping on axis {i} "
                                      f"(u, v, r), got {mass!r} and {d!r}")  # fmt: skip
            self.loops.append(Pid(PidGains(kp=float(mass) / lam, ki=d / lam)))
        self._t_prev: float | None = None
        self.hold_since: float | None = None
        self.last: WrenchAllocation | None = None

    @classmethod
    def from_params(cls, params: VesselParams, center_of_mass: Sequence[float], mass: float, yaw_inertia: float,
                    goal: tuple[float, float, float], gains: HolonomicGains | None = None) -> PoseKeeper:  # fmt: skip
        """The keeper for a vessel description: thrusters at engine angle 0, CoM [m] body FLU from the
        compiled model, rigid ``mass`` [kg] and ``yaw_inertia`` about the CoM [kg m²]."""
        from usv_mujoco.analysis.fossen3dof import Fossen3DOF
        from usv_mujoco.errors import UsvError

        try:
            plant = Fossen3DOF(params, mass, yaw_inertia, center_of_mass, thrust_lag=False)
        except UsvError as exc:
            raise ControllerError(f"holonomic keeper: {exc}") from None
        thrusters = list(params.thrusters)
        allocation = MatrixAllocation(plant.allocation_matrix(),
                                      [achievable_thrust_range(t.mapping) for t in thrusters])  # fmt: skip
        return cls([t.name for t in thrusters], {t.name: t.mapping for t in thrusters}, allocation, plant, goal,
                   gains)  # fmt: skip

    def setpoints(self, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        """Body velocity setpoint (u_d [m/s], v_d [m/s], r_d [rad/s]) for the pose (x, y, yaw)."""
        g = self.gains
        ex, ey = self.goal[0] - x, self.goal[1] - y
        c, s = math.cos(yaw), math.sin(yaw)
        u_d, v_d = g.position_gain * (c * ex + s * ey), g.position_gain * (-s * ex + c * ey)
        norm = math.hypot(u_d, v_d)
        if norm > g.max_speed:
            u_d, v_d = u_d * g.max_speed / norm, v_d * g.max_speed / norm
        r_d = g.heading_gain * wrap_angle(self.goal[2] - yaw)
        return u_d, v_d, max(-g.max_yaw_rate, min(g.max_yaw_rate, r_d))

    def commands(self, estimate) -> dict[str, float]:
        """Thruster commands for one control period from a
        :class:`~usv_mujoco.controllers.estimation.PlanarEstimate`."""
        e = estimate
        t = float(e.t)
        if self._t_prev is not None and t <= self._t_prev and self.last is not None:
            return self._commands(self.last)
        dt = None if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        inside = math.hypot(self.goal[0] - e.x, self.goal[1] - e.y) < self.gains.hold_radius
        self.hold_since = (self.hold_since if self.hold_since is not None else t) if inside else None
        wanted = self.setpoints(e.x, e.y, e.yaw)
        nu_d = np.array(wanted)
        feed_forward = self.plant.D(nu_d) @ nu_d
        forces = [loop.update(setpoint, value, dt, feed_forward=float(ff))
                  for loop, setpoint, value, ff in zip(self.loops, wanted, (e.u, e.v, e.r), feed_forward)]  # fmt: skip
        self.last = self.allocation.allocate(*forces)
        if self.last.saturated:  # what was asked but not made is not integrated further (anti-windup)
            for loop, asked, made in zip(self.loops, forces, self.last.achieved):
                if abs(asked) > abs(made) + 1e-9:
                    loop.reset(made)
        return self._commands(self.last)

    def _commands(self, allocation: WrenchAllocation) -> dict[str, float]:
        return {n: thrust_to_command(self.mappings[n], t) for n, t in zip(self.names, allocation.thrusts)}
