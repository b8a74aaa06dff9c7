"""Heading controller: PID on the wrapped heading error plus yaw-rate damping → yaw moment N.

Yaw ψ [rad] is counter-clockwise from world +x (ENU), yaw rate r [rad/s]
about body z, yaw moment N [N m] about body z (positive turns to port).

Control law::

    e = wrap(ψ_d - ψ)              in [-π, π): the short way round
    N = PID(e) - k_r r

The PID's derivative (if kd > 0) acts on the *unwrapped* measured heading,
so crossing ±π causes no spike; usually kd = 0 and the measured yaw rate
provides the damping through k_r.

Tuning (:func:`tune_heading_pid`, pole placement): the yaw model
``(I_z + n_dot_r) ṙ = N - n_r r`` with the PD part gives the closed loop
``I s² + (n_r + k_r) s + kp = 0``; choose ω_n and ζ:
``kp = I ω_n²``, ``k_r = 2 ζ ω_n I - n_r`` (clipped at 0); ζ ≥ 1 gives no overshoot. A slow
integral ``ki = kp / T_i`` (T_i ≫ 1/ω_n) removes steady offsets (wind,
asymmetric thrust); it runs only inside an integral zone |e| ≤ e_I, so a large
heading step does not charge it during the turn (which would cost overshoot).
"""

from __future__ import annotations

import numpy as np

from usv_mujoco.controllers.gains import ControllerError, HeadingGains, check_finite, tune_heading_pid
from usv_mujoco.controllers.pid import PID_LAW, PID_STATE_SIZE, Pid, pid_step
from usv_mujoco.physics.frames import wrap_angle
from usv_mujoco.physics.jit import buffer, compiled, record

__all__ = ["HeadingController", "HeadingGains", "tune_heading_pid", "wrap_angle"]

#: Record of the compiled heading law (:func:`heading_step`).
HEADING_LAW = np.dtype([("pid", PID_LAW), ("yaw_rate_damping", "f8")], align=True)
#: Slots of the heading controller's state: the unwrapped heading (and whether there is one), the previous
#: measured heading; then the PID's state (HEADING_PID onwards, PID_STATE_SIZE slots).
HEADING_UNWRAPPED, HEADING_HAS_UNWRAPPED, HEADING_PREV, HEADING_PID = range(4)
HEADING_STATE_SIZE = HEADING_PID + PID_STATE_SIZE


@compiled
def heading_step(g, s, heading_setpoint, heading, yaw_rate, dt, lo, hi):
    """One update of the heading law ``g`` (:data:`HEADING_LAW`), state ``s`` (HEADING_* slots), ``dt`` [s]
    ≤ 0: the first update. Returns (yaw moment N [N m] within [lo, hi], its unclipped value)."""
    if s[HEADING_HAS_UNWRAPPED] == 0.0:
        unwrapped = heading
    else:
        unwrapped = s[HEADING_UNWRAPPED] + wrap_angle(heading - s[HEADING_PREV])
    e = wrap_angle(heading_setpoint - heading)
    out, v = pid_step(g.pid, s[HEADING_PID:], unwrapped + e, unwrapped, dt, -g.yaw_rate_damping * yaw_rate, lo,
                      hi)  # fmt: skip
    s[HEADING_UNWRAPPED] = unwrapped
    s[HEADING_HAS_UNWRAPPED] = 1.0
    s[HEADING_PREV] = heading
    return out, v


@compiled
def heading_step_of(law_buffer, s, heading_setpoint, heading, yaw_rate, dt, lo, hi):
    """:func:`heading_step` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return heading_step(law_buffer.view(HEADING_LAW)[0], s, heading_setpoint, heading, yaw_rate, dt, lo, hi)


class HeadingController:
    """Heading ψ [rad] and yaw rate r [rad/s] → desired yaw moment N [N m].

    Args:
        gains: PID gains and yaw-rate damping.
    """

    def __init__(self, gains: HeadingGains | None = None, state: np.ndarray | None = None) -> None:
        """``state``: a (HEADING_STATE_SIZE,) float array to keep the state in (default: its own)."""
        self._gains = HeadingGains() if gains is None else gains
        if not isinstance(self._gains, HeadingGains):
            raise ControllerError(f"heading gains must be HeadingGains, got {type(gains).__name__}")
        self.state = np.zeros(HEADING_STATE_SIZE) if state is None else state
        self._pid = Pid(self._gains.pid, state=self.state[HEADING_PID:])
        #: the compiled law's record (:data:`HEADING_LAW`)
        self.law = record(HEADING_LAW)
        raw = self.law.view(np.ndarray)[0]
        raw["pid"] = self._pid.law.view(np.ndarray)[0]
        raw["yaw_rate_damping"] = self._gains.yaw_rate_damping
        self._law = buffer(self.law)
        self.reset()

    @property
    def gains(self) -> HeadingGains:
        return self._gains

    @property
    def pid(self) -> Pid:
        """The underlying PID (for logging its terms)."""
        return self._pid

    def reset(self, moment: float | None = None) -> None:
        """Clear the history; ``moment`` [N m]: bumpless preload of the next output."""
        self._pid.reset(moment)
        self.state[:HEADING_PID] = 0.0

    def error(self, heading_setpoint: float, heading: float) -> float:
        """Wrapped heading error ψ_d - ψ in [-π, π) [rad]."""
        return wrap_angle(heading_setpoint - heading)

    def update(
        self,
        heading_setpoint: float,
        heading: float,
        yaw_rate: float,
        dt: float | None,
        *,
        moment_limits: tuple[float, float] | None = None,
    ) -> float:
        """Desired yaw moment N [N m].

        Args:
            heading_setpoint: desired heading ψ_d [rad] (any branch).
            heading: measured heading ψ [rad] (any branch).
            yaw_rate: measured yaw rate r [rad/s].
            dt: time since the previous update [s] (None on the first one).
            moment_limits: feasible (min, max) yaw moment [N m] for this step,
                overriding the gains' limits (anti-windup uses them).
        """
        sp = check_finite("heading", "heading_setpoint", heading_setpoint)
        psi = check_finite("heading", "heading", heading)
        r = check_finite("heading", "yaw_rate", yaw_rate)
        step, lo, hi = self._pid.checked_step(dt, moment_limits)
        return self._pid.checked_output(*heading_step_of(self._law, self.state, sp, psi, r, step, lo, hi))
