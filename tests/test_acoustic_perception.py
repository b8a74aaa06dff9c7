"""VRX's acoustic perception: the score recomputed from the log with VRX's rule, every branch of the rule, the
built-in solution finding the pinger by ear in every practice world, the task file and its errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels.acoustic import acoustic_step
from usv_mujoco.tasks.kernels.score import FINISHED, INITIAL, READY, RUNNING
from usv_mujoco.tasks.scoring import TaskClock

CLOCK = np.array([10.0, 10.0, 300.0])
PINGER = np.array([0.0, 0.0, -2.0])


def step(t: float, position, keeper, tolerance: float = 3.0) -> np.ndarray:
    probe = np.zeros(3)
    acoustic_step(t, *position, CLOCK, PINGER, tolerance, keeper, probe)
    return probe


def fresh() -> np.ndarray:
    return np.array([0.0, math.nan])


def test_the_score_is_the_running_time_and_freezes_when_the_vessel_comes_within_the_tolerance():
    keeper = fresh()
    far, near = (10.0, 0.0, 0.0), (2.0, 0.0, 0.0)  # 10.2 m and 2.83 m from the pinger 2 m down
    probe = step(5.0, far, keeper)
    assert probe[0] == INITIAL and math.isnan(probe[2]) and probe[1] == pytest.approx(math.sqrt(104.0))
    assert step(15.0, far, keeper)[0] == READY
    probe = step(27.5, far, keeper)
    assert (probe[0], probe[2]) == (RUNNING, 7.5)
    probe = step(31.25, near, keeper)  # within 3 m: finished, its elapsed time is the score
    assert (probe[0], probe[2], keeper[0]) == (FINISHED, 11.25, 1.0)
    probe = step(40.0, far, keeper)  # afterwards nothing changes the score
    assert (probe[0], probe[2]) == (FINISHED, 11.25)


def test_the_tolerance_is_three_dimensional_and_inclusive():
    keeper = fresh()
    assert step(30.0, (math.sqrt(5.0) + 1e-9, 0.0, 0.0), keeper)[0] == RUNNING  # 2.24 m across, 2 m up: > 3 m
    assert step(30.004, (math.sqrt(5.0) - 1e-9, 0.0, 0.0), keeper)[0] == FINISHED
    edge = fresh()
    assert step(30.0, (0.0, 3.0, -2.0), edge)[0] == FINISHED  # exactly 3 m: within (VRX: distance <= tolerance)


def test_finishing_before_running_scores_zero_and_a_timeout_scores_the_running_time():
    early = fresh()
    probe = step(12.0, (0.5, 0.0, 0.0), early)  # within reach during "ready": VRX finishes, its score never set
    assert (probe[0], probe[2]) == (FINISHED, 0.0)
    late = fresh()
    step(320.0, (50.0, 0.0, 0.0), late)  # the last running step
    probe = step(320.004, (50.0, 0.0, 0.0), late)  # past the end: timed out, the score stays the running time
    assert (probe[0], late[0]) == (FINISHED, 1.0) and probe[2] == pytest.approx(300.0)


def recompute(t, x, y, z, pinger, clock: TaskClock, tolerance: float):
    """VRX's rule on a logged trajectory, independently of the compiled law: the first step within the 3-D
    tolerance ends the task; the score is the elapsed running time of the last scored step (NaN if none)."""
    distance = np.sqrt((x - pinger[0]) ** 2 + (y - pinger[1]) ** 2 + (z - pinger[2]) ** 2)
    within = np.flatnonzero(distance <= tolerance)
    end = within[0] if within.size else len(t) - 1
    running = clock.scored(t[: end + 1])
    return (float(t[: end + 1][running][-1] - clock.start) if running.any() else 0.0), distance


@pytest.fixture(scope="module")
def practice(tmp_path_factory):
    """The built-in solution on the three practice worlds (VRX 2023's acoustic_perception0-2), with their logs."""
    from usv_mujoco.tasks.runner import run_task

    runs = {}
    for run in (0, 1, 2):
        log = tmp_path_factory.mktemp(f"ap{run}") / "log.csv"
        runs[run] = (run_task("acoustic-perception", run=run, log_path=log), log)
    return runs


@pytest.mark.parametrize("run", [0, 1, 2])
def test_the_built_in_solution_finds_the_pinger_by_ear_well_before_120_s(practice, run):
    outcome, _ = practice[run]
    assert outcome.finish_time is not None and outcome.score < 120.0
    assert outcome.controller.startswith("built-in pinger homing")
    report = outcome.to_dict()
    assert report["finished"] and report["complete"] and report["pinger"]["z"] == -2.0
    assert not hasattr(outcome.info, "pinger") and outcome.info.goals == ()  # the controller is not told
    pings = [r for r in outcome.result.readings if r.kind == "pinger"]
    assert 20 <= len(pings) <= outcome.finish_time + 2  # it listened (1 Hz), nothing else told it where


@pytest.mark.parametrize("run", [0, 1, 2])
def test_the_score_recomputed_from_log_csv_is_the_reported_one(practice, run):
    outcome, path = practice[run]
    log = np.genfromtxt(path, delimiter=",", names=True)
    t, x, y, z = (log[c] for c in ("t", "x", "y", "z"))
    score, distance = recompute(t, x, y, z, outcome.pinger, outcome.info.clock, outcome.info.goal_tolerance)
    assert outcome.score == pytest.approx(score, abs=1e-9)
    assert math.isnan(log["pinger_distance"][0])  # the row before the first step: nothing scored yet
    np.testing.assert_allclose(log["pinger_distance"][1:], distance[1:], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(log["score"][np.isfinite(log["score"])][-1], outcome.score)
    first = int(np.flatnonzero(distance <= outcome.info.goal_tolerance)[0])
    assert outcome.finish_time == t[first]
    assert len(t) - 1 - first < 5  # the run ends with the control period the task finished in (5 steps)
    assert log["task_state"][first] == FINISHED and log["task_state"][first - 1] == RUNNING


def test_a_task_file_is_checked_in_words(tmp_path):
    from usv_mujoco.tasks.task import load_task, task_from_dict

    spec = load_task("acoustic-perception")
    assert spec.runs() == (0, 1, 2, 3, 4, 5) and spec.pinger(0) == (-560.0, 185.0, -2.0)
    assert spec.goal_poses(0) == () and spec.goal_tolerance == 3.0
    with pytest.raises(UsvError, match="has no pinger for run 7"):
        spec.check_run(7)
    base = {"name": "ap", "task": {"kind": "acoustic-perception", "pingers": [{"runs": [0], "position": [1, 2, -2]}]}}
    for change, message in [
        ({"pingers": []}, "no pingers given"),
        ({"pingers": [{"runs": [0], "position": [1, 2]}]}, r"position must be \[x, y, z\]"),
        ({"pingers": [{"runs": [0, 0], "position": [1, 2, 3]}]}, "run 0 has two pingers"),
        ({"pingers": [{"runs": [0], "where": [1, 2, 3]}]}, r"needs runs = \[...\] and position"),
        ({"goal_tolerance": -1.0}, r"goal_tolerance must be in \[0"),
        ({"goals": [{"runs": [0], "poses": [{"latitude": 0.0, "longitude": 0.0, "heading": 0.0}]}]},
         "has pingers, not goals"),
    ]:  # fmt: skip
        with pytest.raises(UsvError, match=message):
            task_from_dict({**base, "task": {**base["task"], **change}})
    station = load_task("station-keeping")
    assert station.pinger(0) is None


def test_the_competition_worlds_of_acoustic_perception():
    from usv_mujoco.tasks.scoring import competition_environment

    calm = competition_environment("acoustic-perception", 3)
    assert calm.wind is None and calm.waves is None and calm.seed == 10
    windy = competition_environment("acoustic-perception", 2)
    assert (windy.wind.speed, math.degrees(windy.wind.direction), windy.wind.gust_gain) == pytest.approx(
        (8.0, 17.0, 4.0)
    )
    assert (windy.waves.gain, windy.waves.period, math.degrees(windy.waves.direction)) == pytest.approx(
        (2.0, 2.0, 90.0)
    )
    assert competition_environment("acoustic-perception", 1).seed == 11 and windy.seed == 19


def test_the_locator_is_the_least_squares_point_of_the_bearing_lines():
    from usv_mujoco.controllers.solutions.pinger_homing import PingerLocator

    pinger = np.array([30.0, -12.0])
    locator = PingerLocator()
    assert locator.estimate() is None
    first = np.array([0.0, 0.0])
    d = pinger - first
    locator.add(*first, 0.3, math.hypot(*d) / math.cos(0.05), math.atan2(d[1], d[0]) - 0.3, 0.05)
    np.testing.assert_allclose(locator.estimate(), pinger, atol=1e-9)  # one line: its point at the range
    for pose in ((10.0, 5.0, -1.0), (20.0, -30.0, 2.0)):
        d = pinger - np.array(pose[:2])
        locator.add(*pose, 99.0, math.atan2(d[1], d[0]) - pose[2], 0.0)  # a wrong range: the lines decide
    np.testing.assert_allclose(locator.estimate(), pinger, atol=1e-9)
