"""Hydrostatic equilibrium of the strip-buoyancy model in calm water.

Unknowns: height z of the base_link origin and pitch θ (roll 0 by symmetry).
A body point (x_k, 0, z_k) lies in world at
``X_k = x_k cosθ + z_k sinθ``, ``Z_k = z - x_k sinθ + z_k cosθ``; its slice is
submerged ``h_k = clamp(level - Z_k, 0, h_max)``. Equilibrium:

    Σ_k ρ g_b A(h_k) L_s = m g                  (vertical forces)
    Σ_k X_k ρ g_b A(h_k) L_s = m g X_CoM        (moments about the y axis)

solved by Newton iterations with the analytic Jacobian. Also the heave
stiffness k_z = ρ g_b L_s Σ_k dA/dh(h_k) and the natural heave frequency
ω_z = √(k_z / (m + a_w)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_mujoco.description.params import Buoyancy
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces.buoyancy import segment_area, segment_area_derivative


@dataclass(frozen=True)
class Equilibrium:
    z: float  # base_link origin height [m]
    pitch: float  # [rad], positive = bow down (ENU/FLU, rotation about +y)
    heave_stiffness: float  # [N/m]
    drafts: tuple[float, ...]  # submergence per point [m]


#: a vessel lighter than this fraction of what its hull can carry is refused (no meaningful draft)
MIN_MASS_FRACTION = 1e-5


def carrying_capacity(buoyancy: Buoyancy, gravity: float) -> float:
    """The largest mass [kg] the strip buoyancy can carry (every slice at its deepest, R or 2R)."""
    k = buoyancy.fluid_density * buoyancy.gravity * buoyancy.slice_length
    return k * len(buoyancy.points) * segment_area(buoyancy.hull_radius, buoyancy.depth_limit) / gravity


def solve_equilibrium(
    buoyancy: Buoyancy,
    mass: float,
    com_body: np.ndarray,
    gravity: float,
) -> Equilibrium:
    """Depth and trim at which buoyancy carries weight ``mass·gravity`` (see module docstring)."""
    r = buoyancy.hull_radius
    h_max = buoyancy.depth_limit
    k = buoyancy.fluid_density * buoyancy.gravity * buoyancy.slice_length
    pts = np.asarray(buoyancy.points, dtype=float)
    weight = mass * gravity
    capacity = carrying_capacity(buoyancy, gravity)
    if weight >= capacity * gravity * (1 - 1e-9):
        raise UsvError(
            f"the vessel ({mass:.1f} kg) is too heavy to float: buoyancy can carry at most {capacity:.1f} kg"
        )
    if mass < MIN_MASS_FRACTION * capacity:
        raise UsvError(
            f"the vessel's mass ({mass:.3g} kg) is implausibly small for its hull, which can carry {capacity:.1f} kg "
            f"(reserve buoyancy {capacity / max(mass, 1e-300):.3g}x): it would float on the surface with no "
            "draft; check the <mass> values of the description"
        )
    xc, zc = float(com_body[0]), float(com_body[2])
    z, th = -0.5 * r, 0.0
    for _ in range(100):
        c, s = math.cos(th), math.sin(th)
        f = np.zeros(2)
        jac = np.zeros((2, 2))
        for x, _, zp in pts:
            xw = x * c + zp * s
            zw = z - x * s + zp * c
            h = buoyancy.water_level - zw
            hc = min(max(h, 0.0), h_max)
            fk = k * segment_area(r, hc)
            dfk_dh = k * segment_area_derivative(r, hc) if 0 < h < h_max else 0.0
            dh_dz, dh_dth = -1.0, x * c + zp * s
            dxw_dth = -x * s + zp * c
            f[0] += fk
            f[1] += xw * fk
            jac[0, 0] += dfk_dh * dh_dz
            jac[0, 1] += dfk_dh * dh_dth
            jac[1, 0] += xw * dfk_dh * dh_dz
            jac[1, 1] += dxw_dth * fk + xw * dfk_dh * dh_dth
        xcw = xc * c + zc * s
        res = np.array([f[0] - weight, f[1] - weight * xcw])
        jac[1, 1] -= weight * (-xc * s + zc * c)
        if abs(res[0]) < 1e-9 * weight and abs(res[1]) < 1e-9 * weight:
            break
        try:
            step = np.linalg.solve(jac, -res)
        except np.linalg.LinAlgError:
            step = np.array([-0.01 * math.copysign(1, res[0]), 0.0])
        # damped Newton: keep steps small enough to stay in the smooth region
        scale = min(1.0, 0.05 / max(abs(step[0]), 1e-12), 0.05 / max(abs(step[1]), 1e-12))
        z += scale * step[0]
        th += scale * step[1]
    else:
        raise UsvError(
            f"hydrostatic equilibrium did not converge for a {mass:.3g} kg vessel with CoM at "
            f"({xc:.3g}, {zc:.3g}) m: check the masses and the buoyancy points of the description"
        )
    c, s = math.cos(th), math.sin(th)
    drafts = tuple(min(max(buoyancy.water_level - (z - x * s + zp * c), 0.0), h_max) for x, _, zp in pts)
    stiffness = sum(k * segment_area_derivative(r, h) for h in drafts)
    return Equilibrium(z=z, pitch=th, heave_stiffness=stiffness, drafts=drafts)


def heave_natural_frequency(eq: Equilibrium, mass: float, added_heave: float = 0.0) -> float:
    """ω_z = √(k_z/(m + a_w)) [rad/s]."""
    return math.sqrt(eq.heave_stiffness / (mass + added_heave))
