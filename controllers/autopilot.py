"""Autopilot for a twin fixed-thruster USV: speed + heading (+ LOS) → thruster commands.

Each control period (:meth:`Autopilot.commands`):

1. guidance: with waypoints, LOS guidance (:mod:`usv_mujoco.controllers.los`)
   gives the desired heading; after the last waypoint the speed setpoint
   becomes 0 (``stop_at_end``) and the heading holds the last leg. Into a
   corner the speed comes down (:meth:`Autopilot.cornering_speed`): over the
   last ``slowdown_distance`` before the acceptance radius it ramps to
   ``corner_speed`` at a turn of 90° or more (in proportion below), and it
   never exceeds U cos(ψ_d − ψ) (nor goes below ``corner_speed`` for that),
   so the boat turns onto a new leg slowly instead of sweeping wide: at
   1.5 m/s the WAM-V's heading loop needs ~10 s for 90°, 15 m of travel;
2. heading loop → desired yaw moment N [N m], limited to what the thrusters
   can produce; without a heading setpoint only yaw-rate damping
   ``N = -k_r r`` is applied;
3. speed loop → desired surge force X [N] (PI + damping feed-forward),
   limited to the surge forces feasible *with that N*, so the surge
   integrator does not wind up while the allocation gives priority to yaw;
   without a speed setpoint X = 0;
4. allocation (:mod:`usv_mujoco.controllers.allocation`) → thrust per
   thruster [N], yaw moment first when saturated;
5. inverse thrust curve (:mod:`usv_mujoco.controllers.inverse_thrust`) →
   command per thruster name, inside the mapping's command range.

Frames: world ENU (x, y [m], yaw ψ [rad] CCW from +x), body FLU (u, v [m/s],
r [rad/s], X along body x, N about body z at the CoM).

Default gains (built-in WAM-V, VRX 1 parameters: m = 258 kg, x_dot_u = 0,
x_u = 51.3 N s/m, x_uu = 72.4 N s²/m², I_z ≈ 450 kg m² about the CoM,
n_r = 400 N m s/rad, thrusters at y = ±1.027 m, GLF thrust -100 … 242.7 N
each), tuned on the linearised models:

* surge (:mod:`usv_mujoco.controllers.speed`): linearised at U0 = 1.5 m/s the
  damping is d = x_u + 2 x_uu U0 = 268.5 N s/m and the surge time constant
  τ_u = (m + x_dot_u)/d = 0.96 s. Lambda (IMC) tuning, PI zero on the plant
  pole, closed-loop time constant λ = 1 s: kp = m/λ = 258 N/(m/s),
  ki = d/λ = 268.5 N/m. The setpoint goes through a first-order reference
  model (τ_ref = 1.5 s) and the feed-forward
  X_ff = m u̇_ref + x_u u_ref + x_uu u_ref|u_ref| supplies the force to follow
  it (240 N at 1.5 m/s; a 0 → 1.5 m/s step asks for at most 258 N of the
  485 N available), so the feedback only corrects model errors: the step
  response is the reference's, 2 % settling ≈ 3.9 τ_ref ≈ 5.9 s, no overshoot;
  the integral removes the steady-state error.
* heading (:mod:`usv_mujoco.controllers.heading`): pole placement on
  I_z ṙ = N - n_r r with ω_n = 0.7 rad/s, ζ = 1.2: kp = I_z ω_n² = 220.5 N m/rad,
  k_r = 2 ζ ω_n I_z - n_r = 356 N m s/rad; slow integral T_i = 20 s
  (ki = kp/T_i = 11 N m/(rad s)) active only within 0.05 rad of the setpoint.
  ζ > 1 leaves margin for a yaw damping or inertia different from the model
  (n_r down to 250 or I_z up to 600 kg m² still keep a 90° step's overshoot
  near 1°). A 90° step asks for 346 N m at first (±352 N m available at
  X = 0); at 1.5 m/s the speed loop then gives way (its force limit drops to
  ≈ 150 N) and the speed dips by ≈ 4 % for a second.

Verified on the simple plant of ``tests/test_autopilot.py`` (first-order
surge, first-order yaw rate, GLF thrust of the commands): 0 → 1.5 m/s settles
(±2 %) in ≈ 5.9 s with no overshoot and < 0.01 % steady-state error; a 90°
heading step settles (±2 %) in ≈ 11.3 s with ≈ 0.3° overshoot.

Setters (:meth:`Autopilot.set_speed`, :meth:`Autopilot.set_heading`,
:meth:`Autopilot.set_waypoints`) only assign attributes, so a viewer thread may
call them while another thread calls :meth:`Autopilot.commands`; each control
period reads every setpoint once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from usv_mujoco.controllers.allocation import (
    ALLOCATION_LAW,
    AllocationResult,
    TwinThrusterAllocation,
    allocate_thrusts,
    surge_range,
)
from usv_mujoco.controllers.gains import AutopilotGains, ControllerError, check_finite
from usv_mujoco.controllers.heading import (
    HEADING_LAW,
    HEADING_STATE_SIZE,
    HeadingController,
    heading_step,
)
from usv_mujoco.controllers.inverse_thrust import (
    INVERSE_LAW,
    achievable_thrust_range,
    command_of_thrust,
    inverse_law,
)
from usv_mujoco.controllers.los import (
    LOS_CROSS_TRACK,
    LOS_DISTANCE,
    LOS_INDEX,
    LOS_STATE_SIZE,
    LineOfSightGuidance,
    los_step,
    los_turn,
)
from usv_mujoco.controllers.speed import (
    SPEED_LAW,
    SPEED_STATE_SIZE,
    SurgeSpeedController,
    speed_step,
)
from usv_mujoco.description.params import Hydrodynamics, ThrustMapping
from usv_mujoco.physics.callbacks import CompiledControl, bytes_at, control_law, float64_array, int64_array
from usv_mujoco.physics.forces.thrusters import S_COMMAND, S_SATURATED
from usv_mujoco.physics.jit import buffer, compiled, compiled_unit, record

if TYPE_CHECKING:
    from usv_mujoco.description.params import VesselParams

__all__ = ["Autopilot", "AutopilotGains", "AutopilotStep"]


class AutopilotStep(NamedTuple):
    """What the autopilot did in one control period (for logging; an immutable record).

    Attributes:
        time: control time t [s].
        speed_setpoint: surge speed setpoint used [m/s] (None: no speed control).
        heading_setpoint: heading setpoint used [rad] (None: yaw-rate damping only).
        surge_force: desired surge force X from the speed loop [N].
        yaw_moment: desired yaw moment N from the heading loop [N m].
        allocation: allocated thrusts and the wrench they produce.
        thrusts: allocated thrust per thruster name [N].
        commands: command per thruster name (mapping units).
    """

    time: float
    speed_setpoint: float | None
    heading_setpoint: float | None
    surge_force: float
    yaw_moment: float
    allocation: AllocationResult
    thrusts: dict[str, float]
    commands: dict[str, float]


#: below this surge speed [m/s] the crab angle is not corrected (atan2 of two small, noisy speeds)
CRAB_MIN_SPEED = 0.3
#: the crab-angle correction is limited to this [rad] (10°: the sideslip of a turn is transient, and correcting
#: more of it made the WAM-V weave across its legs)
CRAB_MAX = math.radians(10.0)
#: the speed setpoint is at most U cos(ψ_d − ψ)^POINTING_POWER: 56 % of U at 30° off the desired heading, 25 % at 45°
POINTING_POWER = 4


@compiled
def crab_angle(u, v):
    """The angle β = atan2(v, u) [rad] between the course and the heading, limited to ±10° (0 below 0.3 m/s)."""
    if u < CRAB_MIN_SPEED:
        return 0.0
    return min(CRAB_MAX, max(-CRAB_MAX, math.atan2(v, u)))


#: Record of the compiled autopilot (:func:`autopilot_step`): each loop's law and the guidance settings.
AUTOPILOT_LAW = np.dtype(
    [("speed", SPEED_LAW), ("heading", HEADING_LAW), ("allocation", ALLOCATION_LAW), ("port", INVERSE_LAW),
     ("starboard", INVERSE_LAW), ("lookahead", "f8"), ("acceptance_radius", "f8"), ("corner_speed", "f8"),
     ("slowdown_distance", "f8"), ("stop_at_end", "i8")],
    align=True,
)  # fmt: skip
#: Slots of the autopilot's state: the last control time (and whether there is one), whether each loop ran
#: last period; the last period's record (setpoints used, NaN: none; X, N; thrusts, commands; the
#: allocation's X, N and saturation); then the speed and the heading loops' states.
AP_T_PREV, AP_HAS_T_PREV, AP_SPEED_ACTIVE, AP_HEADING_ACTIVE = range(4)
AP_SPEED_USED, AP_HEADING_USED, AP_X, AP_N, AP_PORT_THRUST, AP_STBD_THRUST = range(4, 10)
AP_PORT_CMD, AP_STBD_CMD, AP_X_OUT, AP_N_OUT, AP_SATURATED = range(10, 15)
AP_SPEED = 15
AP_HEADING = AP_SPEED + SPEED_STATE_SIZE
AP_STATE_SIZE = AP_HEADING + HEADING_STATE_SIZE


@compiled
def cornering(ap, waypoints, guidance, speed, heading_error):
    """The speed setpoint [m/s] on the way to the active waypoint (module docstring, step 1); ``guidance``:
    the LOS state after its update on ``waypoints``; ``heading_error``: ψ_d − ψ [rad] (any branch)."""
    n = waypoints.shape[0]
    k = int(guidance[LOS_INDEX])
    if speed <= ap.corner_speed or k >= n:
        return speed
    turn = 0.0 if k == n - 1 and ap.stop_at_end == 0 else los_turn(waypoints, guidance)
    at_corner = speed - (speed - ap.corner_speed) * min(1.0, turn / (0.5 * math.pi))
    if ap.slowdown_distance > 0.0:
        ahead = (guidance[LOS_DISTANCE] - ap.acceptance_radius) / ap.slowdown_distance
        speed_here = at_corner + (speed - at_corner) * min(1.0, max(0.0, ahead))
    else:
        speed_here = speed
    pointing = speed * max(0.0, math.cos(heading_error)) ** POINTING_POWER
    return min(speed_here, max(ap.corner_speed, pointing))


@compiled_unit
def autopilot_step(ap, s, waypoints, guidance, guided, speed_sp, heading_sp, t, x, y, yaw, u, v, r):
    """One control period of the autopilot ``ap`` (:data:`AUTOPILOT_LAW`) with state ``s`` (AP_* slots):
    steps 1-5 of the module docstring. Setpoints NaN: none; ``guided``: follow ``waypoints`` (m, 2) [m] with
    the LOS state ``guidance``. The period's record lands in ``s``; a NaN command means a loop overflowed."""
    dt = t - s[AP_T_PREV] if s[AP_HAS_T_PREV] != 0.0 else 0.0
    if guided:
        heading_sp = los_step(waypoints, guidance, ap.lookahead, ap.acceptance_radius, x, y) - crab_angle(u, v)
        if int(guidance[LOS_INDEX]) >= waypoints.shape[0] and ap.stop_at_end != 0:
            speed_sp = 0.0
        elif not math.isnan(speed_sp):
            speed_sp = cornering(ap, waypoints, guidance, speed_sp, heading_sp - yaw)
    al = ap.allocation
    bad = False
    if math.isnan(heading_sp):
        s[AP_HEADING_ACTIVE] = 0.0
        n_des = min(max(-ap.heading.yaw_rate_damping * r, al.n_lo), al.n_hi)
    else:
        head = s[AP_HEADING:AP_STATE_SIZE]
        if s[AP_HEADING_ACTIVE] == 0.0:
            head[:] = 0.0
        n_des, _ = heading_step(ap.heading, head, heading_sp, yaw, r, dt if s[AP_HEADING_ACTIVE] != 0.0 else 0.0,
                                al.n_lo, al.n_hi)  # fmt: skip
        bad = not math.isfinite(n_des)
        s[AP_HEADING_ACTIVE] = 1.0
    if math.isnan(speed_sp):
        s[AP_SPEED_ACTIVE] = 0.0
        x_des = 0.0
    else:
        speed = s[AP_SPEED:AP_HEADING]
        if s[AP_SPEED_ACTIVE] == 0.0:
            speed[:] = 0.0
        lo, hi = surge_range(al, n_des)
        x_des, _ = speed_step(ap.speed, speed, speed_sp, u, dt if s[AP_SPEED_ACTIVE] != 0.0 else 0.0, lo, hi)
        bad = bad or not math.isfinite(x_des)
        s[AP_SPEED_ACTIVE] = 1.0
    s[AP_SPEED_USED] = speed_sp
    s[AP_HEADING_USED] = heading_sp
    s[AP_X] = x_des
    s[AP_N] = n_des
    s[AP_T_PREV] = t
    s[AP_HAS_T_PREV] = 1.0
    if bad:
        s[AP_PORT_CMD] = s[AP_STBD_CMD] = math.nan
        return
    tp, ts, x_out, n_out, saturated = allocate_thrusts(al, x_des, n_des)
    s[AP_PORT_THRUST] = tp
    s[AP_STBD_THRUST] = ts
    s[AP_PORT_CMD] = command_of_thrust(ap.port, tp)
    s[AP_STBD_CMD] = command_of_thrust(ap.starboard, ts)
    s[AP_X_OUT] = x_out
    s[AP_N_OUT] = n_out
    s[AP_SATURATED] = 1.0 if saturated else 0.0


@compiled
def autopilot_step_of(law_buffer, s, waypoints, guidance, guided, speed_sp, heading_sp, t, x, y, yaw, u, v, r):
    """:func:`autopilot_step` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    autopilot_step(law_buffer.view(AUTOPILOT_LAW)[0], s, waypoints, guidance, guided, speed_sp, heading_sp, t, x,
                   y, yaw, u, v, r)  # fmt: skip


@compiled
def cornering_of(law_buffer, waypoints, guidance, speed, heading_error):
    """:func:`cornering` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return cornering(law_buffer.view(AUTOPILOT_LAW)[0], waypoints, guidance, speed, heading_error)


#: Slots of the compiled control law's context (:meth:`Autopilot.compiled_control`): the addresses of the law
#: record, the state, the waypoints (their number), the LOS state and the two setpoints (speed, heading; NaN:
#: none); whether it follows the waypoints; the port and starboard thrusters' indices and the thruster count.
(CX_LAW, CX_STATE, CX_WAYPOINTS, CX_N_WAYPOINTS, CX_GUIDANCE, CX_SETPOINTS, CX_GUIDED, CX_PORT, CX_STARBOARD,
 CX_THRUSTERS) = range(10)  # fmt: skip
CX_SIZE = 10
AUTOPILOT_LAW_SIZE = AUTOPILOT_LAW.itemsize


@control_law
def autopilot_control(context, t, x, y, yaw, u, v, r, thruster_state):
    """:func:`autopilot_step` as the kernel's control law (:mod:`usv_mujoco.physics.callbacks`): the period's
    commands into the port and starboard thrusters' rows of ``thruster_state`` (saturation flags cleared);
    returns 1 when a loop output overflowed (the commands are then left as they were)."""
    c = int64_array(context, CX_SIZE)
    ap = bytes_at(c[CX_LAW], AUTOPILOT_LAW_SIZE).view(AUTOPILOT_LAW)[0]
    s = float64_array(c[CX_STATE], AP_STATE_SIZE)
    waypoints = float64_array(c[CX_WAYPOINTS], (c[CX_N_WAYPOINTS], 2))
    guidance = float64_array(c[CX_GUIDANCE], LOS_STATE_SIZE)
    setpoints = float64_array(c[CX_SETPOINTS], 2)
    autopilot_step(ap, s, waypoints, guidance, c[CX_GUIDED] != 0, setpoints[0], setpoints[1], t, x, y, yaw, u, v, r)
    if not (math.isfinite(s[AP_PORT_CMD]) and math.isfinite(s[AP_STBD_CMD])):
        return 1
    ts = float64_array(thruster_state, (4, c[CX_THRUSTERS]))
    ts[S_COMMAND, c[CX_PORT]] = s[AP_PORT_CMD]
    ts[S_COMMAND, c[CX_STARBOARD]] = s[AP_STBD_CMD]
    ts[S_SATURATED, c[CX_PORT]] = 0.0
    ts[S_SATURATED, c[CX_STARBOARD]] = 0.0
    return 0


#: the LOS arguments of a period without waypoints
NO_WAYPOINTS = np.zeros((1, 2))
NO_GUIDANCE = np.zeros(LOS_STATE_SIZE)


def _optional_finite(name: str, value: float | None) -> float | None:
    return None if value is None else check_finite("autopilot", name, value)


class Autopilot:
    """Speed/heading/waypoint autopilot for two fixed aft thrusters.

    Args:
        mappings: command → thrust mapping per thruster name (exactly two).
        lateral_positions: body-y position of each thruster relative to the
            centre of mass [m], from the model (the larger one is the port
            thruster).
        hydrodynamics: damping model for the surge feed-forward (None: none).
        gains: loop gains and guidance settings (default: built-in WAM-V).
        speed: surge speed setpoint [m/s] (None: no surge force).
        heading: heading setpoint [rad] (None: hold yaw rate 0 by damping only).
        waypoints: (x, y) world waypoints [m] for LOS guidance; overrides the
            heading setpoint while active.
        stop_at_end: set the speed setpoint to 0 after the last waypoint.

    Raises:
        ControllerError: not exactly two thrusters, names that do not match,
            thrusters at the same lateral position, or invalid setpoints.
    """

    def __init__(
        self,
        mappings: Mapping[str, ThrustMapping],
        lateral_positions: Mapping[str, float],
        hydrodynamics: Hydrodynamics | None = None,
        gains: AutopilotGains | None = None,
        *,
        speed: float | None = None,
        heading: float | None = None,
        waypoints: Sequence[tuple[float, float]] | None = None,
        stop_at_end: bool = True,
    ) -> None:
        names = list(mappings)
        if len(names) != 2:
            raise ControllerError(
                "autopilot supports exactly two fixed aft thrusters (port and starboard); "
                f"got {len(names)}: {', '.join(names) or 'none'}"
            )
        if set(lateral_positions) != set(names):
            raise ControllerError(
                f"autopilot lateral_positions names {sorted(lateral_positions)} "
                f"must match the thrusters {sorted(names)}"
            )
        for n in names:
            if not isinstance(mappings[n], ThrustMapping):
                raise ControllerError(f"autopilot mapping of thruster {n!r} must be a ThrustMapping")
            check_finite("autopilot", f"lateral_positions[{n!r}]", lateral_positions[n])
        a, b = names
        if lateral_positions[a] == lateral_positions[b]:
            raise ControllerError(
                f"autopilot thrusters {a!r} and {b!r} are both at y = {lateral_positions[a]!r} m: "
                "they cannot produce a yaw moment"
            )
        port, stbd = (a, b) if lateral_positions[a] > lateral_positions[b] else (b, a)
        self._port, self._stbd = port, stbd
        self._mappings = {n: mappings[n] for n in (port, stbd)}
        self._allocation = TwinThrusterAllocation(
            port_y=float(lateral_positions[port]),
            starboard_y=float(lateral_positions[stbd]),
            port_limits=achievable_thrust_range(mappings[port]),
            starboard_limits=achievable_thrust_range(mappings[stbd]),
        )
        self._gains = AutopilotGains() if gains is None else gains
        if not isinstance(self._gains, AutopilotGains):
            raise ControllerError(f"autopilot gains must be AutopilotGains, got {type(gains).__name__}")
        #: the autopilot's state (AP_* slots), which the compiled law advances; the loops keep theirs in it
        self.state = np.zeros(AP_STATE_SIZE)
        self._speed_ctrl = SurgeSpeedController(self._gains.speed, hydrodynamics,
                                                state=self.state[AP_SPEED:AP_HEADING])  # fmt: skip
        self._heading_ctrl = HeadingController(self._gains.heading, state=self.state[AP_HEADING:])
        self._stop_at_end = bool(stop_at_end)
        #: the compiled law's record (:data:`AUTOPILOT_LAW`)
        self.law = record(AUTOPILOT_LAW)
        raw = self.law.view(np.ndarray)[0]
        raw["speed"] = self._speed_ctrl.law.view(np.ndarray)[0]
        raw["heading"] = self._heading_ctrl.law.view(np.ndarray)[0]
        raw["allocation"] = self._allocation.law.view(np.ndarray)[0]
        raw["port"] = inverse_law(mappings[port]).view(np.ndarray)[0]
        raw["starboard"] = inverse_law(mappings[stbd]).view(np.ndarray)[0]
        raw["lookahead"], raw["acceptance_radius"] = self._gains.lookahead, self._gains.acceptance_radius
        raw["corner_speed"], raw["slowdown_distance"] = self._gains.corner_speed, self._gains.slowdown_distance
        raw["stop_at_end"] = 1 if self._stop_at_end else 0
        self._law = buffer(self.law)
        self._speed = _optional_finite("speed", speed)
        self._heading = _optional_finite("heading", heading)
        if waypoints is not None and heading is not None:
            raise ControllerError("autopilot takes a heading setpoint or waypoints, not both")
        self._guidance = self._make_guidance(waypoints) if waypoints is not None else None
        self._last: AutopilotStep | None = None
        self._stale = False  # state holds periods run since _last was built

    @classmethod
    def from_params(
        cls,
        params: VesselParams,
        center_of_mass: Sequence[float],
        gains: AutopilotGains | None = None,
        **setpoints: object,
    ) -> Autopilot:
        """Autopilot for a vessel description.

        Args:
            params: vessel parameters (thruster mappings, positions, damping).
            center_of_mass: CoM in body FLU relative to base_link [m] (from the
                compiled model), for the lever arms.
            gains: loop gains (default: built-in WAM-V).
            **setpoints: ``speed``, ``heading``, ``waypoints``, ``stop_at_end``.

        Raises:
            ControllerError: not two thrusters, or a thruster not pointing along body +x.
        """
        if len(center_of_mass) != 3:
            raise ControllerError(f"center_of_mass must be (x, y, z), got {center_of_mass!r}")
        com_y = check_finite("autopilot", "center_of_mass[1]", center_of_mass[1])
        for t in params.thrusters:
            if abs(t.direction[0] - 1.0) > 1e-6:
                raise ControllerError(f"autopilot needs thrusters along body +x; {t.name!r} points {t.direction!r}")
        return cls(
            {t.name: t.mapping for t in params.thrusters},
            {t.name: t.position[1] - com_y for t in params.thrusters},
            params.hydrodynamics,
            gains,
            **setpoints,  # type: ignore[arg-type]
        )

    def _make_guidance(self, waypoints: Sequence[tuple[float, float]]) -> LineOfSightGuidance:
        return LineOfSightGuidance(waypoints, self._gains.lookahead, self._gains.acceptance_radius)

    # --- setpoints (simple assignments: safe to call from another thread) ---

    def set_speed(self, speed: float | None) -> None:
        """Set the surge speed setpoint [m/s]; None: no surge force."""
        self._speed = _optional_finite("speed", speed)

    def set_heading(self, heading: float | None) -> None:
        """Set the heading setpoint [rad] (cancels waypoint following); None: damping only."""
        value = _optional_finite("heading", heading)
        self._guidance = None
        self._heading = value

    def set_waypoints(self, waypoints: Sequence[tuple[float, float]] | None) -> None:
        """Follow new waypoints [m] from the current position; None: stop following."""
        self._guidance = None if waypoints is None else self._make_guidance(waypoints)

    # --- read-outs ---

    @property
    def port_thruster(self) -> str:
        """Name of the port thruster (larger lateral position)."""
        return self._port

    @property
    def starboard_thruster(self) -> str:
        """Name of the starboard thruster."""
        return self._stbd

    @property
    def allocation(self) -> TwinThrusterAllocation:
        return self._allocation

    @property
    def gains(self) -> AutopilotGains:
        return self._gains

    @property
    def speed_setpoint(self) -> float | None:
        """Current surge speed setpoint [m/s] (as last set)."""
        return self._speed

    @property
    def heading_setpoint(self) -> float | None:
        """Current heading setpoint [rad] (as last set; LOS overrides it while active)."""
        return self._heading

    @property
    def guidance(self) -> LineOfSightGuidance | None:
        """Active LOS guidance, if any."""
        return self._guidance

    @property
    def last(self) -> AutopilotStep | None:
        """Record of the last control period (None before the first)."""
        if self._stale:
            self.record_period()
        return self._last

    #: the columns :meth:`logged` gives without and with waypoints
    LOGGED = ("speed_setpoint", "heading_setpoint")
    LOGGED_GUIDED = (*LOGGED, "cross_track_error", "waypoint")

    def logged(self, states: np.ndarray, guidance_states: np.ndarray | None = None) -> list[np.ndarray]:
        """The log columns (:attr:`LOGGED`, or :attr:`LOGGED_GUIDED` with ``guidance_states``) of (m, ...) rows
        of :attr:`state` and of the guidance's state sampled during a run.

        speed_setpoint [m/s], heading_setpoint [rad]: what the last period used (NaN before the first
        period); cross_track_error [m]: of the last update (NaN before the first period and once the last
        waypoint is reached); waypoint: the index of the active waypoint (0 before the first period).
        """
        states = np.atleast_2d(states)
        ran = states[:, AP_HAS_T_PREV] != 0.0
        columns = [np.where(ran, states[:, AP_SPEED_USED], math.nan),
                   np.where(ran, states[:, AP_HEADING_USED], math.nan)]  # fmt: skip
        if guidance_states is not None:
            guidance_states = np.atleast_2d(guidance_states)
            index = guidance_states[:, LOS_INDEX]
            n_points = len(self._guidance.waypoints) if self._guidance is not None else 0
            columns.append(np.where(ran & (index < n_points), guidance_states[:, LOS_CROSS_TRACK], math.nan))
            columns.append(np.where(ran, index, 0.0))
        return columns

    @property
    def desired_surge_force(self) -> float:
        """Last desired surge force X [N] (0 before the first period)."""
        last = self.last
        return 0.0 if last is None else last.surge_force

    @property
    def desired_yaw_moment(self) -> float:
        """Last desired yaw moment N [N m] (0 before the first period)."""
        last = self.last
        return 0.0 if last is None else last.yaw_moment

    @property
    def thrusts(self) -> dict[str, float]:
        """Last allocated thrust per thruster name [N]."""
        last = self.last
        if last is None:
            return dict.fromkeys(self._mappings, 0.0)
        return dict(last.thrusts)

    def reset(self) -> None:
        """Forget the loop histories (integrators, timing); setpoints stay."""
        self.state[:] = 0.0
        self._speed_ctrl.reset()
        self._heading_ctrl.reset()
        self._last = None
        self._stale = False

    def periods_ran(self) -> None:
        """Compiled code ran control periods on :attr:`state`: :attr:`last` is built from it when read.

        Raises:
            ControllerError: a loop output overflowed.
        """
        s = self.state
        if not (math.isfinite(s[AP_PORT_CMD]) and math.isfinite(s[AP_STBD_CMD])):
            self.record_period()  # raises, in words
        self._stale = True

    # --- control ---

    def cornering_speed(self, speed: float, guidance: LineOfSightGuidance, heading_error: float) -> float:
        """The speed setpoint [m/s] on the way to the active waypoint (module docstring, step 1).

        Args:
            speed: the speed asked for [m/s]; guidance: the LOS guidance after its update;
            heading_error: ψ_d − ψ [rad] (any branch).
        """
        return float(cornering_of(self._law, guidance.points, guidance.state, speed, heading_error))

    def setpoint_arguments(self) -> tuple[np.ndarray, np.ndarray, bool, float, float]:
        """(waypoints, guidance state, guided, speed, heading) as :func:`autopilot_step` takes them now (one
        read of every setpoint: they may change from another thread; NaN: none)."""
        guidance = self._guidance
        speed = math.nan if self._speed is None else self._speed
        if guidance is not None:
            return guidance.points, guidance.state, True, speed, math.nan
        heading = math.nan if self._heading is None else self._heading
        return NO_WAYPOINTS, NO_GUIDANCE, False, speed, heading

    def compiled_control(self, thrusters: Mapping[str, int], t: float) -> CompiledControl:
        """The compiled law for one call of the kernel's loop from time ``t`` [s] (raises for a time before the
        last period's): this autopilot's law, state and setpoints as they are now (read once), commanding the
        thrusters of these indices (by name, in the vessel's order)."""
        self.check_time(t)
        waypoints, guidance, guided, speed, heading = self.setpoint_arguments()
        setpoints = np.array([speed, heading])
        waypoints = np.ascontiguousarray(waypoints, dtype=float)
        context = np.zeros(CX_SIZE, dtype=np.int64)
        context[[CX_LAW, CX_STATE, CX_WAYPOINTS, CX_GUIDANCE, CX_SETPOINTS]] = [
            a.ctypes.data for a in (self._law, self.state, waypoints, guidance, setpoints)
        ]
        context[CX_N_WAYPOINTS] = len(waypoints)
        context[CX_GUIDED] = 1 if guided else 0
        context[CX_PORT], context[CX_STARBOARD] = thrusters[self._port], thrusters[self._stbd]
        context[CX_THRUSTERS] = len(thrusters)
        return CompiledControl(autopilot_control.address, context, (self._law, self.state, waypoints, guidance,
                                                                    setpoints))  # fmt: skip

    def controls_ran(self, failed: bool) -> None:
        """The kernel's loop ran control periods of :meth:`compiled_control`'s law; ``failed``: the last one's
        outputs overflowed (raises ControllerError, in words)."""
        if failed:
            self.record_period()
        self.periods_ran()

    def record_period(self) -> AutopilotStep:
        """The record of the period the compiled law last ran (its outputs in :attr:`state`)."""
        s = self.state
        if not (math.isfinite(s[AP_PORT_CMD]) and math.isfinite(s[AP_STBD_CMD])):
            raise ControllerError(f"autopilot: a loop output overflowed (X = {s[AP_X]!r} N, N = {s[AP_N]!r} N m); "
                                  "check the gains")  # fmt: skip
        result = AllocationResult(
            port_thrust=float(s[AP_PORT_THRUST]),
            starboard_thrust=float(s[AP_STBD_THRUST]),
            surge_force=float(s[AP_X_OUT]),
            yaw_moment=float(s[AP_N_OUT]),
            requested_surge_force=float(s[AP_X]),
            requested_yaw_moment=float(s[AP_N]),
            saturated=bool(s[AP_SATURATED]),
        )
        speed, heading = float(s[AP_SPEED_USED]), float(s[AP_HEADING_USED])
        self._last = AutopilotStep(
            time=float(s[AP_T_PREV]),
            speed_setpoint=None if math.isnan(speed) else speed,
            heading_setpoint=None if math.isnan(heading) else heading,
            surge_force=float(s[AP_X]),
            yaw_moment=float(s[AP_N]),
            allocation=result,
            thrusts={self._port: result.port_thrust, self._stbd: result.starboard_thrust},
            commands={self._port: float(s[AP_PORT_CMD]), self._stbd: float(s[AP_STBD_CMD])},
        )
        self._stale = False
        return self._last

    def check_time(self, t: float) -> bool:
        """True when ``t`` [s] is the last period's time (its commands stand); raises for an earlier one."""
        if not self.state[AP_HAS_T_PREV]:
            return False
        t_prev = float(self.state[AP_T_PREV])
        if t < t_prev:
            raise ControllerError(f"autopilot.commands: time went backwards ({t!r} s after {t_prev!r} s)")
        return t == t_prev

    def commands(  # noqa: PLR0917 - the (t, x, y, yaw, u, v, r) signature is the API
        self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float
    ) -> dict[str, float]:
        """Thruster commands for one control period (the compiled :func:`autopilot_step`).

        Args:
            t: time [s], non-decreasing between calls (a repeated t returns the
                previous commands).
            x, y: position of the vessel in the world [m] (ENU).
            yaw: heading ψ [rad], CCW from world +x.
            u, v: surge and sway speed [m/s] (body FLU).
            r: yaw rate [rad/s] (body z).

        Returns:
            Command per thruster name, inside each mapping's command range.

        Raises:
            ControllerError: a non-finite input or a time earlier than the last.
        """
        try:  # one test for the common case; per-field messages otherwise
            ok = math.isfinite(t + x + y + yaw + u + v + r)
        except TypeError:
            ok = False
        if not ok or isinstance(t, bool):
            t = check_finite("autopilot.commands", "t", t)
            for name, val in (("x", x), ("y", y), ("yaw", yaw), ("u", u), ("v", v), ("r", r)):
                check_finite("autopilot.commands", name, val)
        t = float(t)
        if self.check_time(t):
            last = self.last
            assert last is not None  # check_time is true once a period has run
            return dict(last.commands)
        autopilot_step_of(self._law, self.state, *self.setpoint_arguments(), t, float(x), float(y), float(yaw),
                          float(u), float(v), float(r))  # fmt: skip
        self.periods_ran()  # the record (last) is built when read; an overflow raises here, in words
        s = self.state
        return {self._port: float(s[AP_PORT_CMD]), self._stbd: float(s[AP_STBD_CMD])}
