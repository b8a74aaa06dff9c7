"""Discrete PID controller with a filtered derivative and anti-windup.

Control law at update k (time step dt_k [s] since update k-1)::

    e_k = r_k - y_k                                  (error, setpoint minus measurement)
    P_k = kp * e_k
    I_k = I_(k-1) + ki * e_k * dt_k                  (backward Euler; see anti-windup)
    d_k = a * d_(k-1) + (1 - a) * (y_k - y_(k-1)) / dt_k,   a = exp(-dt_k / tf)
    D_k = -kd * d_k                                  (derivative on measurement)
    v_k = f_k + P_k + I_k + D_k                      (f_k: optional feed-forward)
    u_k = clip(v_k, output_min, output_max)

``d`` is the measurement rate passed through a first-order low-pass filter
with time constant ``tf`` [s] (``tf = 0``: plain backward difference). The
factor ``a = exp(-dt/tf)`` is exact for a zero-order-held rate, so the filter
is stable and consistent at any control period. Taking the derivative of the
measurement rather than of the error avoids a kick on setpoint steps.

The first update after construction or :meth:`Pid.reset` has no history: it
has no derivative action (no previous measurement), and it integrates only if
a ``dt`` is given.

Anti-windup (:class:`AntiWindup`):

* ``CONDITIONAL`` (default, "clamping"): the integrator keeps its previous
  value whenever the unclipped output is beyond a limit *and* the new error
  would push it further beyond. It resumes as soon as the error changes sign
  or the output comes back inside the limits.
* ``BACK_CALCULATION``: after the integral step, the integrator is pulled
  towards the value that would put the output on the limit:
  ``I_k += (1 - exp(-kt * dt_k)) * (u_k - v_k)`` with tracking gain ``kt``
  [1/s] (the exponential form is the exact solution of the continuous
  tracking loop ``dI/dt = kt (u - v)`` over ``dt``, so it never overshoots
  the limit, however long ``dt`` is).
* ``NONE``: plain integration (for comparisons only).

Independently of the scheme, ``integral_zone`` (integral separation) stops
integration while ``|e|`` exceeds it, so large setpoint steps do not charge the
integrator; it then only removes the small steady-state errors it is for.

Gains are in output units per error unit: ``kp`` [out/err], ``ki``
[out/(err s)], ``kd`` [out s/err].
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from usv_mujoco.errors import UsvError

__all__ = ["AntiWindup", "ControllerError", "Pid", "PidGains"]


class ControllerError(UsvError, ValueError):
    """Invalid controller configuration or input (bad gain, dt <= 0, NaN measurement ...)."""


class AntiWindup(enum.Enum):
    """Integrator anti-windup scheme (see the module docstring)."""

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


class Pid:
    """Discrete PID controller (see the module docstring for the exact law).

    Args:
        gains: gains, limits and anti-windup settings.
    """

    def __init__(self, gains: PidGains) -> None:
        if not isinstance(gains, PidGains):
            raise ControllerError(f"Pid needs PidGains, got {type(gains).__name__}")
        self._gains = gains
        self.reset()

    @property
    def gains(self) -> PidGains:
        """The controller's gains."""
        return self._gains

    @property
    def integral(self) -> float:
        """Integrator state I [output units]."""
        return self._integral

    @property
    def output(self) -> float | None:
        """Last (clipped) output, or None before the first update."""
        return self._output

    @property
    def terms(self) -> tuple[float, float, float]:
        """Last (P, I, D) terms [output units]; zeros before the first update."""
        return self._terms

    def reset(self, output: float | None = None) -> None:
        """Forget the history (integrator, derivative filter, previous measurement).

        Args:
            output: for a bumpless start, the output [output units] the next
                update should return. The integrator is then preloaded on that
                update so that ``P + I + D + feed-forward`` equals ``output``
                (clipped to the limits); integration resumes on the update after.
                None: the integrator starts at zero.
        """
        self._pending = None if output is None else check_finite("pid.reset", "output", output)
        self._integral = 0.0
        self._rate = 0.0
        self._prev_measurement: float | None = None
        self._output: float | None = None
        self._terms = (0.0, 0.0, 0.0)

    def update(
        self,
        setpoint: float,
        measurement: float,
        dt: float | None,
        *,
        feed_forward: float = 0.0,
        output_limits: tuple[float, float] | None = None,
    ) -> float:
        """Advance the controller by one control period and return the output.

        Args:
            setpoint: reference r [error units].
            measurement: measured value y [error units].
            dt: time since the previous update [s], > 0. On the first update
                after construction or reset it may be None (no integration).
            feed_forward: term added before clipping [output units]; the
                anti-windup sees the total.
            output_limits: (low, high) overriding the gains' limits for this
                update only [output units] (e.g. limits that depend on the
                state of another loop); low == high pins the output.

        Returns:
            The clipped output [output units]; always finite.

        Raises:
            ControllerError: non-finite inputs, dt <= 0, dt None after the first
                update, or an invalid output_limits.
        """
        g = self._gains
        r = check_finite("pid.update", "setpoint", setpoint)
        y = check_finite("pid.update", "measurement", measurement)
        ff = check_finite("pid.update", "feed_forward", feed_forward)
        first = self._prev_measurement is None
        if dt is None:
            if not first:
                raise ControllerError("pid.update: dt is required after the first update")
        else:
            dt = check_positive("pid.update", "dt", dt)
        if output_limits is None:
            lo, hi = g.output_min, g.output_max
        else:
            lo, hi = check_limits("pid.update", *output_limits, allow_equal=True)

        error = r - y
        p_term = g.kp * error
        if first or dt is None:
            self._rate = 0.0
        else:
            tf = g.derivative_time_constant
            a = math.exp(-dt / tf) if tf > 0 else 0.0
            self._rate = a * self._rate + (1.0 - a) * (y - self._prev_measurement) / dt
        d_term = -g.kd * self._rate
        self._prev_measurement = y

        if self._pending is not None:
            target = min(max(self._pending, lo), hi)
            self._integral = target - ff - p_term - d_term
            self._pending = None
        elif dt is not None:
            self._integrate(error, dt, ff + p_term + d_term, lo, hi)

        v = ff + p_term + self._integral + d_term
        out = min(max(v, lo), hi)
        if not math.isfinite(out):  # only reachable with overflowing gains
            raise ControllerError(f"pid.update: output overflowed ({v!r}); check the gains")
        self._output = out
        self._terms = (p_term, self._integral, d_term)
        return out

    def _integrate(self, error: float, dt: float, rest: float, lo: float, hi: float) -> None:
        g = self._gains
        if g.ki == 0.0 or abs(error) > g.integral_zone:
            return
        step = g.ki * error * dt
        candidate = self._integral + step
        v = rest + candidate
        if g.anti_windup is AntiWindup.CONDITIONAL:
            if (v > hi and step > 0) or (v < lo and step < 0):
                return
        elif g.anti_windup is AntiWindup.BACK_CALCULATION:
            sat = min(max(v, lo), hi)
            candidate += -math.expm1(-g.tracking_gain * dt) * (sat - v)
        self._integral = candidate
