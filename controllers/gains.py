"""The controllers' settings: PID, surge-speed, heading and autopilot gains, their tuning rules, their checks.

Frozen dataclasses validated on construction (errors name the field and its range, as a
:class:`ControllerError`), with the built-in WAM-V design as defaults (the tuning in
:mod:`usv_mujoco.controllers.speed` and :mod:`usv_mujoco.controllers.heading`'s docstrings). Plain values: no
NumPy, no compiled code, so that a scenario (:class:`usv_mujoco.runs.scenario.Scenario`, whose ``autopilot``
these are) imports no machinery. Units: gains in output units per error unit (module docstrings), SI,
angles in radians.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from usv_mujoco.errors import UsvError

__all__ = [
    "AntiWindup",
    "AutopilotGains",
    "ControllerError",
    "HeadingGains",
    "PidGains",
    "SpeedGains",
    "tune_heading_pid",
    "tune_surge_pi",
]


class ControllerError(UsvError, ValueError):
    """Invalid controller configuration or input (bad gain, dt <= 0, NaN measurement ...)."""


class AntiWindup(enum.Enum):
    """Integrator anti-windup scheme (see :mod:`usv_mujoco.controllers.pid`)."""

    NONE = "none"
    CONDITIONAL = "conditional"
    BACK_CALCULATION = "back_calculation"


def check_finite(owner: str, name: str, value: float) -> float:
    """Return ``value`` as a float or raise :class:`ControllerError` naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ControllerError(f"{owner}.{name} must be a finite number, got {value!r}")
    return float(value)


def check_nonneg(owner: str, name: str, value: float) -> float:
    """Return ``value`` if finite and >= 0, else raise :class:`ControllerError`."""
    v = check_finite(owner, name, value)
    if v < 0:
        raise ControllerError(f"{owner}.{name} must be >= 0, got {value!r}")
    return v


def check_positive(owner: str, name: str, value: float) -> float:
    """Return ``value`` if finite and > 0, else raise :class:`ControllerError`."""
    v = check_finite(owner, name, value)
    if v <= 0:
        raise ControllerError(f"{owner}.{name} must be > 0, got {value!r}")
    return v


def check_limits(owner: str, lo: float, hi: float, *, allow_equal: bool = False) -> tuple[float, float]:
    """Validate an output interval: no NaN, ``lo < hi`` (or ``<=``), infinite bounds allowed."""
    for name, v in (("output_min", lo), ("output_max", hi)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
            raise ControllerError(f"{owner}.{name} must be a number or +/-inf, got {v!r}")
    if not (lo <= hi if allow_equal else lo < hi):
        rel = "<=" if allow_equal else "<"
        raise ControllerError(f"{owner}.output_min must be {rel} output_max, got [{lo!r}, {hi!r}]")
    return float(lo), float(hi)


@dataclass(frozen=True)
class PidGains:
    """PID gains and settings; validated on construction.

    Attributes:
        kp: proportional gain [output/error], >= 0.
        ki: integral gain [output/(error s)], >= 0.
        kd: derivative gain [output s/error], >= 0 (acts on the measurement).
        output_min: lower output limit [output units] (may be -inf).
        output_max: upper output limit [output units] (may be +inf), > output_min.
        derivative_time_constant: low-pass time constant tf of the derivative [s], >= 0.
        anti_windup: integrator anti-windup scheme.
        tracking_gain: back-calculation tracking gain kt [1/s], > 0 (used only with
            ``AntiWindup.BACK_CALCULATION``).
        integral_zone: integrate only while |error| <= integral_zone [error units],
            > 0 (inf: always).
    """

    kp: float = 1.0
    ki: float = 0.0
    kd: float = 0.0
    output_min: float = -math.inf
    output_max: float = math.inf
    derivative_time_constant: float = 0.0
    anti_windup: AntiWindup = AntiWindup.CONDITIONAL
    tracking_gain: float = 1.0
    integral_zone: float = math.inf

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "derivative_time_constant"):
            check_nonneg("pid", name, getattr(self, name))
        check_limits("pid", self.output_min, self.output_max)
        if not isinstance(self.anti_windup, AntiWindup):
            choices = ", ".join(m.name for m in AntiWindup)
            raise ControllerError(f"pid.anti_windup must be an AntiWindup ({choices}), got {self.anti_windup!r}")
        check_positive("pid", "tracking_gain", self.tracking_gain)
        zone = self.integral_zone
        if isinstance(zone, bool) or not isinstance(zone, (int, float)) or not zone > 0:
            raise ControllerError(f"pid.integral_zone must be > 0 (inf allowed), got {zone!r}")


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
    """Lambda-tuned surge PI (see :mod:`usv_mujoco.controllers.speed`).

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
    """Pole-placement heading gains (see :mod:`usv_mujoco.controllers.heading`).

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


@dataclass(frozen=True)
class AutopilotGains:
    """Gains and guidance settings of the autopilot (defaults: built-in WAM-V).

    Attributes:
        speed: surge-speed loop.
        heading: heading loop.
        lookahead: LOS lookahead distance [m], > 0 (about 2.5 hull lengths: with the slowing into corners
            12 m keeps the 3D WAM-V on a 30 m square within 2.1 m of its legs and weaves least, ±18° of
            heading; 4 m weaved ±50°; tests/test_scenarios.py).
        acceptance_radius: waypoint switching radius [m], > 0.
        corner_speed: speed setpoint at a waypoint where the path turns ≥ 90° [m/s], ≥ 0
            (:mod:`usv_mujoco.controllers.autopilot`).
        slowdown_distance: how far before the acceptance radius the speed starts to come down [m], ≥ 0
            (0: no slowing into corners).
    """

    speed: SpeedGains = field(default_factory=SpeedGains)
    heading: HeadingGains = field(default_factory=HeadingGains)
    lookahead: float = 12.0
    acceptance_radius: float = 2.5
    corner_speed: float = 0.3
    slowdown_distance: float = 10.0

    def __post_init__(self) -> None:
        if not isinstance(self.speed, SpeedGains):
            raise ControllerError(f"autopilot.speed must be SpeedGains, got {type(self.speed).__name__}")
        if not isinstance(self.heading, HeadingGains):
            raise ControllerError(f"autopilot.heading must be HeadingGains, got {type(self.heading).__name__}")
        check_positive("autopilot", "lookahead", self.lookahead)
        check_positive("autopilot", "acceptance_radius", self.acceptance_radius)
        check_nonneg("autopilot", "corner_speed", self.corner_speed)
        check_nonneg("autopilot", "slowdown_distance", self.slowdown_distance)
