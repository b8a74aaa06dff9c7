"""The flat layout's names (releases 0.1 and 0.2) keep working for one release: each old module and name
resolves to its new home with a DeprecationWarning naming it, and the twin types' old constructors give the
one value of today (degrees in, radians kept)."""

from __future__ import annotations

import importlib
import math
import warnings

import numpy as np
import pytest

import usv_mujoco as usv
from usv_mujoco import _moved
from usv_mujoco.physics.values import Current, Environment, InitialState, Waves, Wind

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")  # each test asks for the ones it checks

#: the Python API example of the README of release 0.2, as users copied it
README_0_2_EXAMPLE = """
import usv_mujoco as usv

scenario = usv.Scenario(
    duration=20.0,  # [s]
    environment=usv.EnvironmentSpec(wind=usv.WindSpec(speed=5.0, direction_deg=90.0), seed=1),
    drive=usv.Drive(speed=1.5, heading_deg=30.0),  # autopilot setpoints
)
result = usv.run(scenario)  # -> usv.Result
print(result["u"][-1], result.summary["final"]["yaw_deg"])  # NumPy columns of log.csv; summary dict
print(result.scenario.to_toml())  # the resolved scenario (dt, rates filled in)

sim = usv.Simulation("wamv")  # step by step
sim.step({"left": 0.8, "right": 0.8})  # commands by thruster name, held until changed
for _ in range(500):
    sim.step()
state = sim.state()  # t [s], position [m], euler [rad], nu (body FLU)
print(state.t, state.position, state.nu[0])
sim.reset()  # back to t = 0 at equilibrium

pilot = usv.Autopilot.from_params(sim.params, sim.com, speed=1.5, heading=0.5)  # heading [rad]
sim.step(pilot.commands(*sim.planar_state()))  # (t, x, y, yaw, u, v, r) -> commands
"""


def test_the_release_0_2_readme_example_still_runs_and_warns(capsys):
    with pytest.warns(DeprecationWarning) as caught:
        exec(compile(README_0_2_EXAMPLE, "README-0.2", "exec"), {})
    said = " ".join(str(w.message) for w in caught)
    assert "usv_mujoco.EnvironmentSpec is now usv_mujoco.physics.values.Environment" in said
    assert "usv_mujoco.WindSpec is now usv_mujoco.physics.values.Wind (direction in radians)" in said
    assert "Drive(heading_deg=...) is now heading= in radians" in said
    lines = capsys.readouterr().out.splitlines()
    assert float(lines[0].split()[0]) == pytest.approx(1.5, abs=0.05)  # it held 1.5 m/s
    assert "heading_deg = 30.0" in "\n".join(lines)  # the file still says degrees


@pytest.mark.parametrize(("old", "new"), sorted(_moved.MOVED_MODULES.items()))
def test_every_old_module_name_imports_as_its_new_home(old, new):
    importlib.import_module(new)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    if old in ("usv_mujoco.cli", "usv_mujoco.sweep", "usv_mujoco.sensors", "usv_mujoco.description",
               "usv_mujoco.bench"):  # fmt: skip
        return  # a package of that name now: its old names resolve by attribute (test below)
    assert any(f"module {old} moved to {new}" in str(w.message) for w in caught)
    public = [n for n in getattr(importlib.import_module(new), "__all__", ()) if not n.startswith("_")]
    for name in public[:3]:
        assert getattr(module, name) is getattr(importlib.import_module(new), name)


@pytest.mark.parametrize(("old", "name"), sorted(k for k, v in _moved.MOVED_NAMES.items() if v is not None))
def test_every_moved_name_is_found_where_the_table_says(old, name):
    target, _, new_name = _moved.new_home(old, name).partition(":")
    assert hasattr(importlib.import_module(target), new_name or name)


def test_a_name_read_from_an_old_module_says_where_it_lives_now():
    with pytest.warns(DeprecationWarning, match=r"usv_mujoco.runner.StopFlag moved to usv_mujoco.cli.signals.StopFlag"):
        from usv_mujoco.runner import StopFlag  # noqa: F401
    with pytest.warns(DeprecationWarning, match=r"usv_mujoco.sweep.run_sweep moved to usv_mujoco.sweep.runner"):
        from usv_mujoco.sweep import run_sweep
    from usv_mujoco.sweep.runner import run_sweep as new

    assert run_sweep is new
    with pytest.raises(ImportError):
        from usv_mujoco.scenario import NoSuchName  # noqa: F401


def test_the_twin_types_old_constructors_give_todays_values():
    with pytest.warns(DeprecationWarning):
        assert usv.WindSpec(5.0, 90.0, 1.0, 3.0) == Wind(5.0, math.radians(90.0), 1.0, 3.0)
        assert usv.WavesSpec(4.0, 0.3, 30.0) == Waves(4.0, 0.3, math.radians(30.0))
        assert usv.WavesSpec().gain == 0.0  # the spec's default: calm
        assert usv.CurrentSpec(0.2, 45.0) == Current(0.2, math.radians(45.0))
        assert usv.InitialSpec(yaw_deg=30.0, pitch_deg=None) == InitialState(yaw=math.radians(30.0))
        assert usv.EnvironmentSpec is Environment
        assert usv.AutopilotSpec(speed_kp=300.0).speed.pid.kp == 300.0
        assert usv.AutopilotSpec(speed_reference_time=0.0).speed.reference_time_constant is None
        from usv_mujoco.forces.waves import WaveParams

        assert WaveParams().gain == 0.1  # the runtime type's default, kept
    with pytest.warns(DeprecationWarning, match="heading_deg is now heading in radians"):
        assert usv.Drive(heading=0.5).heading_deg == pytest.approx(math.degrees(0.5))
    with pytest.raises(TypeError, match="heading or heading_deg, not both"), pytest.warns(DeprecationWarning):
        usv.Drive(heading=0.5, heading_deg=10.0)


def test_the_old_degree_keywords_read_back_the_degrees_given():
    """Drive kept degrees before: its ``*_deg`` read back what was given, not the degrees of its radians."""
    rng = np.random.default_rng(1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        for deg in [359.7, -0.1, 33.3, *np.round(rng.uniform(-360.0, 360.0, 200), 1)]:
            drive = usv.Drive(heading_deg=float(deg), angles_deg=(("left", float(deg)),))
            assert drive.heading_deg == deg and drive.angles_deg == (("left", deg),)
            assert drive.heading == math.radians(deg)


def test_removed_names_say_what_replaces_them():
    for (module, name), instead in _moved.REMOVED.items():
        with pytest.raises(AttributeError, match="was removed"):
            _moved.moved_attribute(module, name)
        assert instead
