"""``usv-mujoco run`` (and ``compare``) on the command line: bad input, clamping, warnings, help, progress.

Bad input must give exit status 2, exactly one ``usv-mujoco: error:`` line on
stderr (warnings are separate ``usv-mujoco: warning:`` lines), no traceback,
nothing on stdout and no output files. The cases run in-process through
``cli.main`` with file-descriptor capture (a stray print from a C library
would show up too) to keep them fast; one case also runs the real entry
point as a subprocess.
"""

from __future__ import annotations

import io
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.__main__ import command_line as main
from usv_mujoco.io.status_line import Progress
from usv_mujoco.runs.log import read_csv

ERROR = "usv-mujoco: error: "
WARNING = "usv-mujoco: warning: "

#: case → (arguments after ``run``, text the error line must contain)
BAD_RUNS: dict[str, tuple[list[str], str]] = {
    "unknown_thruster": (
        ["--command", "middle=0.5"],
        "--command: unknown thruster 'middle'; this vessel has: left, right",
    ),
    "unknown_thruster_angle": (["--angle", "middle=0.1"], "--angle: unknown thruster 'middle'"),
    "nan_command": (["--command", "left=nan"], "--command left: value must be finite, got 'nan'"),
    "inf_command": (["--command", "right=-inf"], "--command right: value must be finite, got '-inf'"),
    "command_not_a_number": (["--command", "left=full"], "--command left: 'full' is not a number"),
    "command_without_value": (["--command", "left"], "--command expects NAME=VALUE, got 'left'"),
    "nan_angle": (["--angle", "left=nan"], "--angle left: value must be finite"),
    "dt_zero": (["--dt", "0"], "dt must be in [1e-05, 0.05] s, got 0.0"),
    "dt_negative": (["--dt", "-0.004"], "dt must be in [1e-05, 0.05] s, got -0.004"),
    "dt_huge": (["--dt", "1e9"], "dt must be in [1e-05, 0.05] s, got 1000000000.0"),
    "dt_nan": (["--dt", "nan"], "dt must be in [1e-05, 0.05] s, got nan"),
    "dt_not_a_number": (["--dt", "fast"], "argument --dt: invalid float value: 'fast'"),
    "duration_zero": (["--duration", "0"], "--duration must be a finite number of seconds > 0, got 0.0"),
    "duration_negative": (["--duration", "-5"], "--duration must be a finite number of seconds > 0, got -5.0"),
    "duration_nan": (["--duration", "nan"], "--duration must be a finite number of seconds > 0, got nan"),
    "duration_inf": (["--duration", "inf"], "--duration must be a finite number of seconds > 0, got inf"),
    "duration_huge": (["--duration", "1e7"], "--duration must be at most 48 h"),
    "wind_one_number": (["--wind", "5"], "--wind SPEED,DIR_DEG[,GAIN,TAU] expects 2-4 comma-separated numbers"),
    "wind_three_numbers": (["--wind", "5,0,1"], "--wind expects SPEED,DIR_DEG or SPEED,DIR_DEG,GAIN,TAU"),
    "wind_five_numbers": (["--wind", "5,0,1,2,3"], "expects 2-4 comma-separated numbers, got '5,0,1,2,3'"),
    "wind_not_a_number": (["--wind", "strong,0"], "'strong' is not a number (in 'strong,0')"),
    "wind_nan": (["--wind", "5,nan"], "values must be finite, got 'nan'"),
    "wind_too_strong": (["--wind", "500,0"], "wind speed must be in [0, 60] m/s, got 500.0"),
    "wind_negative_speed": (["--wind", "-1,0"], "wind speed must be in [0, 60] m/s, got -1.0"),
    "wind_negative_gust": (["--wind", "5,0,-1,2"], "wind gust gain must be in [0, 30] m/s, got -1.0"),
    "wind_zero_tau": (["--wind", "5,0,1,0"], "wind gust time constant must be in [0.001, 100000] s, got 0.0"),
    "wind_tau_below_dt": (["--wind", "5,0,1,0.001"], "gust correlation time TAU = 0.001 s must be at least 2 dt"),
    "waves_one_number": (["--waves", "5"], "--waves PERIOD,GAIN[,DIR_DEG] expects 2-3 comma-separated numbers"),
    "waves_not_a_number": (["--waves", "5,big"], "'big' is not a number"),
    "waves_zero_period": (["--waves", "0,1"], "waves.period must be in [0.1, 60] s, got 0.0"),
    "waves_negative_gain": (["--waves", "5,-1"], "waves.gain must be in [0, 20], got -1.0"),
    "waves_huge_gain": (["--waves", "5,100"], "waves.gain must be in [0, 20], got 100.0"),
    "waves_beyond_any_sea": (["--waves", "60,20"], "reach 1.53e+03 m (crest above calm water): beyond any sea"),
    "current_one_number": (["--current", "1"], "--current SPEED,DIR_DEG expects 2 comma-separated numbers"),
    "current_not_a_number": (["--current", "1,north"], "'north' is not a number"),
    "current_too_fast": (["--current", "50,0"], "current speed must be in [0, 10] m/s, got 50.0"),
    "waypoints_odd": (["--waypoints", "10,0;20"], "--waypoints expects x1,y1;x2,y2;... got '10,0;20'"),
    "waypoints_not_numbers": (["--waypoints", "a,b"], "--waypoints: 'a,b' is not a pair of numbers"),
    "waypoints_empty": (["--waypoints", ";"], "--waypoints needs at least one x,y pair"),
    # two bad flags: the drive's are read before the vessel's and the environment's (the first error reported)
    "waypoints_before_wind": (["--wind", "nope", "--waypoints", "a,b"], "--waypoints: 'a,b' is not a pair"),
    "command_before_xacro_arg": (["--arg", "nope", "--command", "left=full"], "--command left: 'full' is not"),
    "waypoints_nan": (["--waypoints", "nan,0"], "--waypoints: coordinates must be finite"),
    "waypoints_huge": (["--waypoints", "1e9,0"], "--waypoints: coordinates must be within"),
    "speed_nan": (["--speed", "nan"], "--speed must be within ±10 m/s, got nan"),
    "heading_inf_in_scenario": (["--scenario", "heading-step", "--heading", "inf"], "--heading must be finite"),
    "seed_negative": (["--seed", "-1"], "argument --seed: expected an integer >= 0, got '-1'"),
    "log_every_zero": (["--log-every", "0"], "argument --log-every: expected an integer >= 1, got '0'"),
    "initial_z_out_of_range": (["--initial-z", "100"], "initial z must be in [-5, 50] m, got 100.0"),
    "initial_speed_out_of_range": (["--initial-speed", "50"], "initial speed must be within ±20 m/s"),
    "initial_roll_nan": (["--initial-roll", "nan"], "initial roll must be a finite number"),
    "unknown_option": (["--wnd", "5,0"], "unrecognized arguments: --wnd 5,0"),
    "out_under_a_file": (["--out", "{tmp}/a_file/run"], "a_file is a file, not a folder"),
    "out_is_a_file": (["--out", "{tmp}/a_file"], "a_file is a file, not a folder"),
    "out_empty": (["--out", ""], "--out must name a folder, got an empty string"),
    "out_dangling_symlink": (["--out", "{tmp}/dangling"], "dangling is a symlink to "),
    "model_is_a_folder": (["--model", "{tmp}"], "is a folder, not a model file"),
    "model_missing_file": (["--model", "{tmp}/no_such_vessel.urdf"], "not found: "),
    "model_malformed_xml": (["--model", "{tmp}/malformed.urdf"], "malformed XML in "),
    "model_malformed_mjcf": (["--model", "{tmp}/malformed.xml"], "MuJoCo cannot compile "),
    "model_negative_mass": (["--arg", "hull_mass=-5"], "mass must be >= 0, got -5.0"),
    "model_undeclared_arg": (["--arg", "hull_mas=200"], "xacro argument 'hull_mas' is not an argument of "),
    "mjcf_with_arg": (["--model", "{tmp}/malformed.xml", "--arg", "hull_mass=200"], "is an MJCF model: xacro arg"),
    "model_negative_inertia": (["--model", "{tmp}/negative_inertia/wamv.urdf.xacro"], "inertia diagonal must be >= 0"),
    "heading_with_waypoints": (["--heading", "30", "--waypoints", "30,0;30,30"], "both steer the boat"),
    # numbers are plain ASCII decimals: Python's float() reads 0_5 as 5 and other scripts' digits
    "command_with_underscore": (["--command", "left=0_5"], "--command left: '0_5' is not a number"),
    "duration_in_arabic_indic_digits": (["--duration", "\u0663"], "argument --duration: invalid float value"),
    "waypoint_with_underscore": (["--waypoints", "1_0,0"], "--waypoints: '1_0,0' is not a pair of numbers"),
    "wind_with_underscore": (["--wind", "5,0_0"], "'0_0' is not a number"),
    "log_every_with_underscore": (["--log-every", "1_0"], "expected an integer >= 1, got '1_0'"),
    "command_repeated": (["--command", "left=0.5", "--command", "left=0.6"], "--command left is given twice"),
    "angle_repeated": (["--angle", "left=5", "--angle", "left=6"], "--angle left is given twice"),
    # bounds: each value gets its range before the run (a huge one used to diverge or overflow)
    "wind_gust_time_huge": (["--wind", "5,0,1,1e308"], "wind gust time constant must be in [0.001, 100000] s"),
    "initial_yaw_huge": (["--initial-yaw", "1e300"], "initial yaw must be within ±360 deg"),
    "seed_beyond_toml": (["--seed", str(2**63)], "environment.seed must be an integer in [0, 2^63 - 1]"),
    "config_endless": (["--config", "/dev/zero"], "scenario file /dev/zero is larger than 16 MiB: refused"),
}

#: case → (arguments after ``compare``, text the error line must contain)
BAD_COMPARES: dict[str, tuple[list[str], str]] = {
    "unknown_thruster": (["--command", "middle=0.5"], "unknown thruster 'middle'"),
    "nan_command": (["--command", "left=nan"], "--command left: value must be finite"),
    "unknown_maneuver": (["--maneuver", "loop"], "unknown maneuver 'loop'"),
    "dt_zero": (["--dt", "0"], "dt must be in [1e-05, 0.05] s"),
    "duration_negative": (["--duration", "-1"], "--duration must be a finite number of seconds > 0"),
    "speed_without_export_linear": (["--speed", "1"], "--speed sets the linearisation speed of --export-linear"),
    "wind_malformed": (["--wind", "5"], "--wind SPEED,DIR_DEG[,GAIN,TAU] expects 2-4"),
    "waves_out_of_range": (["--waves", "5,-1"], "waves.gain must be in [0, 20]"),
    "current_malformed": (["--current", "x,0"], "'x' is not a number"),
    "seed_negative": (["--seed", "-3"], "expected an integer >= 0"),
    "out_under_a_file": (["--out", "{tmp}/a_file/cmp"], "a_file is a file, not a folder"),
    "model_malformed_xml": (["--model", "{tmp}/malformed.urdf"], "malformed XML in "),
}


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory: pytest.TempPathFactory, wamv_dir: Path) -> Path:
    """A folder with a regular file, malformed descriptions and a WAM-V copy with a negative inertia."""
    root = tmp_path_factory.mktemp("bad_run_inputs")
    (root / "a_file").write_text("not a folder\n")
    (root / "dangling").symlink_to(root / "no" / "such" / "target")
    (root / "malformed.urdf").write_text('<?xml version="1.0"?>\n<robot name="broken">\n  <link name="hull"\n')
    (root / "malformed.xml").write_text("<mujoco><worldbody><body name='hull'></worldbody>\n")
    copy = root / "negative_inertia"
    shutil.copytree(wamv_dir, copy, ignore=shutil.ignore_patterns("*.xml", "*.json", "*.py"))
    entry = copy / "wamv.urdf.xacro"
    text = entry.read_text()
    assert 'ixx="120.0"' in text, "the model no longer has the hull inertia this test edits"
    entry.write_text(text.replace('ixx="120.0"', 'ixx="-120.0"', 1))
    return root


def listing(folder: Path) -> set[Path]:
    return {p.relative_to(folder) for p in folder.rglob("*")}


def check_one_error_line(err: str, expected: str) -> None:
    """stderr: exactly one error line (with ``expected``), any other line a warning; no traceback."""
    assert "Traceback" not in err, err
    lines = err.splitlines()
    errors = [line for line in lines if line.startswith(ERROR)]
    assert len(errors) == 1, err
    assert expected in errors[0], err
    assert all(line.startswith(WARNING) for line in lines if line not in errors), err


def run_bad(
    command: str,
    args: list[str],
    expected: str,
    bad_files: Path,
    tmp_path: Path,
    capfd: pytest.CaptureFixture,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)  # the default --out lands here
    args = [a.replace("{tmp}", str(bad_files)) for a in args]
    out = tmp_path / "out"
    if "--out" not in args:
        args += ["--out", str(out)]
    before_files, before_here = listing(bad_files), listing(tmp_path)
    extra = ["--no-progress"] + (["--no-plots"] if command == "run" else [])
    if "--duration" not in args:
        extra += ["--duration", "0.2"]
    status = main([command, *args, *extra])
    captured = capfd.readouterr()
    assert status == 2, captured.err
    check_one_error_line(captured.err, expected)
    assert captured.out == ""
    assert not out.exists(), f"output left in {out}"
    assert listing(tmp_path) == before_here, "files were created"
    assert listing(bad_files) == before_files, "files were created beside the inputs"


@pytest.mark.parametrize("case", list(BAD_RUNS))
def test_bad_run_input_is_one_line_exit_2_and_no_output(
    case: str, bad_files: Path, tmp_path: Path, capfd: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    args, expected = BAD_RUNS[case]
    run_bad("run", list(args), expected, bad_files, tmp_path, capfd, monkeypatch)


@pytest.mark.parametrize("case", list(BAD_COMPARES))
def test_bad_compare_input_is_one_line_exit_2_and_no_output(
    case: str, bad_files: Path, tmp_path: Path, capfd: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    args, expected = BAD_COMPARES[case]
    run_bad("compare", list(args), expected, bad_files, tmp_path, capfd, monkeypatch)


def test_bad_input_through_the_real_entry_point(tmp_path: Path) -> None:
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "usv_mujoco", "run", "--command", "left=nan", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr == "usv-mujoco: error: --command left: value must be finite, got 'nan'\n"
    assert not out.exists()


def test_out_of_range_commands_are_clamped_with_a_warning_and_logged_clamped(
    tmp_path: Path, capfd: pytest.CaptureFixture
) -> None:
    out = tmp_path / "clamped"
    argv = ["run", "--command", "left=5", "--command", "right=-3", "--angle", "left=100", "--duration", "0.4"]
    status = main([*argv, "--out", str(out), "--no-plots", "--no-progress"])
    captured = capfd.readouterr()
    assert status == 0, captured.err
    assert captured.err.splitlines() == [
        "usv-mujoco: warning: command left=5 is outside [-1, 1]; clamped to 1",
        "usv-mujoco: warning: command right=-3 is outside [-1, 1]; clamped to -1",
        "usv-mujoco: warning: angle left=100 deg is outside ±90 deg; clamped to 90",
    ]
    log = read_csv(out / "log.csv")
    assert np.all(log["cmd_left"] == 1.0)
    assert np.all(log["cmd_right"] == -1.0)
    assert np.allclose(log["angle_left"], np.pi / 2)
    assert np.all(log["sat_left"] == 1.0) and np.all(log["sat_right"] == 1.0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["thrusters"]["left"]["max_abs_command"] == 1.0
    assert summary["thrusters"]["left"]["saturated_fraction"] == 1.0


def test_large_dt_warns_with_a_suggested_dt(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    status = main(["run", "--dt", "0.05", "--duration", "1", "--out", str(tmp_path), "--no-plots", "--no-progress"])
    captured = capfd.readouterr()
    assert status == 0, captured.err
    (line,) = captured.err.splitlines()
    assert line.startswith("usv-mujoco: warning: dt = 0.05 s is large for the heave natural period 0.54 s")
    assert line.endswith("suggest --dt 0.0108 or less")


def test_default_dt_does_not_warn(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    status = main(["run", "--duration", "0.2", "--out", str(tmp_path), "--no-plots", "--no-progress", "--json"])
    captured = capfd.readouterr()
    assert status == 0
    assert captured.err == ""
    summary = json.loads(captured.out)  # stdout is only the JSON
    assert summary["interrupted"] is False and summary["error"] is None and summary["exit_status"] == 0
    assert summary["steps"] == 50 and summary["log_every"] == 5  # by default a row per 0.02 s control period


def test_log_every_thins_the_log(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    status = main(
        ["run", "--duration", "1", "--log-every", "10", "--out", str(tmp_path), "--no-plots", "--no-progress"]
    )
    assert status == 0, capfd.readouterr().err
    t = read_csv(tmp_path / "log.csv")["t"]
    assert np.allclose(t, np.arange(0.0, 1.0 + 1e-9, 0.04))


@pytest.mark.parametrize("command", ["run", "compare"])
def test_help_teaches_ranges_and_examples(command: str, capsys: pytest.CaptureFixture) -> None:
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert "examples:" in text
    for option in ("--wind", "--waves", "--current", "--seed", "--dt", "--duration", "--no-progress", "--out"):
        assert option in text
    if command == "run":
        for phrase in ("clamped", "0-60", "0.1-60", "0-10", "exit status", '"interrupted": true', "1e-5 to 0.05"):
            assert phrase in text, phrase


@pytest.mark.parametrize(
    "command", ["convert", "run", "compare", "view", "bench", "sweep", "task", "identify", "render"]
)
def test_help_is_plain_text_not_docstring_markup(command: str, capsys: pytest.CaptureFixture) -> None:
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    for markup in (":mod:", ":func:", ":class:", ":meth:", ":data:", "``"):
        assert markup not in text, markup


def test_progress_on_a_terminal_is_a_bar_redrawn_in_place() -> None:
    stream = io.StringIO()
    bar = Progress(10.0, after=0.0, stream=stream, interactive=True)
    bar.update(5.0)
    bar.close()
    text = stream.getvalue()
    assert text.startswith("\r[###############") and " 50.0%" in text and text.endswith("\n")


def test_progress_elsewhere_is_plain_lines_and_can_be_disabled() -> None:
    stream = io.StringIO()
    bar = Progress(10.0, after=0.0, stream=stream, interactive=False, every=1e9)
    bar.update(2.5)
    bar.update(5.0)  # within `every`: nothing
    bar.close()
    assert stream.getvalue().startswith("usv-mujoco: progress: t = 2.50 / 10.00 s (25.0 %), ")
    assert stream.getvalue().count("\n") == 1 and "\r" not in stream.getvalue()
    quiet = io.StringIO()
    off = Progress(10.0, enabled=False, after=0.0, stream=quiet)
    off.update(5.0)
    off.close()
    assert quiet.getvalue() == ""


def test_initial_state_options_set_the_first_logged_row(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    argv = ["run", "--initial-z", "2", "--initial-roll", "10", "--initial-pitch", "-5", "--initial-yaw", "30"]
    argv += ["--initial-speed", "1.5", "--duration", "0.1", "--out", str(tmp_path), "--no-plots", "--no-progress"]
    assert main(argv) == 0, capfd.readouterr().err
    log = read_csv(tmp_path / "log.csv")
    first = {c: log[c][0] for c in ("z", "roll", "pitch", "yaw", "u", "v")}
    expected = {"z": 2.0, "roll": np.radians(10), "pitch": np.radians(-5), "yaw": np.radians(30), "u": 1.5, "v": 0.0}
    assert first == pytest.approx(expected, abs=1e-9)
    assert log["z"][-1] < 2.0  # falling


def test_negative_numbers_may_start_a_list_value(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    argv = ["run", "--waypoints", "-10,0;-10,-10", "--current", "0.5,-90", "--duration", "0.2"]
    assert main([*argv, "--out", str(tmp_path), "--no-plots", "--no-progress"]) == 0, capfd.readouterr().err
    assert (tmp_path / "log.csv").is_file()


def test_very_long_runs_are_thinned_to_a_million_rows_with_a_warning(capsys: pytest.CaptureFixture) -> None:
    from usv_mujoco.errors import UsvWarning
    from usv_mujoco.runs.prepare import MAX_LOG_ROWS, thinning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert thinning(MAX_LOG_ROWS, 0.004) == 1
        assert thinning(4 * MAX_LOG_ROWS, 0.004, every=5) == 5  # a row per control period is thin enough
        assert caught == []
        assert thinning(43_200_000, 0.004) == 44  # 48 h at 4 ms
    assert [w.category for w in caught] == [UsvWarning]
    assert str(caught[0].message) == (
        "43200000 steps: logging every 44th step (0.176 s) to keep log.csv under 1000000 rows; set --log-every to "
        "choose"
    )


def test_high_seas_for_the_hull_warn_with_the_ratio(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    status = main(["run", "--waves", "8,2", "--duration", "0.2", "--out", str(tmp_path), "--no-plots", "--no-progress"])
    err = capfd.readouterr().err
    assert status == 0, err
    assert "usv-mujoco: warning: waves of period 8 s and gain 2 reach 2.71 m" in err and "13 hull radii" in err


def test_compare_warns_once_about_a_clamped_command(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    argv = ["compare", "--maneuver", "speed-step", "--duration", "0.5", "--command", "left=5"]
    assert main([*argv, "--out", str(tmp_path), "--no-progress"]) == 0
    warnings_ = [line for line in capfd.readouterr().err.splitlines() if line.startswith(WARNING)]
    assert warnings_ == ["usv-mujoco: warning: command left=5 is outside [-1, 1]; clamped to 1"]


def test_the_program_leaves_without_teardown_its_output_complete(tmp_path):
    """run (a QUICK_EXIT command) ends with os._exit after flushing: a piped --json summary is whole, the
    files are there, and the statuses are those of the command (0, and 2 for bad input)."""
    from usv_mujoco.__main__ import QUICK_EXIT, command_of

    assert command_of(["--help"]) is None and command_of(["run", "--speed", "1"]) == "run" and "run" in QUICK_EXIT
    argv = [sys.executable, "-m", "usv_mujoco", "run", "--duration", "2", "--speed", "1", "--no-progress",
            "--out", str(tmp_path / "r"), "--json"]  # fmt: skip
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["final"]["t"] == pytest.approx(2.0)
    assert (tmp_path / "r" / "log.csv").is_file() and (tmp_path / "r" / "speeds.png").is_file()
    bad = subprocess.run([*argv[:4], "--duration", "-1"], capture_output=True, text=True, timeout=300, check=False)
    assert bad.returncode == 2 and bad.stderr.startswith("usv-mujoco: error: --duration")


def test_a_compile_is_reported_only_when_the_cache_missed(capsys: pytest.CaptureFixture, monkeypatch) -> None:
    """A load from the on-disk cache that takes 5 s (a busy machine) is not a compile; a cache miss is."""
    from types import SimpleNamespace

    from usv_mujoco.cli.run import report_compile
    from usv_mujoco.physics import kernel

    kernel.ensure_compiled()
    loaded = SimpleNamespace(stats=SimpleNamespace(cache_hits={"signature": 1}, cache_misses={}))
    monkeypatch.setattr(kernel, "fleet_forces", loaded)  # this process's own first run may have compiled
    assert not kernel.compiled_from_source()
    report_compile(5.0)
    assert capsys.readouterr().err == ""
    missed = SimpleNamespace(stats=SimpleNamespace(cache_hits={}, cache_misses={"signature": 1}))
    monkeypatch.setattr(kernel, "fleet_forces", missed)
    assert kernel.compiled_from_source()
    report_compile(5.0)
    assert "compiled the force laws in 5.0 s" in capsys.readouterr().err
    report_compile(0.0)  # a later run of the same process: warm already, nothing compiled now
    assert capsys.readouterr().err == ""


def test_run_and_compare_say_what_they_found_and_name_every_file_they_wrote(
    tmp_path: Path, capfd: pytest.CaptureFixture, lists_every_file
) -> None:
    """The last line lists every file (run used to say "and plots", compare named metrics.json only), and
    ``compare --sensitivity`` prints its result (the 3-DOF model's numerical floor per maneuver)."""
    assert main(["run", "--speed", "1", "--duration", "0.5", "--out", str(tmp_path / "r"), "--no-progress"]) == 0
    out = capfd.readouterr().out.splitlines()
    assert out[0].startswith("completed: t = 0.50 s")
    lists_every_file(out[-1], tmp_path / "r")
    assert "track.png" in out[-1] and "log.csv" in out[-1]
    args = ["compare", "--maneuver", "speed-step", "--duration", "2", "--sensitivity", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "c")]) == 0
    out = capfd.readouterr().out.splitlines()
    metrics = json.loads((tmp_path / "c" / "metrics.json").read_text())
    floor = metrics["maneuvers"]["speed-step"]["fossen3dof_step_size_sensitivity"]
    assert out[1].split() == ["numerical", "floor", "(the", "3-DOF", "track", "at", "dt/4", "against", "dt", "=",
                              "0.004", "s):", f"{floor['max_track_difference']:.4f}", "m",
                              f"({floor['max_track_difference_percent_of_path']:.4f}", "%", "of", "path)"]  # fmt: skip
    lists_every_file(out[-1], tmp_path / "c")
