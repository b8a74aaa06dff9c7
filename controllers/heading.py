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

import math
from dataclasses import dataclass, field

import numpy as np

from usv_mujoco.controllers.pid import (
    PID_LAW,
    PID_STATE_SIZE,
    ControllerError,
    Pid,
    PidGains,
    check_finite,
    check_nonneg,
    check_positive,
    pid_step,
)
from usv_mujoco.physics.frames import wrap_angle
from usv_mujoco.physics.jit import buffer, compiled, record

__all__ = ["HeadingController", "HeadingGains", "tune_heading_pid", "wrap_angle"]

#: Built-in WAM-V yaw parameters used for the default gains (VRX 1 values).
WAMV_YAW_INERTIA = 450.0  # [kg m^2] about the CoM; n_dot_r = 0
WAMV_N_R = 400.0  # [N m s/rad]
#: Default closed-loop design: natural frequency [rad/s], damping ratio, integral time [s].
DEFAULT_HEADING_OMEGA = 0.7
DEFAULT_HEADING_ZETA = 1.2
DEFAULT_HEADING_INTEGRAL_TIME = 20.0
#: Default integral zone [rad]: the integrator runs only within ±0.05 rad (2.9°) of the setpoint.
DEFAULT_HEADING_INTEGRAL_ZONE = 0.05


def tune_heading_pid(
    inertia: float,
    n_r: float,
    natural_frequency: float,
    damping_ratio: float,
    integral_time: float | None,
    *,
    integral_zone: float = math.inf,
    moment_limits: tuple[float, float] = (-math.inf, math.inf),
) -> tuple[PidGains, float]:
    """Pole-placement heading gains (see the module docstring).

    Args:
        inertia: yaw inertia I_z + n_dot_r about the CoM [kg m^2], > 0.
        n_r: linear yaw damping [N m s/rad], >= 0.
        natural_frequency: closed-loop ω_n [rad/s], > 0.
        damping_ratio: closed-loop ζ, > 0.
        integral_time: T_i [s] (> 0) for ki = kp / T_i; None: no integral.
        integral_zone: integrate only while |heading error| <= this [rad].
        moment_limits: (min, max) yaw moment [N m] for the PID output.

    Returns:
        (PID gains with kp [N m/rad], ki [N m/(rad s)], kd = 0;
        yaw-rate damping k_r [N m s/rad]).
    """
    inertia = check_positive("tune_heading_pid", "inertia", inertia)
    n_r = check_nonneg("tune_heading_pid", "n_r", n_r)
    w = check_positive("tune_heading_pid", "natural_frequency", natural_frequency)
    z = check_positive("tune_heading_pid", "damping_ratio", damping_ratio)
    kp = inertia * w * w
    ki = 0.0
    if integral_time is not None:
        ki = kp / check_positive("tune_heading_pid", "integral_time", integral_time)
    k_r = max(2.0 * z * w * inertia - n_r, 0.0)
    gains = PidGains(
        kp=kp,
        ki=ki,
        output_min=moment_limits[0],
        output_max=moment_limits[1],
        integral_zone=integral_zone,
    )
    return gains, k_r


def _default_heading_pid() -> PidGains:
    return tune_heading_pid(
        WAMV_YAW_INERTIA,
        WAMV_N_R,
        DEFAULT_HEADING_OMEGA,
        DEFAULT_HEADING_ZETA,
        DEFAULT_HEADING_INTEGRAL_TIME,
        integral_zone=DEFAULT_HEADING_INTEGRAL_ZONE,
    )[0]


def _default_yaw_rate_damping() -> float:
    return tune_heading_pid(WAMV_YAW_INERTIA, WAMV_N_R, DEFAULT_HEADING_OMEGA, DEFAULT_HEADING_ZETA, None)[1]


@dataclass(frozen=True)
class HeadingGains:
    """Heading controller settings.

    Attributes:
        pid: PID on the wrapped heading error [N m per rad]; its output limits
            bound the total yaw moment [N m] (damping term included). Default:
            the built-in WAM-V pole placement (:func:`tune_heading_pid` with
            I_z = 450 kg m², n_r = 400, ω_n = 0.7 rad/s, ζ = 1.2, T_i = 20 s,
            integral zone 0.05 rad).
        yaw_rate_damping: k_r [N m s/rad], >= 0 (default from the same design).
    """

    pid: PidGains = field(default_factory=_default_heading_pid)
    yaw_rate_damping: float = field(default_factory=_default_yaw_rate_damping)

    def __post_init__(self) -> None:
        if not isinstance(self.pid, PidGains):
            raise ControllerError(f"heading.pid must be PidGains, got {type(self.pid).__name__}")
        check_nonneg("heading", "yaw_rate_damping", self.yaw_rate_damping)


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
