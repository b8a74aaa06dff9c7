"""Sweeps: the spec expands to the same numbered runs wherever they run; every finished run is a committed
row; a killed worker, an erroring run or Ctrl-C + --resume leave the same table.

The cluster test starts a real scheduler and two worker processes on 127.0.0.1 (``dask scheduler`` /
``dask worker``), a two-machine cluster in miniature, and SIGKILLs one worker mid-sweep.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.sweep.spec import SweepSpec

distributed = pytest.importorskip("distributed")

#: 40 runs: a 2 x 2 grid (one value fails in prepare: waves beyond any sea) x 5 random draws x 2 replicates
SPEC = """
name = "test-sweep"
seed = 11
samples = 5
replicates = 2
metrics = ["speed.itae", "speed.max_settling_time", "final.u", "final.y"]
[scenario]
base = "speed-steps"
dt = 0.01
duration = {duration}
[scenario.environment.wind]
speed = 4.0
direction_deg = 90.0
gust_gain = 1.0
[scenario.environment.waves]
period = 8.0
[[grid]]
field = "autopilot.speed_kp"
values = [150.0, 600.0]
[[grid]]
field = "environment.waves.gain"
values = [0.1, 20.0]
[[random]]
field = "vessel.scale.x_u"
low = 0.8
high = 1.2
"""


def write_spec(folder: Path, duration: float = 24.0) -> Path:
    path = folder / "spec.toml"
    path.write_text(SPEC.replace("{duration}", str(duration)))
    return path


def sweep(spec: Path, out: Path, *extra: str, wait: bool = True):
    argv = [sys.executable, "-m", "usv_mujoco", "sweep", str(spec), "--out", str(out), "--no-plots", *extra]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if not wait:
        return p
    out_text, err = p.communicate(timeout=600)
    assert "Traceback" not in err, err
    return p.returncode, out_text, err


def table(out: Path) -> list[tuple]:
    """The runs table without what depends on where and when a run ran (wall time, worker)."""
    db = sqlite3.connect(out / "sweep.sqlite")
    cols = [c[1] for c in db.execute("PRAGMA table_info(runs)") if c[1] not in ("wall_time", "worker")]
    rows = db.execute(f"SELECT {', '.join(repr(c).replace(chr(39), chr(34)) for c in cols)} FROM runs ORDER BY idx")
    return [tuple(r) for r in rows.fetchall()]


def count_in(out: Path, what: str = "*") -> int:
    """COUNT(what) of the runs table of the sweep in ``out`` so far (0 before it exists)."""
    try:
        db = sqlite3.connect(f"file:{out / 'sweep.sqlite'}?mode=ro", uri=True, timeout=5)
        return db.execute(f"SELECT COUNT({what}) FROM runs").fetchone()[0]
    except sqlite3.Error:
        return 0


def rows_in(out: Path) -> int:
    return count_in(out)


def workers_in(out: Path) -> int:
    """How many workers have recorded a row so far."""
    return count_in(out, "DISTINCT worker")


# ------------------------------------------------------------------ the spec
def test_the_spec_expands_to_stable_runs_with_spawned_seeds(tmp_path: Path):
    spec = SweepSpec.load(write_spec(tmp_path))
    runs = spec.runs()
    assert spec.size == len(runs) == 40
    assert [r.id for r in runs] == [f"r{k:05d}" for k in range(40)]
    children = np.random.SeedSequence(11).spawn(40)
    assert [r.seed for r in runs] == [int(c.generate_state(1, dtype=np.uint32)[0]) for c in children]
    assert all(r.scenario.environment.seed == r.seed for r in runs)
    # the grid varies slowest, then the draws, then the replicates (same values, other seed)
    assert runs[0].values == runs[1].values and runs[0].seed != runs[1].seed
    assert [r.values["autopilot.speed_kp"] for r in runs[::20]] == [150.0, 600.0]
    draws = sorted({r.values["vessel.scale.x_u"] for r in runs})
    assert len(draws) == 5 and all(0.8 <= d <= 1.2 for d in draws)
    assert runs[7].scenario.vessel.scale == (("x_u", runs[7].values["vessel.scale.x_u"]),)
    assert SweepSpec.load(write_spec(tmp_path)).runs()[13] == runs[13]  # the same whenever it is expanded


def test_latin_hypercube_puts_one_draw_in_each_stratum(tmp_path: Path):
    spec = SweepSpec.from_dict({"seed": 3, "samples": 10, "latin_hypercube": True, "scenario": {"duration": 5.0},
                                "random": [{"field": "drive.speed", "low": 0.0, "high": 1.0},
                                           {"field": "initial.yaw_deg", "low": 0.0, "high": 10.0}]})  # fmt: skip
    draws = spec.draws()
    for j, scale in enumerate((1.0, 10.0)):
        assert sorted(np.floor(draws[:, j] / scale * 10).astype(int)) == list(range(10))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"grid": [{"field": "drive.sped", "values": [1.0]}]}, "run 0 (drive.sped = 1): drive: unknown key(s) sped"),
        ({"grid": [{"field": "drive.speed", "range": [1, 0, 1]}]}, "range must be [start, stop, step]"),
        ({"random": [{"field": "drive.speed", "low": 0, "high": 1}]}, "need samples = N"),
        ({"samples": 3, "random": [{"field": "drive.speed", "distribution": "normal", "mean": 1}]}, "needs mean, std"),
        (
            {"samples": 3, "random": [{"field": "drive.speed", "distribution": "log-uniform", "low": 0, "high": 1}]},
            "log-uniform draw needs low > 0",
        ),
        (
            {"grid": [{"field": "drive.speed", "values": [1.0]}, {"field": "drive.speed", "values": [2.0]}]},
            "a field is varied twice: drive.speed",
        ),
        ({"metrics": ["final.u"], "best": "final.x"}, "best = 'final.x' is not among the metrics"),
        ({"workers": 3}, "sweep: unknown key(s) workers"),
        ({"grid": [{"field": "vessel.scale.x_q", "values": [1.1]}]}, "vessel.scale: unknown coefficient 'x_q'"),
        # internal errors before, and metric names checked before the first run
        ({"scenario": 5}, "[scenario] must be a table, got 5"),
        ({"grid": [{"field": "drive.speed", "range": [0.0, math.inf, 1.0]}]}, "range must be [start, stop, step] of"),
        ({"grid": [{"field": "drive.speed", "range": [0.0, 1.0, 1e-308]}]}, "range gives over 1000000 values"),
        ({"metrics": ["final.u", "final.u"]}, "metrics names final.u twice"),
        ({"metrics": ["final.speed"]}, "metric 'final.speed' is not in a run's summary.json (a typo?)"),
        ({"metrics": ["status"]}, "metric 'status' is a column of the runs table already"),
        ({"metrics": ["drive.speed"], "grid": [{"field": "drive.speed", "values": [1.0]}]}, "'drive.speed' is a col"),
    ],
)
def test_bad_specs_are_refused_with_the_field(change: dict, message: str):
    data = {"scenario": {"duration": 5.0}, **change}
    with pytest.raises(UsvError) as err:
        SweepSpec.from_dict(data).runs()
    assert message in str(err.value)


# ------------------------------------------------------------------ running
@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory, lists_every_file) -> tuple[Path, list[tuple]]:
    """The test sweep on the default LocalCluster (one worker per core); its last line names every file."""
    folder = tmp_path_factory.mktemp("sweep_reference")
    spec = write_spec(folder)
    status, out_text, err = sweep(spec, folder / "local", "--no-progress")
    assert status == 0, err
    lists_every_file(out_text.splitlines()[-1], folder / "local")
    return spec, table(folder / "local")


def test_every_run_is_a_row_and_a_failing_run_is_recorded_with_its_error(reference):
    _, rows = reference
    assert len(rows) == 40
    db_cols = ["id", "idx", "seed", "replicate", "autopilot.speed_kp", "environment.waves.gain", "vessel.scale.x_u",
               "speed.itae", "speed.max_settling_time", "final.u", "final.y", "status", "error"]  # fmt: skip
    by = [dict(zip(db_cols, r)) for r in rows]
    bad = [r for r in by if r["environment.waves.gain"] == 20.0]
    good = [r for r in by if r["environment.waves.gain"] == 0.1]
    assert len(bad) == len(good) == 20
    assert all(r["status"] == "error" and "beyond any sea on record" in r["error"] for r in bad)
    assert all(r["final.u"] is None for r in bad)  # undefined metrics are NULL, not a number
    assert all(r["status"] == "ok" and r["error"] is None and r["final.u"] > 0.9 for r in good)
    # gusts differ between replicates: their own seeds, not the same run twice
    assert by[0]["final.y"] != by[1]["final.y"] and by[0]["vessel.scale.x_u"] == by[1]["vessel.scale.x_u"]


def test_one_worker_gives_the_same_table_and_exports_csv(reference, tmp_path: Path):
    """... and says nothing of Dask's own: Dask's default HTTP port taken (another sweep) used to print its
    'Port 8787 is already in use' warning with a source line."""
    import socket

    spec, rows = reference
    taken = socket.socket()
    try:
        taken.bind(("127.0.0.1", 8787))
        taken.listen()
    except OSError:
        pass  # taken by something else already: the same case
    with taken:
        status, out_text, err = sweep(spec, tmp_path / "one", "--workers", "1", "--no-progress", "--json")
    assert "8787" not in err, err
    assert status == 0, err
    assert table(tmp_path / "one") == rows
    summary = json.loads(out_text)
    assert summary["recorded"] == summary["ran"] == 40 and summary["interrupted"] is False
    assert "warning" not in err  # every metric of the spec has values
    csv_lines = (tmp_path / "one" / "results.csv").read_text().splitlines()
    assert csv_lines[0].startswith("id,idx,seed,replicate,autopilot.speed_kp") and len(csv_lines) == 41


def test_a_cluster_losing_a_worker_mid_sweep_still_gives_the_same_table(reference, tmp_path: Path):
    spec, rows = reference
    scheduler_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(scheduler_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        worker = ["dask", "worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1", "--no-nanny",
                  "--no-dashboard", "--name"]  # fmt: skip
        workers = [subprocess.Popen([*worker, f"w{i}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                   for i in range(2)]  # fmt: skip
        procs += workers
        out = tmp_path / "cluster"
        p = sweep(spec, out, "--scheduler", address, "--no-progress", wait=False)
        # both workers have run something (one can join late on a busy machine) and the sweep is under way
        while (rows_in(out) < 6 or workers_in(out) < 2) and p.poll() is None and time.monotonic() < deadline + 120:
            time.sleep(0.05)
        assert p.poll() is None, "the sweep ended before a worker could be killed"
        workers[0].send_signal(signal.SIGKILL)  # mid-sweep: its run in hand is retried on the other worker
        out_text, err = p.communicate(timeout=600)
        assert p.returncode == 0 and "Traceback" not in err, err
        assert table(out) == rows
        db = sqlite3.connect(out / "sweep.sqlite")
        assert {w for (w,) in db.execute("SELECT DISTINCT worker FROM runs")} == {"w0", "w1"}
    finally:
        for proc in procs:
            proc.kill()
            proc.wait(timeout=30)


def test_ctrl_c_keeps_the_finished_rows_and_resume_completes_the_same_table(reference, tmp_path: Path):
    spec, rows = reference
    out = tmp_path / "interrupted"
    p = sweep(spec, out, "--workers", "1", "--no-progress", wait=False)
    deadline = time.monotonic() + 120
    while rows_in(out) < 5 and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out_text, err = p.communicate(timeout=300)
    assert p.returncode == 130, err
    kept = table(out)
    assert 5 <= len(kept) < 40 and set(kept) <= set(rows)  # every kept row is the reference's row
    assert "--resume continues" in err
    status, out_text, err = sweep(spec, out, "--resume", "--workers", "2", "--no-progress", "--json")
    assert status == 0, err
    assert json.loads(out_text)["ran"] == 40 - len(kept)
    assert table(out) == rows


def test_a_second_sweep_into_the_same_folder_needs_resume_and_the_same_spec(reference, tmp_path: Path):
    spec, _ = reference
    out = tmp_path / "again"
    assert sweep(spec, out, "--workers", "1", "--no-progress")[0] == 0
    status, _, err = sweep(spec, out, "--no-progress")
    assert status == 2 and "holds an earlier sweep: pass --resume" in err
    (tmp_path / "other").mkdir()
    other = write_spec(tmp_path / "other", duration=12.0)
    status, _, err = sweep(other, out, "--resume", "--no-progress")
    assert status == 2 and "holds another sweep" in err


def test_speed_metrics_follow_their_definitions():
    from usv_mujoco.analysis.metrics import itae
    from usv_mujoco.runs.prepare import run
    from usv_mujoco.runs.scenario import builtin_scenario
    from usv_mujoco.sweep.runner import run_metrics

    result = run(builtin_scenario("speed-steps"))
    m = run_metrics(result, ["speed.itae", "speed.rms_error", "speed.max_settling_time", "speed.max_overshoot",
                             "final.u", "speed_tracking.2.setpoint", "no.such.metric"])  # fmt: skip
    steps = result.summary["speed_tracking"]
    assert m["speed.itae"] == itae(result["t"], result["u"], result["speed_setpoint"])
    assert m["speed.max_settling_time"] == max(s["settling_time"] for s in steps)
    assert m["speed.max_overshoot"] == max(s["overshoot_percent"] for s in steps)
    e = result["u"] - result["speed_setpoint"]
    assert m["speed.rms_error"] == pytest.approx(math.sqrt(np.nanmean(e**2)), rel=0.02)
    assert m["final.u"] == result.summary["final"]["u"] and m["speed_tracking.2.setpoint"] == 2.0
    assert math.isnan(m["no.such.metric"])


def test_the_python_api_returns_the_table_and_the_report_draws_every_plot(tmp_path: Path, monkeypatch, capsys):
    """... with at most 3 runs submitted at once (a million-run sweep never holds a million futures), and the
    runs checked first with a progress line (a large sweep used to expand for minutes in silence)."""
    from usv_mujoco import SweepSpec, run_sweep
    from usv_mujoco.plots.sweep import plot_sweep
    from usv_mujoco.sweep import runner
    from usv_mujoco.sweep.report import export_table
    from usv_mujoco.sweep.store import FIXED_COLUMNS, TRAILING_COLUMNS

    monkeypatch.setattr(runner, "MAX_IN_FLIGHT", 3)
    monkeypatch.setattr(runner, "CHECK_QUIETLY", 4)

    spec = SweepSpec.from_dict({
        "name": "api", "seed": 4, "replicates": 2, "metrics": ["speed.itae", "final.u"],
        "scenario": {"duration": 6.0, "dt": 0.01, "drive": {"speed": 1.0}},
        "grid": [{"field": "autopilot.speed_kp", "values": [100.0, 400.0]},
                 {"field": "drive.speed", "values": [0.5, 1.0]}],
    })  # fmt: skip
    submitted = []
    from distributed import Client

    original = Client.map

    def counting_map(self, fn, runs, **kw):
        submitted.append(len(runs))
        return original(self, fn, runs, **kw)

    monkeypatch.setattr(Client, "map", counting_map)
    assert runner.check_runs(spec, progress=False) == 8
    result = run_sweep(spec, tmp_path, workers=1)
    assert result.complete and result.ran == 8 and [r["id"] for r in result.rows] == [f"r{k:05d}" for k in range(8)]
    assert max(submitted) <= 3 and sum(submitted) == 8
    monkeypatch.setattr(runner, "CHECK_PROGRESS_AFTER_S", 0.0)
    large = SweepSpec.from_dict({"scenario": {"duration": 1.0}, "grid": [{"field": "drive.speed",
                                                                          "range": [0.0, 1.0, 0.0005]}]})  # fmt: skip
    capsys.readouterr()
    assert runner.check_runs(large, progress=True) == 2001
    assert "usv-mujoco: sweep: checking the runs' scenarios: 1000/2001" in capsys.readouterr().err
    assert all(r["status"] == "ok" and abs(r["final.u"] - r["drive.speed"]) < 0.3 for r in result.rows)
    columns = FIXED_COLUMNS + spec.fields + spec.metrics + TRAILING_COLUMNS
    names = {p.name for p in export_table(result.rows, columns, tmp_path) + plot_sweep(result.rows, spec, tmp_path)}
    assert {"results.csv", "results.parquet", "metric_vs_autopilot.speed_kp.png", "metric_vs_drive.speed.png",
            "heatmap.png", "best.png", "distribution.png"} <= names  # fmt: skip
    import pyarrow.parquet as pq

    parquet = pq.read_table(tmp_path / "results.parquet").to_pylist()
    assert parquet == [{c: r.get(c) for c in columns} for r in result.rows]
    assert all((tmp_path / n).stat().st_size > 5000 for n in names if n.endswith(".png"))


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["{tmp}/missing.toml"], "sweep file not found: "),
        (["{tmp}/bad.toml"], "is not valid TOML"),
        (["{spec}", "--workers", "0"], "--workers must be >= 1, got 0"),
        (["{spec}", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers sizes the LocalCluster"),
        (["{spec}", "--scheduler", "tcp://127.0.0.1:9", "--out", "{tmp}/x"], "cannot reach the Dask scheduler"),
        (["{spec}", "--scheduler", "nonsense"], "--scheduler: expected [tcp://]HOST:PORT"),
        (["{spec}", "--scheduler", "tcp://:::1"], "--scheduler: expected [tcp://]HOST:PORT"),
        (["{spec}", "--scheduler", "tcp://127.0.0.1:70000"], "the port must be in 1..65535, got 70000"),
    ],
)
def test_bad_command_lines_are_one_line_and_write_nothing(
    tmp_path: Path, capfd, monkeypatch, argv: list[str], message: str
):
    from usv_mujoco.__main__ import command_line as main
    from usv_mujoco.sweep import runner as sweep

    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT_S", 2.0)  # nothing listens on port 9: it would try for 20 s

    (tmp_path / "bad.toml").write_text("name = [\n")
    spec = write_spec(tmp_path, duration=5.0)
    args = [a.replace("{tmp}", str(tmp_path)).replace("{spec}", str(spec)) for a in argv]
    assert main(["sweep", *args, "--no-progress"]) == 2
    err = capfd.readouterr().err
    assert err.count("usv-mujoco: error:") == 1 and message in err and "Traceback" not in err, err
    assert not (tmp_path / "x").exists() and not (tmp_path / "sweep-out").exists()


def test_each_distribution_draws_what_it_says():
    """Many draws: uniform and log-uniform fill their bounds (log-uniform evenly in log), normal has its mean
    and std and is clipped to its bounds."""
    spec = SweepSpec.from_dict({"seed": 5, "samples": 20000, "scenario": {"duration": 5.0}, "random": [
        {"field": "drive.speed", "low": 0.5, "high": 1.5},
        {"field": "vessel.scale.x_u", "distribution": "log-uniform", "low": 0.1, "high": 10.0},
        {"field": "initial.yaw_deg", "distribution": "normal", "mean": 30.0, "std": 5.0, "low": 25.0},
    ]})  # fmt: skip
    u, lu, n = spec.draws().T
    assert 0.5 <= u.min() < 0.51 and 1.49 < u.max() <= 1.5 and abs(u.mean() - 1.0) < 0.01
    logs = np.log10(lu)
    assert -1 <= logs.min() < -0.98 and 0.98 < logs.max() <= 1 and abs(logs.mean()) < 0.02
    assert abs(np.mean(logs < 0) - 0.5) < 0.02  # half the draws below 1: even in log, not in value
    assert n.min() == 25.0 and np.mean(n == 25.0) == pytest.approx(0.1587, abs=0.01)  # P(z < -1) clipped
    above = n[n > 25.0]
    assert abs(np.median(n) - 30.0) < 0.15 and np.percentile(above, 50) > 30.0


def test_fields_into_lists_take_an_index_and_a_wrong_index_is_named(tmp_path: Path):
    base = {"base": "speed-steps", "duration": 5.0}
    spec = SweepSpec.from_dict({"scenario": base, "grid": [{"field": "drive.steps.1.speed", "values": [1.7]}]})
    (run,) = spec.runs()
    assert [s.speed for s in run.scenario.drive.steps] == [0.5, 1.7, 2.0]
    with pytest.raises(UsvError, match=r"run 0 \(drive.steps.3.speed = 1\): field drive.steps.3.speed: drive.steps "
                                       r"has 3 items \(0 … 2\), not '3'"):  # fmt: skip
        SweepSpec.from_dict({"scenario": base, "grid": [{"field": "drive.steps.3.speed", "values": [1.0]}]}).runs()
    with pytest.raises(UsvError, match="field duration.x: duration is a value, not a table"):
        SweepSpec.from_dict({"scenario": base, "grid": [{"field": "duration.x", "values": [1.0]}]}).runs()


@pytest.mark.parametrize(("name", "runs"), [("pid_gains.toml", 30), ("monte_carlo.toml", 40)])
def test_the_shipped_sweeps_expand(name: str, runs: int):
    spec = SweepSpec.load(Path(__file__).resolve().parents[1] / "examples" / "sweeps" / name)
    expanded = spec.runs()
    assert len(expanded) == runs and spec.best in spec.metrics
    assert len({r.seed for r in expanded}) == runs


def test_a_metric_no_run_has_is_warned_about(tmp_path: Path):
    """A summary key these runs never write (no heading step in an open-loop run): said once, at the end; a
    name that is no summary key at all (a typo) is refused before the first run (the spec tests)."""
    spec = tmp_path / "empty.toml"
    spec.write_text('name = "empty"\nreplicates = 2\nmetrics = ["final.u", "heading_tracking.0.rise_time"]\n'
                    '[scenario]\nduration = 2.0\ndt = 0.01\n')  # fmt: skip
    status, _, err = sweep(spec, tmp_path / "o", "--workers", "1", "--no-progress")
    assert status == 0 and "warning: metric 'heading_tracking.0.rise_time' is empty in every finished run" in err
    assert "'final.u'" not in err


def test_a_run_the_cluster_gave_up_on_is_a_failed_row_that_says_why(tmp_path: Path):
    """A future whose result raises (its worker died more often than the retries) becomes a ``failed`` row
    with the run's own values and NaN metrics; a future that has a result gives that result."""
    from usv_mujoco.sweep import runner as sweep_module

    run = SweepSpec.load(write_spec(tmp_path)).runs()[3]

    class Gone:
        def result(self):
            from types import SimpleNamespace

            raise distributed.KilledWorker("usv-sweep-x", SimpleNamespace(address="tcp://127.0.0.1:1"), 3)

    class Done:
        def result(self):
            return {"id": run.id, "status": "ok"}

    row = sweep_module._row_of(Gone(), run, ["final.u", "speed.itae"])
    assert row["status"] == "failed" and row["error"].startswith("KilledWorker") and run.id == row["id"]
    assert math.isnan(row["final.u"]) and math.isnan(row["speed.itae"])
    assert {k: row[k] for k in run.values} == run.values and row["seed"] == run.seed
    assert sweep_module._row_of(Done(), run, ["final.u"]) == {"id": run.id, "status": "ok"}


def test_the_progress_line_counts_runs_and_errors_and_always_shows_the_last_run(capsys):
    """Off a terminal: the first run's line, nothing within the next 2 s, and the line of the last run."""
    from usv_mujoco.sweep.runner import SweepProgress

    bar = SweepProgress(total=3, already=0, enabled=True)
    for status in ("ok", "error", "ok"):
        bar.update({"status": status})
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and lines[0].startswith("usv-mujoco: sweep: 1/3 runs (0 not ok), ")
    assert lines[1].startswith("usv-mujoco: sweep: 3/3 runs (1 not ok), ") and lines[1].endswith(" 0 s left")
    quiet = SweepProgress(total=3, already=1, enabled=False)
    quiet.update({"status": "ok"})
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("plant", ["dangling link", "link to a database", "foreign database", "linked -wal"])
def test_the_database_is_opened_by_the_writers_rule_and_checked_before_any_write(tmp_path: Path, plant: str):
    """No link followed, nothing outside the folder created or changed, another program's SQLite file left
    byte for byte as it was (SQLite's WAL switch used to rewrite it before the refusal)."""
    from usv_mujoco.errors import UsvError
    from usv_mujoco.sweep.store import ResultStore

    folder, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    folder.mkdir(), elsewhere.mkdir()
    other = elsewhere / "theirs.sqlite"
    if plant != "dangling link":
        db = sqlite3.connect(other)
        db.execute("CREATE TABLE notes (text TEXT)")
        db.execute("INSERT INTO notes VALUES ('keep me')")
        db.commit(), db.close()
    before = other.read_bytes() if other.exists() else None
    path = folder / "sweep.sqlite"
    if plant == "foreign database":
        path.write_bytes(before)
    elif plant == "linked -wal":
        (folder / "sweep.sqlite-wal").symlink_to(other)
    else:
        path.symlink_to(other)
    with pytest.raises(UsvError, match="symbolic link|not a usv-mujoco sweep"):
        ResultStore(path, "s", "fingerprint", ["a"], ["m"], resume=True)
    assert (other.read_bytes() if other.exists() else None) == before
    assert sorted(p.name for p in elsewhere.iterdir()) == ([] if before is None else ["theirs.sqlite"])
    if plant == "foreign database":
        assert path.read_bytes() == before and not (folder / "sweep.sqlite-wal").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_cluster_starts_is_deferred_not_dropped(tmp_path: Path, sig: signal.Signals):
    """Sent to the whole process group (a Ctrl-C in the terminal) as soon as the cluster's first process
    exists: the sweep stops as an interruption, with the signal's status (it used to be ignored there: the
    sweep ran to the end and exited 0). The workers ignore it: none is cut short and recorded as failed."""
    spec = write_spec(tmp_path, duration=5.0)
    out = tmp_path / "o"
    argv = [sys.executable, "-m", "usv_mujoco", "sweep", str(spec), "--out", str(out), "--no-plots", "--no-progress",
            "--workers", "2"]  # fmt: skip
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)

    def children() -> list[str]:  # of every thread (the cluster's loop thread starts the workers)
        try:
            return [
                c for task in Path(f"/proc/{p.pid}/task").iterdir() for c in (task / "children").read_text().split()
            ]
        except OSError:  # a thread ended while listed
            return []

    deadline = time.monotonic() + 120
    while p.poll() is None and time.monotonic() < deadline and not children():
        time.sleep(0.01)
    os.killpg(p.pid, sig)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 128 + sig, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert rows_in(out) < 40 and count_in(out, "CASE WHEN status = 'failed' THEN 1 END") == 0


def test_a_peer_that_is_not_a_dask_scheduler_is_named_so(tmp_path: Path, capfd):
    """A server speaking another protocol whose first bytes read as a 5 EiB length: Dask's client would try
    to allocate it; the sweep refuses the peer in one line instead."""
    import socket
    import struct
    import threading

    from usv_mujoco.__main__ import command_line as main

    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]

    def serve() -> None:
        with server:
            conn, _ = server.accept()
            with conn:
                conn.sendall(struct.pack("<Q", 5 * 2**60) + b"HTTP/1.1 400 Bad Request\r\n\r\n")

    threading.Thread(target=serve, daemon=True).start()
    spec = write_spec(tmp_path, duration=1.0)
    assert main(["sweep", str(spec), "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "o"),
                 "--no-progress"]) == 2  # fmt: skip
    err = capfd.readouterr().err
    assert err.count("usv-mujoco: error:") == 1 and "is not a Dask scheduler" in err, err
    assert not (tmp_path / "o").exists()
