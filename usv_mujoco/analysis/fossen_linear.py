"""The 3-DOF model linearised about straight motion: δν̇ = A δν + B δτ (for controller design).

Still water and calm air; the model (:class:`~usv_mujoco.analysis.fossen3dof.Fossen3DOF`) gives M, C(ν),
D(ν) and the thruster allocation; the Jacobians of C(ν)ν and D(ν)ν are here, the damping's from the
damping law's slope (:func:`usv_mujoco.physics.forces.damping.damping_slope`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces.damping import damping_slope

__all__ = ["coriolis_jacobian", "damping_jacobian", "linearize"]


def coriolis_jacobian(model, nu: np.ndarray) -> np.ndarray:
    """∂(C(ν) ν)/∂ν."""
    u, v, r = nu
    m = model.M()
    px, py = m[0] @ nu, m[1] @ nu
    e0, e1, e2 = np.eye(3)
    return np.array([-r * m[1] - py * e2, r * m[0] + px * e2, py * e0 + u * m[1] - px * e1 - v * m[0]])


def damping_jacobian(model, nu: np.ndarray) -> np.ndarray:
    """∂(D(ν) ν)/∂ν."""
    u, v, r = nu
    h, k = model.params.hydrodynamics, model.coupled_damping
    sv, sr = float(np.sign(v)), float(np.sign(r))
    jac = np.array(
        [
            [damping_slope(h.x_u, h.x_uu, u), 0.0, 0.0],
            [
                0.0,
                damping_slope(h.y_v, h.y_vv, v) + k.y_vr * sv * r,
                k.y_r + k.y_vr * abs(v) + 2.0 * k.y_rr * abs(r),
            ],
            [
                0.0,
                k.n_v + 2.0 * k.n_vv * abs(v) + k.n_rv * abs(r),
                damping_slope(k.n_rv * sr * v + h.n_r, h.n_rr, r),  # the coupling's slope is linear in r
            ],
        ]
    )
    return model.transfer() @ jac


def linearize(model, surge_speed: float) -> dict[str, Any]:
    """Linearise the velocity dynamics about straight motion ν₀ = (U, 0, 0).

    Still water and calm air. With δν = ν − ν₀ and δτ = τ − τ₀ (τ₀ = D(ν₀) ν₀
    holds ν₀ steady), δν̇ = A δν + B δτ with
    A = −M⁻¹ (∂(C(ν)ν)/∂ν + ∂(D(ν)ν)/∂ν) at ν₀ and B = M⁻¹; the input is the
    generalised force [X, Y, N] about the reference point. ``B_thrust`` =
    M⁻¹ · allocation maps thrusts [N] at engine angle 0 instead.

    Args:
        surge_speed: U [m/s].

    Returns:
        JSON-serialisable dict (nested lists): M, C, D (at ν₀), D_linearized
        (∂(Dν)/∂ν), A, B, B_thrust, tau0, plus the layout and the form.
    """
    if not math.isfinite(surge_speed):
        raise UsvError(f"surge_speed must be finite, got {surge_speed!r}")
    nu0 = np.array([float(surge_speed), 0.0, 0.0])
    m_inv = model.M_inverse
    d_lin = damping_jacobian(model, nu0)
    a = -m_inv @ (coriolis_jacobian(model, nu0) + d_lin)
    d0 = model.D(nu0)
    return {
        "form": model.form,
        "surge_speed": float(surge_speed),
        "reference_point": "base_link origin" if model.form == "exact" else "centre of mass",
        "center_of_mass": list(model.center_of_mass),
        "state": ["u", "v", "r"],
        "input": ["X", "Y", "N"],
        "thrusters": list(model.thruster_names),
        "nu0": nu0.tolist(),
        "tau0": (d0 @ nu0).tolist(),
        "M": model.M().tolist(),
        "C": model.C(nu0).tolist(),
        "D": d0.tolist(),
        "D_linearized": d_lin.tolist(),
        "A": a.tolist(),
        "B": m_inv.tolist(),
        "B_thrust": (m_inv @ model.allocation_matrix()).tolist(),
    }
