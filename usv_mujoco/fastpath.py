"""Compiled force kernel: the whole force model of :meth:`Simulation.compute_forces` in one call.

The readable force models in :mod:`usv_mujoco.forces` are the reference; this
module evaluates the same equations, in the same order, as scalar code
compiled by numba (``cache=True``), for one vessel or a fleet in one call.
``tests/test_fastpath.py`` holds trajectories of both backends equal to 1e-9.
Why: a step of the reference costs ~70 MuJoCo steps in numpy overhead
(tiny arrays); the kernel costs less than one.

Layout: every constant lives in one float64 vector ``P`` (indices below) and
one per-thruster table; per-vessel state (thruster commands/angles/thrust/
saturation, gust value, pre-drawn normal deviates) lives in small arrays the
Simulation keeps views of. Gusts draw their N(0, 1) deviates in batches from
the same generator, which yields the same sequence as one draw per step.
"""

from __future__ import annotations

import math
import os

import numpy as np

try:  # numba is a dependency; the reference path still works without it
    from numba import njit

    HAVE_NUMBA = os.environ.get("USV_MUJOCO_NO_NUMBA", "") == ""
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        def wrap(f):
            return f

        return wrap


# ---- indices into P
MASS, COM, GRAV = 0, 1, 4
LIN, QUAD, ADDED = 7, 13, 19
MINV = 25  # 36 entries, row-major
INERTIA = 61  # 9 entries
B_R, B_HMAX, B_K, B_LEVEL = 70, 71, 72, 73
W_MEAN, W_COS, W_SIN, W_GAIN, W_TAU, W_MODEL, W_CX, W_CY, W_CN = 74, 75, 76, 77, 78, 79, 80, 81, 82
CUR, HAS_CUR = 83, 86
WAVE_TAU, N_WAVE, WAVES = 87, 88, 89  # 3 x (a, kx, ky, w, phase)
ADDED_ACTIVE = 104
GLF_F, GLF_R, GLF_SWITCH = 105, 111, 117  # (a, k, b, nu, c, m) each
WAVE_T0 = 118  # time the waves were switched on [s]
P_SIZE = 119

# ---- thruster table columns
T_POS, T_PIVOT, T_DIR, T_KIND, T_MAXCMD, T_FWD, T_REV, T_TAU = 0, 3, 6, 9, 10, 11, 12, 13
T_SIZE = 14
KIND = {"glf": 0.0, "linear": 1.0, "newtons": 2.0}

# ---- per-vessel thruster state rows
S_CMD, S_ANGLE, S_THRUST, S_SAT = 0, 1, 2, 3

NORMAL_BATCH = 4096
MAX_LINEAR_SPEED = 100.0
MAX_ANGULAR_SPEED = 100.0


@njit(cache=True, inline="always")
def _segment_area(r, depth):
    if depth <= 0.0:
        return 0.0
    if depth >= 2 * r:
        return math.pi * r * r
    d = r - depth
    x = 2 * r * depth - depth * depth
    return r * r * math.acos(d / r) - d * math.sqrt(x if x > 0.0 else 0.0)


@njit(cache=True, inline="always")
def _glf(P, base, x):
    a = P[base]
    k = P[base + 1]
    b = P[base + 2]
    nu = P[base + 3]
    c = P[base + 4]
    m = P[base + 5]
    return a + (k - a) / (c + math.exp(-b * (x - m))) ** (1.0 / nu)


@njit(cache=True)
def fleet_forces(qpos, qvel, xfrc, qadr, vadr, bodies, t, dt, P, pts, thr, ts, gust, normals, nidx, terms, total, acc,
                 wind):  # fmt: skip
    """Force model of every vessel (scalar code, no allocation); returns a diverged vessel's index or -1.

    Per vessel k: qpos[qadr[k]:+7], qvel[vadr[k]:+6] are read; terms[k] (5, 6), total[k], acc[k], wind[k],
    ts[k] (thruster state), gust[k], nidx[k] are updated; xfrc[bodies[k]] receives the world wrench.
    """
    com0, com1, com2 = P[COM], P[COM + 1], P[COM + 2]
    r = P[B_R]
    hmax = P[B_HMAX]
    kb = P[B_K]
    nwave = int(P[N_WAVE])
    ramp = 1.0
    if nwave > 0 and P[WAVE_TAU] > 0:
        age = t - P[WAVE_T0]
        ramp = 1.0 - math.exp(-age / P[WAVE_TAU]) if age > 0 else 0.0
    has_cur = P[HAS_CUR] != 0.0
    for k in range(bodies.shape[0]):
        qa = qadr[k]
        va = vadr[k]
        v0, v1, v2 = qvel[va], qvel[va + 1], qvel[va + 2]
        w0_, w1_, w2_ = qvel[va + 3], qvel[va + 4], qvel[va + 5]
        lin = abs(v0) + abs(v1) + abs(v2)
        ang = abs(w0_) + abs(w1_) + abs(w2_)
        if not (lin < MAX_LINEAR_SPEED and ang < MAX_ANGULAR_SPEED and math.isfinite(qpos[qa + 2])):
            return k
        px0, px1, px2 = qpos[qa], qpos[qa + 1], qpos[qa + 2]
        qw, qx, qy, qz = qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]
        r00 = 1 - 2 * (qy * qy + qz * qz)
        r01 = 2 * (qx * qy - qw * qz)
        r02 = 2 * (qx * qz + qw * qy)
        r10 = 2 * (qx * qy + qw * qz)
        r11 = 1 - 2 * (qx * qx + qz * qz)
        r12 = 2 * (qy * qz - qw * qx)
        r20 = 2 * (qx * qz - qw * qy)
        r21 = 2 * (qy * qz + qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        # ν of the origin, body axes
        n0 = r00 * v0 + r10 * v1 + r20 * v2
        n1 = r01 * v0 + r11 * v1 + r21 * v2
        n2 = r02 * v0 + r12 * v1 + r22 * v2
        n3, n4, n5 = w0_, w1_, w2_

        # buoyancy
        comw0 = px0 + (r00 * com0 + r01 * com1 + r02 * com2)
        comw1 = px1 + (r10 * com0 + r11 * com1 + r12 * com2)
        fz = 0.0
        mx = 0.0
        my = 0.0
        for j in range(pts.shape[0]):
            a0, a1, a2 = pts[j, 0], pts[j, 1], pts[j, 2]
            pwx = px0 + (r00 * a0 + r01 * a1 + r02 * a2)
            pwy = px1 + (r10 * a0 + r11 * a1 + r12 * a2)
            pwz = px2 + (r20 * a0 + r21 * a1 + r22 * a2)
            eta = 0.0
            if nwave > 0:
                sw = 0.0
                for i in range(nwave):
                    b = WAVES + 5 * i
                    sw += P[b] * math.cos(P[b + 1] * pwx + P[b + 2] * pwy - P[b + 3] * t + P[b + 4])
                eta = ramp * sw
            h = P[B_LEVEL] + eta - pwz
            h = 0.0 if h < 0.0 else hmax if h > hmax else h
            f = kb * _segment_area(r, h)
            if f == 0.0:
                continue
            fz += f
            mx += (pwy - comw1) * f
            my -= (pwx - comw0) * f
        terms[k, 0, 0] = r20 * fz
        terms[k, 0, 1] = r21 * fz
        terms[k, 0, 2] = r22 * fz
        terms[k, 0, 3] = r00 * mx + r10 * my + r20 * 0.0
        terms[k, 0, 4] = r01 * mx + r11 * my + r21 * 0.0
        terms[k, 0, 5] = r02 * mx + r12 * my + r22 * 0.0

        # current and damping on the relative velocity
        cb0 = cb1 = cb2 = 0.0
        u0, u1, u2 = n0, n1, n2
        if has_cur:
            cb0 = r00 * P[CUR] + r10 * P[CUR + 1] + r20 * P[CUR + 2]
            cb1 = r01 * P[CUR] + r11 * P[CUR + 1] + r21 * P[CUR + 2]
            cb2 = r02 * P[CUR] + r12 * P[CUR + 1] + r22 * P[CUR + 2]
            u0 -= cb0
            u1 -= cb1
            u2 -= cb2
        terms[k, 1, 0] = -(P[LIN] + P[QUAD] * abs(u0)) * u0
        terms[k, 1, 1] = -(P[LIN + 1] + P[QUAD + 1] * abs(u1)) * u1
        terms[k, 1, 2] = -(P[LIN + 2] + P[QUAD + 2] * abs(u2)) * u2
        terms[k, 1, 3] = -(P[LIN + 3] + P[QUAD + 3] * abs(n3)) * n3
        terms[k, 1, 4] = -(P[LIN + 4] + P[QUAD + 4] * abs(n4)) * n4
        terms[k, 1, 5] = -(P[LIN + 5] + P[QUAD + 5] * abs(n5)) * n5

        # wind with OU gust
        if P[W_GAIN] > 0.0:
            nrm = normals[k, nidx[k]]
            nidx[k] += 1
            gust[k] += (dt / P[W_TAU]) * (-gust[k] + P[W_GAIN] * math.sqrt(2 * P[W_TAU] / dt) * nrm)
        g = gust[k]
        sp = P[W_MEAN] + g
        wx0 = sp * P[W_COS]
        wx1 = sp * P[W_SIN]
        wind[k, 0] = wx0
        wind[k, 1] = wx1
        wind[k, 2] = 0.0
        for i in range(6):
            terms[k, 3, i] = 0.0
        if P[W_MEAN] != 0.0 or g != 0.0 or P[W_MODEL] == 1.0:
            if P[W_MODEL] == 0.0:
                vx = r00 * wx0 + r10 * wx1 + r20 * 0.0
                vy = r01 * wx0 + r11 * wx1 + r21 * 0.0
                terms[k, 3, 0] = P[W_CX] * vx * abs(vx)
                terms[k, 3, 1] = P[W_CY] * vy * abs(vy)
                terms[k, 3, 5] = -2.0 * P[W_CN] * vx * vy
            else:
                ax = wx0 - v0
                ay = wx1 - v1
                fx = P[W_CX] * ax * abs(ax)
                fy = P[W_CY] * ay * abs(ay)
                mz = -2.0 * P[W_CN] * ax * ay
                terms[k, 3, 0] = r00 * fx + r10 * fy + r20 * 0.0
                terms[k, 3, 1] = r01 * fx + r11 * fy + r21 * 0.0
                terms[k, 3, 2] = r02 * fx + r12 * fy + r22 * 0.0
                terms[k, 3, 3] = r00 * 0.0 + r10 * 0.0 + r20 * mz
                terms[k, 3, 4] = r01 * 0.0 + r11 * 0.0 + r21 * mz
                terms[k, 3, 5] = r02 * 0.0 + r12 * 0.0 + r22 * mz

        # thrusters
        t0 = t1 = t2 = t3 = t4 = t5 = 0.0
        for i in range(thr.shape[0]):
            kind = thr[i, T_KIND]
            c = ts[k, S_CMD, i]
            if kind == 0.0:
                x = c / thr[i, T_MAXCMD]
                target = _glf(P, GLF_F, x) if x > P[GLF_SWITCH] else _glf(P, GLF_R, x)
            elif kind == 1.0:
                x = c / thr[i, T_MAXCMD]
                target = x * thr[i, T_FWD] if x >= 0 else x * -thr[i, T_REV]
            else:
                target = c
            if target > thr[i, T_FWD]:
                target = thr[i, T_FWD]
                ts[k, S_SAT, i] = 1.0
            elif target < thr[i, T_REV]:
                target = thr[i, T_REV]
                ts[k, S_SAT, i] = 1.0
            tau = thr[i, T_TAU]
            if tau > 0:
                ts[k, S_THRUST, i] += (1.0 - math.exp(-dt / tau)) * (target - ts[k, S_THRUST, i])
            else:
                ts[k, S_THRUST, i] = target
            a = ts[k, S_ANGLE, i]
            if a == 0.0:
                p0, p1, p2 = thr[i, T_POS], thr[i, T_POS + 1], thr[i, T_POS + 2]
                d0, d1, d2 = thr[i, T_DIR], thr[i, T_DIR + 1], thr[i, T_DIR + 2]
            else:
                ca = math.cos(a)
                sa = math.sin(a)
                q0 = thr[i, T_POS] - thr[i, T_PIVOT]
                q1 = thr[i, T_POS + 1] - thr[i, T_PIVOT + 1]
                q2 = thr[i, T_POS + 2] - thr[i, T_PIVOT + 2]
                p0 = thr[i, T_PIVOT] + (ca * q0 + -sa * q1 + 0.0 * q2)
                p1 = thr[i, T_PIVOT + 1] + (sa * q0 + ca * q1 + 0.0 * q2)
                p2 = thr[i, T_PIVOT + 2] + (0.0 * q0 + 0.0 * q1 + 1.0 * q2)
                e0, e1, e2 = thr[i, T_DIR], thr[i, T_DIR + 1], thr[i, T_DIR + 2]
                d0 = ca * e0 + -sa * e1 + 0.0 * e2
                d1 = sa * e0 + ca * e1 + 0.0 * e2
                d2 = 0.0 * e0 + 0.0 * e1 + 1.0 * e2
            T = ts[k, S_THRUST, i]
            f0, f1, f2 = T * d0, T * d1, T * d2
            t0 += f0
            t1 += f1
            t2 += f2
            a0, a1, a2 = p0 - com0, p1 - com1, p2 - com2
            t3 += a1 * f2 - a2 * f1
            t4 += a2 * f0 - a0 * f2
            t5 += a0 * f1 - a1 * f0
        terms[k, 4, 0] = t0
        terms[k, 4, 1] = t1
        terms[k, 4, 2] = t2
        terms[k, 4, 3] = t3
        terms[k, 4, 4] = t4
        terms[k, 4, 5] = t5
        for i in range(6):
            total[k, i] = terms[k, 0, i] + terms[k, 1, i] + terms[k, 3, i] + terms[k, 4, i]

        # added mass: exact solve (see forces/added_mass.py)
        if P[ADDED_ACTIVE] != 0.0:
            m = P[MASS]
            c0 = n0 + (n4 * com2 - n5 * com1)
            c1 = n1 + (n5 * com0 - n3 * com2)
            c2 = n2 + (n3 * com1 - n4 * com0)
            e0, e1, e2 = c0, c1, c2
            if has_cur:
                e0 -= cb0
                e1 -= cb1
                e2 -= cb2
            A0, A1, A2 = P[ADDED], P[ADDED + 1], P[ADDED + 2]
            A3, A4, A5 = P[ADDED + 3], P[ADDED + 4], P[ADDED + 5]
            av0, av1, av2 = A0 * e0, A1 * e1, A2 * e2
            aw0, aw1, aw2 = A3 * n3, A4 * n4, A5 * n5
            ca0 = n4 * av2 - n5 * av1
            ca1 = n5 * av0 - n3 * av2
            ca2 = n3 * av1 - n4 * av0
            ca3 = (e1 * av2 - e2 * av1) + (n4 * aw2 - n5 * aw1)
            ca4 = (e2 * av0 - e0 * av2) + (n5 * aw0 - n3 * aw2)
            ca5 = (e0 * av1 - e1 * av0) + (n3 * aw1 - n4 * aw0)
            iw0 = P[INERTIA] * n3 + P[INERTIA + 1] * n4 + P[INERTIA + 2] * n5
            iw1 = P[INERTIA + 3] * n3 + P[INERTIA + 4] * n4 + P[INERTIA + 5] * n5
            iw2 = P[INERTIA + 6] * n3 + P[INERTIA + 7] * n4 + P[INERTIA + 8] * n5
            cr0 = m * (n4 * c2 - n5 * c1)
            cr1 = m * (n5 * c0 - n3 * c2)
            cr2 = m * (n3 * c1 - n4 * c0)
            cr3 = n4 * iw2 - n5 * iw1
            cr4 = n5 * iw0 - n3 * iw2
            cr5 = n3 * iw1 - n4 * iw0
            g0 = m * (r00 * P[GRAV] + r10 * P[GRAV + 1] + r20 * P[GRAV + 2])
            g1 = m * (r01 * P[GRAV] + r11 * P[GRAV + 1] + r21 * P[GRAV + 2])
            g2 = m * (r02 * P[GRAV] + r12 * P[GRAV + 1] + r22 * P[GRAV + 2])
            h0 = ((total[k, 0] + g0) - cr0) - ca0
            h1 = ((total[k, 1] + g1) - cr1) - ca1
            h2 = ((total[k, 2] + g2) - cr2) - ca2
            h3 = ((total[k, 3] + 0.0) - cr3) - ca3
            h4 = ((total[k, 4] + 0.0) - cr4) - ca4
            h5 = ((total[k, 5] + 0.0) - cr5) - ca5
            at0 = at1 = at2 = 0.0
            if has_cur:
                at0 = n4 * cb2 - n5 * cb1
                at1 = n5 * cb0 - n3 * cb2
                at2 = n3 * cb1 - n4 * cb0
                h0 -= A0 * at0
                h1 -= A1 * at1
                h2 -= A2 * at2
                h3 -= A3 * 0.0
                h4 -= A4 * 0.0
                h5 -= A5 * 0.0
            for i in range(6):
                b = MINV + 6 * i
                acc[k, i] = ((((P[b] * h0 + P[b + 1] * h1) + P[b + 2] * h2) + P[b + 3] * h3) + P[b + 4] * h4) + P[
                    b + 5
                ] * h5
            terms[k, 2, 0] = -A0 * (acc[k, 0] + at0) - ca0
            terms[k, 2, 1] = -A1 * (acc[k, 1] + at1) - ca1
            terms[k, 2, 2] = -A2 * (acc[k, 2] + at2) - ca2
            terms[k, 2, 3] = -A3 * (acc[k, 3] + 0.0) - ca3
            terms[k, 2, 4] = -A4 * (acc[k, 4] + 0.0) - ca4
            terms[k, 2, 5] = -A5 * (acc[k, 5] + 0.0) - ca5
            for i in range(6):
                total[k, i] = total[k, i] + terms[k, 2, i]

        b = bodies[k]
        xfrc[b, 0] = r00 * total[k, 0] + r01 * total[k, 1] + r02 * total[k, 2]
        xfrc[b, 1] = r10 * total[k, 0] + r11 * total[k, 1] + r12 * total[k, 2]
        xfrc[b, 2] = r20 * total[k, 0] + r21 * total[k, 1] + r22 * total[k, 2]
        xfrc[b, 3] = r00 * total[k, 3] + r01 * total[k, 4] + r02 * total[k, 5]
        xfrc[b, 4] = r10 * total[k, 3] + r11 * total[k, 4] + r12 * total[k, 5]
        xfrc[b, 5] = r20 * total[k, 3] + r21 * total[k, 4] + r22 * total[k, 5]
    return -1


def pack_parameters(sim) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(P, buoyancy points, thruster table) of a Simulation (see the index constants)."""
    from usv_mujoco import thrust_curve

    p = np.zeros(P_SIZE)
    params = sim.params
    hydro = params.hydrodynamics
    b = params.buoyancy
    p[MASS] = sim.mass
    p[COM : COM + 3] = sim.com
    p[GRAV : GRAV + 3] = sim.gravity_world
    p[LIN : LIN + 6] = hydro.linear
    p[QUAD : QUAD + 6] = hydro.quadratic
    p[ADDED : ADDED + 6] = hydro.added_mass
    p[MINV : MINV + 36] = sim.added_mass.m_total_inv.ravel()
    p[INERTIA : INERTIA + 9] = sim.added_mass.inertia.ravel()
    p[B_R] = b.hull_radius
    p[B_HMAX] = 2 * b.hull_radius if sim.full_submersion else b.hull_radius
    p[B_K] = b.fluid_density * b.gravity * b.slice_length
    p[B_LEVEL] = b.water_level
    w = sim.wind
    p[W_MEAN] = w.speed
    p[W_COS] = math.cos(w.direction)
    p[W_SIN] = math.sin(w.direction)
    p[W_GAIN] = w.gust_gain
    p[W_TAU] = w.gust_tau
    p[W_MODEL] = 0.0 if params.wind.model == "body" else 1.0
    p[W_CX], p[W_CY], p[W_CN] = params.wind.cx, params.wind.cy, params.wind.cn
    p[CUR : CUR + 3] = sim.current_world
    p[HAS_CUR] = 1.0 if sim.has_current else 0.0
    if sim.waves is not None:
        p[N_WAVE] = 3
        p[WAVE_TAU] = sim.waves.params.ramp_time
        p[WAVE_T0] = sim.waves.start_time
        for j, term in enumerate(sim.waves._terms):
            p[WAVES + 5 * j : WAVES + 5 * j + 5] = term
    p[ADDED_ACTIVE] = 1.0 if sim.added_mass.active else 0.0
    for base, br in ((GLF_F, thrust_curve.GLF_FORWARD), (GLF_R, thrust_curve.GLF_REVERSE)):
        p[base : base + 6] = (br.a, br.k, br.b, br.nu, br.c, br.m)
    p[GLF_SWITCH] = thrust_curve.GLF_SWITCH
    pts = np.asarray(b.points, dtype=float).reshape(-1, 3)
    thr = np.zeros((len(params.thrusters), T_SIZE))
    for i, t in enumerate(params.thrusters):
        thr[i, T_POS : T_POS + 3] = t.position
        thr[i, T_PIVOT : T_PIVOT + 3] = t.pivot
        thr[i, T_DIR : T_DIR + 3] = t.direction
        thr[i, T_KIND] = KIND[t.mapping.kind]
        thr[i, T_MAXCMD] = t.mapping.max_cmd
        thr[i, T_FWD] = t.mapping.max_forward
        thr[i, T_REV] = t.mapping.max_reverse
        thr[i, T_TAU] = t.time_constant
    return p, pts, thr


class KernelState:
    """Per-vessel arrays the kernel reads and writes (leading axis: vessel).

    Attributes:
        ts: (n, 4, k) thruster command, angle, thrust, saturation (0/1) per thruster.
        terms: (n, 5, 6) body wrenches about the CoM in ``FORCE_TERMS`` order.
        total, acc: (n, 6) total body wrench and the solved acceleration (added mass).
        wind: (n, 3) world wind velocity of the last step [m/s].
        gust: (n,) OU gust value [m/s]; normals, nidx: pre-drawn N(0, 1) deviates and the next one's index.
    """

    def __init__(self, n: int, n_thrusters: int, n_terms: int = 5) -> None:
        self.ts = np.zeros((n, 4, n_thrusters))
        self.terms = np.zeros((n, n_terms, 6))
        self.total = np.zeros((n, 6))
        self.acc = np.zeros((n, 6))
        self.wind = np.zeros((n, 3))
        self.gust = np.zeros(n)
        self.normals = np.zeros((n, NORMAL_BATCH))
        self.nidx = np.full(n, NORMAL_BATCH, dtype=np.int64)

    def restart_gusts(self) -> None:
        """Gusts back to 0; a fresh batch of deviates is drawn on first use."""
        self.gust[:] = 0.0
        self.nidx[:] = NORMAL_BATCH

    def refill(self, rngs, gust_gain: float) -> None:
        """Draw a new batch for every vessel that used its batch up (only when gusts are on)."""
        if gust_gain <= 0.0:
            return
        for i in np.nonzero(self.nidx >= NORMAL_BATCH)[0]:
            self.normals[i] = rngs[i].standard_normal(NORMAL_BATCH)
            self.nidx[i] = 0

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The kernel's trailing arguments, in order."""
        return (self.ts, self.gust, self.normals, self.nidx, self.terms, self.total, self.acc, self.wind)


_WARM: list[float] = []  # seconds of the first warm-up of this process


def ensure_compiled() -> float:
    """Compile or load the kernel once per process (before any timed loop); seconds it took."""
    if _WARM or not HAVE_NUMBA:
        return 0.0
    _WARM.append(warm_up())
    return _WARM[0]


def warm_up() -> float:
    """Compile (or load from cache) the kernel; returns the seconds it took."""
    import time

    start = time.perf_counter()
    qpos = np.array([0.0, 0.0, -0.1, 1.0, 0.0, 0.0, 0.0])
    P = np.zeros(P_SIZE)
    P[MASS] = 1.0
    P[B_R] = P[B_HMAX] = 0.2
    P[W_TAU] = 1.0
    P[MINV] = P[MINV + 7] = P[MINV + 14] = P[MINV + 21] = P[MINV + 28] = P[MINV + 35] = 1.0
    idx = np.zeros(1, np.int64)
    fleet_forces(qpos, np.zeros(6), np.zeros((2, 6)), idx, idx, np.ones(1, np.int64), 0.0, 0.004, P, np.zeros((1, 3)),
                 np.zeros((1, T_SIZE)) + 1.0, *KernelState(1, 1).arrays())  # fmt: skip
    return time.perf_counter() - start


# ----------------------------------------------------------------------------
# Multi-step loop in compiled code: force kernel + MuJoCo's C mj_step per step.
def _load_mj_step():
    """ctypes handle of MuJoCo's C ``mj_step`` (pointers passed as integers), or None."""
    import ctypes
    import glob

    import mujoco

    try:
        candidates = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
        candidates += sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib")))
        if not candidates:
            return None
        lib = ctypes.CDLL(candidates[0])
        f = lib.mj_step
        f.argtypes = [ctypes.c_uint64, ctypes.c_uint64]
        f.restype = None
        return f
    except (OSError, AttributeError):
        return None


_MJ_STEP = _load_mj_step() if HAVE_NUMBA else None
HAVE_LOOP = _MJ_STEP is not None


if HAVE_LOOP:
    _c_mj_step = _MJ_STEP

    @njit
    def advance(n, m_addr, d_addr, t, dt, qpos, qvel, xfrc, qadr, vadr, bodies, P, pts, thr, ts, gust, normals, nidx,
                terms, total, acc, wind):  # fmt: skip
        """Up to ``n`` steps; returns (steps done, code): code -1 done, -2 normals needed, k >= 0 vessel k diverged."""
        nb = normals.shape[1]
        for s in range(n):
            if P[W_GAIN] > 0.0:
                for k in range(bodies.shape[0]):
                    if nidx[k] >= nb:
                        return s, -2
            bad = fleet_forces(qpos, qvel, xfrc, qadr, vadr, bodies, t, dt, P, pts, thr, ts, gust, normals, nidx,
                               terms, total, acc, wind)  # fmt: skip
            if bad >= 0:
                return s, bad
            _c_mj_step(m_addr, d_addr)
            t += dt
        return n, -1
