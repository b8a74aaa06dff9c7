"""The simulation thread: steps a Simulation at real time × a factor, under one lock.

Every ``tick`` [s] of wall time the thread takes :attr:`RealTimeLoop.lock`
and runs as many ``Simulation.step`` calls as keep simulated time at
``t_anchor + factor · (wall - wall_anchor)`` (for at most ``max_hold`` [s]
before it lets go of the lock); each step takes its commands from the
:class:`~usv_mujoco.viewer.pilot.Pilot`. If the machine cannot keep up, a
backlog beyond ``max_lag`` [s] of wall time is dropped and the anchor moves
(the simulation slows down instead of freezing the viewer); the measured
real-time factor shows it.

Everything else that touches the simulation (GUI callbacks, the renderer's
:meth:`RealTimeLoop.snapshot`) takes the same lock, so no reader sees a
half-finished step. The lock is re-entrant: a viser callback fired by a
programmatic GUI change made while holding it does not deadlock.

A :class:`~usv_mujoco.errors.UsvError` from a step (divergence) pauses the
loop and is kept in :attr:`RealTimeLoop.error` until :meth:`RealTimeLoop.reset`.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.runs.loop import drive
from usv_mujoco.viewer.pilot import Pilot

__all__ = ["History", "RealTimeLoop", "Snapshot"]

MIN_FACTOR, MAX_FACTOR = 0.01, 100.0


@dataclass
class Snapshot:
    """A consistent copy of what the viewer shows, taken under the lock.

    Attributes:
        t: simulated time [s]; steps: steps since the last reset.
        position: base_link origin, world ENU [m]; quat: hull orientation (w, x, y, z).
        euler: (roll, pitch, yaw) [rad]; nu: [u, v, w, p, q, r] body FLU [m/s, rad/s].
        commands, thrust [N], angles [rad]: per thruster (bank order).
        thrust_points, thrust_directions: (n, 3) body frame, at the current angles.
        body_xpos, body_xquat: world pose of every body (MuJoCo's last kinematics pass).
        wind_world: wind velocity incl. gust, world ENU [m/s].
        elevation: the simulation's η(x, y, t) [m] (the function buoyancy uses);
        waves: whether waves are on (False: η = 0 everywhere).
        water_level: calm water height [m].
        mode, speed_setpoint [m/s], heading_setpoint [rad]: the pilot's state.
        paused, realtime_factor (target), measured_rtf, error: loop state.
        epoch: increments on every reset (consumers clear trails/plots).
        lidar_points: a task's last lidar scan, its hits (n, 3) in world ENU [m] (None: no lidar).
    """

    t: float
    steps: int
    position: np.ndarray
    quat: np.ndarray
    euler: tuple[float, float, float]
    nu: np.ndarray
    commands: np.ndarray
    thrust: np.ndarray
    angles: np.ndarray
    thrust_points: np.ndarray
    thrust_directions: np.ndarray
    body_xpos: np.ndarray
    body_xquat: np.ndarray
    wind_world: np.ndarray
    elevation: Callable
    waves: bool
    water_level: float
    mode: str
    speed_setpoint: float | None
    heading_setpoint: float | None
    paused: bool
    realtime_factor: float
    measured_rtf: float
    error: str | None
    epoch: int
    names: tuple[str, ...] = field(default=())
    lidar_points: np.ndarray | None = None


class History:
    """Ring buffers of t, x, y, u, speed setpoint and commands, sampled every ``interval`` [s].

    Preallocated (no growth per sample). :meth:`arrays` returns copies in time order.
    """

    def __init__(self, n_thrusters: int, capacity: int = 1200, interval: float = 0.1) -> None:
        self.capacity = capacity
        self.interval = interval
        self._t = np.zeros(capacity)
        self._xy = np.zeros((capacity, 2))
        self._u = np.zeros(capacity)
        self._sp = np.zeros(capacity)
        self._cmd = np.zeros((capacity, n_thrusters))
        self._n = 0
        self._head = 0
        self._next_t = -math.inf

    def clear(self) -> None:
        self._n = 0
        self._head = 0
        self._next_t = -math.inf

    def due(self, t: float) -> bool:
        return t >= self._next_t

    def append(self, t: float, x: float, y: float, u: float, setpoint: float, commands: np.ndarray) -> None:
        i = self._head
        self._t[i] = t
        self._xy[i] = (x, y)
        self._u[i] = u
        self._sp[i] = setpoint
        self._cmd[i] = commands
        self._head = (i + 1) % self.capacity
        self._n = min(self._n + 1, self.capacity)
        self._next_t = t + self.interval - 1e-9

    def __len__(self) -> int:
        return self._n

    def arrays(self, last: int | None = None) -> dict[str, np.ndarray]:
        """{"t", "xy", "u", "setpoint", "commands"}, oldest first (the ``last`` samples)."""
        n = self._n if last is None else min(last, self._n)
        idx = (self._head - n + np.arange(n)) % self.capacity
        return {
            "t": self._t[idx],
            "xy": self._xy[idx],
            "u": self._u[idx],
            "setpoint": self._sp[idx],
            "commands": self._cmd[idx],
        }


class _PilotDrive:
    """The viewer's driver (:class:`usv_mujoco.runs.loop.Driver`): every step the pilot's inputs (open-loop
    sliders, the autopilot or the task's controller), then what the pilot samples and the history's sample."""

    control_every = 1
    compiled = None

    def __init__(self, loop: RealTimeLoop) -> None:
        self.loop = loop

    def start(self, sim) -> None:
        pass

    def before_period(self, sim) -> None:
        self.loop.pilot.before_step(sim)

    def after_step(self, sim) -> None:
        self.loop.pilot.after_step(sim)
        self.loop._record()


class _Deadline:
    """A stop request that comes once the wall clock passes ``deadline`` [s, perf_counter] (checked every 16
    polls: the lock is released within max_hold, and the clock is not read every step)."""

    def __init__(self, deadline: float) -> None:
        self.deadline = deadline
        self.polls = 0

    @property
    def requested(self) -> bool:
        self.polls += 1
        return self.polls % 16 == 1 and self.polls > 1 and time.perf_counter() > self.deadline


class RealTimeLoop:
    """Runs ``sim`` in a background thread at ``realtime_factor`` × real time.

    Args:
        sim: the Simulation (owned by this loop while it runs).
        pilot: gives each step's commands.
        realtime_factor: simulated seconds per wall second, in [0.01, 100].
        tick: wall period of the loop [s].
        max_lag: largest backlog of wall time that is caught up [s]; beyond it time is dropped.
        max_hold: longest the loop holds the lock per tick [s] (keeps the GUI responsive).
        on_error: called (outside the lock) with the message when a step fails.
    """

    def __init__(
        self,
        sim,
        pilot: Pilot,
        realtime_factor: float = 1.0,
        tick: float = 0.01,
        max_lag: float = 0.25,
        max_hold: float = 0.05,
        on_error: Callable[[str], None] | None = None,
    ) -> None:
        self.sim = sim
        self.pilot = pilot
        self.lock = threading.RLock()
        self.tick = tick
        self.max_lag = max_lag
        self.max_hold = max_hold
        self.on_error = on_error
        self._factor = check_factor(realtime_factor)
        self._paused = False
        self.error: str | None = None
        self.epoch = 0
        self._anchor: tuple[float, float] | None = None
        self._rtf_samples: deque[tuple[float, float]] = deque(maxlen=200)
        self.history = History(len(sim.thrusters.names))
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        pilot.start(sim)
        self._record()

    # ------------------------------------------------------------ lifecycle
    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="usv-mujoco-sim", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ------------------------------------------------------------- controls
    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        with self.lock:
            self._paused = True
            self._anchor = None

    def resume(self) -> None:
        with self.lock:
            self._paused = False
            self._anchor = None

    @property
    def realtime_factor(self) -> float:
        return self._factor

    @realtime_factor.setter
    def realtime_factor(self, value: float) -> None:
        value = check_factor(value)
        with self.lock:
            self._factor = value
            self._anchor = None

    def reset(self) -> None:
        """Simulation back to its initial state; clears the error, history and controller memory."""
        with self.lock:
            self.sim.reset()
            self.pilot.reset(self.sim)
            self.error = None
            self.epoch += 1
            self._anchor = None
            self._rtf_samples.clear()
            self.history.clear()
            self._record()

    # ----------------------------------------------------------------- loop
    def _run(self) -> None:
        while not self._stop.is_set():
            started = time.perf_counter()
            failure = None
            with self.lock:
                try:
                    self._advance(started)
                except UsvError as exc:
                    failure = self._fail(str(exc))
            if failure is not None and self.on_error is not None:
                self.on_error(failure)
            self._stop.wait(max(0.0, self.tick - (time.perf_counter() - started)))

    def _fail(self, message: str) -> str:
        self.error = message
        self._paused = True
        self._anchor = None
        return message

    def _advance(self, now: float) -> None:
        """Step until simulated time catches up with the anchored wall clock (lock held)."""
        sim = self.sim
        if self._paused or self.error is not None:
            self._rtf_samples.clear()
            return
        if self._anchor is None:
            self._anchor = (now, sim.time)
        wall0, sim0 = self._anchor
        dt = sim.dt
        target = sim0 + self._factor * (now - wall0)
        n = int(math.floor((target - sim.time) / dt + 1e-9))
        n_max = max(1, int(math.ceil(self._factor * self.max_lag / dt)))
        if n > n_max:  # cannot keep up: drop the backlog
            n = n_max
            self._anchor = (now, sim.time + n * dt)
        # the rest is caught up next tick (within max_lag) when the lock has been held for max_hold
        end = drive(sim, _PilotDrive(self), n, stop=_Deadline(now + self.max_hold))
        end.raise_unfinished()
        self._rtf_samples.append((now, sim.time))

    def _record(self) -> None:
        sim = self.sim
        h = self.history
        t = sim.time
        if not h.due(t):
            return
        q = sim.data.qpos
        s = sim.state()
        sp = self.pilot.speed_setpoint
        h.append(t, q[0], q[1], s.nu[0], 0.0 if sp is None else sp, sim.thrusters.commands)

    def measured_rtf(self) -> float:
        """Simulated seconds per wall second over the last ~1 s (0 when paused)."""
        samples = self._rtf_samples
        if self._paused or len(samples) < 2:
            return 0.0
        w1, s1 = samples[-1]
        for w0, s0 in samples:
            if w1 - w0 <= 1.0:
                break
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0

    # ------------------------------------------------------------- readouts
    def snapshot(self) -> Snapshot:
        """A consistent copy of the simulation and pilot state."""
        with self.lock:
            sim = self.sim
            st = sim.state()
            tb = sim.thrusters
            n = len(tb.names)
            points = np.zeros((n, 3))
            dirs = np.zeros((n, 3))
            for i in range(n):
                p, d = tb.point_and_direction(i)
                points[i] = p
                dirs[i] = d
            return Snapshot(
                t=st.t,
                steps=sim.steps,
                position=st.position,
                quat=np.array(sim.data.qpos[3:7]),
                euler=st.euler,
                nu=st.nu,
                commands=tb.commands.copy(),
                thrust=tb.thrust.copy(),
                angles=tb.angles.copy(),
                thrust_points=points,
                thrust_directions=dirs,
                body_xpos=np.array(sim.data.xpos),
                body_xquat=np.array(sim.data.xquat),
                wind_world=np.array(sim.wind_world),
                elevation=sim.elevation,
                waves=sim.waves is not None,
                water_level=float(sim.params.buoyancy.water_level),
                mode=self.pilot.mode,
                speed_setpoint=self.pilot.speed_setpoint,
                heading_setpoint=self.pilot.heading_setpoint,
                paused=self._paused,
                realtime_factor=self._factor,
                measured_rtf=self.measured_rtf(),
                error=self.error,
                epoch=self.epoch,
                names=tuple(tb.names),
                lidar_points=self.pilot.lidar_points(),
            )

    def history_arrays(self, last: int | None = None) -> dict[str, np.ndarray]:
        with self.lock:
            return self.history.arrays(last)


def check_factor(value: float) -> float:
    """Validate a real-time factor (simulated s per wall s)."""
    if not isinstance(value, (int, float)) or not math.isfinite(value) or not MIN_FACTOR <= value <= MAX_FACTOR:
        raise UsvError(f"real-time factor must be in [{MIN_FACTOR:g}, {MAX_FACTOR:g}], got {value!r}")
    return float(value)
