"""Approach-and-hold's setpoints in each mode, and the waypoint sequence's rules for moving on."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from usv_mujoco.controllers.estimation import PlanarEstimate
from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.controllers.station_keeping import (
    ApproachAndHold,
    HoldSettings,
    LineApproach,
    WaypointSequence,
    WeathervaneKeeper,
    WeathervaneSettings,
)


def keeper(goal=(10.0, 0.0, 0.0), **settings) -> ApproachAndHold:
    return ApproachAndHold(None, goal, HoldSettings(**settings))  # setpoints() does not use the autopilot


def test_far_away_it_points_at_the_goal_and_runs_at_a_speed_that_falls_with_the_heading_error():
    k = keeper()
    speed, heading = k.setpoints(0.0, 0.0, 0.0)
    assert heading == 0.0 and speed == pytest.approx(min(1.5, 0.25 * 10.0))  # dead ahead: cos⁴ 0 = 1
    speed, heading = k.setpoints(0.0, 0.0, 0.3)
    assert heading == 0.0 and speed == pytest.approx(1.5 * math.cos(0.3) ** 4)
    speed, heading = keeper(goal=(4.5, 0.0, 0.0)).setpoints(0.0, 0.0, 0.0)
    assert speed == pytest.approx(0.25 * 4.5)  # the position gain below the speed limit
    assert not k.holding
    speed, heading = keeper(goal=(10.0, 10.0, 0.0)).setpoints(0.0, 0.0, 0.5)  # bearing 45°, 0.285 rad off
    assert heading == pytest.approx(math.pi / 4) and speed == pytest.approx(1.5 * math.cos(math.pi / 4 - 0.5) ** 4)


def test_with_the_goal_off_the_bow_it_turns_on_the_spot_first():
    speed, heading = keeper().setpoints(0.0, 0.0, math.pi / 2)  # goal to starboard: 90° heading error
    assert speed == 0.0 and heading == 0.0
    speed, heading = keeper(goal=(-10.0, 0.0, 0.0)).setpoints(0.0, 0.0, 0.0)  # behind, no reverse range
    assert speed == 0.0 and abs(heading) == pytest.approx(math.pi)


def test_backing_up_to_a_near_goal_behind_within_the_reverse_range():
    speed, heading = keeper(goal=(-3.0, 0.0, 0.0), reverse_range=5.0, hold_enter=1.0).setpoints(0.0, 0.0, 0.0)
    assert heading == pytest.approx(0.0, abs=1e-12) and speed == pytest.approx(-0.25 * 3.0)
    speed, heading = keeper(goal=(-3.0, -0.3, 0.0), reverse_range=5.0, hold_enter=1.0).setpoints(0.0, 0.0, 0.1)
    assert heading == pytest.approx(math.atan2(0.3, 3.0)) and speed < 0.0  # the stern towards the goal
    speed, heading = keeper(goal=(3.0, 0.0, 0.0), reverse_range=5.0, hold_enter=1.0).setpoints(0.0, 0.0, 0.0)
    assert speed > 0.0 and heading == 0.0  # ahead: forwards, whatever the reverse range
    speed, heading = keeper(goal=(0.0, 3.0, 0.0), reverse_range=5.0, hold_enter=1.0).setpoints(0.0, 0.0, -math.pi / 2)
    assert speed < 0.0 and heading == pytest.approx(-math.pi / 2)  # north of a boat facing south: back up


def test_holding_steers_the_goal_heading_corrects_along_the_hull_only_and_leaves_with_hysteresis():
    k = keeper(goal=(0.0, 0.0, 0.2))
    speed, heading = k.setpoints(-1.0, 0.5, 0.1)  # 1.1 m off: hold (enter 2 m)
    assert k.holding and heading == 0.2
    along = 1.0 * math.cos(0.1) - 0.5 * math.sin(0.1)  # the goal's offset along body x
    assert speed == pytest.approx(0.25 * along)
    speed, _ = k.setpoints(-30.0, 0.0, 0.1)
    assert not k.holding  # far beyond the exit radius
    k.setpoints(-1.0, 0.0, 0.2)
    assert k.holding
    k.setpoints(-3.0, 0.0, 0.2)  # between enter (2 m) and exit (4 m): still holding
    assert k.holding
    assert k.setpoints(-1.0, 0.0, 1.2) == (0.0, 0.2)  # a heading error beyond turn_first: pivot, no speed
    near = keeper(goal=(0.0, 0.0, 0.5))
    speed, _ = near.setpoints(-1.0, 0.0, 0.4)  # 0.1 rad off the goal heading: no pivot
    assert near.holding and speed == pytest.approx(0.25 * math.cos(0.4))
    speed, _ = keeper(goal=(0.0, 0.0, 0.0)).setpoints(-1.9, 0.0, 0.0)
    assert speed == pytest.approx(0.25 * 1.9)  # below hold_speed 0.6: not clipped


class FakeKeeper:
    def __init__(self, goal):
        self.goal, self.hold_since, self.calls = goal, None, 0

    def commands(self, estimate):
        self.calls += 1
        return {"goal": self.goal}


def at(t: float, x: float = 0.0) -> PlanarEstimate:
    return PlanarEstimate(t, x, 0.0, 0.0, 0.0, 0.0, 0.0)


def distance(x, y, yaw, goal) -> float:
    return math.hypot(goal[0] - x, goal[1] - y)


def test_the_sequence_moves_on_when_reached_when_dwelt_and_when_it_stops_improving():
    goals = [(1.0, 0.0, 0.0), (2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (4.0, 0.0, 0.0)]
    keepers = [FakeKeeper(g) for g in goals]
    seq = WaypointSequence(keepers, distance, reached=0.25, dwell=20.0, patience=30.0)
    assert seq.commands(at(0.0, 0.0)) == {"goal": goals[0]}
    assert seq.commands(at(1.0, 0.8)) == {"goal": goals[1]}  # 0.2 m from goal 1: reached
    keepers[1].hold_since = 1.0
    assert seq.commands(at(20.9, 1.0))["goal"] == goals[1]
    assert seq.commands(at(21.0, 1.0))["goal"] == goals[2]  # 20 s holding: dwelt
    for t in range(22, 52):  # circling goal 3 at 1.5 m: the best error stays the one at t = 22 s
        assert seq.commands(at(float(t), 1.5 if t == 22 else 1.0 + 0.4 * (t % 2)))["goal"] == goals[2]
    assert seq.commands(at(52.0, 1.0))["goal"] == goals[3]  # 30 s without improving: moves on
    assert seq.commands(at(500.0, -50.0))["goal"] == goals[3]  # the last goal is kept to the end
    assert seq.commands(at(900.0, 3.9))["goal"] == goals[3]  # ... reached, or stalled for 400 s
    assert seq.commands(at(1300.0, 3.9))["goal"] == goals[3] and seq.index == 3


def test_a_steadily_improving_approach_is_never_given_up():
    seq = WaypointSequence([FakeKeeper((100.0, 0.0, 0.0)), FakeKeeper((0.0, 0.0, 0.0))], distance, patience=5.0)
    for t in range(200):
        assert seq.commands(at(float(t), 0.4 * t))["goal"] == (100.0, 0.0, 0.0)


def test_bad_sequences_are_refused():
    with pytest.raises(ControllerError, match="at least one goal"):
        WaypointSequence([], distance)
    with pytest.raises(ControllerError, match="patience"):
        WaypointSequence([FakeKeeper((0.0, 0.0, 0.0))], distance, patience=0.0)
    with pytest.raises(ControllerError, match="hold_exit"):
        HoldSettings(hold_enter=3.0, hold_exit=2.0)


class FakeAutopilot:
    """What the weathervane keeper's calm keeper uses of an Autopilot (setpoints and commands only)."""

    allocation, port_thruster, starboard_thruster = None, "left", "right"

    def __init__(self):
        self.resets = 0

    def set_speed(self, speed):
        self.speed = speed

    def set_heading(self, heading):
        self.heading = heading

    def reset(self):
        self.resets += 1

    def commands(self, *state):
        return {"left": 0.0, "right": 0.0}


def weathervane(goal=(0.0, 0.0, 0.0), **settings) -> WeathervaneKeeper:
    hydro = SimpleNamespace(x_u=0.0, x_uu=0.0, n_r=0.0, n_rr=0.0)
    mappings = {"left": None, "right": None}
    return WeathervaneKeeper(FakeAutopilot(), mappings, 300.0, 400.0, hydro, goal, WeathervaneSettings(**settings))


def test_the_weathervane_point_sits_a_lever_ahead_and_its_target_follows_the_hull_in_weather():
    k = weathervane(goal=(0.0, 0.0, 0.0), goal_heading_gain=0.0)
    k.weather, k.mean_heading = True, 1.0  # the weather holds the hull at 1 rad
    u_d, r_d, d = k.setpoints(PlanarEstimate(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
    assert d == 0.0 and u_d == pytest.approx(0.0, abs=1e-12) and r_d == pytest.approx(0.0, abs=1e-12)  # at rest on it
    off = weathervane(goal=(5.0, 2.0, 0.0), goal_heading_gain=0.0)
    off.weather, off.mean_heading = True, 1.0
    u_d, r_d, d = off.setpoints(PlanarEstimate(0.0, 4.0, 1.0, 1.0, 0.0, 0.0, 0.0))  # (1, 1) m short of the goal
    c1, s1 = math.cos(1.0), math.sin(1.0)
    assert d == pytest.approx(math.sqrt(2.0)) and u_d == pytest.approx(0.3 * (c1 + s1))
    assert r_d == pytest.approx(0.3 * (c1 - s1) / 1.5)
    u_d, r_d, _ = k.setpoints(PlanarEstimate(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0))  # 1 m west of the goal
    c, s = math.cos(1.0), math.sin(1.0)
    assert u_d == pytest.approx(0.3 * c) and r_d == pytest.approx(-0.3 * s / 1.5)  # P's error in body axes, w / L
    k.weather = False  # calm: the target follows the goal heading, the lever is the short one astern
    k.sign = -1.0
    u_d, r_d, _ = k.setpoints(PlanarEstimate(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    assert u_d == pytest.approx(0.0, abs=1e-12) and r_d == pytest.approx(0.0, abs=1e-12)


def test_the_first_estimate_tells_calm_from_weather_and_which_end_goes_into_it():
    for velocity, goal_heading, weather, sign in [
        ((0.001, 0.0), 0.0, False, -1.0),  # calm (below calm_drift)
        ((0.2, 0.0), math.pi, True, 1.0),  # drifting east, the goal faces west: bow into the weather
        ((0.2, 0.0), 0.3, True, -1.0),  # drifting east, the goal faces nearly east: stern into it
        ((0.0, -0.2), math.pi, True, 1.0),  # facing north, drifting to starboard (east): bow into it
    ]:
        k = weathervane(goal=(5.0, 0.0, goal_heading))
        k._drive = lambda e, u_d, r_d: {}  # the velocity loops are not what is checked here
        yaw = math.pi / 2 if velocity[0] == 0.0 else 0.0
        k.commands(PlanarEstimate(10.0, 0.0, 0.0, yaw, *velocity, 0.0))
        assert (k.weather, k.sign) == (weather, sign)


def test_in_calm_water_a_hold_at_rest_off_the_goal_is_retried_until_within_half_the_distance():
    k = weathervane(goal=(0.0, 0.0, 0.0))
    k.weather, k.calm.holding = False, True
    resting = PlanarEstimate(0.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0)  # 1.2 m abeam of the goal, at rest
    assert k.calm_commands(resting, 1.2) is None and k.enter == 0.6 and k.retries == 1  # the look-ahead law drives
    assert k.calm_commands(PlanarEstimate(1.0, 0.0, 0.7, 0.0, 0.0, 0.0, 0.0), 0.7) is None  # not yet within 0.6 m
    assert k.calm_commands(PlanarEstimate(2.0, 0.0, 0.5, 0.0, 0.1, 0.0, 0.0), 0.5) is not None  # the hold again
    assert k.calm.holding and k.retry_since is None
    moving = PlanarEstimate(3.0, 0.0, 0.4, 0.0, 0.1, 0.0, 0.0)
    assert k.calm_commands(moving, 0.8) is not None  # still moving: no retry
    near = weathervane(goal=(0.0, 0.0, 0.0))
    near.weather, near.calm.holding = False, True
    assert near.calm_commands(PlanarEstimate(0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0), 0.05) is not None  # on the goal
    assert near.retries == 0 and near.line is None
    k = weathervane(goal=(0.0, 0.0, 0.0), retry_time=5.0)
    k.weather, k.calm.holding = False, True
    k.calm_commands(PlanarEstimate(10.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0), 1.2)
    assert k.calm_commands(PlanarEstimate(14.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0), 1.2) is None  # still trying
    assert k.calm_commands(PlanarEstimate(16.0, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0), 1.2) is not None  # gave up: the keeper


def test_in_calm_water_a_hold_at_rest_a_little_off_the_goal_is_retried_along_the_goal_line():
    k = weathervane(goal=(0.0, 0.0, 0.0))
    k.weather, k.calm.holding = False, True
    assert k.calm_commands(PlanarEstimate(0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0), 0.3) is not None  # within settle
    autopilot = k.calm.autopilot
    assert k.retries == 1 and k.line is not None and autopilot.speed == 0.0  # it turns on the spot first ...
    run_up = WeathervaneSettings().run_up
    assert autopilot.heading == pytest.approx(math.atan2(0.3, run_up))  # ... its stern to the run-up point astern
    assert k.calm_commands(PlanarEstimate(1.0, 0.0, 0.3, 0.0, 0.01, 0.0, 0.0), 0.3) is not None and k.retries == 1
    k.line.leg = 3  # driving in along the line: within arrive of the goal, the hold takes over
    k.calm_commands(PlanarEstimate(30.0, -0.1, 0.0, 0.0, 0.02, 0.0, 0.0), 0.1)
    assert k.line is None and k.retry_since is None and k.calm.holding
    slow = weathervane(goal=(0.0, 0.0, 0.0), line_time=5.0)
    slow.weather, slow.calm.holding = False, True
    slow.calm_commands(PlanarEstimate(0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0), 0.3)
    slow.calm_commands(PlanarEstimate(6.0, 0.0, 0.3, 0.0, 0.1, 0.0, 0.0), 0.3)
    assert slow.line is None and slow.calm.holding  # gave up after line_time: the hold


def test_the_line_approach_backs_up_turns_at_rest_and_ends_on_the_goal_with_its_heading():
    """A plant with no sway (surge lag 1 s, a proportional yaw rate): from rest 0.3 m to port of the goal."""
    goal = (2.0, 1.0, 0.5)
    c, s = math.cos(goal[2]), math.sin(goal[2])
    x, y, yaw, u, r = goal[0] - 0.3 * s, goal[1] + 0.3 * c, goal[2], 0.0, 0.0
    line = LineApproach(goal, (x, y), run_up=4.0, speed=0.4, gain=0.25, aligned=0.01, rest=0.02, arrive=0.15)
    dt, along, turns_under_way = 0.05, [], 0
    for _ in range(4000):
        setpoints = line.setpoints(x, y, yaw, r)
        if setpoints is None:
            break
        u += dt * (setpoints[0] - u)
        r = max(-0.3, min(0.3, 0.5 * math.remainder(setpoints[1] - yaw, 2.0 * math.pi)))
        turns_under_way += abs(u) > 0.1 and abs(r) > 0.01
        yaw += r * dt
        x, y = x + u * math.cos(yaw) * dt, y + u * math.sin(yaw) * dt
        along.append((x - goal[0]) * c + (y - goal[1]) * s)
    assert setpoints is None and turns_under_way == 0
    assert min(along) < -3.5  # it backed up to the run-up point
    assert -0.15 <= along[-1] < 0.0 and abs(-(x - goal[0]) * s + (y - goal[1]) * c) < 0.02  # on the line, short
    assert abs(math.remainder(yaw - goal[2], 2.0 * math.pi)) < 0.01  # with the goal heading


def test_the_point_setpoint_saturates_and_the_goal_heading_pulls_the_yaw_rate():
    k = weathervane(goal=(0.0, 0.0, 0.0))
    k.weather, k.mean_heading = True, 0.0
    u_d, r_d, d = k.setpoints(PlanarEstimate(0.0, -100.0, -50.0, 0.0, 0.0, 0.0, 0.0))
    assert d == pytest.approx(math.hypot(100.0, 50.0)) and u_d == pytest.approx(0.8 * 100.0 / d)  # |e_P| at 0.8
    assert r_d == pytest.approx(0.8 * 50.0 / d / 1.5)  # w / L, below max_yaw_rate
    _, r_d, _ = k.setpoints(PlanarEstimate(0.0, -100.0, -50.0, 0.0, 0.0, -0.9, 0.0))  # skidding: w - v
    assert r_d == pytest.approx(0.4)  # clipped at max_yaw_rate
    k.mean_heading = 0.5
    _, r_d, _ = k.setpoints(PlanarEstimate(0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0))  # on the goal, along the weather
    assert r_d == pytest.approx(0.05 * -0.5)  # P on its target: only the pull towards the goal heading


def test_the_heading_is_low_passed_and_the_surge_integral_runs_near_the_goal_only():
    k = weathervane(goal=(0.0, 0.0, 0.0))
    seen = []
    k._drive = lambda e, u_d, r_d: seen.append((u_d, r_d)) or {}  # the velocity loops are not what is checked
    k.commands(PlanarEstimate(10.0, -1.0, 0.0, 0.2, 0.2, 0.0, 0.0))  # drifting at 0.2 m/s: weather
    assert k.weather and k.mean_heading == pytest.approx(0.2) and k.integral == 0.0  # no time has passed yet
    k.commands(PlanarEstimate(11.0, -1.0, 0.0, 0.4, 0.2, 0.0, 0.0))  # 1 s later, the hull at 0.4 rad, 1 m off
    assert k.mean_heading == pytest.approx(0.2 + 0.2 * 1.0 / 10.0)  # heading_time 10 s
    u_d = seen[-1][0]
    assert k.integral == pytest.approx(300.0 / 1.0 / 20.0 * (u_d - 0.2) * 1.0)  # mass / λ / T_i (u_d - u) dt
    before = k.integral
    k.commands(PlanarEstimate(12.0, -10.0, 0.0, 0.4, 0.2, 0.0, 0.0))  # 10 m off: beyond integral_zone
    assert k.integral == before and k.hold_since is None
    k.commands(PlanarEstimate(12.0, -1.0, 0.0, 0.4, 0.2, 0.0, 0.0))  # the same time again: the last commands
    assert len(seen) == 3
    full = weathervane(goal=(0.0, 0.0, 0.0), max_integral=1.0)
    full._drive = lambda e, u_d, r_d: {}
    full.commands(PlanarEstimate(10.0, -1.0, 0.0, 0.0, 0.2, 0.0, 0.0))
    full.commands(PlanarEstimate(20.0, -1.0, 0.0, 0.0, -1.0, 0.0, 0.0))
    assert full.integral == 1.0  # clipped
