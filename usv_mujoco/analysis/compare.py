"""MuJoCo 6-DOF vs analytic 3-DOF comparison (``usv-mujoco compare``).

Both models get identical inputs: the thruster commands the MuJoCo run applied
in each step (zero-order hold, same time step) and, with wind, the same wind
velocity sequence (gusts included). The 3-DOF model is
:class:`~usv_mujoco.analysis.fossen3dof.Fossen3DOF` with its parameters taken from the
same compiled model (mass, yaw inertia and CoM from MuJoCo, coefficients and
thrusters from the description). Its default form here is ``exact`` (the
planar projection of the 3D force model about base_link); ``simplified`` is the
seed's model, referenced at the CoM, whose pose is moved to base_link for the
comparison.

Maneuvers (commands as fractions f of full forward command, mapped per
thruster: ``f·max_cmd`` for VRX 1 curves, ``f·max_forward`` newtons for VRX 2):

* ``speed-step``: 0 until 2 s, then both 0.7.
* ``turning-circle``: both 0.8 until 10 s, then port 0.2 / starboard 1.0
  (a turn to port; IMO advance, transfer and tactical diameter from t = 10 s).
* ``zigzag``: both 0.7 until 10 s, then a 20°/20° zig-zag with differential
  ±0.3; the same switching rule runs on each model's own heading (the IMO
  definition; replaying MuJoCo's switch times open loop would let a
  directionally unstable hull amplify any difference). First and second
  overshoot angles for both models.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from usv_mujoco.analysis.fossen3dof import Fossen3DOF, SampledWind
from usv_mujoco.analysis.maneuvers import MANEUVERS
from usv_mujoco.analysis.metrics import imo_turning, imo_zigzag
from usv_mujoco.description.model import VesselModel
from usv_mujoco.errors import UsvError
from usv_mujoco.io.status_line import Progress
from usv_mujoco.physics.frames import base_link_position, base_link_velocity, com_position, com_velocity, wrap_angle
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.physics.values import Environment
from usv_mujoco.runs.log import LogWriter, Recorder, StateLog
from usv_mujoco.runs.loop import LoopEnd, drive_streamed
from usv_mujoco.runs.protocols import StopRequest

TURN_START = 10.0
ZIGZAG_ANGLE = math.radians(20.0)


def fraction_to_command(vessel: VesselModel, name: str, fraction: float) -> float:
    """Command of thruster ``name`` for a fraction of its full forward command."""
    m = vessel.params.thruster(name).mapping
    if m.kind == "newtons":
        return fraction * (m.max_forward if fraction >= 0 else -m.max_reverse)
    return fraction * m.max_cmd


class Maneuver:
    """Command schedule of a maneuver for a two-thruster (port/starboard) vessel."""

    def __init__(self, kind: str, vessel: VesselModel, overrides: dict[str, float] | None = None) -> None:
        if kind not in MANEUVERS:
            raise UsvError(f"unknown maneuver {kind!r}; choose from {', '.join(MANEUVERS)} or all")
        self.kind = kind
        self.vessel = vessel
        self.overrides = overrides or {}
        arms = vessel.thruster_lever_arms()
        ports = [n for n, a in arms.items() if a[1] > 1e-6 and abs(vessel.params.thruster(n).direction[0]) > 0.9]
        stbds = [n for n, a in arms.items() if a[1] < -1e-6 and abs(vessel.params.thruster(n).direction[0]) > 0.9]
        if not ports or not stbds:
            raise UsvError(f"maneuvers need port and starboard aft thrusters; this vessel has {', '.join(arms)}")
        self.port, self.stbd = ports[0], stbds[0]
        self.others = [n for n in arms if n not in (self.port, self.stbd)]
        self.psi0: float | None = None
        self.zig_sign = 1.0
        self._known: dict[tuple[float, float], dict[str, float]] = {}

    def _cmd(self, port: float, stbd: float) -> dict[str, float]:
        """The commands of these port and starboard fractions (a copy: a rule runs it at every step, so each
        pair is worked out once)."""
        known = self._known.get((port, stbd))
        if known is None:
            known = {
                self.port: fraction_to_command(self.vessel, self.port, port),
                self.stbd: fraction_to_command(self.vessel, self.stbd, stbd),
            }
            for n in self.others:
                known[n] = 0.0
            known.update(self.overrides)
            self._known[(port, stbd)] = known
        return dict(known)

    @property
    def steers_by_heading(self) -> bool:
        """True when the rule reads the heading (the zig-zag); the others are schedules in time."""
        return self.kind == "zigzag"

    def phases(self) -> tuple[tuple[float, float, float], ...]:
        """(start [s], port, starboard thrust fraction) of each phase of a schedule in time, in order."""
        if self.kind == "speed-step":
            return ((0.0, 0.0, 0.0), (2.0, 0.7, 0.7))
        if self.kind == "turning-circle":
            return ((0.0, 0.8, 0.8), (TURN_START, 0.2, 1.0))
        raise UsvError(f"the {self.kind} rule reads the heading: it has no schedule in time")

    def schedule(self, times: np.ndarray, names: Sequence[str]) -> np.ndarray:
        """(len(times), k) commands of a schedule in time at each time [s], thrusters in ``names`` order."""
        phases = self.phases()
        rows = np.array([[self._cmd(port, stbd)[n] for n in names] for _, port, stbd in phases])
        which = np.searchsorted([start for start, _, _ in phases], np.asarray(times, dtype=float), side="right")
        return rows[np.maximum(which - 1, 0)]

    def commands(self, t: float, yaw: float) -> dict[str, float]:
        if not self.steers_by_heading:
            _, port, stbd = next(p for p in reversed(self.phases()) if t >= p[0] or p[0] == 0.0)
            return self._cmd(port, stbd)
        if t < TURN_START:
            return self._cmd(0.7, 0.7)
        if self.psi0 is None:
            self.psi0 = yaw
        dpsi = wrap_angle(yaw - self.psi0)
        if self.zig_sign > 0 and dpsi >= ZIGZAG_ANGLE:
            self.zig_sign = -1.0
        elif self.zig_sign < 0 and dpsi <= -ZIGZAG_ANGLE:
            self.zig_sign = 1.0
        d = 0.3 * self.zig_sign  # positive: more starboard thrust, turn to port
        return self._cmd(0.7 - d, 0.7 + d)


@dataclass
class Pair:
    mujoco: Recorder
    fossen: Recorder
    interrupted: bool


class ManeuverDrive:
    """The MuJoCo side's driver (:class:`usv_mujoco.runs.loop.Driver`): before every step the maneuver's rule (or
    the autopilot) reads the planar state and the commands that changed are set; after it the commands and
    the world wind of that step are recorded, the 3-DOF model's inputs (:attr:`commands`, :attr:`winds`, a
    row per step)."""

    control_every = 1
    compiled = None

    def __init__(self, rule: Callable[[tuple[float, ...]], dict[str, float]], n_steps: int) -> None:
        self.rule = rule
        self.held: dict[str, float] = {}
        self.commands: np.ndarray = np.zeros((0, 0))
        self.winds = np.zeros((n_steps + 1, 3))
        self.k = 0

    def start(self, sim) -> None:
        self.commands = np.zeros((len(self.winds) - 1, len(sim.thrusters.names)))
        self.held = self.rule(sim.planar_state())
        sim.thrusters.set_commands(self.held, None)

    def before_period(self, sim) -> None:
        wanted = self.rule(sim.planar_state())
        if wanted != self.held:  # the schedules change their commands a few times a run: set only the changes
            self.held = wanted
            sim.thrusters.set_commands(wanted, None)

    def after_step(self, sim) -> None:
        self.commands[self.k] = sim.thrusters.commands
        self.winds[self.k] = sim.wind_world
        self.k += 1


#: wall time the 3-DOF replay of an interrupted maneuver may take after the signal [s], and the most rows it
#: replays (their conversion and CSV take about 10 µs a row: well under a second)
REPLAY_AFTER_STOP_S = 0.5
REPLAY_ROWS_AFTER_STOP = 30_000


def run_pair(
    vessel: VesselModel,
    maneuver: str,
    duration: float,
    environment: Environment,
    form: str = "exact",
    overrides: dict[str, float] | None = None,
    dt: float | None = None,
    stop: StopRequest | None = None,
    progress: bool = False,
    closed_loop: bool = False,
    log_path=None,
) -> Pair:
    """Run the maneuver in MuJoCo, then replay its inputs in the 3-DOF model.

    With ``closed_loop`` each model is driven by its own autopilot instance
    (surge speed 1.5 m/s from rest, heading 0 then 90° at t = 20 s), fed with
    its own state; the maneuver argument then only names the run.
    """
    sim = Simulation(vessel, environment, dt=dt)
    if closed_loop:
        mj_pilot, fossen_pilot = closed_loop_pilot(sim), closed_loop_pilot(sim)
        rule: Callable[[tuple[float, ...]], dict[str, float]] = lambda s: mj_pilot.commands(*s)  # noqa: E731
    else:
        man = Maneuver(maneuver, vessel, overrides)
        rule = lambda s: man.commands(s[0], s[3])  # noqa: E731 - s: (t, x, y, yaw, u, v, r)
    rec, inputs, end = mujoco_side(sim, rule, int(round(duration / sim.dt)), stop, progress, log_path)
    interrupted, steps = end.stopped, end.steps
    if interrupted:  # after a stop: what the wall-time budget can replay and write (the comparison covers it)
        steps = min(steps, REPLAY_ROWS_AFTER_STOP)
    fossen = fossen_for(vessel, environment, form, inputs.winds[: max(steps, 1)], sim.dt)
    pose, vel = initial_pose(vessel, form, rec.rows[0], rec.index)
    fossen.reset(pose=pose, velocity=vel)
    own = Maneuver(maneuver, vessel, overrides) if maneuver == "zigzag" and not closed_loop else None
    order = list(sim.thrusters.names)

    def command_fn(t: float, state: np.ndarray) -> np.ndarray:
        if closed_loop:
            x, y = to_base_link(vessel, form, state[0], state[1], state[2])
            u, v = velocity_to_base_link(vessel, form, state[3], state[4], state[5])
            c = fossen_pilot.commands(t, x, y, float(state[2]), u, v, float(state[5]))
        else:  # the zig-zag rule switches on the model's own heading
            c = own.commands(t, float(state[2]))  # type: ignore[union-attr]
        return np.array([c[name] for name in order])

    # the recorded commands, one row per step (the last held at the final sample): a compiled replay
    replay = command_fn if closed_loop or own is not None else inputs.commands[: max(steps, 1)]
    frec = Recorder(rec.columns, steps + 1)
    if steps > 0:
        # a signal during the replay ends it; after one during the MuJoCo run the recorded part is replayed for
        # at most REPLAY_AFTER_STOP_S of wall time (the comparison then covers the replayed part), so the command
        # stops within seconds of the signal whatever the load and the length of the run
        should_stop: Callable[[], bool] | None = None
        if stop is not None and interrupted:
            deadline = time.monotonic() + REPLAY_AFTER_STOP_S
            should_stop = lambda: time.monotonic() > deadline  # noqa: E731
        elif stop is not None:
            should_stop = lambda: stop.requested  # type: ignore[union-attr]  # noqa: E731
        run = fossen.simulate(steps * sim.dt, sim.dt, replay, should_stop=should_stop)
        interrupted = interrupted or len(run.t) < steps + 1
        fossen_rows(run, vessel, form, rec.index, frec)
    return Pair(rec, frec, interrupted)


def mujoco_side(sim: Simulation, rule, n: int, stop, progress: bool,
                log_path=None) -> tuple[Recorder, ManeuverDrive, LoopEnd]:  # fmt: skip
    """The MuJoCo run of ``n`` steps driven by ``rule`` (:class:`ManeuverDrive`): its log (every step), its
    recorded inputs and how it ended; a divergence or a Ctrl-C is raised. ``log_path``: the log is streamed
    there while the run goes (as ``run``'s ``log.csv``), so a stop leaves only its last chunk to write; a run
    stopped before two rows leaves no file."""
    log = StateLog(sim, capacity=n + 1)
    writer = LogWriter(log, log_path) if log_path is not None else None
    inputs = ManeuverDrive(rule, n)
    inputs.start(sim)
    log.append(sim)
    bar = Progress(n * sim.dt, enabled=progress)
    try:
        end = drive_streamed(sim, inputs, n, log=log, writer=writer, stop=stop, progress=bar)
    finally:
        bar.close()
    rec = log.to_recorder()
    if writer is not None:
        if rec.n < 2 or end.keyboard or end.failure is not None:  # raised below: no file kept
            writer.discard()
        else:
            writer.finish(rec.n)
    end.raise_unfinished()
    return rec, inputs, end


def fossen_rows(run, vessel: VesselModel, form: str, index: dict[str, int], out: Recorder) -> None:
    """The 3-DOF ``run``'s samples as rows of the MuJoCo log's layout (``index``: its columns), moved to
    base_link, into ``out``."""
    frow = np.zeros(len(index))
    for i in range(len(run.t)):
        x, y = to_base_link(vessel, form, run.x[i], run.y[i], run.yaw[i])
        u, v = velocity_to_base_link(vessel, form, run.u[i], run.v[i], run.r[i])
        frow[:] = 0.0
        frow[0] = run.t[i]
        frow[1], frow[2], frow[6] = x, y, run.yaw[i]
        frow[7], frow[8], frow[12] = u, v, run.r[i]
        cmd_row = run.commands[i]
        for j, name in enumerate(run.thruster_names):
            frow[index[f"cmd_{name}"]] = cmd_row[j]
            frow[index[f"thrust_{name}"]] = run.thrusts[i, j]
        out.append(frow)


def closed_loop_pilot(sim: Simulation):
    """An autopilot for the closed-loop comparison (speed 1.5 m/s, heading 90° at 20 s)."""
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.runs.setpoints import SetpointSchedule

    pilot = Autopilot.from_params(sim.params, sim.com)
    return SetpointSchedule(pilot, [(0.0, 1.5)], [(0.0, 0.0), (20.0, math.pi / 2)])


def fossen_for(vessel: VesselModel, environment: Environment, form: str, winds: np.ndarray, dt: float) -> Fossen3DOF:
    """The 3-DOF model of ``vessel`` with the recorded wind sequence (linear interpolation)."""
    wind = None
    if environment.wind is not None or vessel.params.wind.model == "apparent":
        # winds[k] is held over MuJoCo's step k, [t_k, t_k+1); sampling the linear interpolation half a step
        # back centres RK4's stages on it (stage weights 1/6, 4/6, 1/6 at t_k, t_k + dt/2, t_k+1)
        wind = SampledWind(dt * np.arange(len(winds)), winds, delay=0.5 * dt)

    cur = environment.current
    return Fossen3DOF(
        vessel.params,
        vessel.mass,
        float(vessel.inertia_com[2, 2]),
        (float(vessel.com[0]), float(vessel.com[1])),
        form=form,
        wind=wind,
        current_speed=cur.speed if cur else 0.0,
        current_direction=cur.direction if cur else 0.0,
    )


def initial_pose(vessel: VesselModel, form: str, row: np.ndarray, index: dict[str, int]):
    """3-DOF initial (x, y, yaw), (u, v, r) from a MuJoCo log row, at the model form's reference point."""
    x, y, yaw = row[index["x"]], row[index["y"]], row[index["yaw"]]
    u, v, r = row[index["u"]], row[index["v"]], row[index["r"]]
    if form == "exact":
        return (x, y, yaw), (u, v, r)
    com = (float(vessel.com[0]), float(vessel.com[1]))
    return (*com_position(x, y, yaw, com), yaw), (*com_velocity(u, v, r, com), r)


def to_base_link(vessel: VesselModel, form: str, x: float, y: float, yaw: float) -> tuple[float, float]:
    if form == "exact":
        return x, y
    return base_link_position(x, y, yaw, (float(vessel.com[0]), float(vessel.com[1])))


def velocity_to_base_link(vessel: VesselModel, form: str, u: float, v: float, r: float) -> tuple[float, float]:
    if form == "exact":
        return u, v
    return base_link_velocity(u, v, r, (float(vessel.com[0]), float(vessel.com[1])))


def step_size_sensitivity(
    vessel: VesselModel,
    maneuver: str,
    duration: float,
    environment: Environment,
    form: str,
    dt: float,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, float] | None:
    """How much the 3-DOF model's own track moves when its time step is divided by 4.

    The maneuver rule drives the model at ``dt`` and at ``dt/4`` (no wind: the
    gust samples are MuJoCo's); the largest distance between the two tracks, as a
    percentage of the path, is the floor below which no model-vs-model agreement
    can be read on this maneuver (large for an unstable hull in a zig-zag, where
    the reversal times are quantised to a step). None when ``should_stop`` ended it.
    """
    names = list(vessel.params.thruster_names)
    runs = []
    for h in (dt, dt / 4):
        model = fossen_for(vessel, Environment(current=environment.current), form, np.zeros((1, 3)), h)
        man = Maneuver(maneuver, vessel)
        commands: Callable | np.ndarray
        if man.steers_by_heading:
            commands = lambda t, s, man=man: np.array([man.commands(t, float(s[2]))[n] for n in names])  # noqa: E731
        else:  # a schedule in time: the whole run in compiled code
            commands = man.schedule(h * np.arange(max(1, int(round(duration / h))) + 1), names)
        runs.append(model.simulate(duration, h, commands, should_stop=should_stop))
        if should_stop is not None and should_stop():
            return None
    a, b = runs
    err = np.hypot(a.x - np.interp(a.t, b.t, b.x), a.y - np.interp(a.t, b.t, b.y))
    path = a.path_length
    return {
        "dt": dt,
        "max_track_difference": float(err.max()),
        "max_track_difference_percent_of_path": 100 * float(err.max()) / path if path > 0 else 0.0,
    }


def pair_metrics(pair: Pair, maneuver: str) -> dict[str, Any]:
    a, b = pair.mujoco, pair.fossen
    n = min(a.n, b.n)
    if n < 2:
        return {"samples": n}
    col = lambda r, c: r.column(c)[:n]  # noqa: E731
    err = np.hypot(col(a, "x") - col(b, "x"), col(a, "y") - col(b, "y"))
    path = float(np.sum(np.hypot(np.diff(col(a, "x")), np.diff(col(a, "y")))))
    dpsi = np.abs(np.vectorize(wrap_angle)(col(a, "yaw") - col(b, "yaw")))
    out: dict[str, Any] = {
        "duration": float(col(a, "t")[-1]),
        "path_length": path,
        "max_position_error": float(np.max(err)),
        "rms_position_error": float(np.sqrt(np.mean(err**2))),
        "max_position_error_percent_of_path": 100 * float(np.max(err)) / path if path > 0 else None,
        "final_position_error": float(err[-1]),
        "max_heading_error_deg": math.degrees(float(np.max(dpsi))),
        "max_speed_error": float(np.max(np.abs(col(a, "u") - col(b, "u")))),
        "max_sway_error": float(np.max(np.abs(col(a, "v") - col(b, "v")))),
        "max_yaw_rate_error": float(np.max(np.abs(col(a, "r") - col(b, "r")))),
        "mujoco_max_abs_roll_deg": math.degrees(float(np.max(np.abs(col(a, "roll"))))),
        "mujoco_max_abs_pitch_deg": math.degrees(float(np.max(np.abs(col(a, "pitch"))))),
        "interrupted": pair.interrupted,
    }
    if maneuver == "turning-circle":
        out["imo"] = {
            "mujoco": imo_turning(col(a, "t"), col(a, "x"), col(a, "y"), col(a, "yaw"), TURN_START),
            "fossen3dof": imo_turning(col(b, "t"), col(b, "x"), col(b, "y"), col(b, "yaw"), TURN_START),
        }
    elif maneuver == "zigzag":
        out["imo"] = {
            "mujoco": imo_zigzag(col(a, "t"), col(a, "yaw"), TURN_START, ZIGZAG_ANGLE),
            "fossen3dof": imo_zigzag(col(b, "t"), col(b, "yaw"), TURN_START, ZIGZAG_ANGLE),
        }
    elif maneuver == "speed-step":
        out["steady_speed"] = {"mujoco": float(col(a, "u")[-1]), "fossen3dof": float(col(b, "u")[-1])}
    return out
