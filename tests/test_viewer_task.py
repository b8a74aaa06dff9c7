"""``view --task``: the task's own controller drives the viewer's boat, as ``usv-mujoco task`` would, until the
user takes control (the panel's Task button), and takes over again when given it back."""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
import pytest

from usv_mujoco.controllers.fallback import viewer_autopilot
from usv_mujoco.physics.values import Environment
from usv_mujoco.runs.loop import drive
from usv_mujoco.tasks.runner import run_task
from usv_mujoco.tasks.scoring import TaskClock
from usv_mujoco.tasks.task import load_task
from usv_mujoco.viewer.app import task_simulation
from usv_mujoco.viewer.pilot import OPEN_LOOP, TASK, Pilot

#: physics steps driven: the 10 s of "initial" (the controller waits, as in VRX) and 2 s under control
STEPS = 3000
#: enough for the controller to be driving (0.4 s past "initial")
SHORT = 2600


class PilotDriver:
    """What the viewer's simulation thread does every step: the pilot's inputs before, its sampling after."""

    control_every = 1
    compiled = None

    def __init__(self, pilot: Pilot) -> None:
        self.pilot = pilot

    def start(self, sim) -> None:
        pass

    def before_period(self, sim) -> None:
        self.pilot.before_step(sim)

    def after_step(self, sim) -> None:
        self.pilot.after_step(sim)


def view_args(**flags) -> argparse.Namespace:
    base = {"model": "wamv", "package": [], "arg": [], "run": 0, "dt": None, "wind": None, "waves": None,
            "current": None}  # fmt: skip
    return argparse.Namespace(**{**base, **flags})


@pytest.fixture(scope="module")
def spec():
    return load_task("station-keeping")


@pytest.fixture
def task_pilot(spec):
    sim, control = task_simulation(spec, view_args(), Environment())
    pilot = Pilot(sim.thrusters.names, viewer_autopilot(sim.params, sim.com)[0], control)
    pilot.start(sim)
    return sim, pilot


def test_view_task_drives_the_boat_as_the_task_run_does(spec, task_pilot):
    sim, pilot = task_pilot
    assert pilot.mode == TASK and pilot.task.label.startswith("built-in")
    start = sim.state().position.copy()
    drive(sim, PilotDriver(pilot), STEPS)
    # the task's run cut to the same 12 s: its "initial" as the viewer's, then 1 s ready and 1 s running
    short = replace(spec, clock=TaskClock(initial=spec.clock.initial, ready=1.0, running=1.0))
    assert round(short.clock.end / sim.dt) == STEPS
    outcome = run_task(short, run=0)
    log = outcome.result
    assert len(log["t"]) == STEPS + 1 and log["t"][-1] == pytest.approx(sim.time)
    # the same controller on the same sensors from the same spawn pose: the same boat, step for step
    np.testing.assert_allclose([sim.state().position[0], sim.state().position[1]], [log["x"][-1], log["y"][-1]],
                               rtol=0, atol=1e-9)  # fmt: skip
    assert math.hypot(*(sim.state().position[:2] - start[:2])) > 0.05  # and it moved: no drifting in place
    assert np.any(np.abs(sim.thrusters.commands) > 0.05)


def test_taking_control_stops_the_task_controller_and_giving_it_back_restarts_it(task_pilot):
    sim, pilot = task_pilot
    driver = PilotDriver(pilot)
    drive(sim, driver, SHORT)
    assert np.any(np.abs(sim.thrusters.commands) > 0.05)  # the task controller drives
    pilot.take_control()
    drive(sim, driver, 10)
    assert pilot.mode == OPEN_LOOP
    np.testing.assert_array_equal(sim.thrusters.commands, 0.0)  # the sliders' commands, not the controller's
    pilot.engage_task()
    drive(sim, driver, 10)
    assert pilot.mode == TASK and np.any(np.abs(sim.thrusters.commands) > 0.05)


def test_a_reset_gives_the_task_controller_a_fresh_start(task_pilot):
    sim, pilot = task_pilot
    driver = PilotDriver(pilot)
    drive(sim, driver, SHORT)
    moved = sim.state().position.copy()
    sim.reset()
    pilot.reset(sim)
    drive(sim, driver, SHORT)  # the same run again: sensors and estimator restarted with the clock
    np.testing.assert_allclose(sim.state().position, moved, rtol=0, atol=1e-9)


def test_without_a_task_there_is_no_task_controller_to_give_control_to():
    from usv_mujoco.controllers.fallback import FallbackAutopilot
    from usv_mujoco.errors import UsvError

    pilot = Pilot(("left", "right"), FallbackAutopilot.__new__(FallbackAutopilot))
    assert pilot.mode == OPEN_LOOP and pilot.task is None
    with pytest.raises(UsvError, match="--task"):
        pilot.engage_task()


def test_the_panel_says_who_drives_and_its_task_button_hands_control_over(spec):
    from usv_mujoco.viewer.panel import BACK_TO_TASK, TAKE_CONTROL
    from usv_mujoco.viewer.server import ViewerServer

    sim, control = task_simulation(spec, view_args(), Environment())
    with ViewerServer(sim, port=0, goals=spec.goals_enu(0), task_label="station-keeping run 0",
                      task_control=control) as viewer:  # fmt: skip
        viewer.loop.pause()
        panel = viewer.panel
        panel.update_status(viewer.loop.snapshot(), 1)
        assert f"**task controller** drives: {control.label}" in panel.status.content
        assert panel.task_button.label == TAKE_CONTROL
        assert viewer.status()["mode"] == TASK and viewer.status()["task"]["controller"] == control.label
        panel.hand_over()
        assert viewer.pilot.mode == OPEN_LOOP
        # the server's own status thread may write a line from a snapshot taken just before the hand-over:
        # the next refresh says who drives now
        deadline = time.monotonic() + 5.0
        while True:
            panel.update_status(viewer.loop.snapshot(), 1)
            if "**open loop**" in panel.status.content or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        assert "**open loop**" in panel.status.content
        assert panel.task_button.label == BACK_TO_TASK
        panel.hand_over()
        assert viewer.pilot.mode == TASK and panel.task_button.label == TAKE_CONTROL


@pytest.mark.parametrize("task", ["follow-path", "scan-dock-deliver"])
def test_view_task_wires_the_lidar_cameras_and_reports_as_the_task_run_does(task):
    """The tasks that see (the lidar, the cameras) and act (reports, shots) run in the viewer as ``usv-mujoco
    task`` runs them: the same boat, step for step, over a short life cycle."""
    spec = replace(load_task(task), clock=TaskClock(initial=3.0, ready=1.0, running=4.0))
    sim, control = task_simulation(spec, view_args(), Environment())
    pilot = Pilot(sim.thrusters.names, viewer_autopilot(sim.params, sim.com)[0], control)
    pilot.start(sim)
    steps = round(spec.clock.end / sim.dt)
    drive(sim, PilotDriver(pilot), steps)
    log = run_task(spec, run=0).result
    assert len(log["t"]) == steps + 1
    np.testing.assert_allclose([sim.state().position[0], sim.state().position[1]], [log["x"][-1], log["y"][-1]],
                               rtol=0, atol=1e-9)  # fmt: skip
    assert math.hypot(log["x"][-1] - log["x"][0], log["y"][-1] - log["y"][0]) > 0.5  # it went somewhere


def test_view_task_shows_the_last_lidar_scan_on_the_buoys():
    """``view --task follow-path``: the pilot gives the task's last lidar scan in the world, its hits on the
    course's buoys; the scene draws them where they are."""
    spec = replace(load_task("follow-path"), clock=TaskClock(initial=1.0, ready=1.0, running=2.0))
    sim, control = task_simulation(spec, view_args(), Environment())
    pilot = Pilot(sim.thrusters.names, viewer_autopilot(sim.params, sim.com)[0], control)
    pilot.start(sim)
    assert pilot.lidar_points() is None  # no scan yet
    drive(sim, PilotDriver(pilot), round(1.5 / sim.dt))
    points = pilot.lidar_points()
    assert points is not None and len(points) > 10
    buoys = np.array([o.position for o in spec.run_scenario(0).objects])
    nearest = np.min(np.linalg.norm(points[:, None, :2] - buoys[None, :, :2], axis=2), axis=1)
    assert np.all(nearest < 0.5)  # every hit on a buoy (radius 0.15-0.33 m, noise 1 cm)
