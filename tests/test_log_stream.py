"""log.csv streamed while the run goes: the same bytes as the log written at once, in any chunking; never a
row of a state that is not finite; nothing under the log's name before the run ends."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.physics.simulation import Simulation
from usv_mujoco.runs import loop as runner
from usv_mujoco.runs.drivers import HeldCommands
from usv_mujoco.runs.log import STATE_COLUMNS, LogWriter, StateLog, read_csv
from usv_mujoco.runs.loop import run_for
from usv_mujoco.runs.prepare import prepare
from usv_mujoco.runs.scenario import Drive, Scenario


@pytest.mark.parametrize("chunk", [1, 7, 4096])
def test_the_streamed_log_is_byte_identical_to_the_log_written_at_once(tmp_path: Path, monkeypatch, chunk: int):
    monkeypatch.setattr(runner, "LOG_CHUNK", chunk)
    scenario = Scenario(duration=2.0, drive=Drive(speed=1.5, heading=math.radians(20.0)))  # extra setpoint columns too
    result = prepare(scenario).run(log_path=tmp_path / "log.csv")
    result.recorder.write_csv(tmp_path / "at_once.csv")
    assert (tmp_path / "log.csv").read_bytes() == (tmp_path / "at_once.csv").read_bytes()
    assert len(read_csv(tmp_path / "log.csv")["t"]) == result.recorder.n == 101  # a row per control period
    assert not list(tmp_path.glob(".*.tmp"))


def test_rows_of_a_non_finite_state_wait_for_the_end_and_are_dropped_there(tmp_path: Path):
    sim = Simulation("wamv")
    log = StateLog(sim, capacity=16)
    writer = LogWriter(log, tmp_path / "log.csv")
    for _ in range(6):
        sim.step()
        log.append(sim)
    log.raw[4, 2] = math.nan  # the 5th row's y: recorded as a divergence began
    writer.flush()
    assert writer.written == 4  # the rows before it only
    partial = next(tmp_path.glob(".log.csv.*.tmp"))
    assert len(read_csv(partial)["t"]) == 4 and not (tmp_path / "log.csv").exists()
    writer.finish(4)  # the run keeps 4 rows (drop_non_finite_tail decided)
    log_csv = read_csv(tmp_path / "log.csv")
    assert len(log_csv["t"]) == 4 and np.all(np.isfinite(np.column_stack([log_csv[c] for c in STATE_COLUMNS])))
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_stopped_run_commits_every_row_recorded(tmp_path: Path, monkeypatch):
    monkeypatch.setattr(runner, "LOG_CHUNK", 10)

    class StopAfter:
        """A stop request after 25 polls (a signal arriving mid-run)."""

        polls = 0
        signal_name = "SIGINT"
        exit_status = 130

        @property
        def requested(self) -> bool:
            self.polls += 1
            return self.polls > 25

    sim = Simulation("wamv")
    result = run_for(sim, 10.0, HeldCommands({"left": 1.0, "right": 1.0}), stop=StopAfter(), progress=False,
                     log_path=tmp_path / "log.csv")  # fmt: skip
    assert result.interrupted and result.exit_status == 130
    log = read_csv(tmp_path / "log.csv")
    n = result.recorder.n
    assert len(log["t"]) == n and 2 * 10 < n < 2500  # stopped mid-run, several whole chunks streamed before
    assert sim.steps == n - 1 and log["t"][-1] == pytest.approx((n - 1) * sim.dt)  # the initial row, a row a step
    assert np.allclose(log["u"], result.recorder.column("u"), rtol=1e-9, atol=1e-12)


def test_a_raw_sample_holds_the_state_thrusters_wind_and_probes_in_their_places():
    """sample.write_sample's layout, which StateLog.convert and the compiled loop share: read back slot by
    slot against the simulation."""
    from usv_mujoco.physics import sample
    from usv_mujoco.physics.values import Environment, Wind
    from usv_mujoco.runs.log import LogExtras

    sim = Simulation("wamv", Environment(wind=Wind(speed=4.0, direction=0.7, gust_gain=1.0, gust_tau=2.0)))
    sim.step({"left": 0.3, "right": -0.2})
    sim.advance(7)
    a, b = np.array([1.5, 2.5]), np.array([-3.0])
    log = StateLog(sim, LogExtras(("p",), lambda s: [s.probes[0][:, 1] + s.probes[1][:, 0]], (a, b)))
    log.append(sim)
    row = log.raw[0]
    assert log.width == sample.sample_width(2, (2, 1)) == len(row)
    k = sample.SAMPLE_STATE
    assert row[0] == sim.data.time and np.array_equal(row[1:8], sim.data.qpos[:7])
    assert np.array_equal(row[8:14], sim.data.qvel[:6])
    assert np.array_equal(row[k : k + 8], sim.thrusters.state.ravel())  # command, angle, thrust, saturated rows
    assert np.array_equal(row[k + 8 : k + 11], sim.wind_world) and np.hypot(*row[k + 8 : k + 10]) > 2.0
    assert np.array_equal(row[k + 11 :], [1.5, 2.5, -3.0])
    rec = log.to_recorder()
    assert rec.column("p")[0] == -0.5  # the extras read their own probes
    assert rec.column("cmd_left")[0] == sim.thrusters.state[0, 0] and rec.column("sat_right")[0] == 0.0
    assert rec.column("u")[0] == pytest.approx(sim.planar_state()[4], abs=1e-12)


def test_log_rows_are_the_bytes_numpy_savetxt_writes_in_any_block():
    """csv_rows formats CSV_BLOCK lines per operation: the same bytes as numpy.savetxt, at every block
    boundary, for every kind of double (NaN, ±inf, -0, subnormals, the extremes) and format."""
    import io

    from usv_mujoco.runs.log import CSV_BLOCK, csv_rows

    rng = np.random.default_rng(4)
    values = rng.standard_normal((3 * CSV_BLOCK + 5, 9)) * 10.0 ** rng.integers(-300, 300, (3 * CSV_BLOCK + 5, 9))
    values[7, :8] = [np.nan, np.inf, -np.inf, -0.0, 0.0, 5e-324, 1.7976931348623157e308, -2.2250738585072014e-308]
    for fmt in ("%.10g", "%.17g"):
        for n in (0, 1, CSV_BLOCK - 1, CSV_BLOCK, CSV_BLOCK + 1, 2 * CSV_BLOCK, len(values)):
            expected = io.BytesIO()
            np.savetxt(expected, values[:n], fmt=fmt, delimiter=",")
            assert csv_rows(values[:n], fmt) == expected.getvalue(), (fmt, n)


def _formatted_with(helper, tmp_path: Path, name: str, monkeypatch) -> bytes:
    monkeypatch.setattr(runner, "LOG_CHUNK", 7)  # many chunks: several handed to the helper
    scenario = Scenario(duration=2.0, drive=Drive(speed=1.5, heading=math.radians(20.0)))
    prepare(scenario).run(log_path=tmp_path / name, helper=helper)
    return (tmp_path / name).read_bytes()


def test_a_log_formatted_by_the_helper_while_the_run_goes_has_the_same_bytes(tmp_path: Path, monkeypatch):
    from usv_mujoco.plots.helper import PlotHelper

    alone = _formatted_with(None, tmp_path, "alone.csv", monkeypatch)
    calls = []
    with PlotHelper.start() as helper:
        if helper is None:
            pytest.skip("no plot helper on this machine (one CPU or not Linux)")
        original = helper.call
        monkeypatch.setattr(helper, "call", lambda *a: calls.append(len(a[1][0][1][0])) or original(*a))  # its rows
        assert _formatted_with(helper, tmp_path, "helped.csv", monkeypatch) == alone
    assert len(calls) > 5 and sum(calls) < len(alone.splitlines()) - 1  # chunks went there; the tail is done here


def _killed_on_the_fourth_call(helper, monkeypatch) -> list:
    """Make ``helper`` die as its fourth call is sent (three were answered); the calls made, one entry each."""
    original, sent = helper.call, []

    def dies_after_three(*args):
        sent.append(1)
        if len(sent) == 4:
            helper.process.kill()
            helper.process.join()
        return original(*args)

    monkeypatch.setattr(helper, "call", dies_after_three)
    return sent


def test_a_helper_that_dies_or_fails_mid_run_costs_no_row(tmp_path: Path, monkeypatch):
    from usv_mujoco.plots.helper import PlotHelper

    alone = _formatted_with(None, tmp_path, "alone.csv", monkeypatch)
    with PlotHelper.start() as helper:
        if helper is None:
            pytest.skip("no plot helper on this machine (one CPU or not Linux)")
        sent = _killed_on_the_fourth_call(helper, monkeypatch)
        assert _formatted_with(helper, tmp_path, "died.csv", monkeypatch) == alone
        assert len(sent) >= 4  # it was killed mid-run
    with PlotHelper.start() as helper:
        monkeypatch.setattr(helper, "answer", lambda: (False, None))  # it failed on every chunk
        assert _formatted_with(helper, tmp_path, "failed.csv", monkeypatch) == alone


def _sensor_lines_with(helper, monkeypatch, tmp_path: Path) -> tuple[str, str]:
    """sensors.csv's lines of a run with sensors as the helper formatted them while it went, and formatted at once."""
    from usv_mujoco.sensors.log import sensor_csv_lines

    monkeypatch.setattr(runner, "LOG_CHUNK", 7)
    scenario = Scenario(duration=2.0, drive=Drive(speed=1.5, heading=math.radians(20.0)), sensors=True)
    result = prepare(scenario).run(log_path=tmp_path / "log.csv", helper=helper)
    assert len(result.readings) > 100
    return result.outcome.sensor_lines.text(), sensor_csv_lines(result.readings)


def test_sensor_lines_formatted_by_the_helper_with_the_log_chunks_are_the_lines_formatted_at_once(
    tmp_path: Path, monkeypatch
):
    from usv_mujoco.plots.helper import PlotHelper

    with PlotHelper.start() as helper:
        if helper is None:
            pytest.skip("no plot helper on this machine (one CPU or not Linux)")
        original, parts = helper.call, []
        monkeypatch.setattr(helper, "call", lambda *a: parts.append(len(a[1])) or original(*a))
        helped, alone = _sensor_lines_with(helper, monkeypatch, tmp_path)
    assert helped == alone
    assert parts.count(2) > 5  # the readings went with the log's chunks


def test_sensor_lines_the_helper_failed_on_or_never_answered_are_formatted_here(tmp_path: Path, monkeypatch):
    from usv_mujoco.plots.helper import PlotHelper

    with PlotHelper.start() as helper:
        if helper is None:
            pytest.skip("no plot helper on this machine (one CPU or not Linux)")
        monkeypatch.setattr(helper, "answer", lambda: (False, None))
        failed, alone = _sensor_lines_with(helper, monkeypatch, tmp_path)
    assert failed == alone
    with PlotHelper.start() as helper:
        sent = _killed_on_the_fourth_call(helper, monkeypatch)
        died, alone = _sensor_lines_with(helper, monkeypatch, tmp_path)
    assert died == alone and len(sent) >= 4
