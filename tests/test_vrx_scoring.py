"""VRX's pose error and scores: closed forms for every branch (heading on/off, wrap-around, the 2019 term),
station keeping's mean, wayfinding's per-waypoint minima, and the life cycle's sample count."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.scoring import ScoreKeeper, TaskClock, pose_error, pose_error_2019


@pytest.mark.parametrize(
    ("pose", "goal", "head_on", "head_off"),
    [
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0),  # on the goal
        ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi / 2), math.pi / 2, 0.0),  # at the spot, 90° off: the full heading term
        ((3.0, 4.0, 1.0), (0.0, 0.0, 1.0), 5.0, 5.0),  # 5 m away, right heading
        ((0.0, 2.0, 0.0), (0.0, 0.0, 1.0), 2.0 + 0.75**2 * 1.0, 2.0),  # the heading term fades as 0.75^d
        ((0.0, 0.0, -3.1), (0.0, 0.0, 3.1), 2 * math.pi - 6.2, 0.0),  # across ±π: the short way round
        ((0.0, 0.0, 7.0), (0.0, 0.0, 7.0 - 2 * math.pi), 0.0, 0.0),  # the same heading written twice
        ((0.0, 0.0, 0.0), (0.0, 0.0, math.pi), math.pi, 0.0),  # opposite: the largest heading error
    ],
)
def test_pose_error_closed_forms(pose, goal, head_on, head_off):
    assert float(pose_error(*pose, goal)) == pytest.approx(head_on, abs=1e-12)
    assert float(pose_error(*pose, goal, head_error=False)) == pytest.approx(head_off, abs=1e-12)


def test_the_2019_heading_term():
    assert float(pose_error_2019(0.0, 0.0, 0.0, (0.0, 0.0, 0.0))) == pytest.approx(0.0, abs=1e-12)
    assert float(pose_error_2019(0.0, 0.0, 0.0, (0.0, 0.0, math.pi))) == pytest.approx(1.0)
    assert float(pose_error_2019(0.0, 3.0, 0.0, (0.0, 0.0, math.pi / 2))) == pytest.approx(3.5)


def test_station_keeping_is_the_mean_of_the_running_samples():
    keeper = ScoreKeeper([(10.0, 0.0, 0.0)], "station-keeping")
    assert math.isnan(keeper.score)
    xs = np.linspace(0.0, 10.0, 11)
    for x in xs:
        keeper.update(x, 0.0, 0.0)
    assert keeper.samples == 11 and keeper.score == pytest.approx(np.mean(10.0 - xs), rel=1e-12)


def test_wayfinding_is_the_mean_of_each_waypoints_minimum_in_any_order():
    goals = [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (10.0, 10.0, math.pi / 2)]
    keeper = ScoreKeeper(goals, "wayfinding", head_error=False)
    for x, y in [(10.0, 9.0), (0.5, 0.0), (9.0, 0.0), (20.0, 20.0)]:  # visits 3rd, 1st, 2nd: order is free
        keeper.update(x, y, 0.0)
    assert keeper.minima == pytest.approx([0.5, 1.0, 1.0])
    assert keeper.score == pytest.approx((0.5 + 1.0 + 1.0) / 3)
    with_head = ScoreKeeper(goals, "wayfinding")
    with_head.update(10.0, 10.0, 0.0)  # on the third waypoint, 90° off
    assert with_head.minima[2] == pytest.approx(math.pi / 2)


def test_a_300_s_run_at_4_ms_scores_exactly_75000_steps():
    clock = TaskClock()
    t_accumulated = np.cumsum(np.full(85000, 0.004))  # how a simulator's clock adds up
    assert int(np.count_nonzero(clock.scored(t_accumulated))) == 75000
    assert [clock.state(t) for t in (5.0, 10.0, 15.0, 20.0, 20.004, 320.0, 320.004)] == [
        "initial", "initial", "ready", "ready", "running", "running", "finished"]  # fmt: skip


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)], "station-keeping"), "station keeping has one goal"),
        (([(0.0, 0.0)], "wayfinding"), "goals must be"),
        (([(0.0, 0.0, 0.0)], "racing"), "task must be station-keeping or wayfinding"),
    ],
)
def test_bad_tasks_are_refused(args, message):
    with pytest.raises(UsvError, match=message):
        ScoreKeeper(*args)
    with pytest.raises(UsvError, match="running duration must be > 0 s"):
        TaskClock(running=0.0)


@pytest.mark.parametrize(("task", "goals"), [("station-keeping", [(3.0, -2.0, 0.4)]),
                                             ("wayfinding", [(3.0, -2.0, 0.4), (10.0, 5.0, -1.0)])])  # fmt: skip
@pytest.mark.parametrize("head_error", [True, False])
def test_the_score_recomputed_from_a_log_equals_the_one_kept_step_by_step(task, goals, head_error):
    from usv_mujoco.tasks.scoring import score_from_log

    clock = TaskClock(initial=1.0, ready=1.0, running=20.0)
    t = np.cumsum(np.full(6000, 0.004))
    x, y, yaw = 5 * np.sin(t / 3), 4 * np.cos(t / 5), np.mod(t, 2 * np.pi) - np.pi  # a wandering, turning boat
    keeper = ScoreKeeper(goals, task, head_error)
    for k in np.nonzero(clock.scored(t))[0]:
        keeper.update(x[k], y[k], yaw[k])
    score, samples = score_from_log(t, x, y, yaw, goals, task, clock, head_error)
    assert samples == keeper.samples == 5000
    assert score == pytest.approx(keeper.score, rel=1e-9)


def test_the_2023_conditions():
    from usv_mujoco.tasks.scoring import competition_environment

    calm = competition_environment("station-keeping", 3)
    assert calm.wind is None and calm.waves is None and calm.seed == 10
    sk1, wf1 = competition_environment("station-keeping", 1), competition_environment("wayfinding", 4)
    assert (sk1.wind.speed, math.degrees(sk1.wind.direction), sk1.wind.gust_gain, sk1.wind.gust_tau) == pytest.approx(
        (5.0, 120.0, 2.0, 2.0)
    )
    assert (wf1.wind.speed, math.degrees(wf1.wind.direction)) == pytest.approx((4.0, 315.0)) and wf1.seed == 15
    assert (sk1.waves.gain, sk1.waves.period, math.degrees(sk1.waves.direction)) == pytest.approx((0.6, 6.0, 45.0))
    wf2 = competition_environment("wayfinding", 5)
    assert (wf2.wind.speed, math.degrees(wf2.wind.direction), wf2.waves.gain, wf2.seed) == pytest.approx(
        (8.0, 244.0, 0.8, 12)
    )
    with pytest.raises(UsvError, match=r"run must be an integer in \[0, 5\]"):
        competition_environment("wayfinding", 6)
