"""The compiled step: every force law composed for one vessel or a fleet, and the step loop.

No force formula lives here: each law is one :func:`usv_mujoco.physics.jit.compiled`
function in its module (:mod:`usv_mujoco.physics.forces`), taking its own parameter
record; this module nests those records into one :data:`VESSEL_LAW`, composes
the laws in the order of PHYSICS.md (buoyancy on the local wave height,
damping on the velocity relative to the current, wind with its OU gust,
thrusters, then the exact added-mass solve), and is the one adapter that
writes the total wrench into MuJoCo's ``xfrc_applied``, for one vessel or N.
Compiled by numba, a step of the force model costs less than an ``mj_step``;
with numba missing (or ``USV_MUJOCO_NO_NUMBA=1``) the same code runs as
plain Python.

Per-vessel state (thruster commands/angles/thrust/saturation, gust value,
pre-drawn normal deviates) lives in :class:`KernelState`. Gusts draw their
N(0, 1) deviates in batches from the same generator, which yields the same
sequence as one draw per step.
"""

from __future__ import annotations

import os
import time

import numpy as np

from usv_mujoco.physics import jit
from usv_mujoco.physics.forces.added_mass import ADDED_MASS_LAW, added_mass_wrench
from usv_mujoco.physics.forces.buoyancy import BUOYANCY_LAW, ramped_buoyancy_wrench
from usv_mujoco.physics.forces.current import current_in_body, relative_velocity
from usv_mujoco.physics.forces.damping import DAMPING_LAW, damping_wrench
from usv_mujoco.physics.forces.floating import F_BODY, F_QA, F_VA, FLOAT_COLUMNS, follower_wrench, water_wrench
from usv_mujoco.physics.forces.thrusters import THRUSTERS_LAW, thrusters_step
from usv_mujoco.physics.forces.waves import WAVE_LAW, wave_ramp
from usv_mujoco.physics.forces.wind import WIND_LAW, gust_step, wind_velocity, wind_wrench
from usv_mujoco.physics.frames import cross, euler_from_quat, rotate, rotate_inverse, rotation_from_quat
from usv_mujoco.physics.jit import compiled, compiled_unit
from usv_mujoco.physics.sample import write_sample

#: True when the kernel is compiled (numba present and not disabled).
HAVE_NUMBA = jit.ENABLED

#: Order of the per-term wrenches in :attr:`KernelState.terms`.
FORCE_TERMS = ("buoyancy", "damping", "added_mass", "wind", "thrust")
T_BUOYANCY, T_DAMPING, T_ADDED_MASS, T_WIND, T_THRUST = range(5)

#: The record of one vessel's laws: rigid-body constants, the environment, each law's own record.
VESSEL_LAW = np.dtype(
    [
        ("mass", "f8"),  # [kg]
        ("com", "f8", (3,)),  # CoM in body axes relative to base_link [m]
        ("gravity", "f8", (3,)),  # world gravity [m/s²]
        ("current", "f8", (3,)),  # world water velocity [m/s]
        ("buoyancy", BUOYANCY_LAW),
        ("waves", WAVE_LAW),
        ("damping", DAMPING_LAW),
        ("wind", WIND_LAW),
        ("added_mass", ADDED_MASS_LAW),
        ("thrusters", THRUSTERS_LAW),
    ],
    align=True,
)

NORMAL_BATCH = 4096
#: |linear velocity| [m/s] or |angular velocity| [rad/s] beyond which a vessel is declared diverged.
MAX_LINEAR_SPEED = 100.0
MAX_ANGULAR_SPEED = 100.0


def vessel_law(
    mass: float,
    com: np.ndarray,
    gravity: np.ndarray,
    current: np.ndarray,
    buoyancy: np.ndarray,
    waves: np.ndarray,
    damping: np.ndarray,
    wind: np.ndarray,
    added_mass: np.ndarray,
    thrusters: np.ndarray,
) -> np.ndarray:
    """The (1,) :data:`VESSEL_LAW` record from each law's (1,) record and the rigid-body constants."""
    law = jit.record(VESSEL_LAW)
    raw = law.view(np.ndarray)[0]
    raw["mass"] = mass
    raw["com"] = com
    raw["gravity"] = gravity
    raw["current"] = current
    for name, part in (
        ("buoyancy", buoyancy),
        ("waves", waves),
        ("damping", damping),
        ("wind", wind),
        ("added_mass", added_mass),
        ("thrusters", thrusters),
    ):
        raw[name] = part.view(np.ndarray)[0]
    return law


@compiled
def vessel_forces(law, ramp, qpos, qvel, qa, va, t, dt, ts, gust, normals, nidx, k, terms, total, acc, wind):
    """Every law of vessel ``k`` at its state; fills ``terms[k]`` (body, about the CoM) and ``total[k]``.

    ``ramp`` is the waves' start-up factor at ``t`` (:func:`usv_mujoco.physics.forces.waves.wave_ramp`).

    Returns the body → world rotation (9-tuple) of the state it read and the total wrench (6-tuple).
    """
    r = rotation_from_quat(qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6])
    v_world = (qvel[va], qvel[va + 1], qvel[va + 2])
    omega = (qvel[va + 3], qvel[va + 4], qvel[va + 5])
    v_body = rotate_inverse(r, v_world[0], v_world[1], v_world[2])
    nu = (v_body[0], v_body[1], v_body[2], omega[0], omega[1], omega[2])  # base_link origin, body axes
    com = (law.com[0], law.com[1], law.com[2])
    position = (qpos[qa], qpos[qa + 1], qpos[qa + 2])

    b = ramped_buoyancy_wrench(law.buoyancy, law.waves, ramp, position, r, com, t)
    current_body = current_in_body(r, (law.current[0], law.current[1], law.current[2]))
    d = damping_wrench(law.damping, relative_velocity(nu, current_body))

    wl = law.wind
    if wl.gust_gain > 0.0:
        gust[k] = gust_step(gust[k], wl.gust_gain, wl.gust_tau, dt, normals[k, nidx[k]])
        nidx[k] += 1
    air = wind_velocity(wl, gust[k])
    wind[k, 0] = air[0]
    wind[k, 1] = air[1]
    wind[k, 2] = air[2]
    w = wind_wrench(wl, air, r, v_world)
    th = thrusters_step(law.thrusters, ts, k, dt, com)

    for i in range(6):
        terms[k, T_BUOYANCY, i] = b[i]
        terms[k, T_DAMPING, i] = d[i]
        terms[k, T_WIND, i] = w[i]
        terms[k, T_THRUST, i] = th[i]
        terms[k, T_ADDED_MASS, i] = 0.0
        total[k, i] = b[i] + d[i] + w[i] + th[i]

    if law.added_mass.active != 0:
        g = rotate_inverse(r, law.gravity[0], law.gravity[1], law.gravity[2])
        m = law.mass
        other = (total[k, 0] + m * g[0], total[k, 1] + m * g[1], total[k, 2] + m * g[2], total[k, 3], total[k, 4],
                 total[k, 5])  # fmt: skip
        wc = cross(omega[0], omega[1], omega[2], com[0], com[1], com[2])
        nu_c = (nu[0] + wc[0], nu[1] + wc[1], nu[2] + wc[2], omega[0], omega[1], omega[2])
        tau_a, a = added_mass_wrench(law.added_mass, other, nu_c, current_body)
        for i in range(6):
            terms[k, T_ADDED_MASS, i] = tau_a[i]
            acc[k, i] = a[i]
            total[k, i] += tau_a[i]
    return r, (total[k, 0], total[k, 1], total[k, 2], total[k, 3], total[k, 4], total[k, 5])


@compiled
def apply_wrench(xfrc, body, rotation, wrench):
    """Write the body-axes wrench (about the CoM) rotated to world axes into ``xfrc[body]``."""
    f = rotate(rotation, wrench[0], wrench[1], wrench[2])
    m = rotate(rotation, wrench[3], wrench[4], wrench[5])
    xfrc[body, 0] = f[0]
    xfrc[body, 1] = f[1]
    xfrc[body, 2] = f[2]
    xfrc[body, 3] = m[0]
    xfrc[body, 4] = m[1]
    xfrc[body, 5] = m[2]


@compiled
def speeds(qvel, va):
    """(|v|₁ [m/s], |ω|₁ [rad/s]): the 1-norms of the free joint's linear and angular velocity."""
    return (abs(qvel[va]) + abs(qvel[va + 1]) + abs(qvel[va + 2]),
            abs(qvel[va + 3]) + abs(qvel[va + 4]) + abs(qvel[va + 5]))  # fmt: skip


@compiled
def planar_state_of(qpos, qvel, qa, va):
    """(x, y [m] world ENU, yaw [rad] ZYX, u, v [m/s] body, r [rad/s], up) of the free joint at qpos[qa],
    qvel[va] (MuJoCo's free-joint velocity: world linear, body angular); ``up``: the world up component of the
    body z axis (1 upright, 0 on its side). The controllers' input."""
    w, x, y, z = qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6]
    rot = rotation_from_quat(w, x, y, z)
    body = rotate_inverse(rot, qvel[va], qvel[va + 1], qvel[va + 2])
    return qpos[qa], qpos[qa + 1], euler_from_quat(w, x, y, z)[2], body[0], body[1], qvel[va + 5], rot[8]


@compiled
def still_wind_into(laws, wind):
    """The world wind velocity [m/s] of the mean wind, gust 0 (a vessel's before its first step) into ``wind``
    (3,); ``laws``: a :data:`VESSEL_LAW` record as a buffer."""
    air = wind_velocity(laws.view(VESSEL_LAW)[0].wind, 0.0)
    wind[0] = air[0]
    wind[1] = air[1]
    wind[2] = air[2]


@compiled
def diverged(qpos, qvel, qa, va):
    """True when the free joint's state is non-finite or absurd (MAX_* speeds)."""
    lin, ang = speeds(qvel, va)
    return not (lin < MAX_LINEAR_SPEED and ang < MAX_ANGULAR_SPEED and np.isfinite(qpos[qa + 2]))


@compiled_unit
def fleet_forces(laws, qpos, qvel, xfrc, qadr, vadr, bodies, dt, ts, gust, normals, nidx, terms, total, acc, wind,
                 clock):  # fmt: skip
    """Force model of every vessel into ``xfrc_applied``; returns a diverged vessel's index or -1.

    Per vessel k: qpos[qadr[k]:+7], qvel[vadr[k]:+6] are read at its own time ``clock[k]`` [s] (the time
    the waves are evaluated at: a vessel reset mid-fleet starts its water at its own 0); terms[k] (5, 6),
    total[k], acc[k], wind[k], ts[k] (thruster state), gust[k], nidx[k] are updated; xfrc[bodies[k]]
    receives the world wrench. ``laws`` is the :data:`VESSEL_LAW` record all vessels share, as
    :func:`usv_mujoco.physics.jit.buffer`.
    """
    law = laws.view(VESSEL_LAW)[0]
    for k in range(bodies.shape[0]):
        qa = qadr[k]
        va = vadr[k]
        if diverged(qpos, qvel, qa, va):
            return k
        t = clock[k]
        ramp = wave_ramp(law.waves, t)  # the waves' start-up factor at this vessel's time
        r, wrench = vessel_forces(law, ramp, qpos, qvel, qa, va, t, dt, ts, gust, normals, nidx, k, terms, total, acc,
                                  wind)  # fmt: skip
        apply_wrench(xfrc, bodies[k], r, wrench)
    return -1


@compiled_unit
def world_forces(floats, triangles, waypoints, laws, qpos, qvel, xfrc, t, dt):
    """The floating objects' laws into ``xfrc_applied``: each row of ``floats``
    (:mod:`usv_mujoco.physics.forces.floating`) its water's buoyancy and drag and its trajectory follower's push
    at time ``t`` [s] (the state at the start of a step of ``dt`` [s]), world axes about its CoM, in the waves
    of ``laws`` (the vessel's record: one sea for all)."""
    if floats.shape[0] == 0:
        return
    law = laws.view(VESSEL_LAW)[0]
    ramp = wave_ramp(law.waves, t)
    g = law.gravity
    for i in range(floats.shape[0]):
        f = floats[i]
        qa = int(f[F_QA])
        va = int(f[F_VA])
        r = rotation_from_quat(qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6])
        px, py, pz = qpos[qa], qpos[qa + 1], qpos[qa + 2]
        w = water_wrench(f, triangles, law.waves, ramp, t, dt, r, px, py, pz, qvel[va], qvel[va + 1], qvel[va + 2],
                         qvel[va + 3], qvel[va + 4], qvel[va + 5], g[0], g[1], g[2])  # fmt: skip
        p = follower_wrench(f, waypoints, r, px, py)
        body = int(f[F_BODY])
        for j in range(6):
            xfrc[body, j] = w[j] + p[j]


def no_floats() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (floats, triangles, waypoints) arrays of a world without floating objects."""
    return np.zeros((0, FLOAT_COLUMNS)), np.zeros((0, 9)), np.zeros((0, 2))


class KernelState:
    """Per-vessel arrays the kernel reads and writes (leading axis: vessel).

    Attributes:
        ts: (n, 4, k) thruster command, angle, thrust, saturation (0/1) per thruster.
        terms: (n, 5, 6) body wrenches about the CoM in ``FORCE_TERMS`` order.
        total, acc: (n, 6) total body wrench and the solved acceleration (added mass).
        wind: (n, 3) world wind velocity of the last step [m/s].
        gust: (n,) OU gust value [m/s]; normals, nidx: pre-drawn N(0, 1) deviates and the next one's index.
        clock: (n,) each vessel's time [s], advanced by dt per step (a Simulation and a Fleet set it to
            MuJoCo's time before each call; an environment keeps one per episode).
    """

    def __init__(self, n: int, n_thrusters: int) -> None:
        self.ts = np.zeros((n, 4, n_thrusters))
        self.terms = np.zeros((n, len(FORCE_TERMS), 6))
        self.total = np.zeros((n, 6))
        self.acc = np.zeros((n, 6))
        self.wind = np.zeros((n, 3))
        self.gust = np.zeros(n)
        self.normals = np.zeros((n, NORMAL_BATCH))
        self.nidx = np.full(n, NORMAL_BATCH, dtype=np.int64)
        self.clock = np.zeros(n)

    def restart_gusts(self) -> None:
        """Gusts back to 0; a fresh batch of deviates is drawn on first use."""
        self.gust[:] = 0.0
        self.nidx[:] = NORMAL_BATCH

    def refill(self, rngs, gust_gain: float, start: int = 0, stop: int | None = None) -> None:
        """Draw a new batch for every vessel (of ``start`` … ``stop - 1``) that used its batch up (only when
        gusts are on)."""
        if gust_gain <= 0.0:
            return
        for i in start + np.nonzero(self.nidx[start:stop] >= NORMAL_BATCH)[0]:
            self.normals[i] = rngs[i].standard_normal(NORMAL_BATCH)
            self.nidx[i] = 0

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The kernel's trailing arguments, in order."""
        return (self.ts, self.gust, self.normals, self.nidx, self.terms, self.total, self.acc, self.wind, self.clock)


_WARM: list[float] = []  # seconds of the first warm-up of this process


def ensure_compiled() -> float:
    """Compile or load the kernel once per process (before any timed loop); seconds it took."""
    if _WARM or not HAVE_NUMBA:
        return 0.0
    _WARM.append(warm_up())
    return _WARM[0]


def compiled_from_source() -> bool:
    """Whether this process compiled the kernel from source (numba's on-disk cache missed) rather than loading
    it from the cache; False before :func:`ensure_compiled` and without numba. A slow load on a busy machine is
    not a compile: only a cache miss is."""
    stats = getattr(fleet_forces, "stats", None)
    return bool(_WARM and stats is not None and sum(stats.cache_misses.values()) > 0)


def warm_up() -> float:
    """Compile (or load from cache) the kernel and the step loop; returns the seconds it took."""
    start = time.perf_counter()
    law = jit.record(VESSEL_LAW)
    law.mass = 1.0
    qpos = np.array([0.0, 0.0, -0.1, 1.0, 0.0, 0.0, 0.0])
    idx = np.zeros(1, np.int64)
    fleet_forces(jit.buffer(law), qpos, np.zeros(6), np.zeros((2, 6)), idx, idx, np.ones(1, np.int64), 0.004,
                 *KernelState(1, 1).arrays())  # fmt: skip
    return time.perf_counter() - start


# ----------------------------------------------------------------------------
# Multi-step loop in compiled code: force kernel + MuJoCo's C mj_step per step.
def _mj_step_address() -> int | None:
    """Address of MuJoCo's C ``mj_step`` in this process (its shared library, found beside the module), or None."""
    import ctypes
    import glob

    import mujoco

    try:
        candidates = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
        candidates += sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib")))
        if not candidates:
            return None
        lib = ctypes.CDLL(candidates[0])
        return ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    except (OSError, AttributeError):
        return None


#: where this process's ``mj_step`` lives (an argument of the compiled loop, so that the loop can be cached)
MJ_STEP_ADDRESS = _mj_step_address() if HAVE_NUMBA else None
HAVE_LOOP = MJ_STEP_ADDRESS is not None


if HAVE_LOOP:
    import numba
    from llvmlite import ir
    from numba.core import types
    from numba.extending import intrinsic

    @intrinsic
    def _call_mj_step(typingctx, function, m_addr, d_addr):
        """``mj_step(m, d)`` through the C function at address ``function`` (all three uint64)."""
        sig = types.void(types.uint64, types.uint64, types.uint64)

        def codegen(context, builder, signature, args):
            fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(64), ir.IntType(64)])
            builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1], args[2]])
            return context.get_dummy_value()

        return sig, codegen

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, inline="always")  # into each loop: no call per step
    def step_once(mj_step, m_addr, d_addr, dt, gusty, laws, qpos, qvel, xfrc, qadr, vadr, bodies, ts, gust, normals,
                  nidx, terms, total, acc, wind, clock, floats, triangles, waypoints):  # fmt: skip
        """One step of every vessel, the one definition both loops take: forces (:func:`fleet_forces`) into
        ``xfrc``, the floating objects' (:func:`world_forces`, at vessel 0's time), then MuJoCo's ``mj_step``,
        then each vessel's ``clock`` += ``dt``.

        Returns -1 stepped; -2 gust normals needed (``gusty`` and a vessel has used all of its draws of
        ``normals``) and k >= 0 vessel k diverged: in both cases nothing was stepped.
        """
        if gusty:
            for k in range(bodies.shape[0]):
                if nidx[k] >= normals.shape[1]:
                    return -2
        bad = fleet_forces(laws, qpos, qvel, xfrc, qadr, vadr, bodies, dt, ts, gust, normals, nidx, terms, total,
                           acc, wind, clock)  # fmt: skip
        if bad >= 0:
            return bad
        if floats.shape[0]:
            world_forces(floats, triangles, waypoints, laws, qpos, qvel, xfrc, clock[0], dt)
        _call_mj_step(mj_step, m_addr, d_addr)
        for k in range(bodies.shape[0]):
            clock[k] += dt
        return -1

    from usv_mujoco.physics.callbacks import call_control, call_observer

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, inline="always")
    def observe(observers, t, qpos, qvel, qacc, qa, va):
        """Every observer of the (k, 2) table (address, context) after a step ended at ``t``, in order, told
        the free joint's addresses ``qa``, ``va`` (a fleet group's observers: 0, their context knows the
        vessels); False when one failed."""
        for o in range(observers.shape[0]):
            if call_observer(observers[o, 0], observers[o, 1], t, qpos.ctypes.data, qvel.ctypes.data,
                             qacc.ctypes.data, qa, va) != 0:  # fmt: skip
                return False
        return True

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, **jit.NO_REFCOUNT)
    def advance(mj_step, n, m_addr, d_addr, dt, laws, qpos, qvel, xfrc, qadr, vadr, bodies, ts, gust, normals, nidx,
                terms, total, acc, wind, clock, qacc, observers, floats, triangles, waypoints):  # fmt: skip
        """Up to ``n`` steps (:func:`step_once`), the ``observers`` (:func:`observe`) after each; returns
        (steps done, code): code -1 done, -2 normals needed, k >= 0 vessel k diverged, -4 an observer failed
        (its step done). ``floats``, ``triangles``, ``waypoints``: the floating objects (:func:`world_forces`;
        :func:`no_floats`: none).

        ``mj_step`` is the address of MuJoCo's C ``mj_step`` (:data:`MJ_STEP_ADDRESS`): an argument rather
        than a constant, so the compiled loop is cached on disk like the laws.
        """
        gusty = laws.view(VESSEL_LAW)[0].wind.gust_gain > 0.0
        for s in range(n):
            code = step_once(mj_step, m_addr, d_addr, dt, gusty, laws, qpos, qvel, xfrc, qadr, vadr, bodies, ts, gust,
                             normals, nidx, terms, total, acc, wind, clock, floats, triangles, waypoints)  # fmt: skip
            if code != -1:
                return s, code
            if observers.shape[0] and not observe(observers, clock[0], qpos, qvel, qacc, 0, 0):
                return s + 1, -4
        return n, -1

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, **jit.NO_REFCOUNT)
    def bare_steps(mj_step, n, m_addr, d_addr):
        """``n`` of MuJoCo's C ``mj_step`` of (model, data) at these addresses in a compiled loop, no force model
        and Python's lock released: the baseline of what the loops above add (``bench``'s thread ceiling)."""
        for _ in range(n):
            _call_mj_step(mj_step, m_addr, d_addr)

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, **jit.NO_REFCOUNT)
    def advance_controlled(mj_step, n, control_every, control_phase, m_addr, d_addr, dt, laws, qpos, qvel, xfrc,
                           qadr, vadr, bodies, ts, gust, normals, nidx, terms, total, acc, wind, clock, law, context,
                           rows, log_every, log_phase, probe_a, probe_b, qacc, observers, floats, triangles,
                           waypoints):  # fmt: skip
        """:func:`advance` of one vessel (index 0) with a compiled control law and observers in the loop,
        logging as it goes.

        Before the steps s with (control_phase + s) % control_every == 0 the control law at address ``law``
        (its ``context`` address: :mod:`usv_mujoco.physics.callbacks`; 0: none, the commands held) reads the
        vessel's planar state at its time ``clock[0]`` and writes its commands into the vessel's thruster state
        ``ts[0]``. After every step each observer of the (k, 2) table ``observers`` (address, context) is
        called, in order, with the time and the state the step left (``qacc``: MuJoCo's accelerations). After
        the steps s with (log_phase + s + 1) % log_every == 0 (``log_every`` 0: none) a raw sample
        (:func:`write_sample`, with ``probe_a``, ``probe_b``) goes into the next row of ``rows`` (the call ends
        when they are full). Returns (steps done, code, rows written); code as :func:`advance`, -3: the control
        law failed, -4: an observer failed (its step done, not logged).
        """
        gusty = laws.view(VESSEL_LAW)[0].wind.gust_gain > 0.0
        qa = qadr[0]
        va = vadr[0]
        thrusters = ts[0].ctypes.data
        written = 0
        for s in range(n):
            if gusty and nidx[0] >= normals.shape[1]:  # before the control law, so that a call again repeats nothing
                return s, -2, written
            if law != 0 and (control_phase + s) % control_every == 0:
                x, y, yaw, u, v, r, _ = planar_state_of(qpos, qvel, qa, va)
                if call_control(law, context, clock[0], x, y, yaw, u, v, r, thrusters) != 0:
                    return s, -3, written
            code = step_once(mj_step, m_addr, d_addr, dt, gusty, laws, qpos, qvel, xfrc, qadr, vadr, bodies, ts, gust,
                             normals, nidx, terms, total, acc, wind, clock, floats, triangles, waypoints)  # fmt: skip
            if code != -1:
                return s, code, written
            if observers.shape[0] and not observe(observers, clock[0], qpos, qvel, qacc, qa, va):
                return s + 1, -4, written  # as a Python observer that raises: that step is not logged
            if log_every > 0 and (log_phase + s + 1) % log_every == 0:
                write_sample(rows[written], clock[0], qpos, qvel, qa, va, ts[0], wind[0], probe_a, probe_b)
                written += 1
                if written == rows.shape[0]:
                    return s + 1, -1, written
        return n, -1, written
