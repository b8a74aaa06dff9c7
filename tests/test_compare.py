"""MuJoCo 6-DOF vs 3-DOF agreement (short runs; the full report is `usv-mujoco compare`)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from usv_mujoco.analysis.compare import pair_metrics, run_pair
from usv_mujoco.analysis.metrics import imo_turning
from usv_mujoco.description.load import load_vessel
from usv_mujoco.models import MODELS_DIR
from usv_mujoco.physics.values import Environment, Wind

WAMV_XACRO = MODELS_DIR / "wamv" / "wamv.urdf.xacro"


@pytest.fixture(scope="module")
def wamv():
    return load_vessel("wamv")


def test_turning_agrees_with_3dof(wamv):
    pair = run_pair(wamv, "turning-circle", 25.0, Environment())
    m = pair_metrics(pair, "turning-circle")
    assert m["max_position_error_percent_of_path"] < 0.1
    assert m["max_heading_error_deg"] < 0.5


def test_turning_with_large_added_mass_agrees_munk_moment():
    """y_dot_v = m, x_dot_u = m/2: the Munk moment (a_u - a_v) u v must match in sign and size."""
    vessel = load_vessel(WAMV_XACRO, xacro_args={"x_dot_u": "129", "y_dot_v": "258"})
    pair = run_pair(vessel, "turning-circle", 25.0, Environment())
    m = pair_metrics(pair, "turning-circle")
    assert m["max_position_error_percent_of_path"] < 0.1
    assert m["max_heading_error_deg"] < 1.0


def test_wind_with_gusts_is_fed_identically(wamv):
    env = Environment(wind=Wind(speed=6.0, direction=math.radians(60), gust_gain=1.0, gust_tau=2.0), seed=2)
    pair = run_pair(wamv, "speed-step", 20.0, env)
    m = pair_metrics(pair, "speed-step")
    assert m["max_position_error_percent_of_path"] < 0.2


def test_simplified_form_differs_by_the_com_offset(wamv):
    exact = pair_metrics(run_pair(wamv, "turning-circle", 25.0, Environment(), form="exact"), "turning-circle")
    simple = pair_metrics(run_pair(wamv, "turning-circle", 25.0, Environment(), form="simplified"), "turning-circle")
    assert simple["max_position_error"] > exact["max_position_error"]


def test_imo_turning_on_a_circle():
    radius = 10.0
    t = np.linspace(0, 20, 2001)
    psi = np.where(t < 5, 0.0, (t - 5) * 0.5)
    x = np.where(t < 5, t, 5 + radius * np.sin(psi))
    y = np.where(t < 5, 0.0, radius * (1 - np.cos(psi)))
    imo = imo_turning(t, x, y, psi, 5.0)
    assert imo["advance"] == pytest.approx(radius, rel=1e-3)
    assert imo["transfer"] == pytest.approx(radius, rel=1e-3)
    assert imo["tactical_diameter"] == pytest.approx(2 * radius, rel=1e-3)


def test_compare_cli_writes_files_and_export_linear(tmp_path, run_cli):
    out = tmp_path / "cmp"
    r = run_cli(
        "compare",
        "--maneuver",
        "speed-step",
        "--duration",
        "5",
        "--out",
        str(out),
        "--json",
        "--no-progress",
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    metrics = json.loads(r.stdout)
    assert metrics["maneuvers"]["speed-step"]["max_position_error"] >= 0
    header = (out / "mujoco.csv").read_text().splitlines()[0]
    assert header == (out / "fossen3dof.csv").read_text().splitlines()[0]
    assert header.startswith("t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r,cmd_left,thrust_left")
    assert (out / "metrics.json").is_file() and (out / "comparison.png").is_file()
    r = run_cli("compare", "--export-linear", "--speed", "1.5", timeout=60)
    assert r.returncode == 0, r.stderr
    lin = json.loads(r.stdout)
    a = np.array(lin["A"])
    assert a.shape == (3, 3) and np.all(np.linalg.eigvals(a).real < 0)


def test_step_size_sensitivity_is_tiny_for_a_smooth_maneuver(wamv):
    from usv_mujoco.analysis.compare import step_size_sensitivity

    s = step_size_sensitivity(wamv, "turning-circle", 15.0, Environment(), "exact", 0.004)
    assert 0 <= s["max_track_difference_percent_of_path"] < 1e-4


def test_after_a_stop_the_replay_gets_a_deadline_and_the_pair_covers_what_was_replayed(wamv, monkeypatch):
    """A stop during the MuJoCo run used to replay the whole recorded part in the 3-DOF model (seconds to
    minutes for a long zig-zag, whatever the signal); now the replay has REPLAY_AFTER_STOP_S of wall time."""
    from usv_mujoco.analysis import compare

    class StopAfter:
        def __init__(self, polls: int) -> None:
            self.polls = polls

        @property
        def requested(self) -> bool:
            self.polls -= 1
            return self.polls < 0

    full = run_pair(wamv, "zigzag", 30.0, Environment(), stop=StopAfter(3))
    assert full.interrupted and full.fossen.n == full.mujoco.n > 2  # the whole recorded part replayed in time
    monkeypatch.setattr(compare, "REPLAY_AFTER_STOP_S", 0.0)
    cut = run_pair(wamv, "zigzag", 30.0, Environment(), stop=StopAfter(3))
    assert cut.interrupted and 1 <= cut.fossen.n < cut.mujoco.n == full.mujoco.n
    monkeypatch.setattr(compare, "REPLAY_AFTER_STOP_S", 60.0)
    monkeypatch.setattr(compare, "REPLAY_ROWS_AFTER_STOP", 7)  # the rows its conversion and CSV can afford
    capped = run_pair(wamv, "turning-circle", 30.0, Environment(), stop=StopAfter(50))
    assert capped.interrupted and capped.fossen.n == 8 < capped.mujoco.n
