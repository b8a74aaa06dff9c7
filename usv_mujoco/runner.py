"""Run a simulation for a duration: commands or a controller in, a log out.

Fixed order every control period: read state → controller → commands →
physics step → record. A stop request (SIGINT/SIGTERM through
:class:`StopFlag`) ends the loop after the current step, and the caller
still gets everything recorded so far.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from usv_mujoco.frames import quat_to_euler_zyx, quat_to_mat
from usv_mujoco.recorder import Recorder, log_columns
from usv_mujoco.simulation import Simulation


class Controller(Protocol):
    """What the runner needs from a closed-loop controller (e.g. the Autopilot)."""

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]: ...


class StopFlag:
    """Set by SIGINT/SIGTERM while installed; the run loop polls it."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""
        self._saved: dict[int, object] = {}

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        self.requested = True
        self.signal_name = signal.Signals(signum).name

    def __enter__(self) -> StopFlag:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._saved[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not in the main thread
                pass
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]


class Progress:
    """A one-line progress bar on stderr, shown only for runs longer than ``after`` s of wall time."""

    def __init__(self, total: float, enabled: bool = True, after: float = 2.0) -> None:
        self.total = total
        self.enabled = enabled and total > 0
        self.after = after
        self.start = time.perf_counter()
        self.last = self.start
        self.shown = False

    def update(self, t: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.start < self.after or now - self.last < 0.25:
            return
        self.last = now
        self.shown = True
        frac = min(t / self.total, 1.0)
        bar = "#" * int(30 * frac)
        rtf = t / max(now - self.start, 1e-9)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {t:8.2f} / {self.total:.2f} s  {rtf:7.1f}x real time")
        sys.stderr.flush()

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


@dataclass
class RunResult:
    recorder: Recorder
    wall_time: float
    interrupted: bool
    stop_reason: str
    error: str | None = None


def record_row(sim: Simulation, extra: tuple[float, ...], row: np.ndarray) -> None:
    """Fill ``row`` with the current state, thruster data and extras (column order of log_columns)."""
    d = sim.data
    q = d.qpos
    rot = quat_to_mat(q[3:7])
    roll, pitch, yaw = quat_to_euler_zyx(q[3:7])
    v = rot.T @ d.qvel[0:3]
    row[0] = d.time
    row[1:4] = q[0:3]
    row[4:7] = (roll, pitch, yaw)
    row[7:10] = v
    row[10:13] = d.qvel[3:6]
    tb = sim.thrusters
    n = len(tb.names)
    k = 13
    for i in range(n):
        row[k] = tb.commands[i]
        row[k + 1] = tb.thrust[i]
        k += 2
    for i in range(n):
        row[k] = tb.angles[i]
        row[k + 1] = float(tb.saturated[i])
        k += 2
    row[k : k + len(extra)] = extra


def run_simulation(
    sim: Simulation,
    duration: float,
    commands: Mapping[str, float] | None = None,
    angles: Mapping[str, float] | None = None,
    controller: Controller | None = None,
    schedule: Callable[[float], Mapping[str, float] | None] | None = None,
    extra_columns: tuple[str, ...] = (),
    extra_values: Callable[[float], tuple[float, ...]] | None = None,
    stop: StopFlag | None = None,
    progress: bool = True,
    record_every: int = 1,
) -> RunResult:
    """Step ``sim`` for ``duration`` [s] and record every ``record_every`` steps.

    Args:
        commands / angles: constant open-loop thruster commands/angles by name.
        controller: closed loop; its commands replace ``commands`` each step.
        schedule: optional ``f(t) -> commands`` for open-loop maneuvers.
        extra_columns / extra_values: additional logged columns and their values at time t.
        stop: a StopFlag polled every step.
    """
    n_steps = int(math.floor(duration / sim.dt + 0.5))
    columns = log_columns(sim.thrusters.names, extra_columns)
    rec = Recorder(columns, n_steps // record_every + 2)
    row = np.zeros(len(columns))
    sim.thrusters.set_commands(commands, angles)
    ex = extra_values or (lambda t: ())
    record_row(sim, ex(sim.time), row)
    rec.append(row)
    bar = Progress(n_steps * sim.dt, enabled=progress)
    start = time.perf_counter()
    interrupted, reason, error = False, "completed", None
    try:
        for k in range(1, n_steps + 1):
            if stop is not None and stop.requested:
                interrupted, reason = True, f"interrupted by {stop.signal_name or 'a stop request'}"
                break
            cmd = None
            if controller is not None:
                s = sim.state()
                cmd = controller.commands(s.t, s.position[0], s.position[1], s.euler[2], s.nu[0], s.nu[1], s.nu[5])
            elif schedule is not None:
                cmd = schedule(sim.time)
            sim.step(cmd)
            if k % record_every == 0 or k == n_steps:
                record_row(sim, ex(sim.time), row)
                rec.append(row)
            bar.update(sim.time)
    except KeyboardInterrupt:
        interrupted, reason = True, "interrupted by SIGINT"
    except Exception as exc:  # divergence etc.: keep what was recorded
        from usv_mujoco.errors import UsvError

        if not isinstance(exc, UsvError):
            raise
        reason, error = "error", str(exc)
    finally:
        bar.close()
    return RunResult(rec, time.perf_counter() - start, interrupted, reason, error)
