"""The 3-DOF model's compiled equations: eqs. (1)-(8) of :mod:`usv_mujoco.analysis.fossen3dof` and RK4.

One :data:`PLANAR_LAW` record per model holds its masses, M⁻¹, the damping law
(:mod:`usv_mujoco.physics.forces.damping`, the same one the 3D hull has), the sway-yaw coupling, the
current, the thrust lags and the 3-D thruster and wind laws (:mod:`usv_mujoco.physics.forces`), so that the
planar model reuses the hull's laws instead of a copy. The ``*_of`` functions take the record as
:func:`usv_mujoco.physics.jit.buffer` (the model class's entry points); the others take the record itself.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.forces.damping import DAMPING_LAW, damping_component
from usv_mujoco.physics.forces.thrusters import (
    MAX_THRUSTERS,
    THRUSTERS_LAW,
    command_to_thrust,
    steered_thruster,
    thrust_wrench,
)
from usv_mujoco.physics.forces.wind import WIND_LAW, wind_wrench
from usv_mujoco.physics.frames import rotate, rotate_inverse, rotation_z
from usv_mujoco.physics.jit import compiled, compiled_unit

#: Record of the compiled 3-DOF model (one per :class:`Fossen3DOF`, built from its parameters).
PLANAR_LAW = np.dtype(
    [
        ("m_u", "f8"),  # m + a_u [kg]
        ("m_v", "f8"),  # m + a_v [kg]
        ("xg", "f8"),  # CoM relative to the reference point, body axes [m]
        ("yg", "f8"),
        ("m_inv", "f8", (3, 3)),  # M⁻¹ of eq. (3)
        ("damping", DAMPING_LAW),  # the 6-DOF damping law: its u, v and r terms
        ("y_r", "f8"), ("y_vr", "f8"), ("y_rr", "f8"), ("n_v", "f8"), ("n_vv", "f8"), ("n_rv", "f8"),  # coupling
        ("current", "f8", (2,)),  # world current (V_x, V_y) [m/s]
        ("windy", "i8"),  # 0: no wind force at all (no wind input)
        ("lag_slot", "i8", (MAX_THRUSTERS,)),  # state index − 6 of each thruster's lag state, −1: instantaneous
        ("time_constant", "f8", (MAX_THRUSTERS,)),  # [s]
        ("thrusters", THRUSTERS_LAW),  # the 3-D thruster law, coordinates relative to the reference point
        ("wind", WIND_LAW),  # the 3-D wind law's coefficients and model
    ],
    align=True,
)  # fmt: skip

#: RK4 steps per compiled call of :meth:`Fossen3DOF.simulate` between two polls of ``should_stop``
STOP_POLL_STEPS = 2000


@compiled
def thruster_planar_wrench(thruster, angle, thrust):
    """(X, Y, N) [N, N, N m] of one thruster of the 3-D law at engine angle ``angle`` [rad], eq. (7)."""
    point, direction = steered_thruster(thruster, angle)
    w = thrust_wrench(point, direction, thrust, (0.0, 0.0, 0.0))
    return w[0], w[1], w[5]


@compiled
def commanded_thrusts_into(thrusters_buffer, commands, out):
    """Thrust [N] of each command by the 3-D thruster law (clamp, curve, saturation) into ``out``."""
    law = thrusters_buffer.view(THRUSTERS_LAW)[0]
    for i in range(law.n_thrusters):
        out[i] = command_to_thrust(law.thrusters[i].mapping, commands[i])


@compiled
def planar_thrust_force(thrusters_buffer, thrusts, angles):
    """(X, Y, N) of the 3-D thruster law's wrenches about the reference point, eq. (7) [N, N, N m]."""
    law = thrusters_buffer.view(THRUSTERS_LAW)[0]
    fx = fy = mz = 0.0
    for i in range(law.n_thrusters):
        x, y, n = thruster_planar_wrench(law.thrusters[i], angles[i], thrusts[i])
        fx += x
        fy += y
        mz += n
    return fx, fy, mz


@compiled
def planar_wind_wrench(wind, wx, wy, yaw, u, v):
    """(X, Y, N) of the 3-D wind law (:data:`WIND_LAW` record) at the CoM of a level hull at ``yaw`` [rad]
    moving at (u, v) [m/s], world wind (wx, wy) [m/s], eq. (8) before the transfer to the reference point."""
    rz = rotation_z(yaw)
    w = wind_wrench(wind, (wx, wy, 0.0), rz, rotate(rz, u, v, 0.0))
    return w[0], w[1], w[5]


@compiled
def wind_about_reference(law, wx, wy, yaw, u, v):
    """τ_wind = [X_w, Y_w, N_w + x_g Y_w − y_g X_w] about the reference point, eq. (8) [N, N, N m]."""
    if law.windy == 0:
        return 0.0, 0.0, 0.0
    xw, yw, nw = planar_wind_wrench(law.wind, wx, wy, yaw, u, v)
    return xw, yw, nw + law.xg * yw - law.yg * xw


@compiled
def actual_thrusts_into(law, state, commands, out):
    """Thrust [N] of each thruster into ``out``: its lag state if lagged, else the commanded thrust."""
    th = law.thrusters
    for i in range(th.n_thrusters):
        slot = law.lag_slot[i]
        out[i] = state[6 + slot] if slot >= 0 else command_to_thrust(th.thrusters[i].mapping, commands[i])


@compiled_unit
def derivatives_into(law, wx, wy, state, commands, angles, out):
    """[ẋ, ẏ, ψ̇, u̇, v̇, ṙ, Ṫ...] of ``state`` into ``out``: eqs. (1)-(8) of :mod:`usv_mujoco.analysis.fossen3dof`.

    ``law`` is the :data:`PLANAR_LAW` record, (wx, wy) the world wind [m/s], ``angles`` already clamped [rad].
    """
    psi = state[2]
    u = state[3]
    v = state[4]
    r = state[5]
    rz = rotation_z(psi)
    c = rotate_inverse(rz, law.current[0], law.current[1], 0.0)
    cx = c[0]
    cy = c[1]
    ur = u - cx
    vr = v - cy
    xg = law.xg
    yg = law.yg

    tau_x = tau_y = tau_n = 0.0
    th = law.thrusters
    for i in range(th.n_thrusters):
        target = command_to_thrust(th.thrusters[i].mapping, commands[i])
        thrust = target
        slot = law.lag_slot[i]
        if slot >= 0:
            thrust = state[6 + slot]
            out[6 + slot] = (target - thrust) / law.time_constant[i]
        fx, fy, mz = thruster_planar_wrench(th.thrusters[i], angles[i], thrust)
        tau_x += fx
        tau_y += fy
        tau_n += mz
    xw, yw, nw = wind_about_reference(law, wx, wy, psi, u, v)
    tau_x += xw
    tau_y += yw
    tau_n += nw

    # Damping (5): the damping law's u, v and r terms on ν_r, the sway-yaw coupling, forces at the CoM, moment N_d.
    lin, quad = law.damping.linear, law.damping.quadratic
    xd = damping_component(lin[0], quad[0], ur)
    yd = damping_component(lin[1], quad[1], vr) - (law.y_r + law.y_vr * abs(vr) + law.y_rr * abs(r)) * r
    nd = -(law.n_v + law.n_vv * abs(vr) + law.n_rv * abs(r)) * vr + damping_component(lin[5], quad[5], r)
    # Coriolis-centripetal (4) with p = M ν_r.
    px = law.m_u * (ur - yg * r)
    py = law.m_v * (vr + xg * r)
    rhs0 = tau_x + xd + r * py
    rhs1 = tau_y + yd - r * px
    rhs2 = tau_n + nd + xg * yd - yg * xd - (ur * py - vr * px)
    mi = law.m_inv
    dur = mi[0, 0] * rhs0 + mi[0, 1] * rhs1 + mi[0, 2] * rhs2
    dvr = mi[1, 0] * rhs0 + mi[1, 1] * rhs1 + mi[1, 2] * rhs2
    dr = mi[2, 0] * rhs0 + mi[2, 1] * rhs1 + mi[2, 2] * rhs2

    velocity = rotate(rz, u, v, 0.0)
    out[0] = velocity[0]
    out[1] = velocity[1]
    out[2] = r
    out[3] = dur + r * cy  # transport term (6)
    out[4] = dvr - r * cx
    out[5] = dr


@compiled_unit
def rk4_into(law, state, dt, commands, angles, winds, scratch, out):
    """One classic RK4 step of ``dt`` [s] from ``state`` into ``out``, inputs held; True when ``out`` is finite.

    ``winds`` (3, 2): the world wind [m/s] at t, t + dt/2 and t + dt; ``scratch`` (5, n): work rows.
    """
    n = state.shape[0]
    k1 = scratch[0]
    k2 = scratch[1]
    k3 = scratch[2]
    k4 = scratch[3]
    s = scratch[4]
    derivatives_into(law, winds[0, 0], winds[0, 1], state, commands, angles, k1)
    for i in range(n):
        s[i] = state[i] + 0.5 * dt * k1[i]
    derivatives_into(law, winds[1, 0], winds[1, 1], s, commands, angles, k2)
    for i in range(n):
        s[i] = state[i] + 0.5 * dt * k2[i]
    derivatives_into(law, winds[1, 0], winds[1, 1], s, commands, angles, k3)
    for i in range(n):
        s[i] = state[i] + dt * k3[i]
    derivatives_into(law, winds[2, 0], winds[2, 1], s, commands, angles, k4)
    finite = True
    for i in range(n):
        out[i] = state[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        if not math.isfinite(out[i]):
            finite = False
    return finite


@compiled
def integrate_rows(law_buffer, dt, commands, angles, winds, states, thrusts, start, stop, scratch):
    """Rows ``start`` … ``stop − 1`` of a run: each row's actual thrusts, and RK4 from it to the next row.

    ``states`` (n + 1, size) holds row ``start`` on entry; row i + 1 is the step from row i with
    ``commands[i]``, ``angles[i]`` and the winds ``winds[2i : 2i + 3]`` (sampled every dt/2). The last row
    (n) gets its thrusts only. Returns the first row whose step is non-finite, or −1.
    """
    law = law_buffer.view(PLANAR_LAW)[0]
    last = states.shape[0] - 1
    for i in range(start, stop):
        actual_thrusts_into(law, states[i], commands[i], thrusts[i])
        if i < last and not rk4_into(law, states[i], dt, commands[i], angles[i], winds[2 * i : 2 * i + 3], scratch,
                                     states[i + 1]):  # fmt: skip
            return i
    return -1


@compiled
def derivatives_of(law_buffer, wx, wy, state, commands, angles, out):
    """:func:`derivatives_into` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    derivatives_into(law_buffer.view(PLANAR_LAW)[0], wx, wy, state, commands, angles, out)


@compiled
def actual_thrusts_of(law_buffer, state, commands, out):
    """:func:`actual_thrusts_into` of a law passed as :func:`usv_mujoco.physics.jit.buffer`."""
    actual_thrusts_into(law_buffer.view(PLANAR_LAW)[0], state, commands, out)


@compiled
def wind_force_of(law_buffer, wx, wy, yaw, u, v):
    """:func:`wind_about_reference` of a law passed as :func:`usv_mujoco.physics.jit.buffer`."""
    return wind_about_reference(law_buffer.view(PLANAR_LAW)[0], wx, wy, yaw, u, v)


@compiled
def rk4_of(law_buffer, state, dt, commands, angles, winds, scratch, out):
    """:func:`rk4_into` of a law passed as :func:`usv_mujoco.physics.jit.buffer` (the Python entry point)."""
    return rk4_into(law_buffer.view(PLANAR_LAW)[0], state, dt, commands, angles, winds, scratch, out)
