"""Strip-method buoyancy (PHYSICS.md §5, VRX).

Each buoyancy point k (body FLU, m) stands for a slice of a circular hull of
radius R and length L_s. With the point in world coordinates P_k and the local
water height η(P_k.x, P_k.y, t), the slice's submergence is

    h_k = clamp(η - P_k.z, 0, h_max),   h_max = R (VRX) or 2R (full submersion)

its submerged circle-segment area
``A(h) = R² acos((R - h)/R) - (R - h) √(2Rh - h²)`` and the force
``ρ g A(h_k) L_s`` acts straight up (world z) at P_k. The returned wrench is
in body axes about the CoM. Bounded by construction: at most ρ g π R² L_s per point.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from usv_mujoco.params import Buoyancy

Elevation = Callable[[float, float, float], float]


def segment_area(radius: float, depth: float) -> float:
    """Submerged area [m²] of a circle of ``radius`` [m] immersed to ``depth`` [m] (0 ≤ depth ≤ 2R)."""
    if depth <= 0.0:
        return 0.0
    if depth >= 2 * radius:
        return math.pi * radius * radius
    d = radius - depth
    return radius * radius * math.acos(d / radius) - d * math.sqrt(max(2 * radius * depth - depth * depth, 0.0))


def segment_area_derivative(radius: float, depth: float) -> float:
    """dA/dh = 2 √(2Rh - h²) [m]: the waterline breadth of the section."""
    if depth <= 0.0 or depth >= 2 * radius:
        return 0.0
    return 2 * math.sqrt(2 * radius * depth - depth * depth)


def buoyancy_wrench(
    params: Buoyancy,
    position: np.ndarray,
    rotation: np.ndarray,
    com_body: np.ndarray,
    t: float,
    elevation: Elevation,
    full_submersion: bool = False,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Buoyancy wrench [N, N m], body axes, about the CoM.

    Args:
        params: strip geometry and fluid constants.
        position: base_link origin in world [m].
        rotation: body → world rotation matrix.
        com_body: CoM in body axes [m].
        t: time [s] (for the wave elevation).
        elevation: η(x, y, t) [m] above ``params.water_level``.
        full_submersion: let slices submerge up to 2R instead of VRX's R.
        out: optional (6,) array to write into.
    """
    r = params.hull_radius
    h_max = 2 * r if full_submersion else r
    k = params.fluid_density * params.gravity * params.slice_length
    fz_total = 0.0
    mx = my = 0.0  # world-axes moment about the CoM of vertical forces: (dx, dy, 0) x (0, 0, F)
    com_w = position + rotation @ com_body
    for p in params.points:
        pw = position + rotation @ np.asarray(p)
        h = params.water_level + elevation(pw[0], pw[1], t) - pw[2]
        h = 0.0 if h < 0.0 else h_max if h > h_max else h
        f = k * segment_area(r, h)
        if f == 0.0:
            continue
        fz_total += f
        mx += (pw[1] - com_w[1]) * f
        my -= (pw[0] - com_w[0]) * f
    w = np.zeros(6) if out is None else out
    rt = rotation.T
    w[0:3] = rt[:, 2] * fz_total
    w[3:6] = rt @ np.array([mx, my, 0.0])
    return w
