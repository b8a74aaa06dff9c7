"""The examples and the README's Python API section run as written, and do what they say."""

from __future__ import annotations

import importlib.util
import re
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_open_loop_example_reaches_a_plausible_speed(capsys):
    u = load("open_loop").main(duration=15.0)
    assert 1.0 < u < 3.0
    assert "final surge speed" in capsys.readouterr().out


def test_pid_speed_steps_example_settles_every_step():
    steps = load("pid_speed_steps").main(duration=60.0)
    assert [s["setpoint"] for s in steps] == [0.5, 1.0, 2.0]
    assert all(s["settling_time"] is not None and s["settling_time"] < 10.0 for s in steps)
    assert all(s["overshoot_percent"] < 5.0 for s in steps)


def test_own_controller_example_holds_its_heading():
    u, heading = load("own_controller").main(duration=30.0, speed=1.5, heading=45.0)
    assert heading == pytest.approx(45.0, abs=2.0)
    assert u == pytest.approx(1.5, abs=0.2)  # a P law: a small steady-state error is expected


def test_examples_run_as_scripts(monkeypatch, capsys):
    monkeypatch.setattr("sys.argv", ["own_controller.py", "--duration", "2"])
    runpy.run_path(str(ROOT / "examples" / "own_controller.py"), run_name="__main__")
    assert "after 2 s" in capsys.readouterr().out


def test_readme_python_api_section_runs(capsys):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert blocks, "the README's Python API section has no python block"
    for code in blocks:
        exec(compile(code, "README.md", "exec"), {})
    assert capsys.readouterr().out.count("\n") >= 3


def test_readme_scenario_example_is_a_valid_scenario():
    import tomllib

    from usv_mujoco.runs.scenario import Scenario

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Scenarios", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```toml\n(.*?)```", section, flags=re.S)
    s = Scenario.from_dict(tomllib.loads(block))
    assert s.name == "gusty-square" and len(s.drive.waypoints) == 4 and s.environment.wind.gust_gain == 1.0


def test_the_learning_example_rises_above_random_actions(tmp_path: Path, capsys):
    """Five iterations of cross-entropy search on the 60 s episodes: the policy's return ends well above
    the random actions' (by 15 m of integrated speed error) and the plot is written."""
    history = load("learn_speed_tracking").main(iterations=5, population=12, out=str(tmp_path / "learning.png"))
    assert history["mean"][-1] > history["random"] + 15.0
    assert max(history["best"]) > history["mean"][0]
    assert (tmp_path / "learning.png").stat().st_size > 10_000 and "iteration  5" in capsys.readouterr().out


def test_the_ppo_example_explains_what_it_needs():
    import ast

    tree = ast.parse((ROOT / "examples" / "ppo_stable_baselines3.py").read_text())
    assert ast.get_docstring(tree) and "pip install stable-baselines3" in ast.get_docstring(tree)


def test_the_lidar_reflex_keeps_a_gate_seeker_off_course_3s_obstacle(capsys):
    """Course 3, starts of seeds 2 and 3: the blind gate seeker hits the obstacle and loses the course from one
    start, the one with the lidar reflex runs both through every gate without a collision."""
    results = load("follow_path_lidar").main(runs=(3,), envs=2, seed=2)
    blind, reflex = results[(3, "blind")], results[(3, "lidar reflex")]
    assert reflex == (33.0, 0) and blind[0] < reflex[0] and blind[1] > 0
    assert "lidar reflex" in capsys.readouterr().out
