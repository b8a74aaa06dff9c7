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

import numpy as np

from usv_mujoco.description.params import Buoyancy
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces.waves import ramped_elevation, wave_ramp
from usv_mujoco.physics.frames import rotate, rotate_inverse
from usv_mujoco.physics.jit import compiled, record

#: Most buoyancy points a vessel may have (the record's fixed size).
MAX_BUOYANCY_POINTS = 256

#: Record of the compiled buoyancy law.
BUOYANCY_LAW = np.dtype(
    [
        ("radius", "f8"),  # R [m]
        ("depth_limit", "f8"),  # h_max: R (VRX) or 2R (full submersion) [m]
        ("force_per_area", "f8"),  # ρ g L_s [N/m²]
        ("water_level", "f8"),  # calm water height, world z [m]
        ("n_points", "i8"),
        ("points", "f8", (MAX_BUOYANCY_POINTS, 3)),  # body FLU [m]
    ],
    align=True,
)


def buoyancy_law(params: Buoyancy) -> np.ndarray:
    """The (1,) :data:`BUOYANCY_LAW` record of a hull's strip geometry (its ``full_submersion`` option too)."""
    n = len(params.points)
    if n > MAX_BUOYANCY_POINTS:
        raise UsvError(f"buoyancy has {n} points; at most {MAX_BUOYANCY_POINTS} are supported")
    law = record(BUOYANCY_LAW)
    law.radius = params.hull_radius
    law.depth_limit = params.depth_limit
    law.force_per_area = params.fluid_density * params.gravity * params.slice_length
    law.water_level = params.water_level
    law.n_points = n
    law.points[0, :n] = np.asarray(params.points, dtype=float).reshape(n, 3)
    return law


@compiled
def segment_area(radius, depth):
    """Submerged area [m²] of a circle of ``radius`` [m] immersed to ``depth`` [m] (0 ≤ depth ≤ 2R)."""
    if depth <= 0.0:
        return 0.0
    if depth >= 2 * radius:
        return math.pi * radius * radius
    d = radius - depth
    x = 2 * radius * depth - depth * depth
    return radius * radius * math.acos(d / radius) - d * math.sqrt(x if x > 0.0 else 0.0)


@compiled
def segment_area_derivative(radius, depth):
    """dA/dh = 2 √(2Rh - h²) [m]: the waterline breadth of the section."""
    if depth <= 0.0 or depth >= 2 * radius:
        return 0.0
    return 2 * math.sqrt(2 * radius * depth - depth * depth)


@compiled
def submergence(buoyancy, depth):
    """Slice submergence h clamped to [0, h_max] [m] for a point ``depth`` below the local surface."""
    if depth < 0.0:
        return 0.0
    if depth > buoyancy.depth_limit:
        return buoyancy.depth_limit
    return depth


@compiled
def buoyancy_wrench(buoyancy, waves, position, rotation, com, t):
    """Buoyancy wrench [N, N m] as a 6-tuple, body axes, about the CoM.

    Args:
        buoyancy: :data:`BUOYANCY_LAW` record.
        waves: wave record (:data:`usv_mujoco.physics.forces.waves.WAVE_LAW`) giving η(x, y, t).
        position: base_link origin in world (3-tuple) [m].
        rotation: body → world rotation (9-tuple, :mod:`usv_mujoco.physics.frames`).
        com: CoM in body axes (3-tuple) [m].
        t: time [s].
    """
    return ramped_buoyancy_wrench(buoyancy, waves, wave_ramp(waves, t), position, rotation, com, t)


@compiled
def ramped_buoyancy_wrench(buoyancy, waves, ramp, position, rotation, com, t):
    """:func:`buoyancy_wrench` with the waves' start-up factor ``ramp`` = wave_ramp(waves, t) given.

    The ramp is the same for every hull at one time: a fleet computes it once per step.
    """
    c = rotate(rotation, com[0], com[1], com[2])
    com_x = position[0] + c[0]
    com_y = position[1] + c[1]
    fz = 0.0
    mx = 0.0  # world-axes moment about the CoM of vertical forces: (dx, dy, 0) x (0, 0, F)
    my = 0.0
    for j in range(buoyancy.n_points):
        p = rotate(rotation, buoyancy.points[j, 0], buoyancy.points[j, 1], buoyancy.points[j, 2])
        px = position[0] + p[0]
        py = position[1] + p[1]
        pz = position[2] + p[2]
        depth = buoyancy.water_level + ramped_elevation(waves, ramp, px, py, t) - pz
        f = buoyancy.force_per_area * segment_area(buoyancy.radius, submergence(buoyancy, depth))
        if f == 0.0:
            continue
        fz += f
        mx += (py - com_y) * f
        my -= (px - com_x) * f
    force = rotate_inverse(rotation, 0.0, 0.0, fz)
    moment = rotate_inverse(rotation, mx, my, 0.0)
    return (force[0], force[1], force[2], moment[0], moment[1], moment[2])
