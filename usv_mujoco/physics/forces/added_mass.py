"""Exact added mass with its skew-symmetric Coriolis term (Fossen), no lagged ν̇.

Symbols (body FLU axes, reference point = the CoM):
    ν_c = [v_c, ω]   velocity of the CoM [m/s] and angular velocity [rad/s]
    ν_r = ν_c - [Rᵀ V_c, 0]   velocity relative to a uniform current V_c (world)
    M_RB = diag(m, m, m, I_c)   rigid-body inertia at the CoM [kg, kg m²]
    M_A  = diag(a_u, a_v, a_w, a_p, a_q, a_r)   added mass (positive magnitudes)
    C_RB(ν_c) ν_c = [m ω × v_c,  ω × I_c ω]          (rigid-body Coriolis)
    C_A(ν_r) ν_r  = [ω × (A₁ v_r),  v_r × (A₁ v_r) + ω × (A₂ ω)]   (Fossen, skew C_A)
    τ            = every other wrench about the CoM (buoyancy, damping, wind, thrust, gravity)

Equation of motion (Fossen):
    M_RB ν̇_c + C_RB(ν_c) ν_c + M_A ν̇_r + C_A(ν_r) ν_r = τ
With a constant world current, d/dt(Rᵀ V_c) = -ω × Rᵀ V_c, hence
ν̇_r = ν̇_c + [ω × Rᵀ V_c, 0] =: ν̇_c + a_t.

Method. Solve the acceleration with the total inertia,
    ν̇* = (M_RB + M_A)⁻¹ (τ - C_RB ν_c - C_A(ν_r) ν_r - M_A a_t),
and apply the added-mass wrench
    τ_A = -M_A (ν̇* + a_t) - C_A(ν_r) ν_r.
At the CoM M_RB + M_A is block diagonal (diag(m + a_u, m + a_v, m + a_w) and
I_c + diag(a_p, a_q, a_r)), so the solve is three divisions and one 3x3 product.
Proof that MuJoCo then produces exactly ν̇*: MuJoCo integrates the rigid
body's Newton–Euler equations, M_RB ν̇_c + C_RB ν_c = τ + τ_A. Substituting
τ_A gives M_RB ν̇_c = τ - C_RB ν_c - C_A ν_r - M_A a_t - M_A ν̇*
= (M_RB + M_A) ν̇* - M_A ν̇* = M_RB ν̇*, so ν̇_c = ν̇* (M_RB is invertible).
The acceleration is the one of the coupled system at the current state; no
acceleration from the previous step enters, so there is no artificial
feedback loop (the lagged −M_A ν̇_{k-1} force of Gazebo/UUV Simulator is a
discrete loop with gain −M_A/M_RB that diverges once M_A ≳ M_RB). The step
is then as stable as the integrator on the true system with inertia
M_RB + M_A: larger added mass only slows the dynamics.
C_A is skew-symmetric, so it does no work: ν_rᵀ C_A(ν_r) ν_r = 0.
"""

from __future__ import annotations

import numpy as np

from usv_mujoco.physics.forces.current import current_transport, relative_velocity
from usv_mujoco.physics.frames import cross
from usv_mujoco.physics.jit import compiled, record

#: Record of the compiled added-mass law.
ADDED_MASS_LAW = np.dtype(
    [
        ("active", "i8"),  # 1 when any added mass is non-zero
        ("mass", "f8"),  # m [kg]
        ("inertia", "f8", (3, 3)),  # I_c about the CoM, body axes [kg m²]
        ("added", "f8", (6,)),  # diag(M_A) [kg, kg m²]
        ("rotational_inverse", "f8", (3, 3)),  # (I_c + diag(a_p, a_q, a_r))⁻¹ [1/(kg m²)]
    ],
    align=True,
)


@compiled
def coriolis_added(added, nu_r):
    """C_A(ν_r) ν_r (6-tuple) for the diagonal added mass ``added`` (6,) (Fossen, skew-symmetric C_A)."""
    av0 = added[0] * nu_r[0]
    av1 = added[1] * nu_r[1]
    av2 = added[2] * nu_r[2]
    aw0 = added[3] * nu_r[3]
    aw1 = added[4] * nu_r[4]
    aw2 = added[5] * nu_r[5]
    f = cross(nu_r[3], nu_r[4], nu_r[5], av0, av1, av2)
    m1 = cross(nu_r[0], nu_r[1], nu_r[2], av0, av1, av2)
    m2 = cross(nu_r[3], nu_r[4], nu_r[5], aw0, aw1, aw2)
    return (f[0], f[1], f[2], m1[0] + m2[0], m1[1] + m2[1], m1[2] + m2[2])


@compiled
def rigid_coriolis(added_mass, nu_c):
    """C_RB(ν_c) ν_c = [m ω × v_c, ω × I_c ω] (6-tuple) at the CoM."""
    i = added_mass.inertia
    w0, w1, w2 = nu_c[3], nu_c[4], nu_c[5]
    iw0 = i[0, 0] * w0 + i[0, 1] * w1 + i[0, 2] * w2
    iw1 = i[1, 0] * w0 + i[1, 1] * w1 + i[1, 2] * w2
    iw2 = i[2, 0] * w0 + i[2, 1] * w1 + i[2, 2] * w2
    f = cross(w0, w1, w2, nu_c[0], nu_c[1], nu_c[2])
    m = cross(w0, w1, w2, iw0, iw1, iw2)
    mass = added_mass.mass
    return (mass * f[0], mass * f[1], mass * f[2], m[0], m[1], m[2])


@compiled
def added_mass_wrench(added_mass, tau_other, nu_c, current_body):
    """(τ_A, ν̇*) as 6-tuples, body axes at the CoM (module docstring).

    Args:
        added_mass: :data:`ADDED_MASS_LAW` record.
        tau_other: sum of all other wrenches about the CoM, gravity included (6-tuple) [N, N m].
        nu_c: CoM velocity [v_c, ω] in body axes (6-tuple) [m/s, rad/s].
        current_body: the current in body axes (3-tuple) [m/s]; zeros in still water.
    """
    a = added_mass.added
    nu_r = relative_velocity(nu_c, current_body)
    at = current_transport((nu_c[3], nu_c[4], nu_c[5]), current_body)
    ca = coriolis_added(a, nu_r)
    cr = rigid_coriolis(added_mass, nu_c)
    h0 = tau_other[0] - cr[0] - ca[0] - a[0] * at[0]
    h1 = tau_other[1] - cr[1] - ca[1] - a[1] * at[1]
    h2 = tau_other[2] - cr[2] - ca[2] - a[2] * at[2]
    h3 = tau_other[3] - cr[3] - ca[3]
    h4 = tau_other[4] - cr[4] - ca[4]
    h5 = tau_other[5] - cr[5] - ca[5]
    # M_RB + M_A is block diagonal at the CoM: diag(m + a_u, m + a_v, m + a_w) and I_c + diag(a_p, a_q, a_r)
    mass = added_mass.mass
    acc0 = h0 / (mass + a[0])
    acc1 = h1 / (mass + a[1])
    acc2 = h2 / (mass + a[2])
    j = added_mass.rotational_inverse
    acc3 = j[0, 0] * h3 + j[0, 1] * h4 + j[0, 2] * h5
    acc4 = j[1, 0] * h3 + j[1, 1] * h4 + j[1, 2] * h5
    acc5 = j[2, 0] * h3 + j[2, 1] * h4 + j[2, 2] * h5
    tau_a = (
        -a[0] * (acc0 + at[0]) - ca[0],
        -a[1] * (acc1 + at[1]) - ca[1],
        -a[2] * (acc2 + at[2]) - ca[2],
        -a[3] * acc3 - ca[3],
        -a[4] * acc4 - ca[4],
        -a[5] * acc5 - ca[5],
    )
    return tau_a, (acc0, acc1, acc2, acc3, acc4, acc5)


def _six(v) -> tuple[float, float, float, float, float, float]:
    a = np.asarray(v, dtype=float).reshape(6)
    return (float(a[0]), float(a[1]), float(a[2]), float(a[3]), float(a[4]), float(a[5]))


class AddedMass:
    """Added-mass wrench solver for one rigid hull (see module docstring)."""

    def __init__(self, mass: float, inertia_com: np.ndarray, added: tuple[float, ...]) -> None:
        """Args: mass [kg]; inertia_com (3, 3) about the CoM, body axes [kg m²]; added (6,)."""
        self.mass = float(mass)
        self.inertia = np.asarray(inertia_com, dtype=float)
        self.added = np.asarray(added, dtype=float)
        self.active = bool(np.any(self.added != 0.0))
        m_rb = np.zeros((6, 6))
        m_rb[0:3, 0:3] = self.mass * np.eye(3)
        m_rb[3:6, 3:6] = self.inertia
        self.m_rb = m_rb
        law = record(ADDED_MASS_LAW)
        law.active = 1 if self.active else 0
        law.mass = self.mass
        law.inertia[0] = self.inertia
        law.added[0] = self.added
        law.rotational_inverse[0] = np.linalg.inv(self.inertia + np.diag(self.added[3:6]))
        #: (1,) :data:`ADDED_MASS_LAW` record
        self.law = law

    def rigid_coriolis(self, nu_c: np.ndarray) -> np.ndarray:
        """C_RB(ν_c) ν_c at the CoM."""
        return np.array(rigid_coriolis(self.law[0], _six(nu_c)))

    def wrench(
        self, tau_other: np.ndarray, nu_c: np.ndarray, current_body: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Added-mass wrench τ_A and the solved acceleration ν̇* (both body axes, CoM).

        Args:
            tau_other: sum of all other wrenches about the CoM, including gravity (6,).
            nu_c: CoM velocity [v_c, ω] in body axes (6,).
            current_body: current velocity in body axes (3,), or None for still water.
        """
        c = (0.0, 0.0, 0.0) if current_body is None else tuple(float(x) for x in current_body)
        tau_a, acc = added_mass_wrench(self.law[0], _six(tau_other), _six(nu_c), c)
        return np.array(tau_a), np.array(acc)
