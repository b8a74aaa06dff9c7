"""Reliability: divergence is reported, edge cases stay physical, interrupts lose nothing, seeds are repeatable.

* Divergence: :meth:`Simulation.check_divergence` names the time, step and a
  likely cause; ``usv-mujoco run`` keeps the log up to the divergence, writes
  a summary with ``"error"`` and exits with status 2.
* Physical edge cases (capsized, dropped, pushed under, 30 m/s wind, huge
  waves) never produce NaN, keep |v| < 20 m/s and the buoyancy within its
  bound ρ g π R² L_s per point (half of it with VRX's clamp at depth R), and
  the boat ends afloat: the mean buoyancy carries its weight.
* SIGINT/SIGTERM: ``run`` (real subprocesses) and ``compare`` (in-process,
  the signal sent to itself at a fixed step) write what they have, marked
  ``"interrupted": true``.
* Determinism: the same seed gives a byte-identical ``log.csv``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from usv_mujoco.__main__ import command_line as main
from usv_mujoco.description.load import load_vessel
from usv_mujoco.errors import DivergenceError
from usv_mujoco.physics.simulation import Simulation, wave_field_for
from usv_mujoco.physics.values import Environment, InitialState, Waves, Wind
from usv_mujoco.runs.drivers import HeldCommands
from usv_mujoco.runs.log import STATE_COLUMNS, read_csv
from usv_mujoco.runs.loop import run_for

HULL_INERTIAL = 'mass="258" fullinertia="217.031744 566.083204 682.856474 0 11.4035777 0"'


# ------------------------------------------------------------------ divergence
@pytest.mark.parametrize(("value", "what"), [(1e6, "absurd velocity"), (math.nan, "non-finite state")])
def test_check_divergence_names_time_step_and_cause(value: float, what: str) -> None:
    sim = Simulation("wamv")
    for _ in range(10):
        sim.step()
    sim.data.qvel[2] = value
    with pytest.raises(DivergenceError) as info:
        for _ in range(3):  # a backend may notice one step late
            sim.step()
    message = str(info.value)
    assert message.startswith("simulation diverged at t = ")
    assert f"(step {sim.steps})" in message
    assert what in message
    assert "likely cause: forces out of range" in message  # dt 4 ms is fine for the heave period


def test_check_divergence_blames_a_large_dt() -> None:
    sim = Simulation("wamv", dt=0.05)
    sim.data.qvel[0] = 1e6
    with pytest.raises(DivergenceError, match=r"likely cause: time step 0.05 s is too large .* \(try --dt 0.0108\)"):
        sim.check_divergence()


def test_a_run_keeps_the_rows_before_a_divergence() -> None:
    sim = Simulation("wamv")
    for _ in range(5):
        sim.step()
    sim.data.qvel[5] = 1e6  # spinning absurdly fast
    result = run_for(sim, 10.0, HeldCommands(), progress=False)
    assert result.stop_reason == "error" and result.exit_status == 2
    assert result.error.startswith("simulation diverged at t = ")
    rows = result.recorder.rows[:, : len(STATE_COLUMNS)]
    assert 1 <= len(rows) <= 3
    assert np.all(np.isfinite(rows))


#: variant → (hull inertial replacing HULL_INERTIAL, thruster commands, what the error says)
TINY_VESSELS = {
    # 10 g: full thrust reaches hundreds of m/s in one step, caught by check_divergence
    "tiny_mass": ('mass="0.01" fullinertia="0.001 0.001 0.001 0 0 0"', ("left=1", "right=1"), "absurd velocity"),
    # 1e-9 kg m²: a yaw acceleration beyond 1e10 rad/s², which MuJoCo answers by resetting the state
    "tiny_inertia": ('mass="0.01" fullinertia="1e-9 1e-9 1e-9 0 0 0"', ("left=1", "right=-1"), "reset the state"),
}


@pytest.fixture(scope="module")
def tiny_vessels(tmp_path_factory: pytest.TempPathFactory, wamv_dir: Path) -> dict[str, Path]:
    """The WAM-V MJCF with absurdly light hulls (see TINY_VESSELS); variant → MJCF path."""
    folder = tmp_path_factory.mktemp("tiny_vessels")
    shutil.copytree(wamv_dir / "assets", folder / "assets")
    text = (wamv_dir / "wamv.xml").read_text()
    assert HULL_INERTIAL in text, "the generated model changed; update HULL_INERTIAL"
    paths = {}
    for variant, (inertial, _, _) in TINY_VESSELS.items():
        paths[variant] = folder / f"{variant}.xml"
        paths[variant].write_text(text.replace(HULL_INERTIAL, inertial))
        shutil.copy(wamv_dir / "wamv.params.json", folder / f"{variant}.params.json")
    return paths


@pytest.mark.parametrize("variant", list(TINY_VESSELS))
def test_run_reports_a_divergence_and_keeps_the_partial_log(
    variant: str, tiny_vessels: dict[str, Path], tmp_path: Path, capfd: pytest.CaptureFixture
) -> None:
    out = tmp_path / "diverged"
    _, commands, what = TINY_VESSELS[variant]
    argv = ["run", "--model", str(tiny_vessels[variant]), "--duration", "5", "--out", str(out)]
    for c in commands:
        argv += ["--command", c]
    status = main([*argv, "--no-plots", "--no-progress"])
    err = capfd.readouterr().err
    assert status == 2
    assert "Traceback" not in err
    errors = [line for line in err.splitlines() if line.startswith("usv-mujoco: error: ")]
    assert len(errors) == 1, err
    assert all(line.startswith("usv-mujoco: warning: ") for line in err.splitlines() if line not in errors), err
    message = errors[0].removeprefix("usv-mujoco: error: ")
    assert message.startswith("simulation diverged at t = ") and "(step " in message and "likely cause: " in message
    assert what in message
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error"] == message
    assert (summary["stop_reason"], summary["exit_status"], summary["interrupted"]) == ("error", 2, False)
    log = read_csv(out / "log.csv")
    assert len(log["t"]) >= 1 and log["t"][0] == 0.0 and log["t"][-1] < 5.0
    assert np.all(np.diff(log["t"]) > 0)  # no row of a state MuJoCo reset
    assert all(np.all(np.isfinite(log[c])) for c in STATE_COLUMNS)


def test_a_step_that_mujoco_resets_raises(tiny_vessels: dict[str, Path]) -> None:
    """run_for catches it (test above); a bare Simulation.step should too."""
    sim = Simulation(tiny_vessels["tiny_inertia"])
    with pytest.raises(DivergenceError):
        for _ in range(3):
            sim.step({"left": 1.0, "right": -1.0})


# ----------------------------------------------------------- physical edge cases
EDGE_CASES = {
    "capsized": {"initial": InitialState(roll=math.pi)},
    "dropped_from_2m": {"initial": InitialState(z=2.0)},
    "pushed_under": {"initial": InitialState(z=-1.0)},
    "pushed_under_full_submersion": {"initial": InitialState(z=-1.0), "full_submersion": True},
    "wind_30ms": {"environment": Environment(wind=Wind(30.0, 0.0))},
    "huge_waves": {"environment": Environment(waves=Waves(8.0, 5.0))},
    "huge_waves_full_submersion": {"environment": Environment(waves=Waves(8.0, 5.0)), "full_submersion": True},
}
EDGE_DURATION = 40.0


@pytest.fixture(scope="module")
def edge_runs() -> dict:
    """case → (simulation after 40 s, per-step arrays)."""
    runs = {}
    for case, kwargs in EDGE_CASES.items():
        kwargs = dict(kwargs)
        vessel = load_vessel("wamv").with_full_submersion(kwargs.pop("full_submersion", False))
        sim = Simulation(vessel, **kwargs)
        n = round(EDGE_DURATION / sim.dt)
        t, z, speed, buoyancy, finite = (np.zeros(n) for _ in range(5))
        com_above_surface = np.zeros(n)
        field = wave_field_for(sim.environment.waves, sim.environment.seed)
        for k in range(n):
            sim.step()
            q, v = sim.data.qpos, sim.data.qvel
            finite[k] = np.all(np.isfinite(q)) and np.all(np.isfinite(v)) and np.all(np.isfinite(sim.total_wrench))
            t[k], z[k] = sim.time, q[2]
            speed[k] = np.linalg.norm(v[0:3])
            buoyancy[k] = np.linalg.norm(sim.wrenches["buoyancy"][0:3])
            com = sim.data.xipos[sim.body]
            eta = field.elevation(com[0], com[1], sim.time) if field is not None else 0.0
            com_above_surface[k] = com[2] - eta
        arrays = {"t": t, "z": z, "speed": speed, "buoyancy": buoyancy, "finite": finite}
        runs[case] = (sim, {**arrays, "com_above_surface": com_above_surface})
    return runs


@pytest.mark.parametrize("case", list(EDGE_CASES))
def test_edge_case_stays_finite_bounded_and_afloat(edge_runs: dict, case: str) -> None:
    sim, r = edge_runs[case]
    assert np.all(r["finite"] == 1.0), f"non-finite state at t = {r['t'][np.argmin(r['finite'])]:.3f} s"
    assert np.max(r["speed"]) < 20.0
    b = sim.params.buoyancy
    per_point = b.fluid_density * b.gravity * math.pi * b.hull_radius**2 * b.slice_length
    bound = len(b.points) * per_point * (1.0 if sim.full_submersion else 0.5)
    assert np.max(r["buoyancy"]) <= bound * (1 + 1e-9)
    weight = sim.mass * sim.vessel.gravity
    settled = r["t"] > 10.0
    # afloat: over 30 s the buoyancy carries the weight (momentum balance; waves throw the boat about)
    assert np.mean(r["buoyancy"][settled]) == pytest.approx(weight, rel=0.10 if "waves" in case else 0.01)
    assert np.max(np.abs(r["com_above_surface"])) < 15.0


@pytest.mark.parametrize("case", ["dropped_from_2m", "pushed_under", "pushed_under_full_submersion"])
def test_dropped_or_pushed_under_the_boat_returns_to_equilibrium(edge_runs: dict, case: str) -> None:
    sim, r = edge_runs[case]
    roll, pitch, _ = sim.state().euler
    assert r["z"][-1] == pytest.approx(sim.equilibrium.z, abs=0.01)
    assert abs(roll) < math.radians(1.0)
    assert pitch == pytest.approx(sim.equilibrium.pitch, abs=math.radians(1.0))


def test_dropped_boat_is_airborne_first_then_splashes(edge_runs: dict) -> None:
    sim, r = edge_runs["dropped_from_2m"]
    airborne = r["z"] > sim.params.buoyancy.hull_radius + 1e-3  # hull bottom above the water
    assert airborne[0] and not airborne[-1]
    splash = int(np.argmin(airborne))
    assert np.all(r["buoyancy"][:splash] == 0.0)
    assert 0.4 < r["t"][splash] < 1.5


def test_capsized_boat_floats_upside_down(edge_runs: dict) -> None:
    sim, r = edge_runs["capsized"]
    roll, _, _ = sim.state().euler
    assert abs(roll) > math.radians(170.0)  # the twin hull is stable upside down too
    assert np.std(r["z"][r["t"] > 30.0]) < 0.01


def test_30ms_wind_drift_is_the_wind_damping_balance(edge_runs: dict) -> None:
    sim, _ = edge_runs["wind_30ms"]
    h, c = sim.params.hydrodynamics, sim.params.wind
    force = c.cx * 30.0**2  # the wind blows along +x, the bow's direction
    u = (-h.x_u + math.sqrt(h.x_u**2 + 4 * h.x_uu * force)) / (2 * h.x_uu)
    assert sim.state().nu[0] == pytest.approx(u, rel=0.02)


# ------------------------------------------------------------------ interrupts
RUN_DURATION = 10000.0  # [s]: far longer than the ~2 s of wall time before the signal


def wait_for(path: Path, text: str, proc: subprocess.Popen, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text():
            return
        if proc.poll() is not None:
            pytest.fail(f"the run ended (status {proc.returncode}) before {text!r}: {path.read_text()}")
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"no {text!r} in {path} after {timeout} s")


@pytest.fixture(scope="module")
def interrupted_runs(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Start ``run --duration 10000`` twice, signal each (SIGINT, SIGTERM) once it reports progress (2 s in)."""
    root = tmp_path_factory.mktemp("interrupted")
    procs = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        out = root / sig.name
        err = root / f"{sig.name}.err"
        with open(err, "w") as err_file, open(root / f"{sig.name}.out", "w") as out_file:
            argv = ["run", "--duration", str(RUN_DURATION), "--out", str(out), "--no-plots", "--log-every", "10"]
            argv += ["--json", "--wind", "5,30,1,2"]
            proc = subprocess.Popen([sys.executable, "-m", "usv_mujoco", *argv], stdout=out_file, stderr=err_file)
        procs[sig] = (proc, out, err, root / f"{sig.name}.out")
    for sig, (proc, _, err, _) in procs.items():
        wait_for(err, "usv-mujoco: progress:", proc)
        proc.send_signal(sig)
    runs = {}
    for sig, (proc, out, err, stdout) in procs.items():
        proc.wait(timeout=120)
        runs[sig] = (proc.returncode, stdout.read_text(), err.read_text(), out)
    return runs


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_run_writes_the_log_so_far(interrupted_runs: dict, sig: signal.Signals) -> None:
    status, stdout, stderr, out = interrupted_runs[sig]
    assert status == 128 + sig.value, stderr  # 130 for SIGINT, 143 for SIGTERM
    assert "Traceback" not in stderr and "error" not in stderr, stderr
    printed = json.loads(stdout)  # progress went to stderr only: stdout is the JSON summary
    summary = json.loads((out / "summary.json").read_text())
    assert summary == printed
    assert summary["interrupted"] is True
    assert summary["stop_reason"] == f"interrupted by {sig.name}"
    assert summary["exit_status"] == 128 + sig.value
    log = read_csv(out / "log.csv")
    t = log["t"]
    assert len(t) > 10
    assert np.all(np.diff(t) > 0)
    assert 1.0 < t[-1] < RUN_DURATION
    assert t[-1] == pytest.approx(summary["duration"], rel=1e-9)  # log.csv keeps 10 significant digits
    assert summary["duration"] == summary["final"]["t"]
    assert all(np.all(np.isfinite(log[c])) for c in STATE_COLUMNS)
    assert not list(out.glob(".*.tmp")), "temporary files left behind"


@pytest.fixture
def signal_at_step(monkeypatch: pytest.MonkeyPatch):
    """``signal_at_step(sig, k)``: the k-th Simulation.step sends ``sig`` to this process (a handler must be set)."""

    def arm(sig: signal.Signals, k: int) -> None:
        original = Simulation.step
        calls = {"n": 0}

        def step(self, *args, **kwargs):
            calls["n"] += 1
            if calls["n"] == k:
                handler = signal.getsignal(sig)
                assert handler not in (signal.SIG_DFL, signal.SIG_IGN, None), f"no {sig.name} handler installed"
                os.kill(os.getpid(), sig)
            return original(self, *args, **kwargs)

        monkeypatch.setattr(Simulation, "step", step)

    return arm


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_compare_writes_the_logs_and_metrics(
    sig: signal.Signals, signal_at_step, tmp_path: Path, capfd: pytest.CaptureFixture
) -> None:
    signal_at_step(sig, 300)
    out = tmp_path / "cmp"
    status = main(["compare", "--maneuver", "speed-step", "--duration", "3000", "--out", str(out), "--no-progress"])
    err = capfd.readouterr().err
    # compare answers 130 for either signal today (see the report); run answers 128 + the signal number
    assert status in (130, 128 + sig.value), err
    assert "Traceback" not in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["interrupted"] is True
    assert metrics["maneuvers"]["speed-step"]["interrupted"] is True
    mujoco_log = read_csv(out / "mujoco.csv")
    assert 2 < len(mujoco_log["t"]) < 3000 / 0.004
    assert np.all(np.diff(mujoco_log["t"]) > 0)
    fossen_log = read_csv(out / "fossen3dof.csv")
    assert len(fossen_log["t"]) == len(mujoco_log["t"])


# ---------------------------------------------------------------- determinism
def test_same_seed_gives_a_byte_identical_log_and_another_seed_differs(tmp_path: Path) -> None:
    procs = {}
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        argv = ["run", "--wind", "5,30,1,2", "--waves", "5,0.5", "--seed", str(seed), "--duration", "10"]
        argv += ["--out", str(tmp_path / name), "--no-plots", "--no-progress"]
        procs[name] = subprocess.Popen(
            [sys.executable, "-m", "usv_mujoco", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
    for name, proc in procs.items():
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, f"{name}: {err}"
    a, b, c = ((tmp_path / n / "log.csv").read_bytes() for n in "abc")
    assert a == b
    assert a != c
    la, lc = read_csv(tmp_path / "a" / "log.csv"), read_csv(tmp_path / "c" / "log.csv")
    assert np.allclose(la["t"], lc["t"])
    assert not np.allclose(la["z"], lc["z"])  # other wave phases
    assert not np.allclose(la["x"], lc["x"])  # other gusts
