"""Uniform current (PHYSICS.md: damping and added mass act on the velocity relative to the water).

With V_c the water velocity in world ENU and R the body → world rotation, the
current in body axes is c_b = Rᵀ V_c, the origin's velocity relative to the
water ν_r = [v - c_b, ω], and since V_c is constant in the world its body
components change as d(c_b)/dt = -ω × c_b: the transport term ω × c_b of the
relative acceleration (:mod:`usv_mujoco.physics.forces.added_mass`).
"""

from __future__ import annotations

from usv_mujoco.physics.frames import cross, rotate_inverse
from usv_mujoco.physics.jit import compiled


@compiled
def current_in_body(rotation, current_world):
    """c_b = Rᵀ V_c (3-tuple) [m/s] of the world water velocity ``current_world`` (3-tuple)."""
    return rotate_inverse(rotation, current_world[0], current_world[1], current_world[2])


@compiled
def relative_velocity(nu, current_body):
    """ν_r = [v - c_b, ω] (6-tuple): body velocity ``nu`` (6-tuple) relative to the water."""
    return (nu[0] - current_body[0], nu[1] - current_body[1], nu[2] - current_body[2], nu[3], nu[4], nu[5])


@compiled
def current_transport(omega, current_body):
    """ω × c_b (3-tuple) [m/s²]: what d(ν_r)/dt adds to d(ν)/dt in a constant world current."""
    return cross(omega[0], omega[1], omega[2], current_body[0], current_body[1], current_body[2])
