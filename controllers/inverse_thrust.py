"""Thrust → command: the inverse of :func:`usv_mujoco.forces.thrusters.thrust_of_command`.

For every mapping kind of :class:`usv_mujoco.params.ThrustMapping`:

* ``"glf"``: per branch of the generalised logistic curve (PHYSICS.md §3)
  ``x = M - ln(((K - A) / (T - A))^ν - C) / B``, command = x · max_cmd.
  The reverse branch covers commands x ≤ ``GLF_SWITCH`` (0.01), the forward
  branch x > ``GLF_SWITCH``. The curve jumps at the switch, from
  T_rev(0.01) ≈ +0.06 N to T_fwd(0.01⁺) ≈ 1.21 N: thrusts inside that dead
  band have no pre-image and get the command whose thrust is nearest (the
  switch command, or the smallest forward command).
* ``"linear"``: x = T / max_forward for T ≥ 0, T / |max_reverse| for T < 0.
* ``"newtons"``: the command is the thrust.

Thrusts at or beyond what the clamped curve can deliver saturate to the end
of the command range (±max_cmd, or the force limits for ``"newtons"``); the
result is never NaN and never outside :attr:`ThrustMapping.command_range`.
Thrust in [N], commands in the mapping's command units.
"""

from __future__ import annotations

import functools
import math

from usv_mujoco.controllers.pid import ControllerError
from usv_mujoco.forces.thrusters import (
    GLF_FORWARD,
    GLF_REVERSE,
    GLF_SWITCH,
    GlfBranch,
    thrust_of_command,
)
from usv_mujoco.params import ThrustMapping

__all__ = ["achievable_thrust_range", "thrust_to_command"]


def achievable_thrust_range(mapping: ThrustMapping) -> tuple[float, float]:
    """Most negative and most positive thrust [N] the mapping delivers.

    These are the thrusts at the ends of the command range after the force
    limits (e.g. the default GLF: (-100, 242.67) N).
    """
    lo_cmd, hi_cmd = mapping.command_range
    return thrust_of_command(mapping, lo_cmd), thrust_of_command(mapping, hi_cmd)


def _glf_inverse(branch: GlfBranch, thrust: float) -> float:
    """Normalised command x of one GLF branch for a thrust inside its range."""
    ratio = (branch.k - branch.a) / (thrust - branch.a)
    inner = ratio**branch.nu - branch.c
    if inner <= 0.0:  # at or beyond the branch's upper asymptote
        return math.inf
    return branch.m - math.log(inner) / branch.b


def _smallest_forward_command(max_cmd: float) -> float:
    """Smallest command whose normalised value lies strictly above GLF_SWITCH."""
    c = math.nextafter(GLF_SWITCH * max_cmd, math.inf)
    while c / max_cmd <= GLF_SWITCH:
        c = math.nextafter(c, math.inf)
    return c


@functools.lru_cache(maxsize=64)
def _glf_constants(mapping: ThrustMapping) -> tuple[float, float, float, float, float]:
    """(lowest, highest, switch-point thrust, first forward command, its thrust): constant per mapping."""
    lo_thrust, hi_thrust = achievable_thrust_range(mapping)
    first_fwd_cmd = _smallest_forward_command(mapping.max_cmd)
    return (
        lo_thrust,
        hi_thrust,
        thrust_of_command(mapping, GLF_SWITCH * mapping.max_cmd),
        first_fwd_cmd,
        thrust_of_command(mapping, first_fwd_cmd),
    )


def _glf_command(mapping: ThrustMapping, thrust: float) -> float:
    max_cmd = mapping.max_cmd
    lo_thrust, hi_thrust, switch_thrust, first_fwd_cmd, first_fwd_thrust = _glf_constants(mapping)
    if thrust >= hi_thrust:
        return max_cmd
    if thrust <= lo_thrust:
        return -max_cmd
    if thrust <= switch_thrust:
        x = _glf_inverse(GLF_REVERSE, thrust / (mapping.curve_reverse if thrust < 0 else mapping.curve_forward))
        return min(max(x * max_cmd, -max_cmd), GLF_SWITCH * max_cmd)
    if thrust < first_fwd_thrust:  # dead band: nearest end
        if thrust - switch_thrust <= first_fwd_thrust - thrust:
            return GLF_SWITCH * max_cmd
        return first_fwd_cmd
    x = _glf_inverse(GLF_FORWARD, thrust / (mapping.curve_forward if thrust >= 0 else mapping.curve_reverse))
    return min(max(x * max_cmd, first_fwd_cmd), max_cmd)


def thrust_to_command(mapping: ThrustMapping, thrust: float) -> float:
    """Command that makes ``mapping`` deliver ``thrust`` (or the nearest it can).

    Args:
        mapping: the thruster's command → thrust mapping.
        thrust: desired thrust along the engine axis [N]; ±inf saturates.

    Returns:
        A command inside ``mapping.command_range``.

    Raises:
        ControllerError: ``thrust`` is NaN or not a number.
    """
    if isinstance(thrust, bool) or not isinstance(thrust, (int, float)) or math.isnan(thrust):
        raise ControllerError(f"thrust_to_command: thrust must be a number, got {thrust!r}")
    thrust = float(thrust)
    if mapping.kind == "glf":
        return _glf_command(mapping, thrust)
    lo, hi = mapping.command_range
    if mapping.kind == "linear":
        if thrust >= 0:
            x = thrust / mapping.max_forward
        else:
            x = thrust / -mapping.max_reverse
        return min(max(x * mapping.max_cmd, lo), hi)
    if mapping.kind == "newtons":
        return min(max(thrust / (mapping.curve_forward if thrust >= 0 else mapping.curve_reverse), lo), hi)
    raise ControllerError(f"thrust_to_command: unknown mapping kind {mapping.kind!r}")
