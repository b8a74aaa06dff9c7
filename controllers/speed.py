"""Surge-speed controller: reference model + feed-forward + PI on the surge speed → force X.

Surge model (body x, PHYSICS.md §2, simplified 3-DOF, positive VRX magnitudes)::

    (m + x_dot_u) u̇ = X - x_u u - x_uu u |u|

Two-degree-of-freedom structure:

* reference model: the setpoint U [m/s] is passed through a first-order
  filter, ``τ_ref u̇_ref = U - u_ref`` (exact discretisation), started at the
  measured speed when the loop engages. It sets the shape of the step
  response (2 % settling ≈ 3.9 τ_ref, no overshoot) and keeps the demanded
  acceleration within what the thrusters can give. ``τ_ref = None``: no filter.
* feed-forward (with :class:`usv_mujoco.params.Hydrodynamics`): the force the
  model needs to follow the reference,
  ``X_ff = m_ff u̇_ref + x_u u_ref + x_uu u_ref |u_ref|`` (the brief's damping
  feed-forward ``x_u U + x_uu U|U|`` plus the inertial term, m_ff = m + x_dot_u).
* feedback: PI on ``u_ref - u``. It only corrects model errors and
  disturbances; its integral removes any steady-state error. Anti-windup
  sees the total force (feed-forward included).

Tuning (:func:`tune_surge_pi`, lambda / IMC tuning): linearised about a design
speed U0 the plant is first order, ``δu/δX = (1/d) / (τ_u s + 1)`` with
``d = x_u + 2 x_uu U0`` [N s/m] and ``τ_u = (m + x_dot_u) / d`` [s]. A PI with
its zero on the plant pole (integral time Ti = τ_u) leaves the closed loop
first order with time constant λ:
``kp = (m + x_dot_u) / λ``, ``ki = kp / τ_u = d / λ``. (Without the reference
model and the inertial feed-forward this PI overshoots a setpoint step: the
integral charges during the rise while the feed-forward already supplies the
steady force.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from usv_mujoco.controllers.pid import (
    ControllerError,
    Pid,
    PidGains,
    check_finite,
    check_nonneg,
    check_positive,
)
from usv_mujoco.params import Hydrodynamics

__all__ = ["SpeedGains", "SurgeSpeedController", "surge_feed_forward", "tune_surge_pi"]

#: Built-in WAM-V surge parameters used for the default gains (VRX 1 values).
WAMV_MASS = 258.0  # [kg] rigid mass; x_dot_u = 0
WAMV_X_U = 51.3  # [N s/m]
WAMV_X_UU = 72.4  # [N s^2/m^2]
#: Design speed [m/s] and closed-loop time constant [s] of the default surge gains.
DEFAULT_DESIGN_SPEED = 1.5
DEFAULT_SURGE_LAMBDA = 1.0
#: Time constant of the default speed reference model [s].
DEFAULT_SPEED_REFERENCE_TIME = 1.5


def tune_surge_pi(
    mass: float,
    x_u: float,
    x_uu: float,
    design_speed: float,
    closed_loop_time_constant: float,
    *,
    force_limits: tuple[float, float] = (-math.inf, math.inf),
) -> PidGains:
    """Lambda-tuned surge PI (see the module docstring).

    Args:
        mass: surge inertia m + x_dot_u [kg], > 0.
        x_u: linear surge damping [N s/m], >= 0.
        x_uu: quadratic surge damping [N s^2/m^2], >= 0.
        design_speed: linearisation speed U0 [m/s], >= 0.
        closed_loop_time_constant: desired closed-loop time constant λ [s], > 0.
        force_limits: (min, max) surge force [N] for the PID output.

    Returns:
        PID gains with kp [N/(m/s)], ki [N/m], kd = 0.

    Raises:
        ControllerError: an argument out of range, or zero damping at U0.
    """
    mass = check_positive("tune_surge_pi", "mass", mass)
    lam = check_positive("tune_surge_pi", "closed_loop_time_constant", closed_loop_time_constant)
    u0 = abs(check_finite("tune_surge_pi", "design_speed", design_speed))
    x_u = check_finite("tune_surge_pi", "x_u", x_u)
    x_uu = check_finite("tune_surge_pi", "x_uu", x_uu)
    d = x_u + 2.0 * x_uu * u0
    if d <= 0:
        raise ControllerError(f"tune_surge_pi: linearised damping x_u + 2 x_uu U0 must be > 0, got {d!r}")
    kp = mass / lam
    return PidGains(kp=kp, ki=d / lam, output_min=force_limits[0], output_max=force_limits[1])


def surge_feed_forward(hydrodynamics: Hydrodynamics, speed: float) -> float:
    """Steady-state surge force X_ff = x_u U + x_uu U |U| [N] for speed U [m/s]."""
    return hydrodynamics.x_u * speed + hydrodynamics.x_uu * speed * abs(speed)


def _default_surge_pid() -> PidGains:
    return tune_surge_pi(WAMV_MASS, WAMV_X_U, WAMV_X_UU, DEFAULT_DESIGN_SPEED, DEFAULT_SURGE_LAMBDA)


@dataclass(frozen=True)
class SpeedGains:
    """Surge-speed controller settings.

    Attributes:
        pid: PI(D) on the speed error [N per m/s]; its output limits bound the
            total surge force X [N] (feed-forward included). Default: the
            built-in WAM-V lambda tuning (:func:`tune_surge_pi` with m = 258 kg,
            x_u = 51.3, x_uu = 72.4, U0 = 1.5 m/s, λ = 1 s).
        feed_forward: add X_ff when the controller has hydrodynamics.
        reference_time_constant: τ_ref of the setpoint reference model [s], > 0;
            None: the PI acts on the raw setpoint.
        feed_forward_mass: m_ff = m + x_dot_u of the inertial feed-forward [kg],
            >= 0 (default: the built-in WAM-V, 258 kg).
    """

    pid: PidGains = field(default_factory=_default_surge_pid)
    feed_forward: bool = True
    reference_time_constant: float | None = DEFAULT_SPEED_REFERENCE_TIME
    feed_forward_mass: float = WAMV_MASS

    def __post_init__(self) -> None:
        if not isinstance(self.pid, PidGains):
            raise ControllerError(f"speed.pid must be PidGains, got {type(self.pid).__name__}")
        if not isinstance(self.feed_forward, bool):
            raise ControllerError(f"speed.feed_forward must be a bool, got {self.feed_forward!r}")
        if self.reference_time_constant is not None:
            check_positive("speed", "reference_time_constant", self.reference_time_constant)
        check_nonneg("speed", "feed_forward_mass", self.feed_forward_mass)


class SurgeSpeedController:
    """Surge speed u [m/s] → desired surge force X [N] (body x).

    Args:
        gains: PI gains, reference model and feed-forward settings.
        hydrodynamics: damping model for the feed-forward; None disables it.
    """

    def __init__(self, gains: SpeedGains | None = None, hydrodynamics: Hydrodynamics | None = None):
        self._gains = SpeedGains() if gains is None else gains
        if not isinstance(self._gains, SpeedGains):
            raise ControllerError(f"speed gains must be SpeedGains, got {type(gains).__name__}")
        if hydrodynamics is not None and not isinstance(hydrodynamics, Hydrodynamics):
            raise ControllerError(f"hydrodynamics must be Hydrodynamics or None, got {type(hydrodynamics).__name__}")
        self._hydro = hydrodynamics if self._gains.feed_forward else None
        self._pid = Pid(self._gains.pid)
        self._reference: float | None = None
        self._reference_rate = 0.0

    @property
    def gains(self) -> SpeedGains:
        return self._gains

    @property
    def pid(self) -> Pid:
        """The underlying PID (for logging its terms)."""
        return self._pid

    @property
    def reference(self) -> float | None:
        """Reference-model speed u_ref of the last update [m/s] (None before it)."""
        return self._reference

    @property
    def reference_acceleration(self) -> float:
        """Reference-model acceleration of the last update [m/s^2]."""
        return self._reference_rate

    def feed_forward(self, speed: float, acceleration: float = 0.0) -> float:
        """Feed-forward surge force [N] for a reference speed [m/s] and acceleration [m/s^2].

        Zero without hydrodynamics (or with ``feed_forward=False``).
        """
        if self._hydro is None:
            return 0.0
        return self._gains.feed_forward_mass * acceleration + surge_feed_forward(self._hydro, speed)

    def reset(self, force: float | None = None) -> None:
        """Clear the history; ``force`` [N]: bumpless preload of the next output."""
        self._pid.reset(force)
        self._reference = None
        self._reference_rate = 0.0

    def update(
        self,
        speed_setpoint: float,
        surge_speed: float,
        dt: float | None,
        *,
        force_limits: tuple[float, float] | None = None,
    ) -> float:
        """Desired surge force X [N].

        Args:
            speed_setpoint: desired surge speed U [m/s].
            surge_speed: measured surge speed u [m/s] (body x).
            dt: time since the previous update [s] (None on the first one).
            force_limits: feasible (min, max) surge force [N] for this step,
                overriding the gains' limits (anti-windup uses them).
        """
        sp = check_finite("speed", "speed_setpoint", speed_setpoint)
        u = check_finite("speed", "surge_speed", surge_speed)
        if dt is not None:
            dt = check_positive("speed", "dt", dt)
        tau = self._gains.reference_time_constant
        if tau is None:
            ref, rate = sp, 0.0
        elif self._reference is None or dt is None:
            ref = u
            rate = (sp - ref) / tau
        else:
            ref = sp + (self._reference - sp) * math.exp(-dt / tau)
            rate = (sp - ref) / tau
        out = self._pid.update(ref, u, dt, feed_forward=self.feed_forward(ref, rate), output_limits=force_limits)
        self._reference, self._reference_rate = ref, rate
        return out
