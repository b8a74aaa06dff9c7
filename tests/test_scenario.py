"""Scenarios as data: TOML round trip, errors that name the field, the run API, and reproduction from
the scenario.toml every run writes."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import tomllib

import usv_mujoco
from usv_mujoco.angles import degrees_for_file
from usv_mujoco.controllers.gains import AutopilotGains
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.values import Current, Environment, InitialState, Waves, Wind
from usv_mujoco.runs.scenario import BUILTIN_SCENARIOS, Drive, Scenario, SetpointStep, VesselSpec, builtin_scenario

RICH = Scenario(
    name="everything",
    vessel=VesselSpec(model="wamv", args=(("hull_mass", "190"),), full_submersion=True),
    environment=Environment(
        wind=Wind(6.5, math.radians(120.0), 1.2, 2.5),
        waves=Waves(4.0, 0.3, math.radians(-30.0), angle=0.3),
        current=Current(0.2, math.radians(45.0)),
        seed=7,
    ),
    initial=InitialState(
        x=1.5, y=-2.0, z=0.1, roll=math.radians(3.0), pitch=math.radians(-1.0), yaw=math.radians(30.0), speed=0.4
    ),  # fmt: skip
    drive=Drive(
        commands=(("left", 0.3), ("right", 0.4)),
        angles=(("left", math.radians(5.0)),),
        speed=1.2,
        heading=math.radians(10.0),
        steps=(SetpointStep(0.0, speed=0.5), SetpointStep(12.5, heading=math.radians(45.0))),
    ),
    autopilot=AutopilotGains(lookahead=8.0),
    duration=12.0,
    dt=0.005,
    control_period=0.05,
    log_every=3,
)


#: RICH steered by waypoints instead of headings (the two are refused together)
GUIDED = replace(RICH, drive=replace(RICH.drive, heading=None, steps=RICH.drive.steps[:1],
                                     waypoints=((10.0, 0.0), (10.0, 10.0))))  # fmt: skip


@pytest.mark.parametrize("scenario", [RICH, GUIDED], ids=["headings", "waypoints"])
def test_a_scenario_file_round_trips(tmp_path: Path, scenario: Scenario):
    path = tmp_path / "s.toml"
    path.write_text(scenario.to_toml())
    again = Scenario.load(path)
    assert again == scenario
    assert again.to_toml() == scenario.to_toml()
    assert Scenario.load(path).drive.closed_loop


@pytest.mark.parametrize("heading", ["heading_deg = 30.0", "steps = [{ t = 5.0, heading_deg = 30.0 }]"],
                         ids=["heading", "heading step"])  # fmt: skip
def test_a_heading_with_waypoints_is_refused_in_words(tmp_path: Path, heading: str):
    """Each steers the boat (LOS guidance sets the heading): the pair is refused, never one silently dropped."""
    path = tmp_path / "s.toml"
    path.write_text(f"[drive]\nwaypoints = [[30.0, 0.0], [30.0, 30.0]]\n{heading}\n")
    with pytest.raises(UsvError, match="both steer the boat.*give one"):
        Scenario.load(path)


@pytest.mark.parametrize("name", BUILTIN_SCENARIOS)
def test_builtin_scenarios_are_shipped_files_that_round_trip(name: str):
    s = builtin_scenario(name)
    assert s.name == name and s.drive.steps
    assert Scenario.from_dict(tomllib.loads(s.to_toml())) == s


BAD_FILES = {
    "not_toml": ("duration = = 3", "is not valid TOML"),
    "unknown_top_key": ("durration = 3", "scenario: unknown key(s) durration; valid: name, vessel"),
    "unknown_wind_key": ("[environment]\nwind = { speed = 5, dir = 3 }", "environment.wind: unknown key(s) dir"),
    "wind_too_strong": ("[environment]\nwind = { speed = 500 }", "wind speed must be in [0, 60] m/s, got 500"),
    "negative_duration": ("duration = -1", "duration must be > 0 s, got -1"),
    "dt_out_of_range": ("dt = 1.0", "dt must be in [1e-05, 0.05] s, got 1.0"),
    "seed_negative": ("[environment]\nseed = -2", "environment.seed must be an integer in [0, 2^63 - 1], got -2"),
    "speed_string": ('[drive]\nspeed = "fast"', "drive.speed must be a number, got 'fast'"),
    "steps_out_of_order": ("[drive]\nsteps = [{ t = 5.0, speed = 1 }, { t = 1.0, speed = 2 }]", "in time order"),
    "empty_step": ("[drive]\nsteps = [{ t = 5.0 }]", "sets none of speed, heading_deg, commands"),
    "mixed_step": ("[drive]\nsteps = [{ t = 0.0, speed = 1, commands = { left = 1 } }]", "mixes autopilot setpoints"),
    "mixed_schedule": (
        "[drive]\nspeed = 1.0\nsteps = [{ t = 0.0, commands = { left = 1 } }]",
        "open-loop command steps cannot be mixed",
    ),
    "waypoints_malformed": ("[drive]\nwaypoints = [[1, 2, 3]]", "drive.waypoints must be a list of [x, y] pairs"),
    "waypoint_far": ("[drive]\nwaypoints = [[1e9, 0]]", "drive.waypoints coordinate must be in [-1e+06, 1e+06] m"),
    "waypoint_far_and_a_bad_step": (  # the steps are checked first, as they always were
        "[drive]\nwaypoints = [[1e9, 0]]\nsteps = [{ t = -1.0, speed = 1 }]",
        "drive.steps t must be in [0, 172800] s, got -1.0",
    ),
    "vessel_not_a_table": ('vessel = "wamv"', "scenario.vessel must be a table"),
    "initial_roll_nan": ("[initial]\nroll_deg = nan", "initial.roll_deg must be a finite number"),
    # inputs that ended in an internal error, and bounds (a huge value diverged or overflowed in the run)
    "name_is_a_table": ("[name]\nx = 1", "name must be a string, got dict"),
    "arrays_5000_deep": ("x = " + "[" * 5000 + "]" * 5000, "nests arrays or tables too deeply to read"),
    "initial_far": ("[initial]\nx = 1e308", "initial x must be within ±1e+06 m"),
    "initial_yaw_huge": ("[initial]\nyaw_deg = 1e9", "initial yaw must be within ±360 deg"),
    "seed_beyond_toml": (
        "[environment]\nseed = 9223372036854775808",
        "environment.seed must be an integer in [0, 2^63",
    ),
    "gust_time_huge": ("[environment]\nwind = { speed = 5, gust_tau = 1e308 }", "wind gust time constant must be in"),
    "waves_scale_huge": ("[environment]\nwaves = { period = 5, gain = 1, scale = 1e300 }", "waves.scale must be in"),
    "log_every_huge": ("log_every = 9223372036854775807", "log_every must be an integer in [1, 2^31]"),
}


def test_any_name_path_or_key_survives_the_written_scenario_file(tmp_path: Path):
    """Newlines, control characters, quotes, backslashes and non-ASCII keys: the hand-written escaper wrote
    files that could not be read back; the maintained writer escapes them."""
    odd = 'run "7"\nline two\x01\ttab \\ back'
    sc = Scenario(
        name=odd, vessel=VesselSpec(packages=(("pké_ü", "/tmp/x y"),)), environment=Environment(seed=2**63 - 1)
    )
    path = tmp_path / "s.toml"
    path.write_text(sc.to_toml())
    assert Scenario.load(path) == sc


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_scenario_files_name_the_file_and_the_field(tmp_path: Path, case: str):
    text, message = BAD_FILES[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text + "\n")
    with pytest.raises(UsvError) as err:
        Scenario.load(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)
    with pytest.raises(UsvError, match="scenario file not found"):
        Scenario.load(tmp_path / "missing.toml")


def test_run_api_returns_arrays_and_a_summary():
    result = usv_mujoco.run(Scenario(duration=3.0, drive=Drive(commands=(("left", 0.6), ("right", 0.6)))))
    assert result.exit_status == 0 and not result.interrupted
    t, u = result["t"], result["u"]
    assert isinstance(u, np.ndarray) and len(t) == len(u) == round(3.0 / 0.02) + 1  # a row per 0.02 s
    assert np.allclose(np.diff(t), 0.02)
    assert u[-1] > 0.5 and result.summary["final"]["u"] == pytest.approx(u[-1])
    assert result.scenario.dt == 0.004 and result.scenario.log_every == 5
    with pytest.raises(KeyError, match="no column 'speed'"):
        result["speed"]


def test_api_and_cli_agree_on_a_closed_loop_scenario(tmp_path: Path, run_cli):
    """The same scenario file through `run --config` and through usv_mujoco.run: the same log."""
    s = Scenario(duration=2.0, environment=Environment(wind=Wind(5.0, math.radians(90.0), 1.0, 2.0), seed=3),
                 drive=Drive(speed=1.0, heading=math.radians(20.0)))  # fmt: skip
    path = tmp_path / "s.toml"
    path.write_text(s.to_toml())
    out = tmp_path / "cli"
    r = run_cli("run", "--config", str(path), "--out", str(out), "--no-plots", "--no-progress")
    assert r.returncode == 0, r.stderr
    api = usv_mujoco.run(s)
    log = np.genfromtxt(out / "log.csv", delimiter=",", names=True)
    # log.csv holds 10 significant digits
    np.testing.assert_allclose(log["u"], api["u"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(log["heading_setpoint"], api["heading_setpoint"], rtol=1e-9)
    assert api["heading_setpoint"][-1] == pytest.approx(math.radians(20.0))


def test_every_run_writes_scenario_toml_that_reproduces_a_byte_identical_log(tmp_path: Path, run_cli):
    first, second = tmp_path / "first", tmp_path / "second"
    r = run_cli("run", "--waypoints", "8,0;8,8", "--wind", "5,45,1,2", "--waves", "4,0.3,30", "--current",
                "0.2,90", "--seed", "5", "--initial-yaw", "10", "--duration", "4", "--log-every", "2",
                "--out", str(first), "--no-plots", "--no-progress")  # fmt: skip
    assert r.returncode == 0, r.stderr
    written = Scenario.load(first / "scenario.toml")
    assert written.environment.seed == 5 and degrees_for_file(written.initial.yaw) == 10.0 and written.log_every == 2
    assert written.drive.waypoints == ((8.0, 0.0), (8.0, 8.0)) and written.dt == 0.004
    r = run_cli("run", "--config", str(first / "scenario.toml"), "--out", str(second), "--no-plots", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert (first / "log.csv").read_bytes() == (second / "log.csv").read_bytes()


def test_flags_override_the_scenario_file(tmp_path: Path, run_cli):
    path = tmp_path / "base.toml"
    path.write_text(Scenario(duration=9.0, environment=Environment(seed=4),
                             drive=Drive(commands=(("left", 0.2), ("right", 0.2)))).to_toml())  # fmt: skip
    out = tmp_path / "o"
    r = run_cli("run", "--config", str(path), "--duration", "1", "--command", "left=0.9", "--out", str(out),
                "--no-plots", "--no-progress")  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = Scenario.load(out / "scenario.toml")
    assert s.duration == 1.0 and s.environment.seed == 4
    assert s.drive.commands == (("left", 0.9),)  # --command replaces the file's commands


def test_scenario_flag_loads_the_shipped_file_and_config_excludes_it(tmp_path: Path, run_cli):
    out = tmp_path / "steps"
    r = run_cli("run", "--scenario", "speed-steps", "--duration", "1", "--out", str(out), "--no-plots",
                "--no-progress")  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert Scenario.load(out / "scenario.toml").drive.steps == builtin_scenario("speed-steps").drive.steps
    r = run_cli("run", "--scenario", "speed-steps", "--config", str(out / "scenario.toml"))
    assert r.returncode == 2 and "give one" in r.stderr


def test_version_from_the_command_line_and_from_another_folder(tmp_path: Path, run_cli):
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"usv-mujoco {usv_mujoco.__version__}"
    code = "import usv_mujoco; print(usv_mujoco.__version__, usv_mujoco.Scenario.__name__)"
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True)
    assert r.stdout.split() == [usv_mujoco.__version__, "Scenario"]


def test_public_api_names_resolve():
    for name in usv_mujoco.__all__:
        assert getattr(usv_mujoco, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        usv_mujoco.nope  # noqa: B018


def test_a_schedule_of_open_loop_commands(tmp_path: Path):
    s = Scenario(
        duration=2.0,
        drive=Drive(steps=(SetpointStep(0.0, commands=(("left", 0.5), ("right", 0.5))),
                           SetpointStep(1.0, commands=(("left", -0.5),)))),
    )  # fmt: skip
    assert not s.drive.closed_loop and s.drive.command_schedule
    path = tmp_path / "cmd.toml"
    path.write_text(s.to_toml())
    assert Scenario.load(path) == s
    result = usv_mujoco.run(s)
    t, left, right = result["t"], result["cmd_left"], result["cmd_right"]
    assert np.all(left[(t > 0) & (t < 1.0 - 1e-9)] == 0.5) and np.all(left[t > 1.0 + 1e-9] == -0.5)
    assert np.all(right[t > 0] == 0.5)  # a step changes only the thrusters it names


def test_the_sysid_scenario_excites_surge_both_ways_and_turns_both_ways():
    """What identify needs (usv_mujoco/runs/scenario_files/sysid.toml): forward speeds at several levels, astern,
    steady turns to port and starboard and a zig-zag whose yaw rate flips sign repeatedly."""
    from usv_mujoco.runs.prepare import run

    result = run(builtin_scenario("sysid"))
    t, u, r = result["t"], result["u"], result["r"]
    assert t[-1] == pytest.approx(180.0) and np.diff(t).max() == pytest.approx(0.1)
    speeds = [np.median(u[(t > a) & (t < b)]) for a, b in ((10, 15), (25, 30), (40, 45))]
    assert 0.3 < speeds[0] < speeds[1] < speeds[2]  # three forward speed levels
    assert u[(t > 70) & (t < 80)].max() < -0.3  # astern
    assert r[(t > 95) & (t < 105)].min() > 0.1 and r[(t > 120) & (t < 130)].max() < -0.1  # port, starboard turns
    zigzag = np.sign(r[(t > 131) & (t < 166)])
    assert np.count_nonzero(np.diff(zigzag)) >= 4  # the yaw rate flips at least four times
