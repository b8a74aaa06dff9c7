"""The step loop's contract (usv_mujoco/runs/loop.py), on a small fake simulation: what a driver is asked and
when, log samples, stops, errors, the compiled path and its blocks, the run around the loop."""

from __future__ import annotations

import pytest

from usv_mujoco.errors import DivergenceError
from usv_mujoco.runs import loop
from usv_mujoco.runs.log import LogWriteError
from usv_mujoco.runs.loop import LoopEnd, drive


class FakeSim:
    """Time advances by dt per step; every call is written to ``events``."""

    def __init__(self, compiled_loop: bool = False, diverge_at: int | None = None, dt: float = 0.5) -> None:
        self.compiled_loop = compiled_loop
        self.dt = dt
        self.steps = 0
        self.diverge_at = diverge_at
        self.events: list[tuple] = []

    @property
    def time(self) -> float:
        return self.steps * self.dt

    def step(self) -> None:
        if self.steps == self.diverge_at:
            raise DivergenceError(f"diverged at step {self.steps}")
        self.steps += 1
        self.events.append(("step", self.steps))

    def check_divergence(self) -> None:
        self.events.append(("check", self.steps))


class FakeDriver:
    def __init__(self, control_every: int = 1, compiled=None, interrupt_at: int | None = None) -> None:
        self.control_every = control_every
        self.compiled = compiled
        self.interrupt_at = interrupt_at

    def start(self, sim) -> None:
        sim.events.append(("start", sim.steps))

    def before_period(self, sim) -> None:
        sim.events.append(("period", sim.steps))

    def after_step(self, sim) -> None:
        sim.events.append(("after", sim.steps))
        if sim.steps == self.interrupt_at:
            raise KeyboardInterrupt


class FakeBlocks:
    """A compiled form: each block runs up to ``most`` steps (fewer: a setpoint change), writing the log's due
    samples itself, as the kernel does."""

    def __init__(self, control_every: int, most: int | None = None) -> None:
        self.control_every = control_every
        self.most = most
        self.blocks: list[int] = []

    def block(self, sim, n, log, log_every, log_phase) -> int:
        n = min(n, self.most) if self.most else n
        self.blocks.append(n)
        for s in range(1, n + 1):
            sim.steps += 1
            if log is not None and (log_phase + s) % log_every == 0:
                log.append(sim)
        return n


class FakeLog:
    def __init__(self) -> None:
        self.samples: list[int] = []
        self.converted = 0

    @property
    def n(self) -> int:
        return len(self.samples)

    def append(self, sim) -> None:
        self.samples.append(sim.steps)


class FakeWriter:
    def __init__(self, log: FakeLog, fail: bool = False) -> None:
        self.log, self.fail, self.flushes = log, fail, 0

    def flush(self) -> None:
        if self.fail:
            raise LogWriteError("cannot write log.csv: No space left on device")
        self.flushes += 1
        self.log.converted = self.log.n


class StopAfter:
    def __init__(self, polls: int) -> None:
        self.polls, self.left = 0, polls

    @property
    def requested(self) -> bool:
        self.polls += 1
        return self.polls > self.left


def test_a_driver_is_asked_before_each_control_period_and_after_each_step():
    sim = FakeSim()
    end = drive(sim, FakeDriver(control_every=3), 7)
    assert end == LoopEnd(7) and end.completed
    periods = [k for what, k in sim.events if what == "period"]
    afters = [k for what, k in sim.events if what == "after"]
    assert periods == [0, 3, 6]  # before steps 1, 4, 7
    assert afters == list(range(1, 8))  # after each step, once
    assert sim.events[:3] == [("period", 0), ("step", 1), ("after", 1)]  # commands, step, record
    assert sim.events[-1] == ("check", 7)  # the last state is checked for divergence


@pytest.mark.parametrize(("n", "every", "expected"), [(10, 3, [3, 6, 9, 10]), (9, 3, [3, 6, 9]), (4, 1, [1, 2, 3, 4])])
def test_the_log_samples_every_log_every_steps_and_after_the_last(n, every, expected):
    log = FakeLog()
    drive(FakeSim(), FakeDriver(), n, log=log, log_every=every)
    assert log.samples == expected


def test_a_stop_request_ends_the_loop_before_the_next_step_and_skips_the_final_check():
    sim = FakeSim()
    log = FakeLog()
    end = drive(sim, FakeDriver(), 100, log=log, stop=StopAfter(4))
    assert end == LoopEnd(4, stopped=True) and not end.completed
    assert sim.steps == 4 and log.samples == [1, 2, 3, 4]
    assert ("check", 4) not in sim.events


def test_a_step_that_raises_a_usv_error_ends_the_loop_with_its_message_and_keeps_the_log():
    sim = FakeSim(diverge_at=5)
    log = FakeLog()
    end = drive(sim, FakeDriver(), 20, log=log)
    assert end == LoopEnd(5, error="diverged at step 5")
    assert log.samples == [1, 2, 3, 4, 5]
    with pytest.raises(DivergenceError, match="diverged at step 5"):  # the error itself, for a caller that raises
        end.raise_unfinished()


def test_raise_unfinished_raises_a_keyboard_interrupt_and_nothing_after_a_stop_or_a_completed_loop():
    with pytest.raises(KeyboardInterrupt):
        LoopEnd(3, keyboard=True).raise_unfinished()
    LoopEnd(4, stopped=True).raise_unfinished()
    LoopEnd(7).raise_unfinished()


def test_ctrl_c_without_a_stop_flag_ends_the_loop_and_keeps_the_log():
    sim = FakeSim()
    log = FakeLog()
    end = drive(sim, FakeDriver(interrupt_at=3), 20, log=log)
    assert end == LoopEnd(3, keyboard=True)
    assert log.samples == [1, 2]  # the third step's sample was not taken: the interrupt came before it


def test_a_log_that_cannot_be_written_is_raised_not_taken_for_a_divergence(monkeypatch):
    monkeypatch.setattr(loop, "LOG_CHUNK", 2)
    log = FakeLog()
    with pytest.raises(LogWriteError, match="No space left"):
        drive(FakeSim(), FakeDriver(), 10, log=log, writer=FakeWriter(log, fail=True))


def test_full_chunks_of_the_log_are_streamed_as_the_run_goes(monkeypatch):
    monkeypatch.setattr(loop, "LOG_CHUNK", 3)
    log = FakeLog()
    writer = FakeWriter(log)
    drive(FakeSim(), FakeDriver(), 10, log=log, writer=writer)
    assert writer.flushes == 3 and log.converted == 9  # after samples 3, 6, 9; the last one waits for the end


def test_the_compiled_form_runs_in_blocks_of_whole_periods_and_logs_what_the_python_loop_logs(monkeypatch):
    monkeypatch.setattr(loop, "BLOCK_STEPS", 12)
    python_log, compiled_log = FakeLog(), FakeLog()
    drive(FakeSim(), FakeDriver(control_every=5), 53, log=python_log, log_every=5)
    blocks = FakeBlocks(control_every=5)
    sim = FakeSim(compiled_loop=True)
    end = drive(sim, FakeDriver(control_every=5, compiled=blocks), 53, log=compiled_log, log_every=5)
    assert end == LoopEnd(53)
    assert blocks.blocks == [10, 10, 10, 10, 10, 3]  # at most BLOCK_STEPS, whole periods but the last
    assert compiled_log.samples == python_log.samples == [5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 53]
    assert not [e for e in sim.events if e[0] in ("period", "after")]  # the driver's Python side is not called


def test_a_shorter_block_than_asked_continues_from_where_it_ended():
    blocks = FakeBlocks(control_every=2, most=6)  # the setpoints change every 6 steps
    sim = FakeSim(compiled_loop=True)
    end = drive(sim, FakeDriver(control_every=2, compiled=blocks), 20, log=FakeLog(), log_every=2)
    assert end.steps == 20 and blocks.blocks == [6, 6, 6, 2]


@pytest.mark.parametrize(("compiled_loop", "log_every"), [(False, 5), (True, 3)])
def test_the_compiled_form_is_not_used_without_the_kernel_loop_or_when_log_rows_fall_inside_periods(
    compiled_loop, log_every
):
    blocks = FakeBlocks(control_every=5)
    sim = FakeSim(compiled_loop=compiled_loop)
    log = FakeLog()
    drive(sim, FakeDriver(control_every=5, compiled=blocks), 12, log=log, log_every=log_every)
    assert blocks.blocks == [] and [k for what, k in sim.events if what == "period"] == [0, 5, 10]
    assert log.samples == [k for k in range(1, 13) if k % log_every == 0 or k == 12]


def test_a_stop_between_compiled_blocks():
    blocks = FakeBlocks(control_every=1, most=4)
    end = drive(FakeSim(compiled_loop=True), FakeDriver(compiled=blocks), 100, stop=StopAfter(3))
    assert end == LoopEnd(12, stopped=True) and blocks.blocks == [4, 4, 4]


class Flag:
    """A StopFlag after a SIGTERM."""

    requested, signal_name, exit_status = True, "SIGTERM", 143


def test_a_run_for_a_duration_says_how_it_ended(monkeypatch):
    """run_for around the loop: the first sample after the driver's start, the exit status of each ending."""
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.runs.drivers import HeldCommands
    from usv_mujoco.runs.loop import run_for

    sim = Simulation("wamv")
    completed = run_for(sim, 0.1, HeldCommands({"left": 0.5}), progress=False)
    assert (completed.stop_reason, completed.exit_status, completed.interrupted) == ("completed", 0, False)
    assert completed.recorder.n == 26 and completed.recorder.column("cmd_left")[0] == 0.5  # set before row 0
    sim.reset()
    stopped = run_for(sim, 0.1, HeldCommands(), stop=Flag(), progress=False)
    assert (stopped.stop_reason, stopped.exit_status, stopped.interrupted) == ("interrupted by SIGTERM", 143, True)
    assert stopped.recorder.n == 1
    sim.reset()
    anonymous = run_for(sim, 0.1, HeldCommands(), stop=StopAfter(0), progress=False)
    assert (anonymous.stop_reason, anonymous.exit_status) == ("interrupted by a stop request", 130)
    with pytest.raises(Exception, match="log_every must be an integer >= 1"):
        run_for(sim, 0.1, HeldCommands(), log_every=0)


class FinishedAt:
    """An end condition that holds from step ``k`` of ``sim`` on (a task that finished there)."""

    def __init__(self, sim, k: int) -> None:
        self.sim, self.k = sim, k

    @property
    def finished(self) -> bool:
        return self.sim.steps >= self.k


@pytest.mark.parametrize("compiled", [False, True])
def test_an_end_condition_ends_the_loop_as_completed_and_checks_the_last_state(compiled: bool):
    driver = FakeDriver(control_every=2, compiled=FakeBlocks(control_every=2, most=2) if compiled else None)
    steps = 6  # compiled: its block of 2 steps ends past step 5; in Python: the period (2 steps) ends there too
    sim = FakeSim(compiled_loop=compiled)
    log = FakeLog()
    end = drive(sim, driver, 100, log=log, until=FinishedAt(sim, 5))
    assert end == LoopEnd(steps, finished=True) and end.completed
    assert sim.steps == steps and log.samples[-1] == steps
    assert sim.events[-1] == ("check", steps)  # the last state is checked for divergence, as a full run's
    assert drive(FakeSim(), FakeDriver(), 3, until=FinishedAt(sim, 10**6)) == LoopEnd(3)  # never holds: all steps


def test_a_run_for_that_its_task_finished_early_is_complete(monkeypatch):
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.runs.drivers import CommandSchedule
    from usv_mujoco.runs.loop import run_for

    sim = Simulation("wamv")  # a driver stepped in Python: the loop polls the condition after every step
    done = run_for(sim, 1.0, CommandSchedule(lambda t: None), progress=False, until=FinishedAt(sim, 10))
    assert (done.stop_reason, done.exit_status, done.interrupted) == ("completed", 0, False)
    assert done.recorder.n == 11 and done.recorder.column("t")[-1] == pytest.approx(10 * sim.dt)
