"""The step loop: the one function that advances a simulation, for every user of it.

A run, a task, the MuJoCo side of a comparison, a sweep's run, an environment's episode and the viewer
all step their simulation through :func:`drive`, each with its own :class:`Driver`. The order is fixed::

    driver.start(sim)                       once, before the first log sample (by the caller: run_for
                                            does; an episode or the viewer steps on from where it is)
    every control period (control_every steps):
        driver.before_period(sim)           commands for the period that starts now
        every physics step:
            sim.step()
            driver.after_step(sim)          what the step leaves to record (sensors, scoring, inputs)
            log sample when due; log chunk streamed when full; progress

A driver that offers a compiled form (:attr:`Driver.compiled`, a :class:`CompiledDrive`) is stepped in
blocks of whole control periods by the kernel's own loop instead (its law inside the loop, the log samples
written there too): the same trajectory and the same log. The compiled form is chosen by what the driver
offers, never by its type. A stop request ends the loop after the current step (or block), a
KeyboardInterrupt likewise; an end condition that holds (``until``: a task that finished) ends it the same
way, as a completed run; a :class:`~usv_mujoco.errors.UsvError` from a step (a divergence, diagnosed by
the simulation: :meth:`~usv_mujoco.physics.simulation.Simulation.check_divergence`) ends it with the error;
either way everything recorded so far is kept.

:func:`run_for` is the loop for a duration with a streamed log, as a run (``usv-mujoco run``, a task, a
sweep's run) uses it.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any

from usv_mujoco.errors import UsvError
from usv_mujoco.io.status_line import Progress
from usv_mujoco.runs.log import (
    LOG_FORMAT,
    LogExtras,
    LogWriteError,
    LogWriter,
    Recorder,
    StateLog,
    drop_non_finite_tail,
)
from usv_mujoco.runs.protocols import Driver, EndCondition, Steppable, StopRequest

__all__ = ["BLOCK_STEPS", "LOG_CHUNK", "LoopEnd", "RunResult", "drive", "drive_streamed", "run_for"]

#: rows converted and appended to a streamed log at a time
LOG_CHUNK = 4096
#: most steps in one call of the compiled loop: a stop request and the progress line wait at most this long
BLOCK_STEPS = 25_000


@dataclass(frozen=True)
class LoopEnd:
    """How :func:`drive` ended.

    Attributes:
        steps: physics steps taken.
        stopped: a stop request ended it; keyboard: a KeyboardInterrupt did (Python's own SIGINT handler).
        finished: the end condition held (a task finished): the loop ended early, completed.
        error: the message of the UsvError that ended it (a divergence...), else None.
        failure: that UsvError itself (its type and traceback: a DivergenceError...).
    """

    steps: int
    stopped: bool = False
    keyboard: bool = False
    error: str | None = None
    finished: bool = False
    failure: UsvError | None = field(default=None, compare=False, repr=False)

    @property
    def completed(self) -> bool:
        return not (self.stopped or self.keyboard or self.error)

    def raise_unfinished(self) -> None:
        """For a caller that keeps no partial result: raise what ended the loop early (KeyboardInterrupt, or
        the UsvError itself); nothing after a completed loop or a stop request."""
        if self.keyboard:
            raise KeyboardInterrupt
        if self.failure is not None:
            raise self.failure


def drive(sim: Steppable, driver: Driver, n_steps: int, *, log: StateLog | None = None, log_every: int = 1,
          writer: LogWriter | None = None, stop: StopRequest | None = None, progress: Progress | None = None,
          until: EndCondition | None = None) -> LoopEnd:  # fmt: skip
    """Advance ``sim`` ``n_steps`` physics steps driven by ``driver`` (module docstring).

    Args:
        log: samples after every ``log_every``-th step and after the last one (the caller takes the first,
            before :func:`drive`, after ``driver.start``).
        writer: streams the log's rows to its file a chunk (:data:`LOG_CHUNK` rows) at a time.
        stop: polled before every step (compiled: every block of at most :data:`BLOCK_STEPS` steps).
        progress: told the simulated time after every step or block.
        until: an end condition polled before every control period (a compiled driver's block ends at the
            period in which it first holds): the loop ends there, ``finished``, its last state checked.

    Returns:
        A :class:`LoopEnd`. A UsvError raised by a step ends the loop without raising; a log that cannot
        be written (:class:`~usv_mujoco.runs.log.LogWriteError`) and anything else are raised.
    """
    compiled = driver.compiled if sim.compiled_loop else None
    period = compiled.control_every if compiled is not None else 1
    if log_every % period != 0 and period % log_every != 0:  # a block of whole periods ends on a sample
        compiled = None
    k = 0
    finished = False
    try:
        if compiled is not None:
            most = max(period, min(BLOCK_STEPS, LOG_CHUNK * log_every) // period * period)
            while k < n_steps:
                if stop is not None and stop.requested:
                    return LoopEnd(k, stopped=True)
                if until is not None and until.finished:
                    finished = True
                    break
                k += compiled.block(sim, min(most, n_steps - k), log, log_every, k % log_every)
                _after(sim, log, writer, progress, k, n_steps, log_every, logged=k % log_every == 0)
        else:
            every = driver.control_every
            while k < n_steps:
                if stop is not None and stop.requested:
                    return LoopEnd(k, stopped=True)
                if k % every == 0:
                    if until is not None and until.finished:  # at a period's end, as a compiled driver's block
                        finished = True
                        break
                    driver.before_period(sim)
                sim.step()
                k += 1
                driver.after_step(sim)
                _after(sim, log, writer, progress, k, n_steps, log_every)
        sim.check_divergence()  # the last step's state (a compiled block checks its steps one step late)
        if finished:
            return LoopEnd(k, finished=True)
    except KeyboardInterrupt:  # Ctrl-C without a StopFlag (Python's own handler): what was recorded is kept
        return LoopEnd(k, keyboard=True)
    except LogWriteError:
        raise
    except UsvError as exc:  # a divergence...: what was recorded is kept
        return LoopEnd(k, error=str(exc), failure=exc)
    return LoopEnd(k)


def _after(sim, log: StateLog | None, writer: LogWriter | None, progress: Progress | None, k: int, n_steps: int,
           log_every: int, logged: bool = False) -> None:  # fmt: skip
    """After step k: the log's sample when one is due (unless ``logged`` already), a full chunk streamed, the
    progress line."""
    if log is not None:
        if not logged and (k % log_every == 0 or k == n_steps):
            log.append(sim)
        if writer is not None and log.n - log.converted >= LOG_CHUNK:
            writer.flush()
    if progress is not None:
        progress.update(sim.time)


@dataclass
class RunResult:
    """What :func:`run_for` returns.

    Attributes:
        recorder: the log (every recorded row up to the stop).
        wall_time: seconds of wall time the loop took.
        interrupted: a stop was requested (signal or KeyboardInterrupt).
        stop_reason: ``"completed"``, ``"interrupted by SIGINT"``/``"... SIGTERM"`` or ``"error"``.
        error: the message of the error that ended the run (e.g. a DivergenceError), else None.
        exit_status: the status a CLI should exit with: 0, 2 (error) or 128 + signal number.
        readings: the sensor samples of a run with sensors (else None).
        sensor_lines: a :class:`usv_mujoco.sensors.log.SensorLines` whose ``text()`` is sensors.csv's lines,
            formatted on the plot helper while the run went; None: :func:`~usv_mujoco.sensors.log.sensor_csv_lines`
            formats them when they are written.
    """

    recorder: Recorder
    wall_time: float
    interrupted: bool
    stop_reason: str
    error: str | None = None
    exit_status: int = 0
    readings: list | None = None
    sensor_lines: Any = None


def drive_streamed(sim: Steppable, driver: Driver, n_steps: int, *, log: StateLog, writer: LogWriter | None,
                   log_every: int = 1, stop: StopRequest | None = None, progress: Progress | None = None,
                   until: EndCondition | None = None) -> LoopEnd:  # fmt: skip
    """:func:`drive` with the log streamed by ``writer`` (None: not streamed): a write that fails (a full disk)
    is one UsvError naming the file, and any exception discards the streamed file (nothing half-written
    keeps its name); on return the caller finishes or discards it."""
    try:
        return drive(sim, driver, n_steps, log=log, log_every=log_every, writer=writer, stop=stop, progress=progress,
                     until=until)  # fmt: skip
    except LogWriteError as exc:  # the disk is full...: nothing more can be kept
        writer.discard()  # type: ignore[union-attr]
        raise UsvError(str(exc)) from None
    except BaseException:
        if writer is not None:
            writer.discard()
        raise


def run_for(sim, duration: float, driver: Driver, *, log_every: int = 1, log_extras: LogExtras | None = None,
            stop: StopRequest | None = None, progress: bool = True, log_path: os.PathLike | str | None = None,
            log_format: str = LOG_FORMAT, helper=None, until: EndCondition | None = None) -> RunResult:  # fmt: skip
    """Step ``sim`` for ``duration`` [s] with ``driver`` (:func:`drive`), logging every ``log_every``-th step.

    Args:
        log_extras: additional logged columns, computed from the samples of their probes (:class:`LogExtras`).
        stop: ends the run early (see :func:`drive`); progress: a progress line on stderr for long runs.
        log_path: stream the log to this CSV while running (:class:`~usv_mujoco.runs.log.LogWriter`): at any
            moment its temporary file holds every row up to the last chunk; renamed to ``log_path`` at the end.
        log_format: printf format of the streamed log's numbers (``%.17g``: every double exactly).
        helper: a :class:`usv_mujoco.plots.helper.PlotHelper` that formats the streamed log's chunks on the
            other core while the run goes (:class:`~usv_mujoco.runs.log.LogWriter`; the same bytes).
        until: ends the run early as completed when it holds (:func:`drive`; a task that finished).

    Returns:
        A RunResult (its ``readings`` are the driver's ``readings``, when it has them). A divergence and a
        stop end the run without raising: the rows recorded so far are kept.

    Raises:
        UsvError: the streamed log cannot be written (disk full...): its temporary file is removed.
    """
    if isinstance(log_every, bool) or not isinstance(log_every, int) or log_every < 1:
        raise UsvError(f"log_every must be an integer >= 1, got {log_every!r}")
    n_steps = int(math.floor(duration / sim.dt + 0.5))
    log = StateLog(sim, log_extras, n_steps // log_every + 2)
    writer = sensor_lines = None
    if log_path is not None:
        readings = getattr(driver, "readings", None)
        if helper is not None and isinstance(readings, list):  # sensors.csv's lines formatted with the log's
            from usv_mujoco.sensors.log import SensorLines

            sensor_lines = SensorLines(readings)
        writer = LogWriter(log, log_path, log_format, helper, () if sensor_lines is None else (sensor_lines,))
    bar = Progress(n_steps * sim.dt, enabled=progress)
    start = time.perf_counter()
    try:
        driver.start(sim)
        log.append(sim)
        end = drive_streamed(sim, driver, n_steps, log=log, log_every=log_every, writer=writer, stop=stop,
                             progress=bar, until=until)  # fmt: skip
    finally:
        bar.close()
    rec = log.to_recorder()
    if end.error is not None:
        drop_non_finite_tail(rec)
    if writer is not None:
        writer.finish(rec.n)
    reason, status = "completed", 0
    if end.keyboard:
        reason, status = "interrupted by SIGINT", 130
    elif end.stopped:
        reason = f"interrupted by {getattr(stop, 'signal_name', '') or 'a stop request'}"
        status = getattr(stop, "exit_status", 0) or 130
    elif end.error is not None:
        reason, status = "error", 2
    readings = getattr(driver, "readings", None)
    return RunResult(rec, time.perf_counter() - start, end.stopped or end.keyboard, reason, end.error,
                     status, readings, sensor_lines)  # fmt: skip
