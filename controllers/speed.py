"""Surge-speed controller: reference model + feed-forward + PI on the surge speed → force X.

Surge model (body x, PHYSICS.md §2, simplified 3-DOF, positive VRX magnitudes)::

    (m + x_dot_u) u̇ = X - x_u u - x_uu u |u|

Two-degree-of-freedom structure:

* reference model: the setpoint U [m/s] is passed through a first-order
  filter, ``τ_ref u̇_ref = U - u_ref`` (exact discretisation), started at the
  measured speed when the loop engages. It sets the shape of the step
  response (2 % settling ≈ 3.9 τ_ref, no overshoot) and keeps the demanded
  acceleration within what the thrusters can give. ``τ_ref = None``: no filter.
* feed-forward (with :class:`usv_mujoco.description.params.Hydrodynamics`): the force the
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

import numpy as np

from usv_mujoco.controllers.gains import ControllerError, SpeedGains, check_finite, tune_surge_pi
from usv_mujoco.controllers.pid import PID_LAW, PID_STATE_SIZE, Pid, pid_step
from usv_mujoco.description.params import Hydrodynamics
from usv_mujoco.physics.jit import buffer, compiled, record

__all__ = ["SpeedGains", "SurgeSpeedController", "surge_feed_forward", "tune_surge_pi"]


@compiled
def surge_damping_force(x_u, x_uu, speed):
    """Steady-state surge force x_u U + x_uu U |U| [N] for speed U [m/s]."""
    return x_u * speed + x_uu * speed * abs(speed)


def surge_feed_forward(hydrodynamics: Hydrodynamics, speed: float) -> float:
    """Steady-state surge force X_ff = x_u U + x_uu U |U| [N] for speed U [m/s]."""
    return surge_damping_force(hydrodynamics.x_u, hydrodynamics.x_uu, speed)


#: Record of the compiled speed law (:func:`speed_step`).
SPEED_LAW = np.dtype(
    [("pid", PID_LAW), ("tau_ref", "f8"), ("ff_mass", "f8"), ("x_u", "f8"), ("x_uu", "f8"), ("feed", "i8")],
    align=True,
)
#: Slots of the speed controller's state: reference speed (and whether there is one), reference
#: acceleration; then the PID's state (SPEED_PID onwards, PID_STATE_SIZE slots).
SPEED_REF, SPEED_HAS_REF, SPEED_REF_RATE, SPEED_PID = range(4)
SPEED_STATE_SIZE = SPEED_PID + PID_STATE_SIZE


@compiled
def speed_feed_forward(g, speed, acceleration):
    """Feed-forward surge force [N] m_ff u̇_ref + x_u u_ref + x_uu u_ref |u_ref| (0 without one)."""
    if g.feed == 0:
        return 0.0
    return g.ff_mass * acceleration + surge_damping_force(g.x_u, g.x_uu, speed)


@compiled
def speed_step(g, s, speed_setpoint, surge_speed, dt, lo, hi):
    """One update of the speed law ``g`` (:data:`SPEED_LAW`), state ``s`` (SPEED_* slots), ``dt`` [s] ≤ 0:
    the first update. Returns (surge force X [N] within [lo, hi], its unclipped value)."""
    tau = g.tau_ref
    if tau <= 0.0:
        ref = speed_setpoint
        rate = 0.0
    elif s[SPEED_HAS_REF] == 0.0 or dt <= 0.0:
        ref = surge_speed
        rate = (speed_setpoint - ref) / tau
    else:
        ref = speed_setpoint + (s[SPEED_REF] - speed_setpoint) * math.exp(-dt / tau)
        rate = (speed_setpoint - ref) / tau
    out, v = pid_step(g.pid, s[SPEED_PID:], ref, surge_speed, dt, speed_feed_forward(g, ref, rate), lo, hi)
    s[SPEED_REF] = ref
    s[SPEED_HAS_REF] = 1.0
    s[SPEED_REF_RATE] = rate
    return out, v


@compiled
def speed_step_of(law_buffer, s, speed_setpoint, surge_speed, dt, lo, hi):
    """:func:`speed_step` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return speed_step(law_buffer.view(SPEED_LAW)[0], s, speed_setpoint, surge_speed, dt, lo, hi)


class SurgeSpeedController:
    """Surge speed u [m/s] → desired surge force X [N] (body x).

    Args:
        gains: PI gains, reference model and feed-forward settings.
        hydrodynamics: damping model for the feed-forward; None disables it.
    """

    def __init__(
        self,
        gains: SpeedGains | None = None,
        hydrodynamics: Hydrodynamics | None = None,
        state: np.ndarray | None = None,
    ):
        """``state``: a (SPEED_STATE_SIZE,) float array to keep the state in (default: its own)."""
        self._gains = SpeedGains() if gains is None else gains
        if not isinstance(self._gains, SpeedGains):
            raise ControllerError(f"speed gains must be SpeedGains, got {type(gains).__name__}")
        if hydrodynamics is not None and not isinstance(hydrodynamics, Hydrodynamics):
            raise ControllerError(f"hydrodynamics must be Hydrodynamics or None, got {type(hydrodynamics).__name__}")
        self._hydro = hydrodynamics if self._gains.feed_forward else None
        self.state = np.zeros(SPEED_STATE_SIZE) if state is None else state
        self._pid = Pid(self._gains.pid, state=self.state[SPEED_PID:])
        #: the compiled law's record (:data:`SPEED_LAW`)
        self.law = record(SPEED_LAW)
        raw = self.law.view(np.ndarray)[0]
        raw["pid"] = self._pid.law.view(np.ndarray)[0]
        tau = self._gains.reference_time_constant
        raw["tau_ref"] = 0.0 if tau is None else tau
        raw["ff_mass"] = self._gains.feed_forward_mass
        raw["feed"] = 0 if self._hydro is None else 1
        raw["x_u"], raw["x_uu"] = (0.0, 0.0) if self._hydro is None else (self._hydro.x_u, self._hydro.x_uu)
        self._law = buffer(self.law)
        self.reset()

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
        return float(self.state[SPEED_REF]) if self.state[SPEED_HAS_REF] else None

    @property
    def reference_acceleration(self) -> float:
        """Reference-model acceleration of the last update [m/s^2]."""
        return float(self.state[SPEED_REF_RATE])

    def feed_forward(self, speed: float, acceleration: float = 0.0) -> float:
        """Feed-forward surge force [N] for a reference speed [m/s] and acceleration [m/s^2].

        Zero without hydrodynamics (or with ``feed_forward=False``).
        """
        return speed_feed_forward(self.law[0], speed, acceleration)

    def reset(self, force: float | None = None) -> None:
        """Clear the history; ``force`` [N]: bumpless preload of the next output."""
        self._pid.reset(force)
        self.state[:SPEED_PID] = 0.0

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
        step, lo, hi = self._pid.checked_step(dt, force_limits, owner="speed")
        return self._pid.checked_output(*speed_step_of(self._law, self.state, sp, u, step, lo, hi))
