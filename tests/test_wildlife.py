"""Wildlife encounter: VRX's scoring rule on known tracks, a built-in run rescored from its log, the task file."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels import wildlife as wk
from usv_mujoco.tasks.scoring import TaskClock
from usv_mujoco.tasks.task import load_task, task_from_dict

DT = 0.004


class Track:
    """A vessel (qpos 0..6) and animals (qpos 7.., 7 each) scored step by step by the compiled rule."""

    def __init__(self, goals, animals, running=300.0, radius=10.0, bonus=30.0) -> None:
        n = len(goals)
        self.qpos = np.zeros(7 + 7 * n)
        self.animals = np.array([7 + 7 * i for i in range(n)], dtype=np.int64)
        for a, (x, y) in zip(self.animals, animals):
            self.qpos[a : a + 2] = (x, y)
        self.goals = np.array(goals, dtype=float)
        self.clock = TaskClock(initial=1.0, ready=1.0, running=running).as_array()
        self.gates = wk.virtual_gates(radius)
        self.status = np.zeros((n, 2 + wk.GATES))
        self.keeper = np.array([math.nan, 0.0, 0.0, 0.0])
        self.probe = np.zeros(wk.PROBE_HEAD + wk.PROBE_PER_ANIMAL * n)
        self.radius, self.bonus, self.t = radius, bonus, 2.0
        self.angle = -math.pi / 2  # where circle() goes on from

    def at(self, x: float, y: float) -> None:
        self.t += DT
        self.qpos[0:2] = (x, y)
        wk.wildlife_step(self.t, self.qpos, 0, self.clock, self.animals, self.goals, self.gates, self.radius,
                         self.bonus, self.status, self.keeper, self.probe)  # fmt: skip

    def circle(self, cx: float, cy: float, r: float, turns: float, direction: float = 1.0, steps: int = 2000) -> None:
        for _ in range(int(steps * turns)):
            self.angle += direction * 2 * math.pi / steps
            self.at(cx + r * math.cos(self.angle), cy + r * math.sin(self.angle))


def test_the_gates_cross_counter_clockwise():
    for j, (ox, oy, c, s) in enumerate(wk.virtual_gates(10.0)):
        alpha = j * math.pi / 4
        assert (ox, oy) == pytest.approx((5 * math.cos(alpha), 5 * math.sin(alpha)), abs=1e-12)
        assert (c, s) == pytest.approx((-math.sin(alpha), math.cos(alpha)), abs=1e-12)  # yaw α + π/2


def test_one_turn_counter_clockwise_circles_a_turtle_and_finishes():
    track = Track([wk.COUNTER_CLOCKWISE, wk.AVOID], [(0.0, 0.0), (100.0, 0.0)])
    track.at(0.0, -6.0)  # engaged: nothing else that step
    assert track.status[0, 0] == wk.ENGAGED
    track.circle(0.0, 0.0, 6.0, 0.9)
    assert track.status[0, 1] == 7 and not track.keeper[wk.K_FINISHED]
    while not track.keeper[wk.K_FINISHED]:
        track.circle(0.0, 0.0, 6.0, 0.0005)
    assert track.status[0, 0] == wk.CIRCLED
    finished_at = track.t
    track.at(50.0, 50.0)  # finished: nothing changes any more
    assert track.keeper[wk.K_SCORE] == pytest.approx(min(300.0, finished_at - 2.0) - 60.0, abs=1e-9)  # 2 bonuses


def test_the_wrong_way_round_counts_nothing():
    track = Track([wk.CLOCKWISE], [(0.0, 0.0)])
    track.at(0.0, -6.0)
    track.circle(0.0, 0.0, 6.0, 1.5)  # counter-clockwise round a platypus
    assert track.status[0, 1] == 0 and track.status[0, 0] == wk.ENGAGED
    track.circle(0.0, 0.0, 6.0, 1.2, direction=-1.0)
    assert track.status[0, 0] == wk.CIRCLED


def test_leaving_the_engagement_distance_resets_the_count():
    track = Track([wk.COUNTER_CLOCKWISE, wk.CLOCKWISE], [(0.0, 0.0), (100.0, 0.0)])
    track.at(0.0, -6.0)
    track.circle(0.0, 0.0, 6.0, 0.6)
    assert track.status[0, 1] >= 4
    track.at(0.0, 11.0)
    assert track.status[0, 0] == wk.NOT_ENGAGED and track.status[0, 1] == 0


def test_a_collision_resets_every_count():
    track = Track([wk.COUNTER_CLOCKWISE, wk.CLOCKWISE], [(0.0, 0.0), (100.0, 0.0)])
    track.at(0.0, -6.0)
    track.circle(0.0, 0.0, 6.0, 0.6)
    counted = track.status[0, 1]
    track.keeper[wk.K_COLLISIONS] = 1.0  # the collision counter's write
    track.circle(0.0, 0.0, 6.0, 0.15)
    assert 0 < track.status[0, 1] < counted


def test_timing_out_takes_the_bonus_off_unless_that_goes_below_zero():
    track = Track([wk.COUNTER_CLOCKWISE, wk.AVOID], [(0.0, 0.0), (100.0, 0.0)], running=40.0)
    while not track.keeper[wk.K_FINISHED]:
        track.at(-50.0, -50.0)  # never near: the crocodile avoided, the turtle not circled
    assert track.keeper[wk.K_SCORE] == pytest.approx(40.0 - 30.0, abs=1e-6)
    short = Track([wk.COUNTER_CLOCKWISE, wk.AVOID], [(0.0, 0.0), (100.0, 0.0)], running=20.0)
    while not short.keeper[wk.K_FINISHED]:
        short.at(-50.0, -50.0)
    assert short.keeper[wk.K_SCORE] == pytest.approx(20.0, abs=1e-6)  # 20 - 30 <= 0: VRX keeps 20


def test_an_engaged_crocodile_loses_its_bonus():
    track = Track([wk.AVOID, wk.COUNTER_CLOCKWISE], [(0.0, 0.0), (100.0, 0.0)])
    assert wk.wildlife_bonus(track.goals, track.status, 30.0) == 30.0
    track.at(0.0, 9.9)
    assert track.status[0, 0] == wk.ENGAGED
    track.at(0.0, 20.0)
    assert track.status[0, 0] == wk.NOT_ENGAGED and wk.wildlife_bonus(track.goals, track.status, 30.0) == 0.0


def vrx_wildlife_score(log, names, goals, clock: TaskClock, r: float = 10.0, b: float = 30.0) -> float:
    """VRX's WildlifeScoringPlugin restated in plain Python over a log's rows (every step logged)."""
    state = {n: "never" for n in names}
    count = dict.fromkeys(names, 0)
    gates = {n: ["outside"] * 8 for n in names}
    t_run, end = clock.initial + clock.ready, clock.end
    score, seen, done = math.nan, 0.0, False

    def bonus():
        return b * sum((g == "avoid" and state[n] == "never") or (g != "avoid" and state[n] == "circled")
                       for n, g in zip(names, goals))  # fmt: skip

    gate_geometry = []
    for j in range(8):
        alpha = 2 * math.pi / 8 * j
        ox, oy = r * math.cos(alpha), r * math.sin(alpha)
        yaw = math.atan2(ox, -oy)
        gate_geometry.append((ox / 2, oy / 2, math.cos(yaw), math.sin(yaw)))
    columns = {n: [log[f"{n}_{c}"].tolist() for c in "xyz"] for n in names}
    ts, xs, ys, zs, hits = (log[c].tolist() for c in ("t", "x", "y", "z", "collisions"))
    for k, t in enumerate(ts):
        if t < t_run - 1e-9 or done:
            continue
        score = min(clock.running, t - t_run)
        collided, seen = hits[k] > seen, hits[k]
        complete = True
        px, py, pz = xs[k], ys[k], zs[k]
        for n, g in zip(names, goals):
            if collided:
                count[n] = 0
            ax, ay, az = (c[k] for c in columns[n])
            if state[n] != "circled":
                d = math.sqrt((px - ax) ** 2 + (py - ay) ** 2 + (pz - az) ** 2)
                if state[n] in ("never", "not"):
                    if d <= r:
                        state[n] = "engaged"
                elif d > r:
                    state[n], count[n] = "not", 0
                elif g != "avoid":
                    for j, (mx, my, c, s) in enumerate(gate_geometry):
                        ex, ey = px - (ax + mx), py - (ay + my)
                        along, across = c * ex + s * ey, -s * ex + c * ey
                        now = ("after" if along >= 0 else "before") if abs(across) <= r / 2 else "outside"
                        if now == "after" and gates[n][j] == "before":
                            now = "crossed"
                            count[n] = count[n] + 1 if g == "circumnavigate_counterclockwise" else 0
                        elif now == "before" and gates[n][j] == "after":
                            now = "crossed"
                            count[n] = count[n] + 1 if g == "circumnavigate_clockwise" else 0
                        if count[n] == 8:
                            state[n] = "circled"
                        gates[n][j] = now
            if g != "avoid" and state[n] != "circled":
                complete = False
        if complete:
            return score - bonus()
        if t >= end - 1e-9:
            late = score - bonus()
            return late if late > 0 else score
    return score


@pytest.fixture(scope="module")
def run0():
    from usv_mujoco.tasks.runner import run_task

    return run_task("wildlife", run=0)


def test_the_built_in_solution_wins_practice_world_0_and_its_log_rescores(run0):
    d = run0.to_dict()
    assert d["score"] < 300 - 60  # the bar
    assert d["finished"] and all(a["done"] for a in d["animals"])
    log = run0.result
    names = [a["name"] for a in d["animals"]]
    goals = [a["goal"] for a in d["animals"]]
    assert vrx_wildlife_score(log, names, goals, run0.info.clock) == pytest.approx(d["score"], abs=1e-9)
    assert d["collisions"] == int(log["collisions"][-1])


def test_the_animals_swim_their_loops(run0):
    log = run0.result
    running = log["t"] > 20.0
    croc = np.hypot(log["crocodile_x"][running] + 521.5, log["crocodile_y"][running] - 179.5)
    assert croc.max() < 3.0  # between (-523, 179) and (-520, 180)
    assert np.ptp(log["crocodile_x"][running]) > 1.5  # and it moves
    assert np.all(np.abs(log["turtle_z"][running]) < 0.1)  # afloat


def test_the_reporter_publishes_from_the_first_running_step():
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.wildlife import AnimalReporter, WildlifeMonitor

    spec = load_task("wildlife")
    prepared = prepare(spec.run_scenario(0))
    sim = prepared.simulation
    monitor = WildlifeMonitor(spec.animals_of(0), sim, spec.clock)
    reporter = AnimalReporter(monitor, spec.clock, spec.origin)
    times = []
    for _ in range(int(round(22.0 / sim.dt))):  # the last step ends at 22 s: a report
        sim.step()
        reporter.after_step(sim)
        if reporter.reports and (not times or reporter.reports[-1].t != times[-1]):
            times.append(reporter.reports[-1].t)
    assert times == pytest.approx([20.0, 21.0, 22.0], abs=1e-6)
    from usv_mujoco.sensors.geodesy import to_enu

    latest = reporter.latest()
    assert [a.type for a in latest.animals] == ["crocodile", "platypus", "turtle"]  # by goal, VRX's order
    turtle = latest.animals[2]
    q = sim.data.qpos[monitor.addresses[2] :]
    assert to_enu(turtle.latitude, turtle.longitude, turtle.altitude, spec.origin) == pytest.approx(q[:3], abs=1e-6)
    assert turtle.orientation == pytest.approx((q[4], q[5], q[6], q[3]))  # x, y, z, w


def test_the_task_file_names_its_errors():
    base = {"name": "w", "task": {"kind": "wildlife", "animals": []}}
    with pytest.raises(UsvError, match="no animals given"):
        task_from_dict(base)
    animal = {"kind": "turtle", "name": "t", "goal": "circle", "x": 0.0, "y": 0.0, "waypoints": [[1.0, 1.0]]}
    with pytest.raises(UsvError, match="goal must be one of"):
        task_from_dict({**base, "task": {"kind": "wildlife", "animals": [{"runs": [0], "animals": [animal]}]}})
    with pytest.raises(UsvError, match="buoyancy must be"):
        task_from_dict({**base, "task": {"kind": "wildlife", "animals": [{"runs": [0], "animals": [
            {**animal, "goal": "avoid", "buoyancy": {"shape": "cone"}}]}]}})  # fmt: skip
    with pytest.raises(UsvError, match="has no animals"):
        task_from_dict({"name": "s", "task": {"kind": "station-keeping", "animals": [{"runs": [0], "animals": []}]}})
    assert load_task("wildlife").runs() == (0, 1, 2, 3, 4, 5)


def test_the_worlds_wind_and_waves():
    import math as m

    from usv_mujoco.tasks.scoring import competition_environment

    assert competition_environment("wildlife", 0).wind is None and competition_environment("wildlife", 3).waves is None
    one = competition_environment("wildlife", 1)
    assert (one.wind.speed, one.wind.direction, one.wind.gust_gain, one.seed) == (3.7, m.radians(37.0), 3.0, 12)
    assert (one.waves.gain, one.waves.period, one.waves.direction) == (0.6, 6.0, m.radians(45.0))
    assert competition_environment("wildlife", 5) == competition_environment("wildlife", 2)
    assert competition_environment("wildlife", 2).wind.speed == 6.35


def test_engagement_is_three_dimensional_and_inclusive():
    track = Track([wk.COUNTER_CLOCKWISE], [(0.0, 0.0)])
    track.qpos[7 + 2] = 1.0  # the animal 1 m up, the vessel 1 m down: 2 m apart in z
    track.qpos[2] = -1.0
    track.at(0.0, 9.9)  # 9.9 m across, 10.1 m in 3-D
    assert track.status[0, 0] == wk.NEVER_ENGAGED
    track.qpos[2] = 1.0
    track.at(0.0, 6.0)
    assert track.status[0, 0] == wk.ENGAGED
    track.at(0.0, 10.0)  # exactly the engagement distance: still engaged
    assert track.status[0, 0] == wk.ENGAGED
    k = wk.PROBE_HEAD
    assert list(track.probe[k : k + 5]) == [0.0, 0.0, 1.0, wk.ENGAGED, 0.0]  # the animal's x, y, z, state, count


def test_nothing_is_scored_before_running_and_the_last_running_step_times_out():
    track = Track([wk.COUNTER_CLOCKWISE, wk.AVOID], [(0.0, 0.0), (100.0, 0.0)], running=40.0)
    track.t = 0.5  # initial
    track.at(-50.0, -50.0)
    assert track.keeper[wk.K_FINISHED] == 0.0 and math.isnan(track.keeper[wk.K_SCORE])
    assert track.probe[0] == 0  # initial
    track.t = 42.0 - DT  # the step ending exactly at the end of running
    track.at(-50.0, -50.0)
    assert track.keeper[wk.K_FINISHED] == 1.0
    assert track.keeper[wk.K_SCORE] == pytest.approx(40.0 - 30.0, abs=1e-9)
