"""Linear + quadratic damping, 6 DOF (PHYSICS.md §6, VRX).

    τ_D,i = -(lin_i + quad_i |ν_r,i|) ν_r,i,   i ∈ {u, v, w, p, q, r}

ν_r is the velocity of the base_link origin relative to the water, body FLU
axes (VRX evaluates damping on the link-origin velocity). As in VRX, the
force part acts at the CoM (it adds no moment) and the moment part is applied
as is. With non-negative coefficients the power τ_D·ν_r ≤ 0: damping never
adds energy.
"""

from __future__ import annotations

import numpy as np

from usv_mujoco.description.params import Hydrodynamics
from usv_mujoco.physics.jit import compiled, record

#: Record of the compiled damping law: coefficients in u, v, w, p, q, r order (positive magnitudes).
DAMPING_LAW = np.dtype([("linear", "f8", (6,)), ("quadratic", "f8", (6,))], align=True)


def damping_law(hydro: Hydrodynamics) -> np.ndarray:
    """The (1,) :data:`DAMPING_LAW` record of a hull's coefficients."""
    law = record(DAMPING_LAW)
    law.linear[0] = hydro.linear
    law.quadratic[0] = hydro.quadratic
    return law


@compiled
def damping_coefficient(linear, quadratic, velocity):
    """lin + quad |ν|: the damping coefficient of one degree of freedom at ``velocity`` (the force is minus it
    times the velocity) [N s/m or N m s/rad]."""
    return linear + quadratic * abs(velocity)


@compiled
def damping_component(linear, quadratic, velocity):
    """-(lin + quad |ν|) ν for one degree of freedom [N or N m]."""
    return -damping_coefficient(linear, quadratic, velocity) * velocity


@compiled
def damping_slope(linear, quadratic, velocity):
    """d/dν of (lin + quad |ν|) ν: lin + 2 quad |ν|, the linearised damping of one degree of freedom."""
    return linear + 2.0 * quadratic * abs(velocity)


@compiled
def damping_wrench(damping, nu_rel):
    """Damping wrench [N, N m] (6-tuple), body axes about the CoM, for the relative velocity ``nu_rel`` (6-tuple)."""
    lin = damping.linear
    quad = damping.quadratic
    return (
        damping_component(lin[0], quad[0], nu_rel[0]),
        damping_component(lin[1], quad[1], nu_rel[1]),
        damping_component(lin[2], quad[2], nu_rel[2]),
        damping_component(lin[3], quad[3], nu_rel[3]),
        damping_component(lin[4], quad[4], nu_rel[4]),
        damping_component(lin[5], quad[5], nu_rel[5]),
    )
