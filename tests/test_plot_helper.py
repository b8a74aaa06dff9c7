"""The plot helper: a forked process draws part of a run's figures. The files are the ones the main process
draws alone, a helper that dies or fails costs nothing but time, and a second signal still skips the rest."""

from __future__ import annotations

import math
import os
import signal
import time
from pathlib import Path

import pytest

import usv_mujoco as usv
from usv_mujoco import __main__ as cli
from usv_mujoco.plots.helper import PlotHelper
from usv_mujoco.plots.run import RunContext, plot_run
from usv_mujoco.runs.outputs import write_plots

pytestmark = pytest.mark.skipif((os.cpu_count() or 1) < 2 or os.name != "posix",
                                reason="the helper runs on Linux with two CPUs")  # fmt: skip

#: figures of one job
HELPER_FIGURES = ("track.png", "speeds.png", "attitude.png")
#: the figures of a closed-loop run with wind and waves
RUN_FIGURES = {"track.png", "speeds.png", "attitude.png", "thrust.png", "environment.png", "scope.png"}
ARGS = ["run", "--speed", "1.5", "--duration", "8", "--wind", "5,45,1,2", "--waves", "5,0.3", "--no-progress"]


class Flag:
    repeated = False


@pytest.fixture(scope="module")
def result():
    env = usv.Environment(wind=usv.Wind(speed=5.0, direction=math.radians(45.0), gust_gain=1.0),
                              waves=usv.Waves(period=5.0, gain=0.3))  # fmt: skip
    return usv.run(usv.Scenario(duration=8.0, environment=env, drive=usv.Drive(speed=1.5)))


def pngs(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.png"))}


def test_the_helper_draws_the_figures_the_main_process_draws_alone(tmp_path: Path, monkeypatch):
    with PlotHelper.start() as helper:
        assert helper is not None and helper.process.is_alive()
    assert not helper.process.is_alive()  # closed on leaving
    cli.command_line([*ARGS, "--out", str(tmp_path / "helped")])
    monkeypatch.setenv("USV_MUJOCO_PLOT_HELPER", "0")
    assert PlotHelper.start() is None
    cli.command_line([*ARGS, "--out", str(tmp_path / "alone")])
    helped, alone = pngs(tmp_path / "helped"), pngs(tmp_path / "alone")
    assert set(helped) == set(alone) >= {"track.png", "speeds.png", "attitude.png", "thrust.png", "scope.png"}
    assert helped == alone  # byte for byte
    assert not list(tmp_path.rglob(".*.tmp"))


def test_a_dead_helper_costs_no_figure(result, tmp_path: Path):
    helper = PlotHelper.start()
    os.kill(helper.process.pid, signal.SIGKILL)  # dead before the plots
    helper.process.join(timeout=10)
    with helper:
        write_plots(result, tmp_path, Flag(), helper)
    assert set(pngs(tmp_path)) == RUN_FIGURES  # drawn by the main process instead
    from usv_mujoco.runs.log import Recorder

    small = Recorder(result.recorder.columns, 10)  # a log that fits in the pipe's buffer
    small.data[:] = result.recorder.rows[:10]
    small.n = 10
    with PlotHelper.start() as helper:  # dies with the log in hand, before drawing it
        os.kill(helper.process.pid, signal.SIGSTOP)
        job = (small, result.simulation.thrusters.names, tmp_path, RunContext())
        assert helper.submit(plot_run, *job, figures=HELPER_FIGURES)
        assert helper.submit(plot_run, *job, figures=("thrust.png",))
        os.kill(helper.process.pid, signal.SIGKILL)
        assert helper.wait(lambda: False) == [(plot_run, job, {"figures": HELPER_FIGURES}),
                                              (plot_run, job, {"figures": ("thrust.png",)})]  # fmt: skip


def test_a_failing_helper_reports_and_the_main_process_draws_its_figures(result, tmp_path: Path):
    with PlotHelper.start() as helper:
        names = result.simulation.thrusters.names
        gone = (result.recorder, names, tmp_path / "gone", RunContext())
        assert helper.submit(plot_run, *gone, figures=HELPER_FIGURES)
        assert helper.submit(plot_run, result.recorder, names, tmp_path, RunContext(), figures=("speeds.png",))
        # it could not write the first job's figures (the main process will try), and it ran the next job
        assert helper.wait(lambda: False) == [(plot_run, gone, {"figures": HELPER_FIGURES})]
        assert helper.process.is_alive()
    assert set(pngs(tmp_path)) == {"speeds.png"}


def test_a_later_signal_skips_the_helpers_figures_not_started(result, tmp_path: Path):
    flag = Flag()
    flag.repeated = True
    with PlotHelper.start() as helper:
        write_plots(result, tmp_path, flag, helper)  # the second signal came before the plots
        assert helper.pending == []
        helper.cancel.set()
        assert helper.submit(plot_run, result.recorder, result.simulation.thrusters.names, tmp_path, RunContext(),
                             figures=HELPER_FIGURES)  # fmt: skip
        assert helper.wait(lambda: True) == []
    assert pngs(tmp_path) == {}


def test_the_helper_leaves_signals_to_the_main_process_and_ends_with_it(tmp_path: Path):
    with PlotHelper.start() as helper:
        time.sleep(0.5)  # its handlers are set as it starts
        os.kill(helper.process.pid, signal.SIGINT)
        time.sleep(0.2)
        assert helper.process.is_alive()  # SIGINT (Ctrl-C reaches the whole process group) is ignored
        helper.connection.close()  # the main process is gone: its end of the pipe closes
        helper.process.join(timeout=10)
        assert not helper.process.is_alive() and helper.process.exitcode == 0


def test_a_stuck_helper_is_ended_and_its_jobs_come_back(result, tmp_path: Path, monkeypatch):
    from usv_mujoco.plots import helper as plot_helper
    from usv_mujoco.runs.log import Recorder

    monkeypatch.setattr(plot_helper, "STUCK", 0.5)
    small = Recorder(result.recorder.columns, 10)  # a log that fits in the pipe's buffer
    small.data[:] = result.recorder.rows[:10]
    small.n = 10
    with PlotHelper.start() as helper:
        os.kill(helper.process.pid, signal.SIGSTOP)  # hung: it never answers
        job = (small, result.simulation.thrusters.names, tmp_path, RunContext())
        assert helper.submit(plot_run, *job, figures=("speeds.png",))
        started = time.monotonic()
        assert helper.wait(lambda: False) == [(plot_run, job, {"figures": ("speeds.png",)})]
        assert time.monotonic() - started < 10 and not helper.process.is_alive()


def fails_in_the_helper(path: Path, should_stop) -> None:  # noqa: ARG001 - a job of PlotHelper.share
    """A job that fails in the helper and writes ``path`` (its process's id) in the main process."""
    import multiprocessing

    if multiprocessing.parent_process() is not None:
        raise OSError("the helper cannot write it")
    path.write_text(str(os.getpid()))


def writes_its_process(path: Path, should_stop) -> None:  # noqa: ARG001 - a job of PlotHelper.share
    path.write_text(str(os.getpid()))


def test_shared_jobs_are_each_done_once_by_the_helpers_and_a_job_they_failed_is_done_here(tmp_path: Path):
    with PlotHelper.start() as helper:
        jobs = [(writes_its_process, (tmp_path / f"{k}.txt",), {}) for k in range(6)]
        jobs.insert(1, (fails_in_the_helper, (tmp_path / "failed.txt",), {}))
        helper.share(jobs, lambda: False)
        assert helper.pending == [] and helper.process.is_alive()
        by = {p.name: int(p.read_text()) for p in tmp_path.iterdir()}
    assert set(by) == {"failed.txt", *(f"{k}.txt" for k in range(6))}
    assert by.pop("failed.txt") == os.getpid()  # failed in the helper: drawn here after
    assert os.getpid() not in by.values()  # the rest by the helper and its copy


def test_a_hung_helper_leaves_every_shared_job_to_the_main_process(tmp_path: Path, monkeypatch):
    from usv_mujoco.plots import helper as plot_helper

    monkeypatch.setattr(plot_helper, "STUCK", 0.5)
    with PlotHelper.start() as helper:
        os.kill(helper.process.pid, signal.SIGSTOP)  # hung before the plots: it never takes a job
        helper.share([(writes_its_process, (tmp_path / f"{k}.txt",), {}) for k in range(3)], lambda: False)
        assert not helper.process.is_alive()  # ended as stuck
    assert sorted(p.read_text() for p in tmp_path.iterdir()) == [str(os.getpid())] * 3
