"""A fleet: N independent vessels stepped together, their forces in compiled loops.

The vessel MJCF is attached ``GROUP_SIZE`` times per MuJoCo model
(``MjSpec.attach``, prefixes ``v0_`` …), on a grid ``spacing`` metres
apart; a fleet of N vessels is ``ceil(N / GROUP_SIZE)`` such models. One
model per group keeps the build linear in N: MuJoCo's compile time grows
with the square of the free bodies (and of the geoms) in one model
(measured: 4096 bare free bodies take 8 s, 2048 WAM-Vs 37 s and, without an
explicit arena size, 6.7 GB; 4096 fail to allocate), while a group of 64
compiles in ~0.1 s. :meth:`Fleet.advance` steps each group in one compiled
call of :func:`usv_mujoco.physics.kernel.advance`, which evaluates every vessel's
force model in one loop; the vessels are independent, so stepping the
groups one after the other gives the same states as stepping them together.

Vessels share the parameters, the water (the same wave field) and the mean
wind; each has its own thruster commands and its own gust process
(generators spawned from the seed). Hulls never touch each other: they pass
through each other. Contacts are disabled in the fleet models unless the
fleet has scenery (``scenery``: fixed objects in the water, shared by every
vessel, as the follow-the-path environment's buoys): then each hull keeps its
collision geoms, which touch the scenery's and nothing else (contact bits
:data:`HULL_CONTACT`), and a MuJoCo contact sensor on each of the ``watched``
geoms of each vessel says whether it touches anything
(:attr:`FleetGroup.touch`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from usv_mujoco.description.load import load_vessel
from usv_mujoco.description.model import VesselModel
from usv_mujoco.description.params import HULL_BODY
from usv_mujoco.errors import UsvError
from usv_mujoco.physics import jit, kernel, parallel
from usv_mujoco.physics.forces.thrusters import ThrusterBank
from usv_mujoco.physics.frames import euler_zyx_to_quat
from usv_mujoco.physics.jit import compiled
from usv_mujoco.physics.kernel import planar_state_of
from usv_mujoco.physics.simulation import NO_OBSERVERS, Simulation
from usv_mujoco.physics.values import Environment

#: a fleet's world has no floating objects
NO_FLOATS = kernel.no_floats()


@compiled
def planar_states(qpos, qvel, qadr, vadr, out):
    """Row k of ``out``: :func:`usv_mujoco.physics.kernel.planar_state_of` of the free joint at qadr[k]/vadr[k]."""
    for k in range(qadr.shape[0]):
        row = planar_state_of(qpos, qvel, qadr[k], vadr[k])
        for i in range(7):
            out[k, i] = row[i]


#: vessels per MuJoCo model of a fleet (the build cost per vessel is flat up to about this size)
GROUP_SIZE = 64
#: the largest fleet
MAX_FLEET = 4096
#: the most threads a fleet steps its groups on
MAX_THREADS = 64
#: MuJoCo arena + stack per group [bytes]: a contact-free fleet uses a few kB per vessel; with scenery its contacts
#: need more
GROUP_MEMORY, SCENERY_GROUP_MEMORY = 4 * 2**20, 32 * 2**20
#: the contact bit of the hulls' collision geoms (contype) and of the scenery's (conaffinity): a hull touches the
#: scenery, never another hull, and the scenery touches nothing of its own
HULL_CONTACT = 2


def default_threads() -> int:
    """The threads a fleet steps on by default: the cores this process may run on (at most MAX_THREADS)."""
    import os

    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        cores = os.cpu_count() or 1
    return max(1, min(MAX_THREADS, cores))


def group_size(n: int, threads: int) -> int:
    """Vessels per MuJoCo model of a fleet of ``n`` on ``threads`` threads: GROUP_SIZE, smaller when there
    would be fewer groups than threads (a vessel's trajectory does not depend on its group)."""
    if math.ceil(n / GROUP_SIZE) >= threads:
        return GROUP_SIZE
    return max(1, math.ceil(n / threads))


@dataclass
class FleetGroup:
    """One MuJoCo model of a fleet: vessels ``start`` … ``stop - 1``.

    Attributes:
        model, data: the group's MuJoCo model and data, for the physics: the hulls carry no geoms (contacts
            are off and the inertia is the description's, so a geom only cost its pose at every step, a third
            of a bare ``mj_step`` of the group); pictures use :meth:`posed`.
        bodies: (count,) hull body ids in ``model``; qadr / vadr: their free joints' qpos / qvel addresses.
        build_scene: makes the group's picture model: the same bodies and joints with the hulls' geoms and
            the scenery (None: ``model`` itself).
        touch: (count, watched) indices into ``data.sensordata`` of each vessel's contact sensors, one per
            watched geom (the number of contacts it has, after each step: > 0 touching); (count, 0) without
            scenery.
    """

    start: int
    stop: int
    model: mujoco.MjModel
    data: mujoco.MjData
    bodies: np.ndarray
    qadr: np.ndarray
    vadr: np.ndarray
    build_scene: Callable[[], mujoco.MjModel] | None = field(default=None, repr=False, compare=False)
    touch: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64))

    @functools.cached_property
    def scene(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The picture model of the group and its data (made on first use)."""
        if self.build_scene is None:
            return self.model, self.data
        model = self.build_scene()
        return model, mujoco.MjData(model)

    def posed(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """:attr:`scene` with the group's current positions, its poses computed (the physics untouched)."""
        model, data = self.scene
        if data is not self.data:
            data.qpos[:] = self.data.qpos
            data.time = self.data.time
        mujoco.mj_kinematics(model, data)
        return model, data

    @functools.cached_property
    def mujoco_arguments(self) -> tuple:
        """What the compiled loop (:func:`usv_mujoco.physics.kernel.advance`) is told of this group's MuJoCo side:
        the model's and data's addresses, then qpos, qvel, xfrc_applied, qadr, vadr, bodies, and qacc last
        (views of the data, made once: each attribute read of MjData makes a new array, ~0.4 µs)."""
        d = self.data
        return (self.model._address, d._address, d.qpos, d.qvel, d.xfrc_applied, self.qadr, self.vadr, self.bodies,
                d.qacc)  # fmt: skip


def _add_scenery(spec) -> None:
    """What frames show around the hulls, for the eye only (no contacts): a sky, and the calm water surface as
    a plane with a faint 2 m checker, so that motion over it is seen."""
    gradient = mujoco.mjtBuiltin.mjBUILTIN_GRADIENT
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=gradient, rgb1=[0.62, 0.76, 0.9],
                     rgb2=[0.95, 0.97, 1.0], width=256, height=256)  # fmt: skip
    spec.add_texture(name="water", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                     rgb1=[0.13, 0.34, 0.5], rgb2=[0.16, 0.39, 0.56], width=64, height=64)  # fmt: skip
    water = spec.add_material(name="water", texrepeat=[0.25, 0.25], texuniform=True, reflectance=0.05)
    water.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "water"
    spec.worldbody.add_geom(name="water", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2000.0, 2000.0, 1.0],
                            material="water", contype=0, conaffinity=0)  # fmt: skip
    # the near clipping plane, a fraction of the model's extent (400 m with that plane): 0.4 m, not 4 m, so that
    # a camera low over the water does not cut away the water in front of it
    spec.visual.map.znear = 0.001


def vessel_mjcf(vessel: VesselModel) -> Path:
    """The vessel-only MJCF of a loaded vessel (``scene.xml`` → its ``<name>.xml``)."""
    if vessel.path.name == "scene.xml":
        candidate = vessel.path.with_name(f"{vessel.params.name}.xml")
        if candidate.is_file():
            return candidate
    return vessel.path


class Fleet:
    """N vessels stepped together (requires the compiled backend); see the module docstring.

    ``threads``: how many threads step the groups (None: :func:`default_threads`, the core count); with more
    threads than full groups the groups are made smaller (:func:`group_size`), which changes no trajectory.

    Attributes:
        n: number of vessels; groups: the MuJoCo models (:class:`FleetGroup`), ``GROUP_SIZE`` vessels each (or
            fewer: :func:`group_size`).
        origins: (n, 3) grid position of each vessel's attachment frame in the world [m].
        thrusters: one ThrusterBank per vessel; template: a lone Simulation with the fleet's parameters.
        own_clocks: False (default): every vessel's time is its group's MuJoCo time; True: each keeps its
            own clock (``state.clock``, reset by :meth:`reset_vessel`), so a vessel restarted mid-run meets
            the water as it was at its own t = 0 (the Gymnasium environments' per-vessel episodes).
    """

    def __init__(
        self,
        n: int,
        vessel: str | Path | VesselModel = "wamv",
        environment: Environment | None = None,
        spacing: float = 15.0,
        threads: int | None = None,
        scenery: Callable[[mujoco.MjSpec], None] | None = None,
        watched: tuple[str, ...] = (),
    ) -> None:
        """``scenery(spec)`` adds fixed objects to a group's MjSpec (bodies without joints, geoms as they would
        collide; module docstring); ``watched``: names of the vessel's geoms whose contacts are sensed (with
        scenery only)."""
        threads = default_threads() if threads is None else threads
        if not isinstance(threads, int) or isinstance(threads, bool) or not 1 <= threads <= MAX_THREADS:
            raise UsvError(f"fleet threads must be an integer in [1, {MAX_THREADS}], got {threads!r}")
        #: threads stepping the groups (their compiled loops in parallel; any count gives the same trajectory)
        self.threads = threads
        self._pool: ThreadPoolExecutor | None = None
        self._pool_size = 0
        if not kernel.HAVE_LOOP:
            raise UsvError("a fleet needs numba and MuJoCo's C library (pip install numba)")
        if not isinstance(n, int) or not 1 <= n <= MAX_FLEET:
            raise UsvError(f"fleet size must be an integer in [1, {MAX_FLEET}], got {n!r}")
        base = vessel if isinstance(vessel, VesselModel) else load_vessel(vessel)
        self.template = Simulation(base, environment)  # parameters, equilibrium, the laws' record
        self._laws = jit.buffer(self.template.laws)
        self.dt = self.template.dt
        self.n = n
        cols = max(1, math.ceil(math.sqrt(n)))
        self.origins = np.array([[spacing * (i % cols), spacing * (i // cols), 0.0] for i in range(n)])
        self.scenery, self.watched = scenery, tuple(watched)
        if self.watched and scenery is None:
            raise UsvError("a fleet senses contacts only with scenery to touch")
        size = group_size(n, threads)
        self.groups = [self._build_group(base, start, min(start + size, n)) for start in range(0, n, size)]
        self.state = kernel.KernelState(n, len(base.params.thrusters))
        self._state_views: dict[int, tuple[np.ndarray, ...]] = {}  # per group (by id): _state_of
        self._group_tables: np.ndarray | None = None  # (groups, rows, 4): _advance_parallel's, made once
        self._observed: list[np.ndarray] = []
        self.thrusters = [ThrusterBank(base.params.thrusters, state=self.state.ts[i]) for i in range(n)]
        seed = self.template.environment.seed
        self.rngs = np.random.default_rng(seed).spawn(n)
        self.steps = 0
        self.own_clocks = False
        self.reset()

    def _build_group(self, base: VesselModel, start: int, stop: int) -> FleetGroup:
        model = self._group_spec(base, start, stop, pictures=False).compile()
        bodies = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"v{i}_{HULL_BODY}") for i in range(start, stop)],
            dtype=np.int64,
        )
        joints = model.body_jntadr[bodies]
        qadr = model.jnt_qposadr[joints].astype(np.int64)
        vadr = model.jnt_dofadr[joints].astype(np.int64)
        if model.njnt != (stop - start) * base.model.njnt:
            raise UsvError("a fleet's scenery must be fixed: its objects can have no joints")
        touch = np.array([[model.sensor_adr[model.sensor(f"v{i}_touch_{k}").id] for k in range(len(self.watched))]
                          for i in range(start, stop)], dtype=np.int64)  # fmt: skip
        touch = touch.reshape(stop - start, len(self.watched))

        def scene() -> mujoco.MjModel:
            return self._group_spec(base, start, stop, pictures=True).compile()

        return FleetGroup(start, stop, model, mujoco.MjData(model), bodies, qadr, vadr, build_scene=scene, touch=touch)

    def _group_spec(self, base: VesselModel, start: int, stop: int, pictures: bool):
        """The MjSpec of vessels ``start`` … ``stop - 1`` at their origins: for the physics (``pictures``
        False: no geoms) or for pictures (the hulls' geoms, a sky and the water plane)."""
        # a fresh vessel spec per group: one spec attached over and over gets slower with every attachment
        child = mujoco.MjSpec.from_file(str(vessel_mjcf(base)))
        touching = self.scenery is not None
        for geom in list(child.geoms):
            if touching and (geom.contype or geom.conaffinity):  # a hull's collision: touches the scenery only
                geom.contype, geom.conaffinity = HULL_CONTACT, 0
            elif not pictures:
                child.delete(geom)
        missing = sorted(set(self.watched) - {g.name for g in child.geoms})
        if missing:
            raise UsvError(f"the fleet's watched geoms {missing} are not collision geoms of the vessel")
        spec = mujoco.MjSpec()
        spec.copy_during_attach = True
        spec.memory = SCENERY_GROUP_MEMORY if touching else GROUP_MEMORY
        spec.option.timestep = base.model.opt.timestep
        spec.option.integrator = base.model.opt.integrator
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        if not touching:  # independent vessels: nothing to touch (and no contact within one hull body)
            spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        if pictures:  # the calm water surface, for the eye only: the environments' rgb_array frames, videos
            _add_scenery(spec)
            spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
        if self.scenery is not None:  # before the vessels are attached: every colliding geom now is the scenery's
            self.scenery(spec)
            for geom in spec.geoms:
                if geom.contype or geom.conaffinity:
                    geom.contype, geom.conaffinity = 0, HULL_CONTACT
        for i in range(start, stop):
            spec.attach(child, frame=spec.worldbody.add_frame(pos=self.origins[i]), prefix=f"v{i}_")
            for k, name in enumerate(self.watched):
                spec.add_sensor(name=f"v{i}_touch_{k}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                                objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=f"v{i}_{name}", intprm=[1, 0, 1])  # fmt: skip
        return spec

    def locate(self, i: int) -> tuple[FleetGroup, int]:
        """The group holding vessel ``i`` and its index in that group (UsvError outside 0 … n − 1)."""
        if not 0 <= i < self.n:
            raise UsvError(f"vessel index must be in [0, {self.n - 1}], got {i}")
        group = self.groups[i // (self.groups[0].stop - self.groups[0].start)]
        return group, i - group.start

    def qpos(self, i: int) -> np.ndarray:
        """Vessel ``i``'s free-joint qpos (7: world position [m], starting at its grid origin; quaternion
        w,x,y,z); a view, writable."""
        group, j = self.locate(i)
        return group.data.qpos[group.qadr[j] : group.qadr[j] + 7]

    def qvel(self, i: int) -> np.ndarray:
        """Vessel ``i``'s free-joint qvel (6: world linear velocity [m/s], body angular velocity [rad/s]); a view."""
        group, j = self.locate(i)
        return group.data.qvel[group.vadr[j] : group.vadr[j] + 6]

    @property
    def time(self) -> float:
        """Simulated time [s] (the same in every group)."""
        return float(self.groups[0].data.time)

    def reset(self) -> None:
        """All vessels at rest at their hydrostatic equilibrium, commands zero."""
        for group in self.groups:
            mujoco.mj_resetData(group.model, group.data)
        for i in range(self.n):
            self.reset_vessel(i)  # at its grid origin, heading 0; thrust, gust and clock to 0
        for group in self.groups:
            mujoco.mj_forward(group.model, group.data)
        self.steps = 0

    def reset_vessel(self, i: int, pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
                     rng: np.random.Generator | None = None) -> None:  # fmt: skip
        """Vessel ``i`` alone back to rest at its hydrostatic equilibrium, the others untouched.

        ``pose`` = (x, y [m] from its grid origin, heading [rad], ENU); thrust state, gust and its clock
        (:attr:`own_clocks`) to 0; ``rng`` (if given) becomes the source of its gust deviates. The state
        is what :meth:`reset` gives that vessel, wherever the rest of the fleet is in its run.
        """
        eq = self.template.equilibrium
        qpos, qvel = self.qpos(i), self.qvel(i)
        qpos[0] = self.origins[i, 0] + float(pose[0])
        qpos[1] = self.origins[i, 1] + float(pose[1])
        qpos[2] = eq.z
        qpos[3:7] = euler_zyx_to_quat(0.0, eq.pitch, float(pose[2]))
        qvel[:] = 0.0
        group, j = self.locate(i)
        group.data.qacc[group.vadr[j] : group.vadr[j] + 6] = 0.0  # at rest (an IMU's first sample reads it)
        self.state.ts[i] = 0.0
        self.state.gust[i] = 0.0
        self.state.nidx[i] = kernel.NORMAL_BATCH
        self.state.clock[i] = 0.0
        if rng is not None:
            self.rngs[i] = rng

    def set_commands(self, i: int, commands: Mapping[str, float], angles: Mapping[str, float] | None = None) -> None:
        """Thruster commands/angles of vessel ``i`` by name."""
        self.thrusters[i].set_commands(commands, angles)

    def set_all_commands(self, commands: np.ndarray) -> None:
        """Every vessel's thruster commands at once: ``commands`` (n, thrusters), in the thrusters' order and
        units, already inside each command range (not clamped or warned about here: the caller's job)."""
        self.state.ts[:, 0, :] = commands
        self.state.ts[:, 3, :] = 0.0

    def advance(self, n_steps: int, observers=None) -> None:
        """Advance every vessel ``n_steps`` steps: one compiled loop per group
        (:func:`usv_mujoco.physics.kernel.advance`, which releases the GIL), the groups shared out over
        :attr:`threads` threads; the vessels are independent, so every thread count gives the same trajectory,
        bit for bit.

        ``observers``: ``f(group) -> table`` of that group's compiled step observers (the (k, 2) address and
        context table of :func:`usv_mujoco.physics.callbacks.observer_table`), called by the group's loop after
        each of its steps (an observer of a group touches only that group's vessels).
        """
        threads = min(self.threads, len(self.groups))
        if threads <= 1:
            self._advance_groups(self.groups, n_steps, observers)
        elif parallel.available(threads):  # numba's threads: a hand-over of ~2 µs (physics/parallel.py)
            self._advance_parallel(n_steps, observers)
        else:
            if self._pool is None or self._pool_size != threads:
                if self._pool is not None:
                    self._pool.shutdown()
                self._pool, self._pool_size = ThreadPoolExecutor(threads, thread_name_prefix="fleet"), threads
            shares = [self.groups[k::threads] for k in range(threads)]
            jobs = [self._pool.submit(self._advance_groups, share, n_steps, observers) for share in shares]
            for job in jobs:  # every share finishes; the first failure (in the groups' order) is raised
                job.exception()
            for job in jobs:
                job.result()
        self.steps += n_steps

    def write_forces(self, groups) -> None:
        """The kernel's wrenches of every vessel of ``groups`` into their ``xfrc_applied`` (one step's forces, as
        the step loop computes them before its ``mj_step``: gusts and thrust lag advance by one step; the
        clocks too when :attr:`own_clocks`); for an outside stepper such as ``mujoco.rollout``."""
        self._batch_forces(groups)

    def _batch_forces(self, groups) -> None:
        """The kernel's wrenches of every vessel of ``groups`` into their xfrc_applied (one step's forces)."""
        self.state.refill(self.rngs, self.template.wind.gust_gain)
        for group in groups:
            a, b = group.start, group.stop
            if not self.own_clocks:
                self.state.clock[a:b] = group.data.time
            code = kernel.fleet_forces(
                self._laws, group.data.qpos, group.data.qvel, group.data.xfrc_applied, group.qadr, group.vadr,
                group.bodies, self.dt, *(x[a:b] for x in self.state.arrays()),
            )  # fmt: skip
            if code >= 0:
                raise UsvError(f"fleet vessel {a + code} diverged at t = {group.data.time:.3f} s (step {self.steps})")
            if self.own_clocks:
                self.state.clock[a:b] += self.dt

    def _state_of(self, group: FleetGroup) -> tuple[np.ndarray, ...]:
        """The group's rows of the kernel state's arrays (views, made once per group: the state's arrays are
        never replaced)."""
        views = self._state_views.get(id(group))
        if views is None:
            views = self._state_views[id(group)] = tuple(x[group.start : group.stop] for x in self.state.arrays())
        return views

    def _advance_groups(self, groups, n_steps: int, observers=None) -> None:
        gust_gain = self.template.wind.gust_gain
        for group in groups:
            arrays = self._state_of(group)
            m_addr, d_addr, qpos, qvel, xfrc, qadr, vadr, bodies, qacc = group.mujoco_arguments
            table = NO_OBSERVERS if observers is None else observers(group)
            done = 0
            while done < n_steps:
                self._before_call(group, gust_gain)
                k, code = kernel.advance(  # type: ignore[call-arg]  # a numba dispatcher
                    kernel.MJ_STEP_ADDRESS, n_steps - done, m_addr, d_addr, self.dt, self._laws, qpos, qvel, xfrc,
                    qadr, vadr, bodies, *arrays, qacc, table, *NO_FLOATS,
                )  # fmt: skip
                done += k
                if code == -4 or code >= 0:
                    raise self._failure(group, code, done)

    def _before_call(self, group: FleetGroup, gust_gain: float) -> None:
        """Before each compiled call of a group's loop: its vessels' gust deviates topped up, and their clocks at
        the group's time (unless they keep their own)."""
        if gust_gain > 0.0:
            self.state.refill(self.rngs, gust_gain, group.start, group.stop)
        if not self.own_clocks:
            self.state.clock[group.start : group.stop] = group.data.time

    def _failure(self, group: FleetGroup, code: int, done: int) -> UsvError:
        """The error of a group's loop that ended with ``code`` (-4: an observer failed; k >= 0: its vessel k
        diverged) after ``done`` steps of this advance."""
        a, b = group.start, group.stop
        if code == -4:
            return UsvError(f"a compiled step observer of fleet vessels {a}-{b - 1} failed")
        return UsvError(f"fleet vessel {a + code} diverged at t = {group.data.time:.3f} s (step {self.steps + done})")

    def _advance_parallel(self, n_steps: int, observers=None) -> None:
        """Every group ``n_steps`` steps in one compiled call on numba's threads
        (:func:`usv_mujoco.physics.parallel.advance_groups`); a group whose gust deviates run out is refilled
        and called again, as :meth:`_advance_groups` does; the first failure in the groups' order is raised."""
        gust_gain = self.template.wind.gust_gain
        groups = self.groups
        tables = self._group_tables
        if tables is None:
            rows = []
            for group in groups:
                m_addr, d_addr, qpos, qvel, xfrc, qadr, vadr, bodies, qacc = group.mujoco_arguments
                arrays = (qpos, qvel, xfrc, qadr, vadr, bodies, *self._state_of(group), qacc)
                rows.append(parallel.group_table(m_addr, d_addr, arrays, NO_OBSERVERS))
            tables = self._group_tables = np.stack(rows)
            self._observed = [NO_OBSERVERS] * len(groups)  # the observers table each group's row points at
        tables_in_use = [NO_OBSERVERS if observers is None else observers(group) for group in groups]
        for g, (table, observed) in enumerate(zip(tables, tables_in_use)):
            if self._observed[g] is not observed:  # the same table as last time (an environment's): as it is
                parallel.set_observers(table, observed)
                self._observed[g] = observed
        done = np.zeros(len(groups), dtype=np.int64)
        left = np.full(len(groups), n_steps, dtype=np.int64)
        out = np.zeros((len(groups), 2), dtype=np.int64)
        failed: dict[int, int] = {}
        todo: list[int] = list(range(len(groups)))
        while todo:
            for g in todo:
                self._before_call(groups[g], gust_gain)
            parallel.advance_groups(kernel.MJ_STEP_ADDRESS, left, self.dt, self._laws, tables, out, *NO_FLOATS)
            done += out[:, 0]
            codes = out[:, 1].tolist()
            todo = [g for g, code in enumerate(codes) if code == -2]  # its gust deviates ran out: refilled, again
            failed.update((g, code) for g, code in enumerate(codes) if code == -4 or code >= 0)
            left[:] = 0
            for g in todo:
                left[g] = n_steps - done[g]
        for g in sorted(failed):
            raise self._failure(groups[g], failed[g], int(done[g]))

    def planar_states(self) -> np.ndarray:
        """(n, 7) of x, y [m] world ENU, yaw [rad], body u, v [m/s], r [rad/s] and the body z axis' world up
        component of every base_link now."""
        out = np.empty((self.n, 7))
        for g in self.groups:
            planar_states(g.data.qpos, g.data.qvel, g.qadr, g.vadr, out[g.start : g.stop])
        return out

    def positions(self) -> np.ndarray:
        """(n, 3) base_link positions in the world now [m] (the free joints' positions)."""
        return np.concatenate([g.data.qpos[g.qadr[:, None] + np.arange(3)] for g in self.groups])
