"""Command → thrust curves of the VRX thrusters (PHYSICS.md §3). No MuJoCo import.

The generalised logistic function (GLF) of VRX 1 (mappingType 1):

    T(x) = A + (K - A) / (C + exp(-B (x - M)))^(1/ν)

with one parameter set for the forward branch (x > 0.01, VRX 1's switch
point) and one for the reverse branch (x ≤ 0.01). The result is clamped to
[max_reverse, max_forward]. ``linear`` (mappingType 0) scales the command
by the force limits; ``newtons`` (VRX 2) takes the thrust itself.
Commands are first clamped to the mapping's command range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_mujoco.params import ThrustMapping


@dataclass(frozen=True)
class GlfBranch:
    """One branch of the generalised logistic curve; thrust in [N]."""

    a: float
    k: float
    b: float
    nu: float
    c: float
    m: float

    def thrust(self, x: float) -> float:
        return self.a + (self.k - self.a) / (self.c + math.exp(-self.b * (x - self.m))) ** (1.0 / self.nu)


#: VRX 1 forward branch (A = +0.01 as in VRX; the seed writes -0.01).
GLF_FORWARD = GlfBranch(a=0.01, k=59.82, b=5.0, nu=0.38, c=0.56, m=0.28)
#: VRX 1 reverse branch.
GLF_REVERSE = GlfBranch(a=-199.13, k=-0.09, b=8.84, nu=5.34, c=0.99, m=-0.57)
#: Command above which VRX 1 uses the forward branch.
GLF_SWITCH = 0.01


def clamp_command(mapping: ThrustMapping, command: float) -> float:
    """Clamp a command to the mapping's command range."""
    lo, hi = mapping.command_range
    return hi if command > hi else lo if command < lo else command


def unclamped_thrust(mapping: ThrustMapping, command: float) -> float:
    """Thrust [N] of an already clamped command, before the force limits."""
    if mapping.kind == "glf":
        x = command / mapping.max_cmd
        return GLF_FORWARD.thrust(x) if x > GLF_SWITCH else GLF_REVERSE.thrust(x)
    if mapping.kind == "linear":
        x = command / mapping.max_cmd
        return x * mapping.max_forward if x >= 0 else x * -mapping.max_reverse
    return command


def command_to_thrust(mapping: ThrustMapping, command: float) -> float:
    """Thrust [N] for a command: clamp the command, map it, clamp the thrust."""
    t = unclamped_thrust(mapping, clamp_command(mapping, command))
    return mapping.max_forward if t > mapping.max_forward else mapping.max_reverse if t < mapping.max_reverse else t
