"""System identification on logs our simulator makes from a boat that is not the description: a copy of the
built-in WAM-V with other damping, positions and heading noisy (0.2 m, 0.5°), velocities removed. identify
recovers the coefficients, its uncertainty covers them, and it predicts an unseen manoeuvre."""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.errors import UsvError

#: the boat the logs come from: the built-in WAM-V's damping changed (its mass, geometry, thrusters kept)
TRUE_DAMPING = {"x_u": 70.0, "x_uu": 55.0, "y_v": 60.0, "y_vv": 30.0, "n_r": 300.0, "n_rr": 80.0}
#: and, for the fit of damping and thrust, its thrust curves scaled (its inertia the description's: known)
TRUE_THRUST = {"thrust_forward": 0.9, "thrust_reverse": 1.1}


@pytest.fixture(scope="module")
def true_boat(tmp_path_factory) -> Path:
    from usv_mujoco.models import MODELS_DIR

    folder = tmp_path_factory.mktemp("true_boat") / "wamv"
    shutil.copytree(MODELS_DIR / "wamv", folder)
    sidecar = folder / "wamv.params.json"
    data = json.loads(sidecar.read_text())
    data["hydrodynamics"].update(TRUE_DAMPING)
    sidecar.write_text(json.dumps(data))
    return folder / "wamv.xml"


def recorded(boat: Path, scenario: str, out: Path, seed: int, log_every: int = 25, noise: float = 1.0,
             span: tuple[float, float] | None = None, scale: tuple = ()) -> Path:  # fmt: skip
    """The scenario run on ``boat`` (its coefficients times ``scale``, as vessel.scale), logged every
    ``log_every`` 4 ms steps (10 Hz), as a GPS-grade CSV: t, x, y, yaw with noise (``noise`` times 0.2 m and
    0.5°), commands; only the times in ``span`` [s] if given."""
    from usv_mujoco.runs.prepare import run
    from usv_mujoco.runs.scenario import VesselSpec, builtin_scenario

    sc = builtin_scenario(scenario)
    sc = replace(sc, vessel=VesselSpec(model=str(boat), scale=scale), log_every=log_every)
    result = run(sc if span is None else replace(sc, duration=span[1]))
    rng = np.random.default_rng(seed)
    n = len(result["t"])
    cols = {"t": result["t"], "x": result["x"] + rng.normal(0, 0.2 * noise, n),
            "y": result["y"] + rng.normal(0, 0.2 * noise, n),
            "yaw": result["yaw"] + rng.normal(0, math.radians(0.5) * noise, n), "cmd_left": result["cmd_left"],
            "cmd_right": result["cmd_right"]}  # fmt: skip
    if span is not None:
        keep = np.asarray(result["t"]) >= span[0]
        cols = {k: np.asarray(v)[keep] for k, v in cols.items()}
    with out.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(cols)
        writer.writerows(zip(*(np.char.mod("%.10g", v) for v in cols.values())))
    return out


@pytest.fixture(scope="module")
def sysid_log(true_boat, tmp_path_factory) -> Path:
    return recorded(true_boat, "sysid", tmp_path_factory.mktemp("logs") / "sysid.csv", seed=1)


@pytest.fixture(scope="module")
def short_log(sysid_log, tmp_path_factory) -> Path:
    """The first 30 s of the sysid log (a surge step): for the command's own behaviour, fast."""
    path = tmp_path_factory.mktemp("short") / "short.csv"
    lines = sysid_log.read_text().splitlines()
    path.write_text("\n".join(lines[:302]) + "\n")
    return path


@pytest.mark.slow
def test_identify_recovers_damping_and_thrust_within_5_percent_and_its_intervals_cover_them(true_boat, tmp_path):
    """The thrust scale fixed by the known inertia (--fit damping,thrust, the added masses the description's):
    the common scale of thrust, damping and inertia is resolved, and every 95 % interval covers the truth."""
    from usv_mujoco.analysis.identify import fit_names, fit_track, read_at_own_sampling, read_track, validate
    from usv_mujoco.description.load import load_vessel

    scale = tuple(TRUE_THRUST.items())
    vessel = load_vessel("wamv")  # the description it starts from: the WAM-V's own damping and thrust
    track = read_track(recorded(true_boat, "sysid", tmp_path / "sysid.csv", seed=1, scale=scale), ["left", "right"])
    fit = fit_track(track, vessel, fit_names("damping,thrust"))
    truths = {**TRUE_DAMPING, **TRUE_THRUST}
    for name, truth in truths.items():
        if name in fit.not_excited or any(name in pair[:2] for pair in fit.correlated if pair[0][0] == "y"):
            continue  # reported as not pinned down by the run: checked below
        assert fit.values[name] == pytest.approx(truth, rel=0.05), name
    for name, truth in truths.items():
        low, high = fit.intervals[name]
        assert low <= truth <= high, (name, fit.values[name], fit.intervals[name])
    assert fit.percent_of_path < 1.0
    # an unseen manoeuvre: the closed-loop 90° turn, its 50 Hz commands logged at their rate
    turn = recorded(true_boat, "heading-step", tmp_path / "turn.csv", seed=2, log_every=5, scale=scale)
    unseen = read_at_own_sampling(turn, ["left", "right"])
    check = validate(unseen, vessel, fit.params)
    assert check["max_position_error_percent_of_path"] < 1.0
    before = validate(unseen, vessel, vessel.params)
    assert before["max_position_error_percent_of_path"] > 3 * check["max_position_error_percent_of_path"]


def test_irregular_sampling_gaps_and_other_column_names_are_read(tmp_path):
    from usv_mujoco.analysis.identify import parse_columns, read_track

    t = np.r_[np.sort(np.random.default_rng(0).uniform(0, 20, 300)), np.linspace(25, 40, 151)]  # a 5 s gap
    path = tmp_path / "boat.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "east", "north", "heading", "port", "stbd"])
        for k, tk in enumerate(t):
            w.writerow([tk, 0.5 * tk, 0.0, math.remainder(0.3 * tk, math.tau), 0.5, 0.4 if tk < 30 else 0.9])
        w.writerow([t[3], 1.0, 1.0, 0.0, 0.5, 0.5])  # a duplicate time: dropped
    columns = parse_columns("t=time,x=east,y=north,yaw=heading,cmd_left=port,cmd_right=stbd")
    track = read_track(path, ["left", "right"], columns, dt=0.1)
    assert len(track.pieces) == 2 and track.dt == 0.1
    second = track.pieces[1]
    assert second["t"][0] == pytest.approx(25.0) and np.allclose(np.diff(second["t"]), 0.1)
    assert np.allclose(second["x"], 0.5 * second["t"], atol=1e-9)
    assert np.allclose(second["yaw"], 0.3 * second["t"], atol=1e-6)  # unwrapped
    # a row's command acted over the interval ending at it: the new value from the grid point before 30 s
    k = int(np.argmin(np.abs(second["t"] - 29.9)))
    assert second["commands"][k, 1] == 0.9 and second["commands"][k - 1, 1] == 0.4


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"columns": {"yaw": "psi"}}, "no yaw \\(column 'psi'\\)"),
    ({"names": ("x_u", "drag")}, "unknown"),
])  # fmt: skip
def test_bad_input_is_one_clear_error(sysid_log, kwargs, message):
    from usv_mujoco.analysis.identify import fit_track, read_track
    from usv_mujoco.description.load import load_vessel

    with pytest.raises(UsvError, match=message):
        track = read_track(sysid_log, ["left", "right"], kwargs.get("columns"))
        fit_track(track, load_vessel("wamv"), kwargs["names"])


def test_the_identify_command_writes_its_report_and_a_model_run_accepts(sysid_log, tmp_path):
    out = tmp_path / "id"
    command = ["identify", str(sysid_log), "--equation-error-only", "--fit", "x_u,x_uu,n_r", "--out", str(out)]
    p = subprocess.run([sys.executable, "-m", "usv_mujoco", *command], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    report = json.loads((out / "identified.json").read_text())
    assert set(report["fitted"]) == {"x_u", "x_uu", "n_r"} and report["method"] == "equation error"
    assert (out / "identify.png").stat().st_size > 10_000
    sidecar = json.loads((out / "model" / "wamv.params.json").read_text())
    assert sidecar["hydrodynamics"]["x_u"] == pytest.approx(report["fitted"]["x_u"]["value"])
    run = subprocess.run([sys.executable, "-m", "usv_mujoco", "run", "--model", str(out / "model" / "wamv.xml"),
                          "--duration", "2", "--out", str(tmp_path / "r"), "--no-progress"], capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    assert run.returncode == 0, run.stderr
    bad = subprocess.run([sys.executable, "-m", "usv_mujoco", "identify", str(tmp_path / "none.csv")],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert bad.returncode == 2 and "cannot read" in bad.stderr and "Traceback" not in bad.stderr


def test_fit_takes_the_group_names_its_help_gives(short_log, tmp_path, capsys):
    """--fit damping, added_mass, thrust (and mixed with names) fit those groups; a wrong name is one error."""
    from usv_mujoco import __main__ as cli
    from usv_mujoco.analysis.identify import FIT_GROUPS, fit_names

    assert fit_names("damping,thrust") == FIT_GROUPS["damping"] + ("thrust_forward", "thrust_reverse")
    assert fit_names("added_mass,x_u") == ("x_dot_u", "y_dot_v", "n_dot_r", "x_u")
    out = tmp_path / "id"
    status = cli.command_line(["identify", str(short_log), "--equation-error-only", "--fit", "x_u,thrust", "--out",
                               str(out)])  # fmt: skip
    # the group is fitted: its reverse factor, which 30 s of forward steps never use, is refused by name
    assert status == 2 and "the run does not excite thrust_reverse" in capsys.readouterr().err
    assert cli.command_line(["identify", str(short_log), "--fit", "damping,x_u", "--out", str(tmp_path / "b")]) == 2
    assert "repeated x_u" in capsys.readouterr().err


@pytest.fixture(scope="module")
def closed_loop_log(tmp_path_factory) -> Path:
    """The description's own WAM-V in the closed-loop 90° turn, its 50 Hz commands logged at their rate."""
    return recorded(Path("wamv"), "heading-step", tmp_path_factory.mktemp("turn") / "turn.csv", seed=2, log_every=5)


def test_validate_predicts_a_closed_loop_log_at_its_own_sampling(closed_loop_log, short_log, tmp_path):
    """The true coefficients predict the turn well only with the commands as given (every 0.02 s): holding them
    over the fit's 0.1 s grid is an error of the prediction, which --validate no longer adds."""
    from usv_mujoco import __main__ as cli
    from usv_mujoco.analysis.identify import read_at_own_sampling, read_track, validate
    from usv_mujoco.description.load import load_vessel

    vessel = load_vessel("wamv")
    track = read_at_own_sampling(closed_loop_log, ["left", "right"])
    assert track.dt == pytest.approx(0.02)
    own = validate(track, vessel, vessel.params)["max_position_error_percent_of_path"]
    coarse = validate(read_track(closed_loop_log, ["left", "right"], dt=0.1), vessel, vessel.params)
    assert own < 0.5 and coarse["max_position_error_percent_of_path"] > 3 * own
    out = tmp_path / "id"
    status = cli.command_line(["identify", str(short_log), "--equation-error-only", "--fit", "x_u", "--validate",
                               str(closed_loop_log), "--out", str(out)])  # fmt: skip
    assert status == 0
    assert json.loads((out / "identified.json").read_text())["validation"]["dt_s"] == pytest.approx(0.02)


def test_fit_all_is_refused_in_words_naming_the_common_scale_and_its_fix(sysid_log):
    """Thrust, damping and total inertia scaled by one factor leave the track unchanged: --fit all cannot be
    identified, and says so (which direction, why, what fixes it) instead of drifting along it (a fit with one
    scale fixed: test_identify_recovers_damping_and_thrust_...)."""
    from usv_mujoco.analysis.identify import FIT_NAMES, fit_track, read_track
    from usv_mujoco.description.load import load_vessel

    vessel, track = load_vessel("wamv"), read_track(sysid_log, ["left", "right"])
    with pytest.raises(UsvError) as refused:
        fit_track(track, vessel, FIT_NAMES, refine=False)
    message = str(refused.value)
    assert "common factor" in message and "thrust_forward" in message and "x_dot_u" in message
    assert "bollard" in message and "--fit damping,added_mass" in message and "--fit damping,thrust" in message


@pytest.mark.slow
def test_the_intervals_of_a_pair_the_run_barely_tells_apart_cover_the_truth(tmp_path):
    """The model's own WAM-V, noise-free, in a steady turn (sysid 80-110 s): n_r and n_rr are correlated -1.00,
    and the 3-DOF model's own error of n_r is carried along that ridge to n_rr. Counting each coefficient's 1.5 %
    alone gave n_rr 6.6 ± 2.5 (truth 0, outside)."""
    from usv_mujoco.analysis.identify import fit_track, read_track
    from usv_mujoco.description.load import load_vessel

    log = recorded(Path("wamv"), "sysid", tmp_path / "turn.csv", seed=0, noise=0.0, span=(80.0, 110.0))
    vessel = load_vessel("wamv")
    fit = fit_track(read_track(log, ["left", "right"]), vessel, ("n_r", "n_rr"))
    for name in fit.names:
        low, high = fit.intervals[name]
        assert low <= getattr(vessel.params.hydrodynamics, name) <= high, (name, fit.values[name], fit.intervals)
        assert fit.interval_methods[name].startswith("linear, model error along the profile trace")
    assert fit.intervals["n_rr"][0] == 0.0 and fit.interval_methods["n_rr"].endswith("cut at the bound 0")


def test_the_model_error_follows_the_profile_trace_of_a_correlated_pair():
    """A 1.5 % model error on the well-known coefficient moves its poorly known partner by the slope of their
    ridge; an uncorrelated coefficient gets only its own 1.5 %."""
    from usv_mujoco.analysis.identify import MODEL_ERROR, uncertainty

    spread = np.array([2.0, 3.0, 1.5])
    rho = np.array([[1.0, -0.99, 0.0], [-0.99, 1.0, 0.0], [0.0, 0.0, 1.0]])
    theta = np.array([400.0, 5.0, 60.0])
    bounds = (np.zeros(3), np.full(3, np.inf))
    sigma, corr, intervals, methods = uncertainty(rho * np.outer(spread, spread), theta, ("a", "b", "c"), bounds)
    slope = -0.99 * 3.0 / 2.0  # of b on a: C_ba / C_aa
    assert sigma[1] == pytest.approx(math.hypot(3.0, MODEL_ERROR * 5.0, slope * MODEL_ERROR * 400.0))
    assert sigma[2] == pytest.approx(math.hypot(1.5, MODEL_ERROR * 60.0))
    assert corr[0, 1] == pytest.approx(-0.99) and methods["c"] == "linear" and "of a" in methods["b"]
    assert intervals["b"] == (0.0, pytest.approx(5.0 + 1.96 * sigma[1])) and methods["b"].endswith("bound 0")
    assert intervals["c"] == pytest.approx((60.0 - 1.96 * sigma[2], 60.0 + 1.96 * sigma[2]))


def test_damping_that_collapses_to_zero_names_a_wrong_added_mass(short_log):
    """A description whose surge added mass is far too large (400 kg; the boat's is 0): the fit takes the linear
    surge damping down to its bound, 0, and says the added mass is the likely cause."""
    from usv_mujoco.analysis.identify import fit_track, read_track
    from usv_mujoco.description.load import load_vessel

    vessel = load_vessel("wamv")
    wrong = replace(vessel, params=replace(vessel.params, hydrodynamics=replace(vessel.params.hydrodynamics,
                                                                                 x_dot_u=400.0)))  # fmt: skip
    fit = fit_track(read_track(short_log, ["left", "right"]), wrong, ("x_u", "x_uu"))
    assert fit.values["x_u"] < 1e-3  # N s/m: on its bound
    assert len(fit.warnings) == 1 and "x_u collapsed to 0" in fit.warnings[0] and "x_dot_u = 400 kg" in fit.warnings[0]


def test_identify_run_from_inside_the_model_folder_copies_only_what_the_model_uses(
    true_boat, short_log, tmp_path, monkeypatch, capsys, lists_every_file
):
    """--out inside the model's folder (the default when run from there) used to copy that folder into itself
    down to a 4,086-character path, with the logs and bags beside the model; now model/ holds the MJCF, its
    sidecar, the meshes it names and the scene that includes it, and the last line names every file."""
    from usv_mujoco import __main__ as cli

    boat = tmp_path / "boat"
    shutil.copytree(true_boat.parent, boat)
    shutil.copy(short_log, boat / "short.csv")
    (boat / "rosbag").mkdir()
    (boat / "rosbag" / "big.mcap").write_bytes(b"\0" * 100_000)
    monkeypatch.chdir(boat)
    status = cli.command_line(["identify", "short.csv", "--model", str(boat / "wamv.xml"), "--fit", "x_u,x_uu",
                               "--equation-error-only"])  # fmt: skip
    out = capsys.readouterr().out
    assert status == 0
    model = sorted(
        str(p.relative_to(boat / "identify-short" / "model"))
        for p in (boat / "identify-short" / "model").rglob("*")
        if p.is_file()
    )
    assert model == ["assets/deck.stl", "assets/pontoon.stl", "scene.xml", "wamv.params.json", "wamv.xml"]
    lists_every_file(out.splitlines()[-1], boat / "identify-short")


@pytest.mark.parametrize(("case", "message"), [
    ("at rest", "stays within 0.00 m over 20 s: nothing to fit"),
    ("dt 1e-9", "--dt must be in [0.001, 2] s, got 1e-09"),
])  # fmt: skip
def test_a_boat_at_rest_and_a_tiny_dt_are_input_errors(short_log, tmp_path, capsys, case, message):
    """Both ended in an internal error (a singular fit; a 1.3 TiB resampling)."""
    from usv_mujoco import __main__ as cli

    log = short_log
    if case == "at rest":
        log = tmp_path / "rest.csv"
        log.write_text("t,x,y,yaw,cmd_left,cmd_right\n" + "".join(f"{k / 10},1,2,0.3,0,0\n" for k in range(200)))
    extra = ["--dt", "1e-9"] if case == "dt 1e-9" else []
    assert cli.command_line(["identify", str(log), "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("usv-mujoco: error:") == 1 and message in err, err
    assert not (tmp_path / "o").exists()
