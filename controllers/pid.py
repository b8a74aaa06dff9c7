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

import math

import numpy as np

from usv_mujoco.controllers.gains import (
    AntiWindup,
    ControllerError,
    PidGains,
    check_finite,
    check_limits,
    check_positive,
)
from usv_mujoco.physics.jit import buffer, compiled, record

__all__ = ["AntiWindup", "ControllerError", "Pid", "PidGains"]


#: Record of the compiled PID law (:func:`pid_step`): the gains, the anti-windup code, the limits.
PID_LAW = np.dtype(
    [("kp", "f8"), ("ki", "f8"), ("kd", "f8"), ("tf", "f8"), ("anti_windup", "i8"), ("kt", "f8"), ("zone", "f8"),
     ("output_min", "f8"), ("output_max", "f8")],
    align=True,
)  # fmt: skip
#: :class:`AntiWindup` → the record's ``anti_windup`` code
ANTI_WINDUP_CODES = {AntiWindup.NONE: 0, AntiWindup.CONDITIONAL: 1, AntiWindup.BACK_CALCULATION: 2}
#: Slots of a PID's state array: integrator, filtered measurement rate, previous measurement (and whether
#: there is one), the pending bumpless output (and whether there is one), the last output (and whether
#: there is one), the last P, I, D terms.
PID_INTEGRAL, PID_RATE, PID_PREV, PID_HAS_PREV, PID_PENDING, PID_HAS_PENDING = range(6)
PID_OUTPUT, PID_HAS_OUTPUT, PID_P, PID_I, PID_D = range(6, 11)
PID_STATE_SIZE = 11


def pid_law(gains: PidGains) -> np.ndarray:
    """The (1,) :data:`PID_LAW` record of ``gains``."""
    law = record(PID_LAW)
    law.kp, law.ki, law.kd, law.tf = gains.kp, gains.ki, gains.kd, gains.derivative_time_constant
    law.anti_windup = ANTI_WINDUP_CODES[gains.anti_windup]
    law.kt, law.zone = gains.tracking_gain, gains.integral_zone
    law.output_min, law.output_max = gains.output_min, gains.output_max
    return law


@compiled
def pid_integrate(g, s, error, dt, rest, lo, hi):
    """One integral step of the state ``s`` with its anti-windup (module docstring)."""
    if g.ki == 0.0 or abs(error) > g.zone:
        return
    step = g.ki * error * dt
    candidate = s[PID_INTEGRAL] + step
    v = rest + candidate
    if g.anti_windup == 1:
        if (v > hi and step > 0) or (v < lo and step < 0):
            return
    elif g.anti_windup == 2:
        sat = min(max(v, lo), hi)
        candidate += -math.expm1(-g.kt * dt) * (sat - v)
    s[PID_INTEGRAL] = candidate


@compiled
def pid_step(g, s, setpoint, measurement, dt, feed_forward, lo, hi):
    """One update of the PID law ``g`` (:data:`PID_LAW`) with state ``s`` (PID_* slots); ``dt`` [s] ≤ 0:
    none (the first update). Returns (clipped output, unclipped value): the output is non-finite only when
    the gains overflow."""
    error = setpoint - measurement
    p_term = g.kp * error
    if s[PID_HAS_PREV] == 0.0 or dt <= 0.0:
        s[PID_RATE] = 0.0
    else:
        a = math.exp(-dt / g.tf) if g.tf > 0 else 0.0
        s[PID_RATE] = a * s[PID_RATE] + (1.0 - a) * (measurement - s[PID_PREV]) / dt
    d_term = -g.kd * s[PID_RATE]
    s[PID_PREV] = measurement
    s[PID_HAS_PREV] = 1.0
    if s[PID_HAS_PENDING] != 0.0:
        target = min(max(s[PID_PENDING], lo), hi)
        s[PID_INTEGRAL] = target - feed_forward - p_term - d_term
        s[PID_HAS_PENDING] = 0.0
    elif dt > 0.0:
        pid_integrate(g, s, error, dt, feed_forward + p_term + d_term, lo, hi)
    v = feed_forward + p_term + s[PID_INTEGRAL] + d_term
    out = min(max(v, lo), hi)
    s[PID_OUTPUT] = out
    s[PID_HAS_OUTPUT] = 1.0
    s[PID_P] = p_term
    s[PID_I] = s[PID_INTEGRAL]
    s[PID_D] = d_term
    return out, v


@compiled
def pid_step_of(law_buffer, s, setpoint, measurement, dt, feed_forward, lo, hi):
    """:func:`pid_step` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return pid_step(law_buffer.view(PID_LAW)[0], s, setpoint, measurement, dt, feed_forward, lo, hi)


@compiled
def pid_reset(s, output, preload):
    """Forget the history of state ``s``; ``preload`` True: the next update returns ``output`` (bumpless)."""
    for i in range(PID_STATE_SIZE):
        s[i] = 0.0
    if preload:
        s[PID_PENDING] = output
        s[PID_HAS_PENDING] = 1.0


class Pid:
    """Discrete PID controller (see the module docstring for the exact law).

    Args:
        gains: gains, limits and anti-windup settings.
    """

    def __init__(self, gains: PidGains, state: np.ndarray | None = None) -> None:
        """``state``: a (PID_STATE_SIZE,) float array to keep the state in (a view into a controller's own
        state, which compiled code steps too); default: its own."""
        if not isinstance(gains, PidGains):
            raise ControllerError(f"Pid needs PidGains, got {type(gains).__name__}")
        self._gains = gains
        #: the compiled law's record (:data:`PID_LAW`)
        self.law = pid_law(gains)
        self._law = buffer(self.law)
        self.state = np.zeros(PID_STATE_SIZE) if state is None else state
        self.reset()

    @property
    def gains(self) -> PidGains:
        """The controller's gains."""
        return self._gains

    @property
    def integral(self) -> float:
        """Integrator state I [output units]."""
        return float(self.state[PID_INTEGRAL])

    @property
    def output(self) -> float | None:
        """Last (clipped) output, or None before the first update."""
        return float(self.state[PID_OUTPUT]) if self.state[PID_HAS_OUTPUT] else None

    @property
    def terms(self) -> tuple[float, float, float]:
        """Last (P, I, D) terms [output units]; zeros before the first update."""
        s = self.state
        return (float(s[PID_P]), float(s[PID_I]), float(s[PID_D]))

    def reset(self, output: float | None = None) -> None:
        """Forget the history (integrator, derivative filter, previous measurement).

        Args:
            output: for a bumpless start, the output [output units] the next
                update should return. The integrator is then preloaded on that
                update so that ``P + I + D + feed-forward`` equals ``output``
                (clipped to the limits); integration resumes on the update after.
                None: the integrator starts at zero.
        """
        value = None if output is None else check_finite("pid.reset", "output", output)
        pid_reset(self.state, 0.0 if value is None else value, value is not None)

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
        r = check_finite("pid.update", "setpoint", setpoint)
        y = check_finite("pid.update", "measurement", measurement)
        ff = check_finite("pid.update", "feed_forward", feed_forward)
        step, lo, hi = self.checked_step(dt, output_limits)
        return self.checked_output(*pid_step_of(self._law, self.state, r, y, step, ff, lo, hi))

    def checked_step(self, dt: float | None, output_limits: tuple[float, float] | None,
                     owner: str = "pid.update") -> tuple[float, float, float]:  # fmt: skip
        """(dt as the compiled laws take it: 0 for none, low, high limits) of an update's ``dt`` and limits.

        Raises:
            ControllerError: dt <= 0, dt None after the first update, or invalid limits.
        """
        if dt is None:
            if self.state[PID_HAS_PREV]:
                raise ControllerError("pid.update: dt is required after the first update")
        else:
            dt = check_positive(owner, "dt", dt)
        g = self._gains
        lo, hi = (g.output_min, g.output_max) if output_limits is None else check_limits(
            "pid.update", *output_limits, allow_equal=True)  # fmt: skip
        return (0.0 if dt is None else dt), lo, hi

    @staticmethod
    def checked_output(out: float, value: float) -> float:
        """A compiled update's (output, unclipped value) as the output; raises for an overflow."""
        if not math.isfinite(out):  # only reachable with overflowing gains
            raise ControllerError(f"pid.update: output overflowed ({value!r}); check the gains")
        return float(out)
