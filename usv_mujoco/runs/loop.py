"""Run a simulation for a duration: commands or a controller in, a log out.

Fixed order every control period: read state → controller → commands →
physics step → record. A stop request (SIGINT/SIGTERM through
:class:`StopFlag`) ends the loop after the current step, and the caller
still gets everything recorded so far.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np

from usv_mujoco.errors import DivergenceError, UsvError
from usv_mujoco.io.status_line import StatusLine
from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.runs.log import LOG_FORMAT, STATE_COLUMNS, CsvStream, LogExtras, Recorder, StateLog

#: rows converted and appended to a streamed log at a time
LOG_CHUNK = 4096
#: most steps in one call of the compiled loop: a stop request and the progress line wait at most this long
BLOCK_STEPS = 25_000


class Controller(Protocol):
    """What the runner needs from a closed-loop controller (e.g. the Autopilot)."""

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]: ...


class StopFlag:
    """Set by SIGINT/SIGTERM while installed; long loops poll it.

    The first signal only sets the flag, so the run ends after the current
    step and its outputs are still written. Later signals never interrupt
    anything half-way (an exception raised at an arbitrary point could leave
    a file or a library's state half-made): they set :attr:`repeated`, which
    optional work (the plots) polls to skip what is left. The first signal
    decides the exit status.

    Attributes:
        requested: a stop was requested.
        repeated: another signal came after the first (skip optional work).
        signal_name: ``"SIGINT"`` or ``"SIGTERM"`` (empty before a signal).
        signum: the first signal's number (0 before a signal); exit status 128 + signum.
    """

    def __init__(self) -> None:
        self.requested = False
        self.repeated = False
        self.signal_name = ""
        self.signum = 0
        self._saved: dict[int, object] = {}
        self._wakeup: tuple[int, int] | None = None  # pipe the C-level handler writes arriving signals to
        self._saved_wakeup = -1

    def _first_arrived(self, signum: int) -> int:
        """The signal that arrived first: Python runs pending handlers in signal-number order, so two
        signals during one long C call would otherwise look like SIGINT came first. The wakeup pipe
        holds them in the order the operating system delivered them."""
        if self._wakeup is None:
            return signum
        try:
            arrived = os.read(self._wakeup[0], 64)
        except OSError:  # nothing pending (BlockingIOError) or the pipe is gone
            return signum
        return arrived[0] if arrived else signum

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        if self.requested:
            self.repeated = True
            return
        first = self._first_arrived(int(signum))
        self.requested = True
        self.signum = first
        self.signal_name = signal.Signals(first).name

    @property
    def exit_status(self) -> int:
        """128 + the signal number (130 for SIGINT, 143 for SIGTERM); 0 without a signal."""
        return 128 + self.signum if self.signum else 0

    def __enter__(self) -> StopFlag:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._saved[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not in the main thread
                pass
        if self._saved:
            r, w = os.pipe()
            os.set_blocking(r, False)
            os.set_blocking(w, False)
            try:
                self._saved_wakeup = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
                self._wakeup = (r, w)
            except ValueError:  # pragma: no cover - main thread checked above
                os.close(r)
                os.close(w)
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)  # type: ignore[arg-type]
        self._saved.clear()
        if self._wakeup is not None:
            signal.set_wakeup_fd(self._saved_wakeup)
            for fd in self._wakeup:
                os.close(fd)
            self._wakeup = None


class Progress(StatusLine):
    """Progress of a simulated span of ``total`` s, on stderr for runs longer than ``after`` s of wall time.

    On a terminal: a one-line bar redrawn in place four times a second. Otherwise (a pipe, a log file,
    CI): a plain line ``usv-mujoco: progress: ...`` when ``after`` has passed and then every ``every``
    s (:class:`usv_mujoco.io.status_line.StatusLine`).
    """

    def __init__(self, total: float, enabled: bool = True, **line) -> None:
        """``total``: the simulated span [s]; ``line``: :class:`StatusLine`'s ``after``, ``stream``,
        ``interactive`` and ``every``."""
        super().__init__(enabled and total > 0, **line)
        self.total = total

    def update(self, t: float) -> None:
        """The simulation has reached ``t`` [s]."""
        if not self.due():
            return
        frac = min(t / self.total, 1.0)
        rtf = t / max(self.elapsed(), 1e-9)
        if self.interactive:
            bar = "#" * int(30 * frac)
            self.show(f"[{bar:<30}] {100 * frac:5.1f}%  t = {t:8.2f} / {self.total:.2f} s  {rtf:7.1f}x real time")
        else:
            self.show(
                f"usv-mujoco: progress: t = {t:.2f} / {self.total:.2f} s ({100 * frac:.1f} %), {rtf:.1f}x real time"
            )


@dataclass
class RunResult:
    """What :func:`run_simulation` returns.

    Attributes:
        recorder: the log (every recorded row up to the stop).
        wall_time: seconds of wall time the loop took.
        interrupted: a stop was requested (signal or KeyboardInterrupt).
        stop_reason: ``"completed"``, ``"interrupted by SIGINT"``/``"... SIGTERM"`` or ``"error"``.
        error: the message of the error that ended the run (e.g. a DivergenceError), else None.
        exit_status: the status a CLI should exit with: 0, 2 (error) or 128 + signal number.
    """

    recorder: Recorder
    wall_time: float
    interrupted: bool
    stop_reason: str
    error: str | None = None
    exit_status: int = 0
    readings: list | None = None


def run_simulation(
    sim: Simulation,
    duration: float,
    commands: Mapping[str, float] | None = None,
    angles: Mapping[str, float] | None = None,
    controller: Controller | None = None,
    schedule: Callable[[float], Mapping[str, float] | None] | None = None,
    log_extras: LogExtras | None = None,
    stop: StopFlag | None = None,
    progress: bool = True,
    record_every: int = 1,
    control_every: int = 1,
    log_path: os.PathLike | str | None = None,
    sensors=None,
    after_step: Callable[[Simulation], None] | None = None,
    log_format: str = LOG_FORMAT,
) -> RunResult:
    """Step ``sim`` for ``duration`` [s] and record every ``record_every`` steps.

    Args:
        commands / angles: constant open-loop thruster commands/angles by name.
        controller: closed loop; its commands replace ``commands`` each step.
        schedule: optional ``f(t) -> commands`` for open-loop maneuvers.
        log_extras: additional logged columns, computed from the samples of their probes (:class:`LogExtras`).
        stop: a StopFlag polled every step (by the compiled loop, every call: at most BLOCK_STEPS steps); when
            set, the loop ends there.
        progress: show progress on stderr (see :class:`Progress`).
        record_every: record every N-th step (and always the last one) [-].
        control_every: call the controller every N-th step (commands held in between) [-].
        log_path: stream the log to this CSV while running (see :class:`LogWriter`): at any moment its
            temporary file holds every row up to the last chunk; it is renamed to ``log_path`` at the end.
        sensors: a :class:`usv_mujoco.sensors.models.SensorSuite` polled after every step; its readings are in
            the result's ``readings``.
        after_step: ``f(sim)`` called after every physics step (after the sensors), e.g. a task's scoring.
        log_format: printf format of the streamed log's numbers (``%.17g``: every double exactly).

    Returns:
        A RunResult. A UsvError raised by a step (DivergenceError) and a stop
        request end the loop without raising: the rows recorded so far are kept.

    Raises:
        UsvError: the streamed log cannot be written (disk full...): its temporary file is removed.
    """
    if not isinstance(record_every, int) or record_every < 1:
        raise UsvError(f"record_every must be an integer >= 1, got {record_every!r}")
    n_steps = int(math.floor(duration / sim.dt + 0.5))
    if not isinstance(control_every, int) or control_every < 1:
        raise UsvError(f"control_every must be an integer >= 1, got {control_every!r}")
    log = StateLog(sim, log_extras, n_steps // record_every + 2)
    writer = LogWriter(log, log_path, log_format) if log_path is not None else None
    sim.thrusters.set_commands(commands, angles)
    log.append(sim)
    readings: list | None = [] if sensors is not None else None
    bar = Progress(n_steps * sim.dt, enabled=progress)
    start = time.perf_counter()
    interrupted, reason, error, status = False, "completed", None, 0
    t_prev = sim.time
    resets_before = mujoco_resets(sim)
    period = compiled_period(controller, schedule, sensors, after_step, record_every, control_every)

    def record(k: int, t_now: float, logged: bool = False) -> None:
        """After step k: the log row when one is due (unless ``logged`` already), the chunks streamed, the
        progress."""
        if not logged and (k % record_every == 0 or k == n_steps):
            log.append(sim)
        if writer is not None and log.n - log.converted >= LOG_CHUNK:
            writer.flush()
        bar.update(t_now)

    try:
        if period:  # blocks of whole control periods in the compiled loop (the autopilot, the log in it)
            most = max(period, min(BLOCK_STEPS, LOG_CHUNK * record_every) // period * period)
            k = 0
            while k < n_steps:
                if stop is not None and stop.requested:
                    interrupted, (reason, status) = True, stop_reason(stop)
                    break
                n = min(most, n_steps - k)
                if controller is not None:
                    controller.apply(sim.time)  # the setpoints due now, constant up to the next change
                    n = min(n, period * periods_before(controller.next_change(sim.time), sim.time, period * sim.dt))
                    sim.advance(n, control=controller.autopilot, control_every=control_every, log=log,
                                log_every=record_every, log_phase=k % record_every)  # fmt: skip
                else:
                    sim.advance(n, log=log, log_every=record_every, log_phase=k % record_every)
                k += n
                t_now = sim.time
                if t_now <= t_prev or (k == n and mujoco_resets(sim) > resets_before):
                    raise_mujoco_reset(sim, t_prev)
                t_prev = t_now
                record(k, t_now, logged=k % record_every == 0)
            else:
                sim.check_divergence()
        else:
            for k in range(1, n_steps + 1):
                if stop is not None and stop.requested:
                    interrupted, (reason, status) = True, stop_reason(stop)
                    break
                cmd = None
                if controller is not None:
                    if (k - 1) % control_every == 0:
                        cmd = controller.commands(*sim.planar_state())
                elif schedule is not None:
                    cmd = schedule(sim.time)
                sim.step(cmd)
                t_now = sim.time
                # MuJoCo resets the state (time included) when it meets a NaN or huge value; after the first
                # step the time going back shows it, for free; the first step reads MuJoCo's warning counters.
                if t_now <= t_prev or (k == 1 and mujoco_resets(sim) > resets_before):
                    raise_mujoco_reset(sim, t_prev)
                t_prev = t_now
                if readings is not None:
                    readings += sensors.poll()
                if after_step is not None:
                    after_step(sim)
                record(k, t_now)
            else:
                sim.check_divergence()  # the last step's state (a backend may check one step late)
    except KeyboardInterrupt:  # Ctrl-C without a StopFlag (Python's own handler): keep the log all the same
        interrupted, reason, status = True, "interrupted by SIGINT", 130
    except LogWriteError as exc:  # the disk is full...: nothing more can be kept
        writer.discard()  # type: ignore[union-attr]
        raise UsvError(str(exc)) from None
    except UsvError as exc:  # divergence etc.: keep what was recorded
        reason, error, status = "error", str(exc), 2
    except BaseException:
        if writer is not None:
            writer.discard()
        raise
    finally:
        bar.close()
    rec = log.to_recorder()
    if error is not None:
        drop_non_finite_tail(rec)
    if writer is not None:
        writer.finish(rec.n)
    return RunResult(rec, time.perf_counter() - start, interrupted, reason, error, status, readings)


def stop_reason(stop: StopFlag) -> tuple[str, int]:
    """(stop reason, exit status) of a requested stop."""
    return f"interrupted by {stop.signal_name or 'a stop request'}", stop.exit_status or 130


def compiled_period(controller, schedule, sensors, after_step, record_every: int, control_every: int) -> int:
    """The steps that calls of the compiled loop come in multiples of (keeping the step-by-step loop's
    trajectory and log), or 0: step by step.

    Open loop: 1. Closed loop (a :class:`SetpointSchedule` of an :class:`Autopilot`, its setpoints applied
    before each control period): a control period, when the log rows fall on period ends. Sensors, a
    per-step hook or a command schedule need the step-by-step loop.
    """
    from usv_mujoco.controllers.autopilot import Autopilot
    from usv_mujoco.physics import kernel

    if not kernel.HAVE_LOOP or sensors is not None or after_step is not None or schedule is not None:
        return 0
    if controller is None:
        return 1
    if isinstance(getattr(controller, "autopilot", None), Autopilot) and hasattr(controller, "next_change"):
        return control_every if record_every % control_every == 0 else 0
    return 0


def periods_before(t_change: float, t: float, period: float) -> int:
    """Control periods from ``t`` [s] that all start before the setpoints change at ``t_change`` [s] (at least
    1: the first starts at ``t``, its setpoints applied)."""
    if not math.isfinite(t_change):
        return sys.maxsize
    return max(1, int(math.floor((t_change - t) / period)))


class LogWriteError(UsvError):
    """The streamed log could not be written (the message names the file)."""


class LogWriter:
    """Streams a :class:`StateLog` to a CSV while the run goes (:class:`usv_mujoco.runs.log.CsvStream`).

    Rows are converted and appended in chunks; a chunk stops before the first
    row whose state is not finite (recorded as a divergence begins), which
    waits for the end, when :func:`drop_non_finite_tail` has decided which
    rows the log keeps. Each chunk is formatted in memory and written with
    one call, so the file only grows by whole lines.
    """

    def __init__(self, log: StateLog, path: os.PathLike | str, number_format: str = LOG_FORMAT) -> None:
        self.log = log
        self.written = 0
        try:
            self.stream = CsvStream(path, log.columns, number_format)
        except OSError as exc:
            raise UsvError(write_error(path, exc)) from None

    def _append(self, upto: int) -> None:
        rows = self.log.table.data[self.written : upto]
        try:
            self.stream.write(rows)
        except OSError as exc:
            raise LogWriteError(write_error(self.stream.path, exc)) from None
        self.written = upto

    def flush(self) -> None:
        """Convert the pending rows and append the finite ones (up to the first that is not)."""
        self.log.convert()
        pending = self.log.table.data[self.written : self.log.converted, : len(STATE_COLUMNS)]
        bad = ~np.all(np.isfinite(pending), axis=1)
        upto = self.written + int(np.argmax(bad)) if bad.any() else self.log.converted
        if upto > self.written:
            self._append(upto)

    def finish(self, n_rows: int) -> None:
        """Append the rows up to ``n_rows`` and rename the file to its name."""
        try:
            if n_rows > self.written:
                self._append(n_rows)
            self.stream.commit()
        except LogWriteError as exc:
            self.stream.discard()
            raise UsvError(str(exc)) from None
        except OSError as exc:
            raise UsvError(write_error(self.stream.path, exc)) from None

    def discard(self) -> None:
        self.stream.discard()


def write_error(path, exc: OSError) -> str:
    """One line for an I/O error on ``path``."""
    return f"cannot write {path}: {exc.strerror or exc}"


def drop_non_finite_tail(rec: Recorder) -> None:
    """Forget trailing rows whose state is not finite (recorded just before a divergence was detected)."""
    n_state = len(STATE_COLUMNS)
    while rec.n > 1 and not np.all(np.isfinite(rec.data[rec.n - 1, :n_state])):
        rec.n -= 1


def mujoco_resets(sim: Simulation) -> int:
    """How many times MuJoCo met a bad qpos/qvel/qacc (and reset the state) in ``sim.data``."""
    w = sim.data.warning
    return sum(int(w[int(k)].number) for k in _BAD_VALUE_WARNINGS)


_BAD_VALUE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def raise_mujoco_reset(sim: Simulation, t_before: float) -> None:
    """Report MuJoCo's automatic reset (it met a NaN or a value beyond 1e10 in qpos/qvel/qacc) as a divergence."""
    raise DivergenceError(
        f"simulation diverged at t = {t_before + sim.dt:.3f} s (step {sim.steps}): MuJoCo found a non-finite or huge "
        "position, velocity or acceleration and reset the state; likely cause: forces out of range "
        "(huge commands, waves or wind, or a model with tiny mass/inertia)"
    )
