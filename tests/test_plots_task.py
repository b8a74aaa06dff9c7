"""task.png names the run under its score line: the model (a converted or identified description told apart, as
in the run's plots) and the environment."""

from __future__ import annotations

from dataclasses import replace

from usv_mujoco.tasks.runner import run_task
from usv_mujoco.tasks.scoring import TaskClock
from usv_mujoco.tasks.task import load_task


def test_the_task_plot_names_the_model(convert_cached, tmp_path, monkeypatch):
    from usv_mujoco.io import output
    from usv_mujoco.plots.run import model_label
    from usv_mujoco.plots.task import plot_task

    mjcf = convert_cached("vrx2").mjcf_path
    task = replace(load_task("station-keeping"), clock=TaskClock(initial=1.0, ready=1.0, running=1.0))
    outcome = run_task(task, run=0, model=str(mjcf), controller=lambda t, readings, task: {"left": 0.0, "right": 0.0})
    captured = []
    monkeypatch.setattr(output, "save_figure", lambda fig, path, dpi=90: captured.append(fig) or path)
    plot_task(outcome, tmp_path)
    lines = captured[0].get_suptitle().splitlines()
    assert lines[0].startswith("station-keeping run 0: score")
    assert lines[1].startswith(model_label(mjcf)) and "VRX 2 description" in lines[1]
    import matplotlib.pyplot as plt

    plt.close("all")
