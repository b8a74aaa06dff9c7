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


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (faster than np.cross for tiny arrays)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def coriolis_added(added: np.ndarray, nu_r: np.ndarray) -> np.ndarray:
    """C_A(ν_r) ν_r for diagonal added mass ``added`` (6,) (Fossen, skew-symmetric C_A)."""
    v, w = nu_r[0:3], nu_r[3:6]
    a1v = added[0:3] * v
    a2w = added[3:6] * w
    out = np.empty(6)
    out[0:3] = cross(w, a1v)
    out[3:6] = cross(v, a1v) + cross(w, a2w)
    return out


def coriolis_added_matrix(added: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """The 6x6 matrix C_A(ν) (skew-symmetric) for diagonal added mass."""

    def skew(x: np.ndarray) -> np.ndarray:
        return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])

    a1v = added[0:3] * nu[0:3]
    a2w = added[3:6] * nu[3:6]
    c = np.zeros((6, 6))
    c[0:3, 3:6] = -skew(a1v)
    c[3:6, 0:3] = -skew(a1v)
    c[3:6, 3:6] = -skew(a2w)
    return c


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
        self.m_total_inv = np.linalg.inv(m_rb + np.diag(self.added))

    def rigid_coriolis(self, nu_c: np.ndarray) -> np.ndarray:
        """C_RB(ν_c) ν_c at the CoM."""
        v, w = nu_c[0:3], nu_c[3:6]
        out = np.empty(6)
        out[0:3] = self.mass * cross(w, v)
        out[3:6] = cross(w, self.inertia @ w)
        return out

    def wrench(
        self, tau_other: np.ndarray, nu_c: np.ndarray, current_body: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Added-mass wrench τ_A and the solved acceleration ν̇* (both body axes, CoM).

        Args:
            tau_other: sum of all other wrenches about the CoM, including gravity (6,).
            nu_c: CoM velocity [v_c, ω] in body axes (6,).
            current_body: current velocity in body axes (3,), or None for still water.
        """
        if current_body is None:
            nu_r = nu_c
            a_t = None
        else:
            nu_r = nu_c.copy()
            nu_r[0:3] -= current_body
            a_t = np.zeros(6)
            a_t[0:3] = cross(nu_c[3:6], current_body)
        ca = coriolis_added(self.added, nu_r)
        rhs = tau_other - self.rigid_coriolis(nu_c) - ca
        if a_t is not None:
            rhs -= self.added * a_t
        acc = self.m_total_inv @ rhs
        rel_acc = acc if a_t is None else acc + a_t
        return -self.added * rel_acc - ca, acc
