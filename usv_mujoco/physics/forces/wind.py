"""Wind force (PHYSICS.md §4, seed §1.4.3, VRX wind plugin) and OU gusts.

Wind velocity in world ENU: V = (V̄ + v_g)(cos θ, sin θ, 0), θ the direction
the air moves towards. The gust v_g is an Ornstein–Uhlenbeck process with
standard deviation K [m/s] and correlation time τ [s], advanced once per
step of Δt:  v_g ← v_g + (Δt/τ)(-v_g + K √(2τ/Δt) n),  n ~ N(0, 1), drawn
from an injected ``numpy.random.Generator``.

Models (coefficients C_x, C_y, C_n from the description):
* ``body`` (VRX 1 / seed): V_R = Rᵀ V (boat velocity ignored), body axes:
  τ = [C_x V_Rx|V_Rx|, C_y V_Ry|V_Ry|, 0, 0, 0, -2 C_n V_Rx V_Ry].
* ``apparent`` (VRX 2): w = V - v_origin (world, horizontal); force
  (C_x w_x|w_x|, C_y w_y|w_y|, 0) and yaw moment -2 C_n w_x w_y in world axes,
  returned rotated into body axes.
Both act at the CoM.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.description.params import WindCoefficients
from usv_mujoco.physics.frames import rotate_inverse
from usv_mujoco.physics.jit import compiled, record
from usv_mujoco.physics.values import Wind

#: Wind models, as the record's ``model`` code.
WIND_MODEL_CODES = {"body": 0, "apparent": 1}

#: Record of the compiled wind law: the vessel's coefficients and the environment's mean wind and gusts.
WIND_LAW = np.dtype(
    [
        ("model", "i8"),  # WIND_MODEL_CODES
        ("cx", "f8"),  # [N s²/m²]
        ("cy", "f8"),  # [N s²/m²]
        ("cn", "f8"),  # [N m s²/m²]
        ("speed", "f8"),  # mean V̄ [m/s]
        ("cos_direction", "f8"),  # cos θ
        ("sin_direction", "f8"),  # sin θ
        ("gust_gain", "f8"),  # K [m/s]
        ("gust_tau", "f8"),  # τ [s]
    ],
    align=True,
)


def wind_law(coeffs: WindCoefficients, params: Wind | None = None) -> np.ndarray:
    """The (1,) :data:`WIND_LAW` record of a vessel's coefficients in a wind (default: calm)."""
    params = params or Wind()
    law = record(WIND_LAW)
    law.model = WIND_MODEL_CODES[coeffs.model]
    law.cx, law.cy, law.cn = coeffs.cx, coeffs.cy, coeffs.cn
    law.speed = params.speed
    law.cos_direction = math.cos(params.direction)
    law.sin_direction = math.sin(params.direction)
    law.gust_gain = params.gust_gain
    law.gust_tau = params.gust_tau
    return law


@compiled
def gust_step(value, gain, tau, dt, normal):
    """One OU update of the gust ``value`` [m/s] over ``dt`` [s] with the N(0, 1) deviate ``normal``."""
    return value + (dt / tau) * (-value + gain * math.sqrt(2 * tau / dt) * normal)


@compiled
def wind_velocity(wind, gust):
    """World wind velocity (3-tuple) [m/s] for the mean plus ``gust`` [m/s]."""
    s = wind.speed + gust
    return (s * wind.cos_direction, s * wind.sin_direction, 0.0)


@compiled
def wind_wrench(wind, wind_world, rotation, origin_velocity_world):
    """Wind wrench [N, N m] (6-tuple), body axes about the CoM (module docstring).

    Args:
        wind: :data:`WIND_LAW` record (its coefficients and model are used).
        wind_world: world wind velocity (3-tuple) [m/s].
        rotation: body → world rotation (9-tuple).
        origin_velocity_world: world velocity of the base_link origin (3-tuple) [m/s].
    """
    if wind.model == 0:
        vr = rotate_inverse(rotation, wind_world[0], wind_world[1], wind_world[2])
        vx = vr[0]
        vy = vr[1]
        return (wind.cx * vx * abs(vx), wind.cy * vy * abs(vy), 0.0, 0.0, 0.0, -2.0 * wind.cn * vx * vy)
    ax = wind_world[0] - origin_velocity_world[0]
    ay = wind_world[1] - origin_velocity_world[1]
    f = rotate_inverse(rotation, wind.cx * ax * abs(ax), wind.cy * ay * abs(ay), 0.0)
    m = rotate_inverse(rotation, 0.0, 0.0, -2.0 * wind.cn * ax * ay)
    return (f[0], f[1], f[2], m[0], m[1], m[2])
