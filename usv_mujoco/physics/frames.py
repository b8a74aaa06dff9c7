"""Frame conversions (PHYSICS.md §1): the one home of every rotation. No MuJoCo import.

World: ENU, z up. Body: FLU. Quaternions are MuJoCo's ``[w, x, y, z]``.
Euler angles are ZYX (yaw ψ about z, then pitch θ about the new y, then
roll φ about the new x): ``R = Rz(ψ) Ry(θ) Rx(φ)`` maps body to world.

The scalar functions are :func:`usv_mujoco.physics.jit.compiled`: the force laws and
the step kernel call them compiled; Python callers use them as they are. A
rotation is passed as the 9-tuple ``(r00, r01, r02, r10, …, r22)`` of R
(row-major, body → world), vectors as 3-tuples.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.jit import compiled


@compiled
def rotation_from_quat(w, x, y, z):
    """R (body → world) of the unit quaternion ``[w, x, y, z]`` as a row-major 9-tuple.

    Plain arithmetic, so ``rotation_from_quat.py_func`` also takes NumPy arrays (one rotation per element).
    """
    return (
        1 - 2 * (y * y + z * z),
        2 * (x * y - w * z),
        2 * (x * z + w * y),
        2 * (x * y + w * z),
        1 - 2 * (x * x + z * z),
        2 * (y * z - w * x),
        2 * (x * z - w * y),
        2 * (y * z + w * x),
        1 - 2 * (x * x + y * y),
    )


@compiled
def rotate(r, x, y, z):
    """R v for the 9-tuple rotation ``r``: body → world."""
    return (
        r[0] * x + r[1] * y + r[2] * z,
        r[3] * x + r[4] * y + r[5] * z,
        r[6] * x + r[7] * y + r[8] * z,
    )


@compiled
def rotate_inverse(r, x, y, z):
    """Rᵀ v for the 9-tuple rotation ``r``: world → body."""
    return (
        r[0] * x + r[3] * y + r[6] * z,
        r[1] * x + r[4] * y + r[7] * z,
        r[2] * x + r[5] * y + r[8] * z,
    )


@compiled
def cross(a0, a1, a2, b0, b1, b2):
    """a × b of two 3-vectors given by components."""
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@compiled
def rotation_z(angle):
    """Rz(angle) as a 9-tuple [rad]."""
    c = math.cos(angle)
    s = math.sin(angle)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


@compiled
def euler_from_quat(w, x, y, z):
    """ZYX Euler angles ``(roll, pitch, yaw)`` [rad] of a quaternion ``[w, x, y, z]``."""
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    s = 2 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1 else -1.0 if s < -1 else s)
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


@compiled
def wrap_angle(angle):
    """Wrap an angle to [-π, π) [rad]."""
    a = (angle + math.pi) % (2.0 * math.pi) - math.pi
    return a - 2.0 * math.pi if a >= math.pi else a  # rounding can land on +π


@compiled
def wrap_rows(angles, out):
    """:func:`wrap_angle` of every element of the 1-D ``angles`` into ``out`` [rad]."""
    for i in range(angles.shape[0]):
        out[i] = wrap_angle(angles[i])


@compiled
def euler_rows(quats, out):
    """ZYX Euler angles of every row of ``quats`` (n, 4) into ``out`` (n, 3) [rad]."""
    for i in range(quats.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = euler_from_quat(quats[i, 0], quats[i, 1], quats[i, 2], quats[i, 3])


@compiled
def body_velocity_rows(quats, world_velocities, out):
    """Rᵀ v of every row: world velocities (n, 3) into body axes ``out`` (n, 3) with quats (n, 4)."""
    for i in range(quats.shape[0]):
        r = rotation_from_quat(quats[i, 0], quats[i, 1], quats[i, 2], quats[i, 3])
        v = world_velocities[i]
        out[i, 0], out[i, 1], out[i, 2] = rotate_inverse(r, v[0], v[1], v[2])


def com_position(x: float, y: float, yaw: float, com: tuple[float, float]) -> tuple[float, float]:
    """World (x, y) [m] of the CoM at body offset ``com`` (x_g, y_g) [m] from base_link at (x, y, yaw [rad])."""
    dx, dy, _ = rotate(rotation_z(float(yaw)), com[0], com[1], 0.0)
    return x + dx, y + dy


def base_link_position(x: float, y: float, yaw: float, com: tuple[float, float]) -> tuple[float, float]:
    """World (x, y) [m] of base_link, given the CoM's (x, y) [m], yaw [rad] and body offset ``com`` [m]."""
    dx, dy, _ = rotate(rotation_z(float(yaw)), com[0], com[1], 0.0)
    return x - dx, y - dy


def com_velocity(u: float, v: float, r: float, com: tuple[float, float]) -> tuple[float, float]:
    """Body-axes (u, v) [m/s] of the CoM from base_link's (u, v) and yaw rate r [rad/s]: v + r ẑ × r_g."""
    return u - r * com[1], v + r * com[0]


def base_link_velocity(u: float, v: float, r: float, com: tuple[float, float]) -> tuple[float, float]:
    """Body-axes (u, v) [m/s] of base_link from the CoM's (u, v) and yaw rate r [rad/s]."""
    return u + r * com[1], v - r * com[0]


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (body → world) of a unit quaternion ``[w, x, y, z]``."""
    w, x, y, z = np.asarray(q, dtype=float).ravel().tolist()
    return np.array(rotation_from_quat(w, x, y, z)).reshape(3, 3)


def quat_to_euler_zyx(q: np.ndarray) -> tuple[float, float, float]:
    """ZYX Euler angles ``(roll, pitch, yaw)`` [rad] of a quaternion ``[w, x, y, z]``."""
    w, x, y, z = np.asarray(q, dtype=float).ravel().tolist()
    return euler_from_quat(w, x, y, z)


def mat_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` (w ≥ 0) of a rotation matrix (Shepperd's branches on the largest of the
    trace and the diagonal; the entries read once as floats, the norm NumPy's: its dot product)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = np.asarray(r, dtype=float).tolist()
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = np.array([0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s])
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = np.array([(m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s])
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = np.array([(m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s])
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = np.array([(m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s])
    q = q / math.sqrt(q.dot(q))  # np.linalg.norm's own sum (a BLAS dot), without its checks
    return -q if q[0] < 0 else q


def euler_zyx_to_quat(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion ``[w, x, y, z]`` of ZYX Euler angles [rad]."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array(
        [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ]
    )
