"""Run a :class:`~usv_mujoco.runs.scenario.Scenario`: the library behind ``usv-mujoco run``.

    from usv_mujoco import Scenario, run
    result = run(Scenario(duration=20.0))
    result["u"]          # surge speed [m/s] per logged row (NumPy array)
    result.summary       # final state, extremes, tracking figures

:func:`prepare` builds the simulation and the controller and checks every
input (so a caller can refuse bad input before writing anything), then
:meth:`Prepared.run` steps it. Warnings (a clamped command, a coarse time
step, a thinned log) are :class:`usv_mujoco.errors.UsvWarning` through
:mod:`warnings`, each shown once.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.description.load import load_vessel
from usv_mujoco.errors import UsvError, UsvWarning
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.runs.drivers import AutopilotDrive, CommandSchedule, HeldCommands, Observed
from usv_mujoco.runs.log import LOG_FORMAT, LogExtras, Recorder, Samples
from usv_mujoco.runs.loop import RunResult, run_for
from usv_mujoco.runs.protocols import Driver, StopRequest
from usv_mujoco.runs.scenario import Scenario
from usv_mujoco.runs.scenario_file import file_table
from usv_mujoco.sim_time import TIME_SLACK

__all__ = ["DEFAULT_CONTROL_PERIOD", "MAX_LOG_ROWS", "Prepared", "Result", "prepare", "run"]

#: autopilot period of closed-loop runs [s] (50 Hz)
DEFAULT_CONTROL_PERIOD = 0.02
#: most rows kept for log.csv when log_every is not given (about 170 MB); by default a row per control period
MAX_LOG_ROWS = 1_000_000
#: surge speed of a waypoint run that sets none [m/s]
DEFAULT_WAYPOINT_SPEED = 1.5
#: spawn key of the sensor noise's generator (a stream of the run's seed apart from gusts and waves)
SENSOR_STREAM = 2**30
#: the lidar's noise stream, beside the sensors'; the cameras' (one each, after it)
LIDAR_STREAM = 2**30 + 1
CAMERA_STREAM = 2**30 + 2


@dataclass
class Result:
    """A finished (or interrupted) run.

    Attributes:
        scenario: the resolved scenario (dt, control period and log rate filled in): running it again
            gives the same log.
        recorder: the log; ``result[column]`` is one column as a NumPy array (names in ``columns``).
        summary: final state, extremes, thruster statistics, tracking figures (units in the key or README).
        simulation: the Simulation in its final state.
        interrupted / stop_reason / error / exit_status / wall_time: how the run ended (see RunResult).
    """

    scenario: Scenario
    recorder: Recorder
    summary: dict[str, Any]
    simulation: Simulation
    outcome: RunResult
    report: Any = None
    #: the lidar's scans of a run with one (:class:`usv_mujoco.sensors.lidar.LidarRecorder`), else None
    lidar: Any = None
    #: the cameras' images of a run with cameras (:class:`usv_mujoco.sensors.camera.CameraRecorder`), else None
    cameras: Any = None

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(self.recorder.columns)

    @property
    def readings(self) -> list:
        """The sensor samples (:class:`usv_mujoco.sensors.models.Reading`) of a run with ``sensors``, else []."""
        return self.outcome.readings or []

    def sensor(self, name: str) -> dict[str, np.ndarray]:
        """One sensor's readings as columns (``t`` and its channels, see usv_mujoco/sensors/log.py)."""
        from usv_mujoco.sensors.log import sensor_series

        series = sensor_series(self.readings, name)
        if not series:
            names = sorted({r.name for r in self.readings})
            raise KeyError(f"no sensor {name!r}; this run has: {', '.join(names) or 'none (run with sensors)'}")
        return series

    def __getitem__(self, column: str) -> np.ndarray:
        if column not in self.recorder.index:
            raise KeyError(f"no column {column!r}; the log has: {', '.join(self.recorder.columns)}")
        return self.recorder.column(column).copy()

    @property
    def interrupted(self) -> bool:
        return self.outcome.interrupted

    @property
    def error(self) -> str | None:
        return self.outcome.error

    @property
    def exit_status(self) -> int:
        return self.outcome.exit_status

    @property
    def stop_reason(self) -> str:
        return self.outcome.stop_reason

    @property
    def wall_time(self) -> float:
        return self.outcome.wall_time


def warn(message: str) -> None:
    warnings.warn(message, UsvWarning, stacklevel=3)


def resolve_model(model: str) -> str:
    """A path-like model made absolute (a resolved scenario runs from any folder); built-in names as they are."""
    p = Path(model)
    if p.suffix or len(p.parts) > 1:
        return str(p.resolve())
    return model


@dataclass
class Prepared:
    """A scenario made ready to run: the simulation built, every input checked, the driver chosen.

    Attributes:
        scenario: the resolved scenario; simulation: built at its initial state.
        driver: what drives the run (:mod:`usv_mujoco.runs.drivers`); closed_loop: a controller drives it
            (the summary then reports the control period).
        log_extras: the log's columns after the thrusters'; report: ``f(log) -> dict`` added to the summary.
        log_every: physics steps between log rows.
    """

    scenario: Scenario
    simulation: Simulation
    driver: Driver
    closed_loop: bool
    log_extras: LogExtras
    report: Any
    log_every: int

    def run(self, stop: StopRequest | None = None, progress: bool = False, log_path: str | Path | None = None,
            sensors=None, after_step=None, log_format: str = LOG_FORMAT, helper=None,
            until=None, samplers=(), lidar=None, cameras=None) -> Result:  # fmt: skip
        """Step the simulation for the scenario's duration (a stop request ends it early, keeping the log).

        Args:
            stop: a stop request (a :class:`usv_mujoco.cli.signals.StopFlag` installed by the caller) that ends
                the run after the current step.
            progress: progress on stderr for long runs.
            log_path: also write the log to this CSV while running (chunk by chunk, renamed into place at
                the end): a run cut short at any moment leaves a parseable log.
            sensors: the SensorSuite to poll (default: :meth:`sensor_suite`, when the scenario has sensors).
            after_step: ``f(sim)`` after every physics step (after the sensors), or a
                :class:`~usv_mujoco.physics.simulation.StepObserver` (a task's scoring), which can run compiled.
            log_format: printf format of the log's numbers.
            helper: formats the streamed log on the other core (:func:`usv_mujoco.runs.loop.run_for`).
            until: ends the run early, completed, once it holds (a task that finished:
                :class:`~usv_mujoco.runs.protocols.EndCondition`).
            samplers: periodic samplers (a collision counter) after the lidar
                (:class:`usv_mujoco.runs.drivers.Observed`).
            lidar: the lidar's recorder when the caller made it (:meth:`lidar_recorder`: a controller reads it).
            cameras: the cameras' recorder when the caller made it (:meth:`camera_recorder`).
        """
        sim, sc = self.simulation, self.scenario
        sensors = sensors if sensors is not None else self.sensor_suite()
        lidar = lidar if lidar is not None else self.lidar_recorder()
        cameras = cameras if cameras is not None else self.camera_recorder()
        samplers = (*(() if lidar is None else (lidar,)), *(() if cameras is None else (cameras,)), *samplers)
        driver = self.driver
        if sensors is not None or after_step is not None or samplers:
            driver = Observed(driver, () if after_step is None else (after_step,), sensors, samplers)
        outcome = run_for(sim, sc.duration, driver, log_every=self.log_every, log_extras=self.log_extras, stop=stop,
                          progress=progress, log_path=log_path, log_format=log_format, helper=helper,
                          until=until)  # fmt: skip
        if cameras is not None:
            cameras.close()
        return Result(sc, outcome.recorder, self.summary(outcome), sim, outcome, self.report, lidar, cameras)

    def camera_recorder(self):
        """The cameras of a scenario with a ``camera_rate`` (the description's, else VRX 2's three, on this
        simulation's model: :func:`prepare` put them there; each one's noise on a stream of its own), else None."""
        if not self.scenario.camera_rate and not self.scenario.camera_trigger:
            return None
        from usv_mujoco.sensors.camera import Camera, CameraRecorder, camera_specs

        specs = camera_specs(self.simulation.params.sensors)
        seed = self.scenario.environment.seed
        cameras = [Camera(c, self.simulation.model, np.random.default_rng(np.random.SeedSequence(
            seed, spawn_key=(CAMERA_STREAM + i,)))) for i, c in enumerate(specs)]  # fmt: skip
        return CameraRecorder(cameras, self.simulation, self.scenario.camera_rate or None)

    def lidar_recorder(self, keep: int | None = None):
        """The lidar of a scenario with ``lidar = true`` (the description's, else VRX 2's 16-beam lidar, on this
        simulation, its noise seeded from the run's seed on a stream of its own; ``keep``: the latest scans it
        keeps, None: every one), else None."""
        if not self.scenario.lidar:
            return None
        from usv_mujoco.sensors.lidar import Lidar, LidarRecorder, lidar_spec

        seed = np.random.SeedSequence(self.scenario.environment.seed, spawn_key=(LIDAR_STREAM,))
        spec = lidar_spec(self.simulation.params.sensors, self.scenario.lidar_beams)
        return LidarRecorder(Lidar(spec, np.random.default_rng(seed)), self.simulation, keep)

    def sensor_suite(self, extra=()):
        """The description's navigation sensors on this simulation when the scenario asks for them (noise seeded
        from its seed), then the ``extra`` sensor specs (a task's pinger receiver); a description that declares
        none gets the VRX 2 WAM-V's IMU, GPS and odometry (a warning)."""
        if not self.scenario.sensors:
            return None
        from usv_mujoco.sensors.models import VRX2_SENSORS, SensorSuite, specs_from_mounts

        specs = specs_from_mounts(self.simulation.params.sensors)
        if not specs:
            warn(f"{self.scenario.vessel.model} declares no sensors: using the VRX 2 WAM-V's IMU, GPS and odometry")
            specs = VRX2_SENSORS
        seed = np.random.SeedSequence(self.scenario.environment.seed, spawn_key=(SENSOR_STREAM,))
        return SensorSuite(self.simulation, (*specs, *extra), np.random.default_rng(seed))

    def summary(self, outcome: RunResult) -> dict[str, Any]:
        from usv_mujoco.runs.summary import run_summary

        sim, sc, rec = self.simulation, self.scenario, outcome.recorder
        summary = run_summary(rec, sim.thrusters.names)
        t_end = float(rec.column("t")[-1])
        env = sc.environment
        summary.update(
            {
                "scenario": sc.name or None,
                "model": sc.vessel.model,
                "dt": sim.dt,
                "log_every": self.log_every,
                "duration": t_end,
                "requested_duration": sc.duration,
                "control_period": sc.control_period if self.closed_loop else None,
                "steps": sim.steps,
                "wall_time": outcome.wall_time,
                "realtime_factor": t_end / max(outcome.wall_time, 1e-9),
                "interrupted": outcome.interrupted,
                "stop_reason": outcome.stop_reason,
                "error": outcome.error,
                "exit_status": outcome.exit_status,
                "seed": env.seed,
                "equilibrium": {"z": sim.equilibrium.z, "pitch_deg": math.degrees(sim.equilibrium.pitch)},
                "environment": {
                    "wind": file_table(env.wind),  # as the scenario file has them: directions in degrees
                    "waves": file_table(env.waves),
                    "current": file_table(env.current),
                },
                "full_submersion": sc.vessel.full_submersion,
            }
        )
        if outcome.readings is not None:
            summary["sensor_samples"] = {n: sum(r.name == n for r in outcome.readings)
                                         for n in dict.fromkeys(r.name for r in outcome.readings)}  # fmt: skip
        if self.report is not None:
            summary.update(self.report(rec))
        from usv_mujoco.runs.summary_units import units_of

        summary["units"] = units_of(summary)  # the schema of what is in it (usv_mujoco/runs/summary_units.py)
        return summary


def prepare(scenario: Scenario, vessel=None) -> Prepared:
    """Build the simulation of ``scenario`` and check every input; raises UsvError with one clear line.

    Args:
        scenario: what to run.
        vessel: an already loaded :class:`~usv_mujoco.description.model.VesselModel` to use instead of
        ``scenario.vessel``.
    """
    sc = scenario
    if vessel is None:
        vessel = load_vessel(sc.vessel.model, sc.vessel.package_paths, sc.vessel.xacro_args)
    if sc.objects or sc.camera_rate or sc.camera_trigger:
        from usv_mujoco.sensors.camera import camera_specs, mujoco_camera
        from usv_mujoco.world.scene import with_objects

        rendered = sc.camera_rate or sc.camera_trigger
        cameras = tuple(map(mujoco_camera, camera_specs(vessel.params.sensors))) if rendered else ()
        vessel = with_objects(vessel, sc.objects, cameras)
    design = vessel.params  # the autopilot's model: the description's values (scale perturbs the plant only)
    sim = Simulation(sc.vessel.applied(vessel), sc.environment, dt=sc.dt, initial=sc.initial)
    check_waves(sim)
    commands = dict(sc.drive.commands)
    angles = dict(sc.drive.angles)
    check_thruster_inputs(sim.params, commands, angles)
    check_gusts(sim)
    n_steps = int(math.floor(sc.duration / sim.dt + 0.5))

    schedule, log_extras, report = None, LogExtras(), None
    control_period = sc.control_period
    if sc.drive.closed_loop:
        if commands:
            warn("drive commands are ignored in closed loop (the autopilot sets the commands)")
        schedule, log_extras, report = closed_loop(sim, sc, design)
        if control_period is None:
            control_period = max(DEFAULT_CONTROL_PERIOD, sim.dt)
        elif control_period < sim.dt * 0.999:
            raise UsvError(f"control_period must be in [dt = {sim.dt:g}, 1] s, got {control_period}")
    log_extras = log_extras.joined(environment_columns(sim))
    period, dt_hint = sim.stability_hint()
    if sim.dt > dt_hint:
        warn(
            f"dt = {sim.dt:g} s is large for the heave natural period {period:.2f} s "
            f"(dt should be at most period/50); suggest --dt {dt_hint:.4f} or less"
        )
    control_every = max(1, int(round(control_period / sim.dt))) if control_period else 1
    if sc.log_every is not None:
        log_every = sc.log_every
    else:  # a row per control period (open loop: per default control period), what a person plots
        log_period = control_period or max(DEFAULT_CONTROL_PERIOD, sim.dt)
        log_every = thinning(n_steps, sim.dt, max(1, int(round(log_period / sim.dt))))
    resolved = replace(
        sc,
        vessel=replace(sc.vessel, model=resolve_model(sc.vessel.model),
                       packages=tuple((n, str(Path(d).resolve())) for n, d in sc.vessel.packages)),
        dt=sim.dt,
        control_period=control_period,
        log_every=log_every,
    )  # fmt: skip
    if schedule is not None:
        driver: Driver = AutopilotDrive(schedule, control_every, commands, angles)
    elif sc.drive.command_schedule:
        driver = CommandSchedule(command_schedule(sim, sc), commands, angles)
    else:
        driver = HeldCommands(commands, angles)
    return Prepared(resolved, sim, driver, schedule is not None, log_extras, report, log_every)


def run(scenario: Scenario, stop: StopRequest | None = None, progress: bool = False) -> Result:
    """Run ``scenario`` to the end (or until ``stop`` is set) and return the :class:`Result`."""
    return prepare(scenario).run(stop=stop, progress=progress)


# ------------------------------------------------------------------ checks
def check_thruster_inputs(params, commands: Mapping[str, float], angles: Mapping[str, float]) -> None:
    """Refuse unknown thruster names of a vessel's ``params`` (out-of-range values are clamped, with one
    warning each, by the thrusters themselves)."""
    names = tuple(params.thruster_names)
    for what, values in (("command", commands), ("angle", angles)):
        for name in values:
            if name not in names:
                raise UsvError(f"{what}: unknown thruster {name!r}; this vessel has: {', '.join(names)}")


#: the largest wave amplitude accepted (sum of the components) [m]: beyond the highest seas on record
MAX_WAVE_AMPLITUDE = 15.0
#: waves higher than this many hull radii get a warning (the strip model is meant for moderate seas)
WAVE_WARNING_RADII = 10.0


def check_waves(sim: Simulation) -> None:
    """Refuse waves beyond any real sea, warn for seas far above the hull (amplitudes of the PM components)."""
    waves = sim.waves
    if waves is None:
        return
    p = waves.params
    amplitude = float(sum(waves.amplitudes))
    where = f"waves of period {p.period:g} s and gain {p.gain:g} reach {amplitude:.3g} m (crest above calm water)"
    if amplitude > MAX_WAVE_AMPLITUDE:
        raise UsvError(f"{where}: beyond any sea on record (at most {MAX_WAVE_AMPLITUDE:g} m accepted); lower the gain")
    radius = sim.params.buoyancy.hull_radius
    if amplitude > WAVE_WARNING_RADII * radius:
        warn(f"{where}, {amplitude / radius:.0f} hull radii: far beyond the moderate seas the strip model is for")


def check_gusts(sim: Simulation) -> None:
    """The gust process needs its correlation time resolved by the time step (TAU >= 2 dt)."""
    wind = sim.environment.wind
    if wind is not None and wind.gust_gain > 0 and wind.gust_tau < 2 * sim.dt:
        raise UsvError(
            f"--wind: gust correlation time TAU = {wind.gust_tau:g} s must be at least 2 dt = {2 * sim.dt:g} s"
        )


def environment_columns(sim: Simulation) -> LogExtras:
    """The log's columns of the environment the hull feels, where there is one to log.

    ``wind_speed`` [m/s]: the wind with its gusts of the step before the row (the direction is the scenario's,
    constant; before the first step the mean); ``wave_elevation`` [m]: the water surface at base_link's x, y
    at the row's time (0 in calm water). The current is constant.
    """
    env = sim.environment
    wind, waves = env.wind is not None and env.wind.speed > 0.0, env.waves is not None
    if not (wind or waves):
        return LogExtras()
    names = (("wind_speed",) if wind else ()) + (("wave_elevation",) if waves else ())

    def values(samples: Samples) -> list[np.ndarray]:
        out = [np.hypot(samples.wind[:, 0], samples.wind[:, 1])] if wind else []
        if waves:
            out.append(np.asarray(sim.elevation(samples.position[:, 0], samples.position[:, 1], samples.t)))
        return out

    return LogExtras(names, values)


def thinning(n_steps: int, dt: float, every: int = 1) -> int:
    """Steps between logged rows: ``every``, or more to keep MAX_LOG_ROWS (with a warning)."""
    needed = max(1, -(-n_steps // MAX_LOG_ROWS))
    if needed > every:
        warn(
            f"{n_steps} steps: logging every {needed}th step ({needed * dt:g} s) to keep log.csv under "
            f"{MAX_LOG_ROWS} rows; set --log-every to choose"
        )
    return max(needed, every)


def command_schedule(sim: Simulation, sc: Scenario):
    """``f(t) -> commands or None`` of the open-loop command steps (each applied once, from its time on)."""
    steps = [(s.t, dict(s.commands)) for s in sc.drive.steps]
    for _, values in steps:
        check_thruster_inputs(sim.params, values, {})
    pending = list(steps)

    def at(t: float):
        due = {}
        while pending and t >= pending[0][0] - TIME_SLACK:
            due.update(pending.pop(0)[1])
        return due or None

    return at


# ------------------------------------------------------------- closed loop
def closed_loop(sim: Simulation, sc: Scenario, design=None):
    """(controller, log columns, report) of the scenario's autopilot drive.

    Steering: waypoints (line-of-sight guidance sets the heading), else the heading setpoints; before the
    first heading setpoint, and in a run that gives none, the heading the boat starts at (``initial.yaw``) is
    held, so a speed setpoint alone goes straight on in wind and waves instead of drifting off.

    ``design``: the VesselParams the autopilot is designed on (feed-forward, allocation); default the
    simulated vessel's. With ``vessel.scale`` the simulated boat differs from its description, and the
    controller, like a real one, only knows the description.
    """
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.runs.setpoints import ScenarioReport, SetpointSchedule

    d = sc.drive
    speed_steps = [(s.t, s.speed) for s in d.steps if s.speed is not None]
    heading_steps = [(s.t, s.heading) for s in d.steps if s.heading is not None]
    if d.speed is not None and not any(t <= TIME_SLACK for t, _ in speed_steps):
        speed_steps.insert(0, (0.0, d.speed))
    waypoints = [tuple(p) for p in d.waypoints] or None
    start_heading = d.heading if d.heading is not None else None if waypoints else sc.initial.yaw
    if start_heading is not None and not any(t <= TIME_SLACK for t, _ in heading_steps):
        heading_steps.insert(0, (0.0, start_heading))  # no heading given: the start heading is held
    if waypoints and not speed_steps:
        speed_steps = [(0.0, DEFAULT_WAYPOINT_SPEED)]
    gains = sc.autopilot
    autopilot = Autopilot.from_params(design or sim.params, sim.com, gains, waypoints=waypoints)
    controller = SetpointSchedule(autopilot, speed_steps, heading_steps)
    report = ScenarioReport(speed_steps, heading_steps, waypoints)

    probes = (autopilot.state,) if not waypoints else (autopilot.state, autopilot.guidance.state)
    columns = autopilot.LOGGED_GUIDED if waypoints else autopilot.LOGGED
    extras = LogExtras(columns, lambda samples: autopilot.logged(*samples.probes), probes)
    return controller, extras, report
