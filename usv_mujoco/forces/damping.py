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

from usv_mujoco.params import Hydrodynamics


def damping_wrench(hydro: Hydrodynamics, nu_rel: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Damping wrench [N, N m], body axes about the CoM, for relative velocity ``nu_rel`` (6,)."""
    lin = np.asarray(hydro.linear)
    quad = np.asarray(hydro.quadratic)
    w = -(lin + quad * np.abs(nu_rel)) * nu_rel
    if out is not None:
        out[:] = w
        return out
    return w
