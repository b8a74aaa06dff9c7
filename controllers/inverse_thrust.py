"""Thrust → command: the inverse of :func:`usv_mujoco.physics.forces.thrusters.thrust_of_command`.

For every mapping kind of :class:`usv_mujoco.description.params.ThrustMapping`:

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

import numpy as np

from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.description.params import ThrustMapping
from usv_mujoco.physics.forces.thrusters import GLF_SWITCH, MAPPING_LAW, mapping_law, thrust_of_command
from usv_mujoco.physics.jit import buffer, compiled, record

__all__ = ["achievable_thrust_range", "thrust_to_command"]


def achievable_thrust_range(mapping: ThrustMapping) -> tuple[float, float]:
    """Most negative and most positive thrust [N] the mapping delivers.

    These are the thrusts at the ends of the command range after the force
    limits (e.g. the default GLF: (-100, 242.67) N).
    """
    lo_cmd, hi_cmd = mapping.command_range
    return thrust_of_command(mapping, lo_cmd), thrust_of_command(mapping, hi_cmd)


#: Record of the compiled inverse (:func:`command_of_thrust`): the mapping and its constant thrusts [N]
#: and commands.
INVERSE_LAW = np.dtype(
    [("mapping", MAPPING_LAW), ("lo_thrust", "f8"), ("hi_thrust", "f8"), ("switch_thrust", "f8"),
     ("first_forward_command", "f8"), ("first_forward_thrust", "f8"), ("lo_command", "f8"), ("hi_command", "f8")],
    align=True,
)  # fmt: skip


@compiled
def glf_inverse(branch, thrust):
    """Normalised command x of one GLF branch (:data:`GLF_BRANCH_LAW` record) for a thrust inside its range."""
    ratio = (branch.k - branch.a) / (thrust - branch.a)
    inner = ratio**branch.nu - branch.c
    if inner <= 0.0:  # at or beyond the branch's upper asymptote
        return math.inf
    return branch.m - math.log(inner) / branch.b


@compiled
def command_of_thrust(inv, thrust):
    """Command for ``thrust`` [N] (not NaN) of the mapping in ``inv`` (:data:`INVERSE_LAW`), module docstring."""
    m = inv.mapping
    if m.kind == 0:
        max_cmd = m.max_cmd
        if thrust >= inv.hi_thrust:
            return max_cmd
        if thrust <= inv.lo_thrust:
            return -max_cmd
        if thrust <= inv.switch_thrust:
            x = glf_inverse(m.glf_reverse, thrust / (m.curve_reverse if thrust < 0 else m.curve_forward))
            return min(max(x * max_cmd, -max_cmd), m.glf_switch * max_cmd)
        if thrust < inv.first_forward_thrust:  # dead band: nearest end
            if thrust - inv.switch_thrust <= inv.first_forward_thrust - thrust:
                return m.glf_switch * max_cmd
            return inv.first_forward_command
        x = glf_inverse(m.glf_forward, thrust / (m.curve_forward if thrust >= 0 else m.curve_reverse))
        return min(max(x * max_cmd, inv.first_forward_command), max_cmd)
    if m.kind == 1:
        x = thrust / m.max_forward if thrust >= 0 else thrust / -m.max_reverse
        return min(max(x * m.max_cmd, inv.lo_command), inv.hi_command)
    return min(max(thrust / (m.curve_forward if thrust >= 0 else m.curve_reverse), inv.lo_command), inv.hi_command)


@compiled
def command_of_thrust_of(law_buffer, thrust):
    """:func:`command_of_thrust` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return command_of_thrust(law_buffer.view(INVERSE_LAW)[0], thrust)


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


@functools.lru_cache(maxsize=256)
def inverse_law(mapping: ThrustMapping) -> np.ndarray:
    """The (1,) :data:`INVERSE_LAW` record of a mapping (cached)."""
    law = record(INVERSE_LAW)
    raw = law.view(np.ndarray)[0]
    raw["mapping"] = mapping_law(mapping).view(np.ndarray)[0]
    raw["lo_command"], raw["hi_command"] = mapping.command_range
    if mapping.kind == "glf":
        (raw["lo_thrust"], raw["hi_thrust"], raw["switch_thrust"], raw["first_forward_command"],
         raw["first_forward_thrust"]) = _glf_constants(mapping)  # fmt: skip
    return law


@functools.lru_cache(maxsize=256)
def _inverse_buffer(mapping: ThrustMapping) -> np.ndarray:
    return buffer(inverse_law(mapping))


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
    if mapping.kind not in ("glf", "linear", "newtons"):
        raise ControllerError(f"thrust_to_command: unknown mapping kind {mapping.kind!r}")
    return float(command_of_thrust_of(_inverse_buffer(mapping), float(thrust)))
