"""The simulation loop: force models → ``xfrc_applied`` → ``mj_step``.

Each :meth:`Simulation.step`:
1. reads the state from ``qpos``/``qvel`` (base_link pose in world ENU; the
   free joint's linear velocity is world-axes at the body origin, its angular
   velocity body-axes), converts it to ν (velocity of the base_link origin,
   body FLU) and the CoM velocity ν_c;
2. evaluates buoyancy, damping, wind (with gusts), thrusters (each a
   body-frame wrench about the CoM) and solves the added-mass wrench exactly
   (:mod:`usv_mujoco.physics.forces.added_mass`);
3. writes their sum, rotated to world axes, into ``xfrc_applied`` of the hull
   (MuJoCo applies it at the CoM; it is overwritten every step);
4. calls ``mujoco.mj_step``.

A diverged state (non-finite, or absurd speeds) is found by the kernel before the next step's forces, and a
state MuJoCo had to reset by its time going back; :meth:`Simulation.check_divergence` diagnoses both (the
one place), naming the time, the step and the likely cause.

Steps 1-3 are one call of the compiled kernel :func:`usv_mujoco.physics.kernel.fleet_forces`
(the laws of :mod:`usv_mujoco.physics.forces` composed), which a fleet shares.

The simulation never imports the viewer. Randomness (gusts, wave phases)
comes from a generator seeded with ``Environment.seed``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import mujoco
import numpy as np

from usv_mujoco.description.load import load_vessel
from usv_mujoco.description.model import VesselModel
from usv_mujoco.errors import DivergenceError, UsvError
from usv_mujoco.physics import jit, kernel
from usv_mujoco.physics.callbacks import CompiledControl, observer_table
from usv_mujoco.physics.forces.added_mass import AddedMass
from usv_mujoco.physics.forces.buoyancy import buoyancy_law
from usv_mujoco.physics.forces.damping import damping_law
from usv_mujoco.physics.forces.thrusters import ThrusterBank
from usv_mujoco.physics.forces.waves import WaveField, calm_elevation, calm_law
from usv_mujoco.physics.forces.wind import wind_law
from usv_mujoco.physics.frames import (
    cross,
    euler_zyx_to_quat,
    quat_to_euler_zyx,
    quat_to_mat,
)
from usv_mujoco.physics.hydrostatics import Equilibrium, heave_natural_frequency, solve_equilibrium
from usv_mujoco.physics.kernel import FORCE_TERMS
from usv_mujoco.physics.sample import NO_PROBE
from usv_mujoco.physics.values import Environment, InitialState, Waves, Wind

__all__ = ["FORCE_TERMS", "Simulation", "State", "StepObserver", "wave_field_for"]

MIN_DT, MAX_DT = 1e-5, 0.05

#: MuJoCo's warnings for a NaN or |value| > 1e10 in qpos/qvel/qacc: it then resets the state (time included)
BAD_VALUE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)
#: the compiled closed loop's log rows when it logs nothing
NO_ROWS = np.zeros((0, 1))
#: no observer in the compiled loop
NO_OBSERVERS = np.zeros((0, 2), dtype=np.int64)
#: no control law in the compiled loop (its address 0): the commands are held
NO_LAW = CompiledControl(0, np.zeros(1, dtype=np.int64))


class CompiledController(Protocol):
    """What :meth:`Simulation.advance` needs from a controller that closes the loop (the Autopilot offers it).

    ``commands(t, x, y, yaw, u, v, r)`` gives the commands by thruster name from the planar state (the
    plain-Python loop); ``compiled_control(thrusters, t)`` the :class:`~usv_mujoco.physics.callbacks.CompiledControl`
    for one call of the compiled loop from time t [s], ``thrusters`` the indices by name; ``controls_ran(failed)``
    is told after that call whether its last period failed (it raises then).
    """

    def commands(
        self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float
    ) -> Mapping[str, float]: ...

    def compiled_control(self, thrusters: Mapping[str, int], t: float) -> CompiledControl: ...

    def controls_ran(self, failed: bool) -> None: ...


class SampleLog(Protocol):
    """Where :meth:`Simulation.advance` puts log samples (:class:`usv_mujoco.runs.log.StateLog`): ``append(sim)``
    takes one now; a compiled loop fills ``reserve(m)``'s rows itself, with the contents of the (at most two)
    ``probes`` arrays, and tells ``extend(w)`` how many it wrote."""

    probes: tuple[np.ndarray, np.ndarray]

    def append(self, sim: Simulation) -> None: ...

    def reserve(self, m: int) -> np.ndarray: ...

    def extend(self, m: int) -> None: ...


class StepObserver(Protocol):
    """What records every step of :meth:`Simulation.advance` (the sensors, a task's scoring): ``after_step(sim)``
    after each step of a Python loop; ``compiled_observer(sim, n)`` its compiled form
    (:class:`~usv_mujoco.physics.callbacks.CompiledControl` of an observer) for a call of at most ``n`` steps of
    the compiled loop, and ``collect(sim)`` when that call returns (what the compiled form recorded)."""

    def after_step(self, sim: Simulation) -> None: ...

    def compiled_observer(self, sim: Simulation, n_steps: int) -> CompiledControl: ...

    def collect(self, sim: Simulation) -> None: ...


@dataclass
class State:
    """Readout of the vessel state (copies).

    Attributes:
        t: time [s]; position: base_link origin, world ENU [m];
        euler: (roll, pitch, yaw) ZYX [rad]; nu: [u, v, w, p, q, r] of the
        base_link origin in body FLU [m/s, rad/s].
    """

    t: float
    position: np.ndarray
    euler: tuple[float, float, float]
    nu: np.ndarray
    rotation: np.ndarray = field(repr=False)


class Simulation:
    """A vessel in an environment, stepped by MuJoCo with the hydrodynamic force models."""

    def __init__(
        self,
        vessel: str | Path | VesselModel = "wamv",
        environment: Environment | None = None,
        dt: float | None = None,
        full_submersion: bool | None = None,
        initial: InitialState | None = None,
        packages: Mapping[str, Path] | None = None,
        xacro_args: Mapping[str, str] | None = None,
    ) -> None:
        """Args:
        vessel: built-in name, description/MJCF path, or a loaded VesselModel.
        environment: wind, waves, current and seed.
        dt: time step [s] (default: the model's).
        full_submersion: deprecated: the buoyancy parameters' ``full_submersion`` says it (the vessel's
            ``params.buoyancy``; a scenario's ``vessel.full_submersion`` sets it).
        initial: initial state (default: at rest at hydrostatic equilibrium).
        packages / xacro_args: for descriptions converted on the fly.
        """
        #: ``"compiled"`` (numba) or ``"python"`` (the same kernel uncompiled: numba missing or disabled)
        self.backend = "compiled" if jit.ENABLED else "python"
        #: seconds spent compiling/loading the kernel in this constructor (first Simulation of a process)
        self.compile_time = kernel.ensure_compiled()
        self.vessel = vessel if isinstance(vessel, VesselModel) else load_vessel(vessel, packages, xacro_args)
        if full_submersion is not None:
            import warnings

            warnings.warn("Simulation(full_submersion=...) is now the buoyancy parameters' full_submersion "
                          "(vessel.with_full_submersion(...))", DeprecationWarning, stacklevel=2)  # fmt: skip
            self.vessel = self.vessel.with_full_submersion(full_submersion)
        self.model = self.vessel.model
        if dt is not None:
            if not isinstance(dt, (int, float)) or not math.isfinite(dt) or not MIN_DT <= dt <= MAX_DT:
                raise UsvError(f"dt must be in [{MIN_DT:g}, {MAX_DT:g}] s, got {dt!r}")
            self.model.opt.timestep = float(dt)
        self.data = mujoco.MjData(self.model)
        self._bad_value_warnings = tuple(self.data.warning[int(w)] for w in BAD_VALUE_WARNINGS)
        self._observer_cache: tuple[list[CompiledControl], np.ndarray] | None = None  # _observer_table
        self.params = self.vessel.params
        self.environment = environment or Environment()
        self.initial = initial or InitialState()
        self.body = self.vessel.body_id
        self.com = self.vessel.com
        self.mass = self.vessel.mass
        self.gravity_world = self.model.opt.gravity.copy()
        # state shared with the compiled kernel (leading axis: one vessel)
        self._ks = kernel.KernelState(1, len(self.params.thrusters))
        self.thrusters = ThrusterBank(self.params.thrusters, state=self._ks.ts[0])
        self.added_mass = AddedMass(self.mass, self.vessel.inertia_com, self.params.hydrodynamics.added_mass)
        self.equilibrium: Equilibrium = solve_equilibrium(
            self.params.buoyancy, self.mass, self.com, self.vessel.gravity
        )
        self.wrenches = {name: self._ks.terms[0, i] for i, name in enumerate(FORCE_TERMS)}
        self.total_wrench = self._ks.total[0]
        self.acceleration = self._ks.acc[0]
        self.wind_world = self._ks.wind[0]
        self.steps = 0
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        self._qacc = self.data.qacc
        self._xfrc = self.data.xfrc_applied
        joint = int(self.model.body_jntadr[self.body])
        #: index of the hull's free joint in ``data.qpos`` (7 entries: position, quaternion)
        self.qpos_address = int(self.model.jnt_qposadr[joint])
        #: index of the hull's free joint in ``data.qvel`` (6 entries: world linear, body angular velocity)
        self.qvel_address = int(self.model.jnt_dofadr[joint])
        self._qadr = np.array([self.qpos_address], dtype=np.int64)
        self._vadr = np.array([self.qvel_address], dtype=np.int64)
        self._bodies = np.array([self.body], dtype=np.int64)
        # the floating objects' rows (constants and state, reset with the simulation), meshes and waypoints
        self._floats0, self._triangles, self._waypoints = self.vessel.floating or kernel.no_floats()
        self._floats = self._floats0.copy()
        self.reset()

    # ----------------------------------------------------------------- setup
    #: whether the kernel's own compiled loop steps this simulation (:meth:`advance`; numba and MuJoCo's C
    #: library found), which the step loop's compiled drivers need (:mod:`usv_mujoco.runs.loop`)
    compiled_loop = kernel.HAVE_LOOP

    @property
    def dt(self) -> float:
        return float(self.model.opt.timestep)

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def full_submersion(self) -> bool:
        """Whether a buoyancy slice may sink to 2R (the buoyancy parameters' option)."""
        return self.params.buoyancy.full_submersion

    def set_environment(self, environment: Environment) -> None:
        """Replace wind/waves/current (e.g. from a viewer); keeps the time and state.

        The random streams are re-seeded from ``environment.seed``; new waves ramp up
        from now (their start-up ramp starts at the current time).
        """
        self.environment = environment
        self._setup_environment()

    def _setup_environment(self) -> None:
        env = self.environment
        self.waves = wave_field_for(env.waves, env.seed, start_time=float(self.data.time))
        _, gust_rng = np.random.default_rng(env.seed).spawn(2)
        self.elevation = self.waves.elevation if self.waves is not None else calm_elevation
        wind = env.wind or Wind()
        self.wind = wind
        #: generator of the gust deviates (spawned from the seed)
        self.gust_rng = gust_rng
        self.current_world = np.array(env.current.velocity_world() if env.current is not None else (0.0, 0.0, 0.0))
        self._ks.restart_gusts()
        #: (1,) :data:`usv_mujoco.physics.kernel.VESSEL_LAW` record: every law's parameters in this environment
        self.laws = kernel.vessel_law(
            self.mass,
            self.com,
            self.gravity_world,
            self.current_world,
            buoyancy_law(self.params.buoyancy),
            self.waves.law if self.waves is not None else calm_law(),
            damping_law(self.params.hydrodynamics),
            wind_law(self.params.wind, wind),
            self.added_mass.law,
            self.thrusters.law,
        )
        self._laws = jit.buffer(self.laws)
        self._dt = float(self.model.opt.timestep)
        kernel.still_wind_into(self._laws, self.wind_world)  # the wind before the first step: the mean

    def reset(self, initial: InitialState | None = None) -> None:
        """Back to t = 0 at ``initial`` (default: the constructor's, at hydrostatic equilibrium)."""
        if initial is not None:
            self.initial = initial
        init = self.initial
        mujoco.mj_resetData(self.model, self.data)
        z = self.equilibrium.z if init.z is None else init.z
        pitch = self.equilibrium.pitch if init.pitch is None else init.pitch
        self.data.qpos[0:3] = (init.x, init.y, z)
        quat = euler_zyx_to_quat(init.roll, pitch, init.yaw)
        self.data.qpos[3:7] = quat
        rot = quat_to_mat(quat)
        self.data.qvel[0:3] = rot @ np.array([init.speed, 0.0, 0.0])
        self.data.qvel[3:6] = 0.0
        self.thrusters.reset()
        self._floats[:] = self._floats0
        self._setup_environment()
        self.steps = 0
        for w in self.wrenches.values():
            w[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def stability_hint(self) -> tuple[float, float]:
        """(heave natural period [s], largest advisable dt [s]) from the hydrostatics."""
        omega = heave_natural_frequency(self.equilibrium, self.mass, self.params.hydrodynamics.z_dot_w)
        period = 2 * math.pi / omega
        return period, period / 50.0

    # ------------------------------------------------------------- readouts
    def state(self) -> State:
        q = self.data.qpos
        rot = quat_to_mat(q[3:7])
        nu = np.empty(6)
        nu[0:3] = rot.T @ self.data.qvel[0:3]
        nu[3:6] = self.data.qvel[3:6]
        return State(
            t=self.time,
            position=q[0:3].copy(),
            euler=quat_to_euler_zyx(q[3:7]),
            nu=nu,
            rotation=rot,
        )

    def planar_state(self) -> tuple[float, float, float, float, float, float, float]:
        """(t, x, y, yaw, u, v, r) of base_link: world ENU position [m], ZYX yaw [rad], body
        velocities [m/s, rad/s]; the controllers' input (:func:`usv_mujoco.physics.kernel.planar_state_of`)."""
        x, y, yaw, u, v, r, _ = kernel.planar_state_of(self._qpos, self._qvel, self.qpos_address, self.qvel_address)
        return float(self.data.time), float(x), float(y), float(yaw), float(u), float(v), float(r)

    def surge_speed(self) -> float:
        """u: forward speed of the base_link origin [m/s]."""
        return float(self.state().nu[0])

    def heading(self) -> float:
        """Yaw ψ [rad], ENU counter-clockwise from +x."""
        return self.state().euler[2]

    def com_velocity(self) -> np.ndarray:
        """ν_c = [v_CoM, ω] in body axes."""
        s = self.state()
        out = s.nu.copy()
        out[0:3] += cross(*s.nu[3:6], *self.com)
        return out

    # ----------------------------------------------------------------- step
    def _forces(self) -> int:
        """One call of the kernel: every law at the current state into the wrenches and ``xfrc_applied``.

        Advances the gust and the thrust lag by one time step (as a step does); returns -1, or 0 when
        the state read has diverged.
        """
        self._ks.refill((self.gust_rng,), self.wind.gust_gain)
        self._ks.clock[0] = self.data.time
        bad = kernel.fleet_forces(
            self._laws, self._qpos, self._qvel, self._xfrc, self._qadr, self._vadr, self._bodies, self._dt,
            *self._ks.arrays(),
        )  # fmt: skip
        if bad < 0 and len(self._floats):
            kernel.world_forces(self._floats, self._triangles, self._waypoints, self._laws, self._qpos, self._qvel,
                                self._xfrc, self.data.time, self._dt)  # fmt: skip
        return bad

    def compute_forces(self) -> np.ndarray:
        """Evaluate every force law at the current state (gust and thrust lag advance one step, as in a step).

        Fills :attr:`wrenches`, :attr:`total_wrench` and ``xfrc_applied``; returns the total body wrench
        about the CoM [N, N m]. Raises DivergenceError for a diverged state.
        """
        if self._forces() >= 0:
            self.check_divergence()
        return self.total_wrench.copy()

    def step(self, commands: Mapping[str, float] | None = None, angles: Mapping[str, float] | None = None) -> None:
        """Advance one time step with thruster ``commands`` and engine ``angles`` [rad] by name (kept until changed).

        Commands are in the thruster's units (VRX 1: [-maxCmd, maxCmd]; VRX 2: newtons); a value out of
        range is clamped, with one UsvWarning per thruster.
        """
        if commands or angles:
            self.thrusters.set_commands(commands, angles)
        if self._forces() >= 0:  # the state reached by the previous step diverged
            self.check_divergence()
        t_before = self.data.time
        mujoco.mj_step(self.model, self.data)
        self.steps += 1
        if self.data.time <= t_before:  # MuJoCo met a non-finite or huge value and reset the state (its time too)
            self.check_divergence()

    def advance(self, n_steps: int, control: CompiledController | None = None, control_every: int = 1,
                log: SampleLog | None = None, log_every: int = 1, log_phase: int = 0,
                autopilot: CompiledController | None = None,
                observers: Sequence[StepObserver] = ()) -> None:  # fmt: skip
        """``n_steps`` steps with the current commands/angles, or driven by ``control``.

        Same trajectory as calling :meth:`step` ``n_steps`` times; compiled, the loop
        (force kernel + MuJoCo's C ``mj_step``) runs in machine code.

        With a ``control`` (:class:`CompiledController`, e.g. the
        :class:`~usv_mujoco.controllers.autopilot.Autopilot`) the loop is closed: before the steps 0,
        ``control_every``, 2 ``control_every`` … of this call the controller reads the planar state
        (:meth:`planar_state`) and sets its thrusters' commands, its setpoints as they are at the call;
        compiled, its compiled law runs inside the loop (the same trajectory as calling its ``commands`` and
        :meth:`step`). ``autopilot`` is the former name of ``control`` (deprecated).

        With a ``log`` (:class:`SampleLog`, e.g. :class:`usv_mujoco.runs.log.StateLog`) a sample is appended
        after each step s = 1 … ``n_steps`` of this call with (``log_phase`` + s) % ``log_every`` == 0: the
        same samples as ``log.append(sim)`` after those steps (compiled, written by the loop itself).

        ``observers`` (:class:`StepObserver`: the sensors, a task's scoring) record what every step did, in
        order, before its log sample: compiled, each one's compiled form runs inside the loop and is told how
        many steps ran when the call returns (``collect``); else its ``after_step(sim)`` after every step.
        """
        if autopilot is not None:
            import warnings

            warnings.warn("Simulation.advance(autopilot=...) is now advance(control=...)", DeprecationWarning,
                          stacklevel=2)  # fmt: skip
            control = autopilot if control is None else control
        if log is not None and (isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1):
            raise UsvError(f"advance: log_every must be an integer >= 1 (steps), got {log_every!r}")
        if control is not None or observers:
            self._advance_controlled(n_steps, control, control_every, log, log_every, log_phase, tuple(observers))
            return
        if log is not None:  # open loop: compiled between the samples
            s = 0
            while s < n_steps:
                k = min(n_steps - s, log_every - (log_phase + s) % log_every)
                self.advance(k)
                s += k
                if (log_phase + s) % log_every == 0:
                    log.append(self)
            return
        if not kernel.HAVE_LOOP:
            for _ in range(n_steps):
                self.step()
            return
        done = 0
        while done < n_steps:
            self._ks.refill((self.gust_rng,), self.wind.gust_gain)
            t_before = self._ks.clock[0] = self.data.time
            k, code = kernel.advance(  # type: ignore[call-arg]  # a numba dispatcher
                kernel.MJ_STEP_ADDRESS, n_steps - done, self.model._address, self.data._address, self._dt,
                self._laws, self._qpos, self._qvel, self._xfrc, self._qadr, self._vadr, self._bodies,
                *self._ks.arrays(), self._qacc, NO_OBSERVERS, self._floats, self._triangles, self._waypoints,
            )  # fmt: skip
            done += k
            self.steps += k
            if code >= 0 or self.data.time <= t_before:  # diverged, or MuJoCo reset the state (see step)
                self.check_divergence()

    def _advance_controlled(self, n_steps: int, control: CompiledController | None, control_every: int,
                            log: SampleLog | None, log_every: int, log_phase: int,
                            observers: tuple[StepObserver, ...] = ()) -> None:  # fmt: skip
        names = ("commands", "compiled_control", "controls_ran")
        if control is not None and not all(callable(getattr(control, name, None)) for name in names):
            raise UsvError(f"advance: control must be a controller (commands, compiled_control, controls_ran), "
                           f"got {type(control).__name__}")  # fmt: skip
        if isinstance(control_every, bool) or not isinstance(control_every, int) or control_every < 1:
            raise UsvError(f"advance: control_every must be an integer >= 1 (steps), got {control_every!r}")
        if not kernel.HAVE_LOOP:
            for s in range(n_steps):
                if control is not None and s % control_every == 0:
                    self.thrusters.set_commands(control.commands(*self.planar_state()), None)
                self.step()
                for o in observers:
                    o.after_step(self)
                if log is not None and (log_phase + s + 1) % log_every == 0:
                    log.append(self)
            return
        law = control.compiled_control(self.thrusters.index, self.time) if control is not None else NO_LAW
        compiled = [o.compiled_observer(self, n_steps) for o in observers]
        table = self._observer_table(compiled)
        if log is not None:
            rows = log.reserve((log_phase + n_steps) // log_every - log_phase // log_every)
            probes = log.probes
        else:
            rows, log_every, probes = NO_ROWS, 0, (NO_PROBE, NO_PROBE)
        context = law.context_address
        done = written = 0
        while done < n_steps:
            if self._ks.nidx[0] >= kernel.NORMAL_BATCH:
                self._ks.refill((self.gust_rng,), self.wind.gust_gain)
            t_before = self._ks.clock[0] = self.data.time
            k, code, w = kernel.advance_controlled(  # type: ignore[call-arg]  # a numba dispatcher
                kernel.MJ_STEP_ADDRESS, n_steps - done, control_every, done % control_every, self.model._address,
                self.data._address, self._dt, self._laws, self._qpos, self._qvel, self._xfrc, self._qadr,
                self._vadr, self._bodies, *self._ks.arrays(), law.address, context, rows[written:], log_every,
                log_phase + done, *probes, self._qacc, table, self._floats, self._triangles, self._waypoints,
            )  # fmt: skip
            done += k
            written += w
            self.steps += k
            if log is not None:
                log.extend(w)
            if code == -3:
                control.controls_ran(failed=True)  # type: ignore[union-attr]  # raises: the law failed
            if code == -4 or code >= 0 or self.data.time <= t_before:
                for o in observers:
                    o.collect(self)  # what the observers recorded up to the step that ended the call
                if code == -4:
                    raise UsvError("a compiled step observer failed")  # each reports its own failure first
                self.check_divergence()  # diverged, or MuJoCo reset the state (see step)
        for o in observers:
            o.collect(self)
        if n_steps > 0 and control is not None:
            control.controls_ran(failed=False)

    def _observer_table(self, compiled: list[CompiledControl]) -> np.ndarray:
        """:func:`observer_table` of ``compiled``, kept while the observers are the same objects (a task asks
        every control period: the same sensors' and scoring's forms, whose contexts are fixed arrays)."""
        cached = self._observer_cache
        if cached is None or len(cached[0]) != len(compiled) or any(a is not b for a, b in zip(cached[0], compiled)):
            cached = self._observer_cache = (compiled, observer_table(compiled))
        return cached[1]

    def check_divergence(self) -> None:
        """Raise DivergenceError if the state is non-finite or absurd, or MuJoCo had to reset it."""
        if any(w.number for w in self._bad_value_warnings):
            kinds = zip(("position", "velocity", "acceleration"), self._bad_value_warnings)
            names = ", ".join(name for name, w in kinds if w.number)
            raise DivergenceError(
                f"simulation diverged at t = {self.steps * self.dt:.3f} s (step {self.steps}): MuJoCo found a "
                f"non-finite or huge {names} and reset the state; likely cause: forces out of range (huge "
                "commands, waves or wind, or a model with tiny mass/inertia)"
            )
        qvel = self.data.qvel
        if not kernel.diverged(self.data.qpos, qvel, self.qpos_address, self.qvel_address):
            return
        lin, ang = kernel.speeds(qvel, self.qvel_address)
        period, dt_hint = self.stability_hint()
        finite = bool(np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(qvel)))
        what = "absurd velocity" if finite else "non-finite state"
        cause = (
            f"time step {self.dt:g} s is too large for the heave period {period:.2f} s (try --dt {dt_hint:.4f})"
            if self.dt > dt_hint
            else "forces out of range (huge commands, waves or wind, or a model with tiny mass/inertia)"
        )
        raise DivergenceError(
            f"simulation diverged at t = {self.time:.3f} s (step {self.steps}): {what} "
            f"(|v| = {lin:.3g} m/s, |ω| = {ang:.3g} rad/s); likely cause: {cause}"
        )


def wave_field_for(waves: Waves | None, seed: int, start_time: float = 0.0) -> WaveField | None:
    """The wave field of a Simulation with this seed (the one place its generator is derived)."""
    if waves is None or waves.gain <= 0:
        return None
    wave_rng, _ = np.random.default_rng(seed).spawn(2)
    return WaveField(waves, wave_rng, start_time)
