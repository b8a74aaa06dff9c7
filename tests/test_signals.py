"""Signals at any moment: the first one ends the run and still writes every output; a second one during
the final writes waits for them; the exit status is the first signal's; Ctrl-C at start-up is one line."""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.runs.log import STATE_COLUMNS, read_csv
from usv_mujoco.runs.scenario import Scenario


def start(out: Path, duration: float = 60.0) -> subprocess.Popen:
    argv = [sys.executable, "-m", "usv_mujoco", "run", "--speed", "1.5", "--wind", "5,30,1,2", "--duration",
            str(duration), "--out", str(out), "--no-progress"]  # fmt: skip
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def start_up_time(tmp_path: Path) -> float:
    """Seconds from starting a run to its output folder appearing (the run's start) on this machine."""
    out = tmp_path / "start-up"
    began = time.monotonic()
    p = start(out, duration=2.0)
    while not out.exists() and p.poll() is None and time.monotonic() - began < 60:
        time.sleep(0.01)
    took = time.monotonic() - began
    p.communicate(timeout=120)
    return took


def check_outputs(out: Path) -> None:
    log = read_csv(out / "log.csv")  # one row when the stop came before the first step
    assert len(log["t"]) >= 1 and log["t"][0] == 0.0 and np.all(np.diff(log["t"]) > 0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["final"]["t"] == pytest.approx(log["t"][-1], rel=1e-9)
    Scenario.load(out / "scenario.toml")
    assert not list(out.glob(".*.tmp")), "temporary files left behind"


def test_double_signals_at_random_moments_always_leave_valid_outputs(tmp_path: Path):
    rng = random.Random(20261215)
    began = start_up_time(tmp_path)  # about 1 s (1.6 s on a slow machine)
    complete = 0
    for k in range(20):
        out = tmp_path / f"try{k}"
        first, second = rng.choice([signal.SIGINT, signal.SIGTERM]), rng.choice([signal.SIGINT, signal.SIGTERM])
        p = start(out)
        time.sleep(rng.uniform(0.9 * began, began + 1.8))  # the end of start-up, the run, the final writes, the plots
        p.send_signal(first)
        time.sleep(rng.uniform(0.0, 0.3))
        if p.poll() is None:
            p.send_signal(second)
        _, err = p.communicate(timeout=120)
        assert "Traceback" not in err, err
        if p.returncode == 0:  # finished before the first signal
            check_outputs(out)
            complete += 1
            continue
        # 128 + the first signal; killed by a signal only when it came as the finished process was exiting
        # (the interpreter's own teardown restores the default handlers): then every output is there
        assert p.returncode in (128 + first, -first, -second), (k, p.returncode, err)
        if out.exists():  # the signal came after the run started: every output is there and parseable
            check_outputs(out)
            complete += 1
        else:  # stopped while starting up (loading the model): nothing was written, nothing half-written
            assert not list(tmp_path.glob(f"try{k}*/.*.tmp"))
    assert complete >= 12  # most tries reached the run


@pytest.mark.parametrize("delay", [0.25, 0.45, 0.6, 0.75])  # from the interpreter start to numba loading its cache
def test_ctrl_c_during_start_up_is_one_line_or_a_stopped_run(tmp_path: Path, delay: float):
    p = start(tmp_path / "early", duration=30.0)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (out, err)  # never -2 (killed by the signal) or 1
    assert "Traceback" not in err and "Exception" not in err, err
    # A fast machine: the run had started and reports its stop (or, had it already finished, the signal
    # came during the final writes: they are completed and the status is still 130)
    if out.startswith(("interrupted by SIGINT", "completed")):
        check_outputs(tmp_path / "early")
    else:  # still starting up: one line
        assert err.splitlines()[-1] == "usv-mujoco: interrupted" and not out, (out, err)


def test_a_signal_during_the_final_writes_keeps_them_and_its_exit_status(tmp_path: Path, monkeypatch, capfd):
    """SIGTERM twice as log.csv's last rows are written: the files are completed, the plots skipped, the
    status is 143."""
    import os

    from usv_mujoco import __main__ as cli
    from usv_mujoco.runs.log import CsvStream

    original = CsvStream.commit

    def commit(self):
        os.kill(os.getpid(), signal.SIGTERM)  # the first signal arrives as the final writes start...
        os.kill(os.getpid(), signal.SIGTERM)  # ...and an impatient second one
        return original(self)

    monkeypatch.setattr(CsvStream, "commit", commit)
    out = tmp_path / "w"
    status = cli.command_line(["run", "--duration", "1", "--out", str(out), "--no-progress"])
    assert status == 143
    check_outputs(out)
    assert not list(out.glob("*.png"))  # the second signal skipped the plots, and only them
    assert "plots skipped (interrupted again)" in capfd.readouterr().err


def test_the_log_is_a_parseable_prefix_while_the_run_goes_even_if_killed(tmp_path: Path):
    """log.csv grows by whole chunks of rows while running: SIGKILL (no handler can run) leaves its
    temporary file with the header and complete rows, the run's first seconds in order."""
    out = tmp_path / "k"
    p = start(out, duration=600.0)
    try:
        deadline = time.monotonic() + 60
        partial: list[Path] = []
        size = -1
        while time.monotonic() < deadline and p.poll() is None:
            partial = list(out.glob(".log.csv.*.tmp")) if out.exists() else []
            now = partial[0].stat().st_size if partial else -1
            if now > 200_000 and now == size:  # a chunk landed and no write is under way: a kill during one
                break  # (one call of a megabyte) may leave part of it, which no writer can prevent
            size = now
            time.sleep(0.005)
        assert partial, "no log is being written while the run goes"
    finally:
        p.kill()
        p.communicate(timeout=60)
    log = read_csv(partial[0])
    n = len(log["t"])
    assert n >= 4096 and partial[0].read_bytes().endswith(b"\n")  # chunks of whole rows only
    assert log["t"][0] == 0.0 and np.all(np.diff(log["t"]) > 0)
    assert np.all(np.isfinite(np.column_stack([log[c] for c in STATE_COLUMNS])))
    assert not (out / "log.csv").exists()  # the name appears only for a finished log


def test_a_signal_during_the_3dof_replay_ends_it_and_marks_the_maneuver(tmp_path: Path, monkeypatch):
    import os

    from usv_mujoco import __main__ as cli
    from usv_mujoco.analysis.fossen3dof import STOP_POLL_STEPS, Fossen3DOF

    original = Fossen3DOF._integrate
    calls = {"n": 0}

    def integrate(self, *args):
        calls["n"] += 1
        if calls["n"] == 2:  # 8 s into the 3-DOF replay of a 60 s speed step (blocks of STOP_POLL_STEPS)
            os.kill(os.getpid(), signal.SIGINT)
        return original(self, *args)

    monkeypatch.setattr(Fossen3DOF, "_integrate", integrate)
    out = tmp_path / "cmp"
    status = cli.command_line(
        ["compare", "--maneuver", "speed-step", "--duration", "60", "--out", str(out), "--no-progress"]
    )
    assert status == 130
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["interrupted"] is True and metrics["maneuvers"]["speed-step"]["interrupted"] is True
    mujoco_log, fossen_log = read_csv(out / "mujoco.csv"), read_csv(out / "fossen3dof.csv")
    assert len(mujoco_log["t"]) == 15001  # the MuJoCo run had finished
    assert len(fossen_log["t"]) == 2 * STOP_POLL_STEPS  # the replay stopped at the block after the signal


def test_the_first_of_two_signals_pending_together_decides():
    """SIGTERM then SIGINT during one long C call: Python would run SIGINT's handler first (it runs pending
    handlers in numeric order); the flag still reports the one the operating system delivered first."""
    import os
    import threading

    from usv_mujoco.cli.signals import StopFlag

    def send() -> None:
        time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGINT)

    big = np.random.default_rng(0).random((1500, 1500))
    with StopFlag() as stop:
        sender = threading.Thread(target=send)
        sender.start()
        start = time.perf_counter()
        while time.perf_counter() - start < 0.3:  # C calls, each much longer than the 10 ms between signals
            big @ big
        sender.join()
    assert stop.signal_name == "SIGTERM" and stop.exit_status == 143
    assert stop.repeated  # the second one was noted, and raised nothing


SWALLOWED_EXIT = """
import os, signal
import usv_mujoco.__main__ as program

def command_that_swallows_the_exit(args, parser):
    try:
        os.kill(os.getpid(), signal.SIGTERM)  # the start-up handler answers: SystemExit(143)
        for _ in range(10**6):
            pass
    except SystemExit:
        pass  # some code catches everything
    return 0

program.command_line = command_that_swallows_the_exit
print("status", program.main(["convert", "--check"]))  # 143 leaves at once
"""


def test_a_signal_the_start_up_handler_answered_during_the_command_still_sets_the_status():
    done = subprocess.run([sys.executable, "-c", SWALLOWED_EXIT], capture_output=True, text=True, timeout=120)
    assert done.returncode == 143, done.stdout + done.stderr  # 128 + SIGTERM, not the command's 0
    assert done.stderr == "usv-mujoco: terminated\n" and "status" not in done.stdout


def test_compare_all_interrupted_as_a_maneuver_starts_leaves_no_stub(tmp_path: Path, monkeypatch):
    """A signal just as the second maneuver starts: the first one's folder is complete, the second is marked
    interrupted in metrics.json with no folder of empty logs, and the rest are listed as not run."""
    import os

    from usv_mujoco import __main__ as cli
    from usv_mujoco.analysis import compare as comparison
    from usv_mujoco.cli import compare as compare_cli

    original = comparison.run_pair
    calls = {"n": 0}

    def run_pair(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return original(*args, **kwargs)

    monkeypatch.setattr(comparison, "run_pair", run_pair)  # the command imports it when it runs
    out = tmp_path / "all"
    status = cli.command_line(["compare", "--maneuver", "all", "--duration", "5", "--out", str(out), "--no-progress"])
    assert status == 130
    metrics = json.loads((out / "metrics.json").read_text())
    first, second, *rest = compare_cli.MANEUVERS
    assert metrics["interrupted"] is True
    assert metrics["maneuvers"][first]["interrupted"] is False and metrics["maneuvers"][first]["duration"] > 4.9
    assert metrics["maneuvers"][second] == {"interrupted": True, "samples": 0, "written": False}
    assert metrics["not_run"] == rest
    assert sorted(p.name for p in out.iterdir()) == sorted([first, "metrics.json"])
    assert len(read_csv(out / first / "mujoco.csv")["t"]) > 100


def test_an_interrupt_inside_a_destructor_is_sent_again_not_raised(monkeypatch):
    """Python can only print and drop an exception raised in ``__del__``: the handler defers it instead."""
    import sys as _sys

    from usv_mujoco.cli import signals as interrupts

    sent: list[int] = []
    monkeypatch.setattr(interrupts, "send_again", sent.append)

    class Finalised:
        def __del__(self):
            interrupts.keyboard_interrupt(signal.SIGINT, _sys._getframe())

    Finalised()  # its __del__ runs the handler at once
    assert sent == [signal.SIGINT]
    with pytest.raises(KeyboardInterrupt):
        interrupts.keyboard_interrupt(signal.SIGINT, _sys._getframe())
    assert sent == [signal.SIGINT]


def test_a_half_built_objects_failing_destructor_is_not_printed_once_the_program_stops():
    """An interrupt that stops an ``__init__`` (llvmlite's ObjectRef, while numba loads its cache) leaves an
    object whose ``__del__`` fails when collected: printed as any other while running, silent after the
    one-line stop message (the CI failure of 2026-12-18)."""
    code = (
        "import gc, sys\n"
        "from usv_mujoco.cli import signals as interrupts\n"
        "sys.unraisablehook = interrupts.redeliver_unraisable\n"
        "class HalfBuilt:\n"
        "    def __init__(self):\n"
        "        raise SystemExit(130)  # the interrupt, before the handle is set\n"
        "    def __del__(self):\n"
        "        self.handle.close()\n"
        "def build():\n"
        "    try:\n"
        "        HalfBuilt()\n"
        "    except SystemExit:\n"
        "        pass\n"
        "    gc.collect()\n"
        "build()\n"
        "sys.stderr.write('-- stop noted --\\n')\n"
        "interrupts.note_stop(2)\n"
        "build()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    running, stopping = done.stderr.split("-- stop noted --\n")
    assert "Exception ignored" in running and "AttributeError" in running  # a real failure is still shown
    assert stopping == ""


@pytest.mark.parametrize("interrupt, status", [(KeyboardInterrupt(), 130), (SystemExit(143), 143)])
def test_an_interrupt_that_a_c_extension_turned_into_an_import_error_is_a_stop_not_an_internal_error(
    interrupt, status, capsys
):
    """pybind11 raises ``ImportError: initialization failed`` from an interrupt landing in a module's
    initialisation: still the user's stop (130 / 143), not a bug report."""
    from usv_mujoco.cli.options import ArgumentParser
    from usv_mujoco.cli.signals import run_command

    def command(args):
        raise ImportError("initialization failed") from interrupt

    def failing(args):
        raise ImportError("initialization failed") from ValueError("a real failure")

    parser = ArgumentParser(prog="usv-mujoco")
    sub = parser.add_subparsers()
    sub.add_parser("stopped").set_defaults(func=command)
    sub.add_parser("broken").set_defaults(func=failing)
    handler = signal.getsignal(signal.SIGINT)
    try:
        assert run_command(parser, ["stopped"]) == status
        stopped = capsys.readouterr().err
        assert run_command(parser, ["broken"]) == 1
        broken = capsys.readouterr().err
    finally:
        signal.signal(signal.SIGINT, handler)
    assert stopped == ("usv-mujoco: interrupted\n" if status == 130 else "")  # SIGTERM's line: the handler's
    assert broken.startswith("usv-mujoco: internal error: ImportError")


SECOND_SIGNAL_WHILE_UNWINDING = """
import argparse, os, signal, sys, time
import usv_mujoco.__main__ as program

first, second = int(sys.argv[1]), int(sys.argv[2])

def command(args, parser):
    def slow_cleanup(args):
        try:
            os.kill(os.getpid(), first)  # the command stops on the first signal ...
            time.sleep(5)
        finally:  # ... and while its exception unwinds (a helper joined, a file closed) the second one comes
            os.kill(os.getpid(), second)
            time.sleep(0.5)
        return 0

    own = argparse.ArgumentParser()
    own.set_defaults(func=slow_cleanup)
    return program.signals.run_command(own, [])

program.command_line = command
sys.exit(program.main(["convert", "--check"]))
"""


@pytest.mark.parametrize(("first", "second"), [(signal.SIGTERM, signal.SIGINT), (signal.SIGINT, signal.SIGTERM)])
def test_a_second_signal_while_the_first_ones_exception_unwinds_changes_neither_status_nor_line(first, second):
    done = subprocess.run([sys.executable, "-c", SECOND_SIGNAL_WHILE_UNWINDING, str(int(first)), str(int(second))],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 128 + first, done.stderr
    assert done.stderr == ("usv-mujoco: interrupted\n" if first == signal.SIGINT else "usv-mujoco: terminated\n")
