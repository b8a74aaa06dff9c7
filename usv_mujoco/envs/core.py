"""N vessel episodes on one fleet: the engine under the single and the vectorised Gymnasium environments.

:class:`EpisodeBatch` owns a :class:`usv_mujoco.physics.fleet.Fleet` of N vessels at
the same spot (contacts off: hulls pass through each other) with a clock per
vessel, so each vessel's episode starts its water and wind at its own
t = 0 whenever it is reset. The single environment is a batch of one, the
vector environment a batch of N: the same compiled calls, hence the same
trajectory bit for bit for the same seeds.

A control step: the actions (N, thrusters) in [-1, 1] become commands
(a ≥ 0: a × the command range's maximum; a < 0: |a| × its minimum, so 0 is
no thrust for the asymmetric newton ranges of VRX 2 too), then
``control_every`` physics steps follow, one compiled call each, with the
task's running sums updated after every physics step (VRX scores every
physics step). Units SI, world ENU, body FLU, angles in radians.

Tasks (:class:`TaskDefinition`):

- ``station-keeping``: reward per control step −Σ(pose errors of its running
  physics steps) / (running samples of the whole task): an episode that runs
  to the end returns exactly −(the VRX score) (to floating-point summation);
- ``wayfinding``: the score S (mean over waypoints of each one's minimum
  pose error so far) is kept from the first running sample; reward −(S_now −
  S_before), with S_before = 0 before running: the return is −S at the end,
  −(the VRX score) again;
- ``speed-tracking``: the seed's experiment (surge-speed setpoint steps of
  the ``speed-steps`` scenario); reward −|u − u_setpoint| × control period:
  the return is −(integral of the absolute speed error) [m];
- ``follow-path``: VRX's course of the run (its gates and obstacles as
  buoys the hull can hit), scored every physics step by VRX's rule with its
  collisions (:mod:`usv_mujoco.envs.path_episodes`); reward +(the score's
  change): the return is the VRX score (higher is better). The observation
  holds the lidar: the nearest buoy in each azimuth sector.

A VRX task's episode starts at its running phase by default (``start="running"``: every step is
scored, the episode is the 300 s of running); ``start="initial"`` runs VRX's whole life cycle, whose
10 s initial and 10 s ready phases are not scored (reward 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from usv_mujoco.envs.episode_kernel import (  # a step used to import them: 0.6 µs each time
    commands_into,
    control_step_end,
    episode_step,
    observations_into,
    setpoints_into,
)
from usv_mujoco.errors import UsvError
from usv_mujoco.physics import kernel
from usv_mujoco.runs.loop import drive

__all__ = ["ARENA_RADIUS", "CAPSIZE_UP", "MAX_SECTORS", "STARTS", "EnvConfig", "EpisodeBatch", "TASKS"]

TASKS = ("station-keeping", "wayfinding", "speed-tracking", "follow-path")
#: largest control period [s] and episode length [s] of an environment (a day: beyond it the episode's
#: per-step arrays outgrow the memory, and a step of 1e9 s never returns)
MAX_CONTROL_PERIOD, MAX_EPISODE_LENGTH = 60.0, 86400.0

#: the most lidar sectors a follow-the-path observation may have
MAX_SECTORS = 360
#: where an episode starts in a VRX task's life cycle (:class:`EnvConfig`'s ``start``)
STARTS = ("running", "initial")
#: an episode ends (terminated) when the vessel is farther than this from its start [m]
ARENA_RADIUS = 250.0
#: ... or capsized: the body z axis' world up component below this (60° of heel or trim)
CAPSIZE_UP = 0.5
#: observation bounds: distances [m], speeds [m/s], yaw rate [rad/s], pose errors [m + rad]
DISTANCE_BOUND, SPEED_BOUND, RATE_BOUND, ERROR_BOUND = 2.0 * ARENA_RADIUS, 10.0, 5.0, 4.0 * ARENA_RADIUS


@dataclass(frozen=True)
class EnvConfig:
    """What ``gymnasium.make`` options choose (README "Gymnasium environments").

    Attributes:
        task: one of :data:`TASKS`.
        model: vessel (built-in name, description or MJCF path); None: the task's (the built-in WAM-V).
        run: VRX 2023 run 0–5 (conditions and goals; speed tracking: the conditions only), or None for
            the task's own calm environment (speed tracking's default).
        control_period: seconds between actions [s] (a whole number of physics steps, at least one).
        episode_length: seconds after which an episode is truncated [s]; None: the task's own length.
        head_error: VRX's heading term in the pose error (its default) or distance only.
        start_noise: (radius [m], heading [rad]): each reset moves the start uniformly within the radius
            and turns it by up to ± the heading, drawn from the environment's ``np_random``.
        xacro_args: xacro arguments of a ``model`` given as a description (VRX 2's
            ``{"thruster_config": "X"}`` gives the X layout of 4 angled thrusters).
        observation: ``"truth"`` (the true state) or ``"sensors"`` (the GPS/IMU estimate of the vessel's
            noisy IMU and GPS: :mod:`usv_mujoco.envs.sensing`); rewards are always scored on the truth.
        start: where a VRX task's episode starts in its life cycle: ``"running"`` (the default: the
            first physics step is scored, the episode lasts the 300 s of running) or ``"initial"`` (VRX's
            whole cycle: 10 s initial and 10 s ready, rewarded 0, then the 300 s of running). Speed
            tracking has no life cycle: either value gives the same episode.
        threads: threads that step the vessels (:class:`usv_mujoco.physics.fleet.Fleet`); None: the core count.
            Every count gives the same episodes, bit for bit.
        lidar_sectors: follow the path: the azimuth sectors of the observation's lidar part (each the nearest
            hit's horizontal distance [m] in its sector, the lidar's maximum range when none).
        lidar_samples: follow the path: the lidar's samples per beam over its azimuths (None: the
            description's, VRX's 1875); fewer: a coarser observation, fewer rays to cast.
    """

    task: str = "station-keeping"
    model: str | None = None
    run: int | None = 0
    control_period: float = 0.1
    episode_length: float | None = None
    head_error: bool = True
    start_noise: tuple[float, float] = (1.0, math.radians(10.0))
    observation: str = "truth"
    xacro_args: tuple[tuple[str, str], ...] | dict = ()
    start: str = "running"
    threads: int | None = None
    lidar_sectors: int = 36
    lidar_samples: int | None = None

    def __post_init__(self) -> None:
        args = self.xacro_args.items() if isinstance(self.xacro_args, dict) else self.xacro_args
        try:
            object.__setattr__(self, "xacro_args", tuple((str(k), str(v)) for k, v in args))
        except (TypeError, ValueError):
            raise UsvError(f"xacro_args must be a dict of name: value, got {self.xacro_args!r}") from None
        if self.observation not in ("truth", "sensors"):
            raise UsvError(f"observation must be 'truth' or 'sensors', got {self.observation!r}")
        if self.start not in STARTS:
            raise UsvError(f"start must be one of {', '.join(map(repr, STARTS))}, got {self.start!r}")
        if self.task not in TASKS:
            raise UsvError(f"task must be one of {', '.join(TASKS)}, got {self.task!r}")
        if self.run is not None and (isinstance(self.run, bool) or self.run not in range(6)):
            raise UsvError(f"run must be a VRX 2023 run 0-5 or None, got {self.run!r}")
        if self.run is None and self.task != "speed-tracking":
            raise UsvError(f"{self.task} needs a VRX run 0-5 (its goals), got None")
        for name, value, high in (("control_period", self.control_period, MAX_CONTROL_PERIOD),
                                  ("episode_length", self.episode_length, MAX_EPISODE_LENGTH)):  # fmt: skip
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                      or not 0 < value <= high):  # fmt: skip
                raise UsvError(f"{name} must be a number of seconds in (0, {high:g}], got {value!r}")
        from usv_mujoco.physics.fleet import MAX_THREADS

        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int)
                                         or not 1 <= self.threads <= MAX_THREADS):  # fmt: skip
            raise UsvError(f"threads must be an integer in [1, {MAX_THREADS}] or None (the core count), got "
                           f"{self.threads!r}")  # fmt: skip
        if isinstance(self.lidar_sectors, bool) or not isinstance(self.lidar_sectors, int) \
                or not 1 <= self.lidar_sectors <= MAX_SECTORS:  # fmt: skip
            raise UsvError(f"lidar_sectors must be an integer in [1, {MAX_SECTORS}], got {self.lidar_sectors!r}")
        if self.lidar_samples is not None and (isinstance(self.lidar_samples, bool)
                                               or not isinstance(self.lidar_samples, int)
                                               or not 1 <= self.lidar_samples <= 10_000):  # fmt: skip
            raise UsvError(f"lidar_samples must be an integer in [1, 10000] or None, got {self.lidar_samples!r}")
        if not isinstance(self.head_error, bool):  # "yes" is truthy: it would have been taken as True
            raise UsvError(f"head_error must be True or False, got {self.head_error!r}")
        noise = tuple(self.start_noise) if isinstance(self.start_noise, (tuple, list)) else ()
        if len(noise) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in noise) \
                or not (0 <= noise[0] <= ARENA_RADIUS and 0 <= noise[1] <= math.pi):  # fmt: skip
            raise UsvError(f"start_noise must be (radius in [0, {ARENA_RADIUS:g}] m, heading in [0, pi] rad), got "
                           f"{self.start_noise!r}")  # fmt: skip


class FleetSteps:
    """A fleet as the step loop steps it (:class:`usv_mujoco.runs.loop.Steppable`): one physics step of every
    vessel per :meth:`step` (a diverged vessel raises there)."""

    def __init__(self, fleet) -> None:
        self.fleet = fleet
        #: the episodes' driver may run a control step in the groups' compiled loops
        self.compiled_loop = kernel.HAVE_LOOP

    @property
    def time(self) -> float:
        return self.fleet.time

    @property
    def dt(self) -> float:
        return self.fleet.dt

    def step(self) -> None:
        self.fleet.advance(1)

    def check_divergence(self) -> None:
        """Nothing: :meth:`step` has checked every vessel."""


class TaskDefinition:
    """The task's fixed data: scenario (vessel, environment, start), goals, clock or setpoints, length."""

    def __init__(self, config: EnvConfig) -> None:
        from usv_mujoco.runs.scenario import builtin_scenario

        self.kind = config.task
        self.goals: tuple[tuple[float, float, float], ...] = ()
        self.clock = None
        self.course = None  # follow the path: the run's course, VRX's points, bonus and penalty
        from usv_mujoco.sensors.geodesy import VRX_ORIGIN

        self.origin = VRX_ORIGIN  # the geodetic origin of world ENU (the GPS's latitude/longitude)
        if self.kind == "speed-tracking":
            scenario = builtin_scenario("speed-steps")
            if config.model is not None:
                from usv_mujoco.runs.scenario import VesselSpec

                scenario = replace(scenario, vessel=VesselSpec(model=config.model))
            if config.run is not None:
                from usv_mujoco.tasks.scoring import competition_environment

                scenario = replace(scenario, environment=competition_environment("station-keeping", config.run))
            self.setpoints = tuple((s.t, s.speed) for s in scenario.drive.steps if s.speed is not None)
            if not self.setpoints:
                raise UsvError("the speed-steps scenario has no speed setpoints")
            self.length = scenario.duration
        else:
            from usv_mujoco.tasks.task import load_task

            spec = load_task(self.kind)
            assert config.run is not None  # EnvConfig requires a run for a VRX task
            scenario = spec.run_scenario(config.run, config.model)
            self.goals = spec.goals_enu(config.run)
            self.course = spec.course(config.run)
            self.points, self.bonus, self.penalty = spec.points, spec.bonus, spec.penalty
            # start="running": the life cycle without its unscored initial and ready phases
            self.clock = spec.clock if config.start == "initial" else replace(spec.clock, initial=0.0, ready=0.0)
            self.origin = spec.origin
            self.length = self.clock.end
        self.scenario = scenario
        self.initial = scenario.initial


class EpisodeBatch:
    """N independent episodes of one task on one fleet (module docstring)."""

    def __init__(self, config: EnvConfig, n: int) -> None:
        from usv_mujoco.description.load import load_vessel
        from usv_mujoco.physics.fleet import Fleet

        self.config = config
        self.task = TaskDefinition(config)
        sc = self.task.scenario
        vessel = load_vessel(
            sc.vessel.model, sc.vessel.package_paths, {**dict(sc.vessel.args), **dict(config.xacro_args)} or None
        )
        scenery, self._lidar = None, None
        watched: tuple[str, ...] = ()
        if self.task.course is not None:  # the course's buoys for every vessel, the hull geoms touching them, the lidar
            from usv_mujoco.envs.path_episodes import fleet_scenery, watched_geoms
            from usv_mujoco.sensors.lidar import lidar_spec

            scenery, watched = fleet_scenery(sc.objects), watched_geoms(vessel)
            self._lidar = lidar_spec(vessel.params.sensors)
            if config.lidar_samples is not None:
                self._lidar = replace(self._lidar, samples=config.lidar_samples)
        self.fleet = Fleet(n, vessel, sc.environment, spacing=0.0, threads=config.threads, scenery=scenery,
                           watched=watched)  # fmt: skip
        self.fleet.own_clocks = True
        self._stepper = FleetSteps(self.fleet)
        self._active = np.ones(n, dtype=bool)
        self.n, self.dt = n, self.fleet.dt
        self.control_every = max(1, int(round(config.control_period / self.dt)))
        self.control_period = self.control_every * self.dt
        length = self.task.length if config.episode_length is None else config.episode_length
        self.max_steps = max(1, int(round(length / self.dt)))  # physics steps before truncation
        self.task_steps = int(round(self.task.length / self.dt))  # physics steps to the task's end
        thrusters = vessel.params.thrusters
        self.thruster_names = tuple(t.name for t in thrusters)
        ranges = np.array([t.mapping.command_range for t in thrusters], dtype=float)
        self.command_low, self.command_high = ranges[:, 0], ranges[:, 1]
        self._all_active = np.ones(n, dtype=bool)  # read only: every vessel steps (a step without ``active``)
        self._resets = 0  # vessel resets so far, and the last setpoints with the (fleet steps, resets) they are of
        self._setpoint: tuple[tuple[int, int], np.ndarray] | None = None
        self._states_table()
        self.steps = np.zeros(n, dtype=np.int64)
        self.start_poses = np.zeros((n, 3))
        self.commands = np.zeros((n, len(thrusters)))
        self.score = np.zeros(n)  # the task's score so far (speed tracking: the integral of |error|)
        self.sums = np.zeros(n)  # station keeping: sum of running pose errors
        self.samples = np.zeros(n, dtype=np.int64)
        self.minima = np.full((n, max(1, len(self.task.goals))), np.inf)
        self.state = self.fleet.planar_states()
        self.sensors = None
        if config.observation == "sensors":
            from usv_mujoco.envs.sensing import VesselSensors

            self.sensors = [VesselSensors(self.fleet, i) for i in range(n)]
        self._bookkeeping()
        self._bounds: tuple[np.ndarray, np.ndarray] | None = None  # the observations' (low, high), once

    def _states_table(self) -> None:
        """Task state of each physics step count, from the clock each vessel accumulates (0 + dt + dt ...)."""
        clock = self.task.clock
        steps = max(self.task_steps, int(round((self.config.episode_length or 0.0) / self.dt))) + 2
        t, running = 0.0, np.zeros(steps, dtype=bool)
        names = []
        for s in range(steps):
            if s:
                t += self.dt
            state = clock.state(t) if clock is not None else "running"
            names.append(state)
            running[s] = state == "running"
        self.running_at, self.state_names = running, names
        self.samples_total = int(running.sum()) if clock is not None else 0

    def _bookkeeping(self) -> None:
        """The arrays of the compiled per-step bookkeeping (usv_mujoco/envs/episode_kernel.py) and each fleet
        group's observer of it (their contexts point into these arrays, updated in place from here on)."""
        from usv_mujoco.envs.episode_kernel import (
            KIND_PATH,
            KIND_SPEED,
            KIND_STATION,
            KIND_WAYFINDING,
            episode_context,
        )

        kind = {"station-keeping": KIND_STATION, "wayfinding": KIND_WAYFINDING, "speed-tracking": KIND_SPEED,
                "follow-path": KIND_PATH}  # fmt: skip
        goals = np.array(self.task.goals, dtype=float).reshape(-1, 3)
        setpoints = getattr(self.task, "setpoints", None) or ((0.0, 0.0),)
        self._arrays: dict[str, Any] = {
            "kind": kind[self.task.kind], "head_error": self.config.head_error, "active": np.ones(self.n, np.int64),
            "steps": self.steps, "state": self.state, "running_at": self.running_at.astype(np.int64),
            "goals": goals, "samples": self.samples, "sums": self.sums, "minima": self.minima, "score": self.score,
            "dt": np.array([self.dt]), "setpoints": np.array(setpoints, dtype=float).reshape(-1, 2),
            "clock": self.fleet.state.clock,
        }  # fmt: skip
        self.path = None
        self._done = np.zeros(self.n, dtype=np.int64)  # each vessel's own finish (the path's last gate)
        if self.task.course is not None:
            from usv_mujoco.envs.path_episodes import PathEpisodes

            self.path = PathEpisodes(self.task, self.fleet, self.n, self._lidar, self.config.lidar_sectors,
                                     self._arrays)  # fmt: skip
        self._observers = {}
        if self._stepper.compiled_loop:
            from usv_mujoco.envs.episode_kernel import episode_observer
            from usv_mujoco.physics.callbacks import CompiledControl, observer_table

            for g in self.fleet.groups:
                context = episode_context(g.start, g.qadr, g.vadr, self._arrays)
                observers = [CompiledControl(episode_observer.address, context)]
                if self.path is not None:  # after the common bookkeeping: the step counted, the state read
                    observers.append(self.path.observer(g))
                self._observers[id(g)] = (observer_table(observers), context, g.qadr, g.vadr, observers)

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Vessel ``i``'s episode from the start (with the start noise), gust deviates from ``rng``."""
        radius, heading = self.config.start_noise
        ini = self.task.initial
        r, a = radius * math.sqrt(rng.uniform()), rng.uniform(0.0, 2.0 * math.pi)
        pose = (ini.x + r * math.cos(a), ini.y + r * math.sin(a), ini.yaw + rng.uniform(-heading, heading))
        gust_rng = np.random.default_rng(int(rng.integers(0, 2**63)))
        self.fleet.reset_vessel(i, pose, gust_rng)
        self._resets += 1  # the clocks changed without a step
        self.steps[i] = 0
        self.start_poses[i] = pose
        self.commands[i] = 0.0
        self.score[i] = self.sums[i] = 0.0
        self.samples[i] = 0
        self.minima[i] = np.inf
        self.state[i] = self.fleet.planar_states()[i]
        if self.sensors is not None:
            self.sensors[i].restart(rng, self.task.origin)
        if self.path is not None:
            self.path.reset(i, rng)

    def commands_of(self, actions: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """(N, thrusters) actions in [-1, 1] (clipped) → commands in each thruster's units, 0 for a vessel whose
        ``active`` is False (:func:`usv_mujoco.envs.episode_kernel.commands_into`, the one definition).

        Raises:
            UsvError: an action of another shape than (N, thrusters) (a scalar, None, a row too many or too
                few: broadcast or reshaped, it used to be applied silently or fail deep inside), or a
                non-finite one (a NaN made MuJoCo reset the whole shared fleet: every hull back at (0, 0));
                checked before any vessel moves, and the error names the environment and the value.
        """
        shape = (self.n, len(self.command_high))
        try:
            a = np.asarray(actions, dtype=float)
        except (TypeError, ValueError):
            raise UsvError(f"actions must be numbers of shape {shape}, got {actions!r}") from None
        if a.shape != shape:
            raise UsvError(f"actions must have shape {shape} (environments, thrusters), got shape {a.shape}")
        out = np.empty(shape)
        if not commands_into(a, self._all_active if active is None else active, self.command_low, self.command_high,
                             out):  # fmt: skip
            i, j = np.argwhere(~np.isfinite(a))[0]
            raise UsvError(f"action of environment {i}, thruster {j} is {a[i, j]}: actions must be finite "
                           "(nothing was stepped)")  # fmt: skip
        return out

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One control step of every vessel (``active`` False: its episode is over, it drifts unscored).

        Returns (reward, terminated, truncated), each (N,).
        """
        active = self._all_active if active is None else active
        self.commands = self.commands_of(actions, active)
        before, sums_before = self.score.copy(), self.sums.copy()
        self._active = active
        end = drive(self._stepper, self, self.control_every)  # before_period, then after_step per physics step
        end.raise_unfinished()
        reward, terminated, truncated = np.empty(self.n), np.empty(self.n, dtype=bool), np.empty(self.n, dtype=bool)
        a = self._arrays
        if self.path is not None:
            self.path.after_control_step(active)
            self._done = self.path.finished()
        control_step_end(a["kind"], active, self.samples, self.sums, self.minima, self.score, before, sums_before,
                         self.samples_total, self.state, self.start_poses, self.steps, self.task_steps,
                         self.max_steps, ARENA_RADIUS, CAPSIZE_UP, self._done, reward, terminated,
                         truncated)  # fmt: skip
        return reward, terminated, truncated

    # ----------------------------------------------- the step loop's driver (usv_mujoco.runs.loop.Driver)
    @property
    def compiled(self):
        """This batch itself (:meth:`block`) when its bookkeeping can run in the groups' compiled loops (no
        sensors: they are polled in Python)."""
        return self if self._observers and self.sensors is None else None

    def start(self, sim) -> None:
        pass

    def before_period(self, sim) -> None:
        """A control step's commands into the fleet (inactive vessels: 0)."""
        self.fleet.set_all_commands(self.commands)
        self._arrays["active"][:] = self._active

    def block(self, sim, n: int, log, log_every: int, log_phase: int, observers=()) -> int:
        """``n`` physics steps of whole control steps in the groups' compiled loops, the bookkeeping observing
        each step (a batch keeps no log)."""
        for start in range(0, n, self.control_every):
            self.before_period(sim)
            self.fleet.advance(min(self.control_every, n - start), observers=lambda g: self._observers[id(g)][0])
        return n

    def after_step(self, sim) -> None:
        """After each physics step: the task's bookkeeping (states, running sums: the one definition,
        :func:`usv_mujoco.envs.episode_kernel.episode_step`), then the sensors of the active vessels."""
        a = self._arrays
        for g in self.fleet.groups:
            episode_step(g.start, g.data.qpos, g.data.qvel, g.qadr, g.vadr, a["active"], self.steps, self.state,
                         a["running_at"], a["kind"], a["goals"], bool(a["head_error"]), self.samples, self.sums,
                         self.minima, self.score, self.dt, a["setpoints"], a["clock"])  # fmt: skip
        if self.path is not None:
            self.path.after_step()
        if self.sensors is not None:
            for i in np.nonzero(self._active)[0]:
                self.sensors[i].poll()

    def setpoint(self) -> np.ndarray:
        """(N,) speed tracking: each vessel's surge speed setpoint at its own time [m/s] (the one definition:
        :func:`usv_mujoco.envs.episode_kernel.setpoint_at`; computed once per state of the clocks: a step's
        observation and its ``info`` read the same one)."""
        return self._current_setpoints().copy()

    def _current_setpoints(self) -> np.ndarray:
        """:meth:`setpoint`'s array itself (not a copy: for reading here)."""
        stamp = (self.fleet.steps, self._resets)
        if self._setpoint is None or self._setpoint[0] != stamp:
            out = np.empty(self.n)
            setpoints_into(self._arrays["setpoints"], self.fleet.state.clock, out)
            self._setpoint = (stamp, out)
        return self._setpoint[1]

    def task_state(self, i: int) -> str:
        """``initial`` / ``ready`` / ``running`` / ``finished`` of vessel ``i`` (speed tracking: running)."""
        return self.state_names[min(int(self.steps[i]), len(self.state_names) - 1)]

    # ------------------------------------------------------------ observations
    def observation_names(self) -> tuple[str, ...]:
        """The observation vector's entries, in order (units in the README's table)."""
        common = ("u", "v", "r")
        if self.task.kind == "speed-tracking":
            return (*common, "speed_setpoint", "speed_error", "time_fraction")
        if self.path is not None:
            return (*self.path.names(), *common, "running", "time_fraction")
        per_goal = []
        for i in range(1, len(self.task.goals) + 1):
            per_goal += [f"goal{i}_dx_body", f"goal{i}_dy_body", f"goal{i}_sin_heading_error",
                         f"goal{i}_cos_heading_error"]  # fmt: skip
            if self.task.kind == "wayfinding":
                per_goal.append(f"goal{i}_min_error")
        return (*per_goal, *common, "running", "time_fraction")

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of every entry: finite, and the observations are clipped to them."""
        bound = {"u": SPEED_BOUND, "v": SPEED_BOUND, "r": RATE_BOUND, "speed_setpoint": SPEED_BOUND,
                 "speed_error": 2 * SPEED_BOUND}  # fmt: skip
        low: list[float] = []
        high: list[float] = []
        names = self.observation_names()
        if self.path is not None:  # its own part first, then the common tail
            low, high = self.path.bounds(DISTANCE_BOUND)
            names = names[len(low) :]
        for name in names:
            if name.endswith(("_dx_body", "_dy_body")):
                lo, hi = -DISTANCE_BOUND, DISTANCE_BOUND
            elif name.endswith(("_heading_error",)):
                lo, hi = -1.0, 1.0
            elif name.endswith("_min_error"):
                lo, hi = 0.0, ERROR_BOUND
            elif name in ("running", "time_fraction"):
                lo, hi = 0.0, 1.0
            else:
                lo, hi = -bound[name], bound[name]
            low.append(lo)
            high.append(hi)
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def observations(self) -> np.ndarray:
        """(N, entries) float32 observations of the current states (a new array): true, or as the sensors
        see them (``observation="sensors"``)."""
        seen = self.state if self.sensors is None else np.array([s.state(t) for s, t in zip(self.sensors, self.state)])
        if self._bounds is None:
            self._bounds = self.observation_bounds()
        low, high = self._bounds
        out = np.empty((self.n, len(low)), dtype=np.float32)
        a = self._arrays
        if self.path is not None:
            self.path.observations_into(np.ascontiguousarray(seen, dtype=float), a["running_at"], self.steps,
                                        self.task_steps, low, high, out)  # fmt: skip
            return out
        setpoint = self._current_setpoints() if self.task.kind == "speed-tracking" else self.score  # (unused then)
        observations_into(a["kind"], np.ascontiguousarray(seen, dtype=float), a["goals"], self.minima,
                          a["running_at"], self.steps, self.task_steps, self.max_steps, setpoint, ERROR_BOUND, low,
                          high, out)  # fmt: skip
        return out

    def info(self, i: int) -> dict:
        """The unscaled quantities of vessel ``i`` (copies): score so far, time, pose, velocities, commands."""
        x, y, yaw, u, v, r = self.state[i, :6].tolist()
        out = {"score": float(self.score[i]), "t": float(self.fleet.state.clock[i]), "x": x, "y": y, "yaw": yaw,
               "u": u, "v": v, "r": r, "commands": dict(zip(self.thruster_names, self.commands[i].tolist())),
               "task_state": self.task_state(i)}  # fmt: skip
        if self.task.kind == "station-keeping":
            out["samples"] = int(self.samples[i])
        elif self.task.kind == "wayfinding":
            out["minima"] = [float(m) for m in self.minima[i]]
        elif self.path is not None:
            out.update(self.path.info(i))
        else:
            out["speed_setpoint"] = float(self._current_setpoints()[i])
        return out
