"""Scan-dock-deliver: VRX's scoring rule on known tracks, the colour reports and the shooter, a built-in run
rescored from its log, the task file."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels import scan_dock as sk
from usv_mujoco.tasks.scan_dock import Bay, DockWorld
from usv_mujoco.tasks.scoring import TaskClock
from usv_mujoco.tasks.task import load_task, task_from_dict

DT = 0.004
BAYS3 = (Bay("red", "circle", True), Bay("blue", "cross"), Bay("green", "triangle"))
LEVEL = DockWorld((-20.0, 0.0, 0.32), ("red", "green", "blue"), (0.0, 0.0, 0.0), BAYS3)


class Track:
    """A vessel (qpos 0..6) and the projectile (qpos 7..13) scored step by step by the compiled rule."""

    def __init__(self, world: DockWorld = LEVEL, initial: float = 1.0, running: float = 300.0) -> None:
        self.qpos = np.zeros(14)
        self.qpos[3] = self.qpos[10] = 1.0
        self.qpos[7:10] = (-100.0, 0.0, 0.0)
        self.clock = TaskClock(initial=initial, ready=1.0, running=running).as_array()
        self.zones = np.ascontiguousarray(world.zones())
        holes, points = world.holes()
        self.holes, self.points = np.ascontiguousarray(holes), np.ascontiguousarray(points)
        self.constants = np.array([10.0, 10.0, 15.0, 5.0, 14.0])
        self.bays = np.zeros((3, 4))
        self.bays[:, 0] = math.inf
        self.inside = np.zeros(6)
        correct = next(i for i, b in enumerate(world.bays) if b.correct)
        self.keeper = np.array([math.nan, 0.0, 0.0, 0.0, 0.0, correct + 1.0, 0.0])
        self.probe = np.zeros(sk.PROBE_SIZE)
        self.t = 0.0

    def run(self, seconds: float, vessel=None, ball=None) -> None:
        if vessel is not None:
            self.qpos[0:3] = vessel
        if ball is not None:
            self.qpos[7:10] = ball
        for _ in range(max(1, int(round(seconds / DT)))):
            self.t += DT
            sk.scan_dock_step(self.t, self.qpos, 0, 7, self.clock, self.zones, self.holes, self.points,
                              self.constants, self.bays, self.inside, self.keeper, self.probe)  # fmt: skip

    @property
    def score(self) -> float:
        return float(self.keeper[sk.K_SCORE])


def test_ten_seconds_in_a_bay_then_its_entrance_docks_and_finishes():
    track = Track()
    track.run(2.5, vessel=(0.0, 30.0, 0.0))  # running from 2 s, away from the dock
    assert track.score == 0.0
    track.run(10.0, vessel=(1.5, 3.0, 0.0))  # in bay 1's internal zone from its first step to 9.996 s after
    assert track.bays[0, sk.B_DOCKED] == 0.0
    track.run(DT)
    assert track.bays[0, sk.B_DOCKED] == 1.0 and track.score == 0.0  # docked, not yet out at the entrance
    track.run(1.0, vessel=(-3.5, 3.0, 0.0))
    assert track.score == 20.0 and track.keeper[sk.K_DOCKED] == 1 and track.keeper[sk.K_FINISHED] == 1.0
    track.run(15.0, vessel=(1.5, 9.0, 0.0))  # finished: nothing more
    assert track.score == 20.0 and track.probe[0] == 3


def test_the_wrong_bay_scores_the_dock_only():
    track = Track()
    track.run(2.5)
    track.run(10.5, vessel=(1.5, 9.0, 0.0))
    track.run(0.1, vessel=(-3.5, 9.0, 0.0))
    assert track.score == 15.0 and track.keeper[sk.K_DOCKED] == 2


def test_leaving_the_bay_early_starts_the_time_again():
    track = Track()
    track.run(2.5)
    track.run(6.0, vessel=(1.5, 15.0, 0.0))
    track.run(DT, vessel=(-10.0, 15.0, 0.0))
    track.run(6.0, vessel=(1.5, 15.0, 0.0))
    assert track.bays[2, sk.B_DOCKED] == 0.0 and math.isinf(track.bays[2, sk.B_TIMER]) is False
    track.run(4.1)
    assert track.bays[2, sk.B_DOCKED] == 1.0
    away = Track()
    away.run(2.5)
    away.run(6.0, vessel=(1.5, 15.0, 0.0))
    away.run(8.0, vessel=(-10.0, 15.0, 0.0))  # left: the 10 s since entering pass outside, nothing latches
    assert away.bays[2, sk.B_DOCKED] == 0.0 and math.isinf(away.bays[2, sk.B_TIMER])
    late = Track()
    late.run(2.5)
    late.run(10.0, vessel=(1.5, 15.0, 0.0))  # in from its first step to 9.996 s after
    late.run(DT, vessel=(-10.0, 15.0, 0.0))  # out on the step that would have made 10 s: not docked
    assert late.bays[2, sk.B_DOCKED] == 0.0


def test_the_zones_are_not_watched_before_running():
    track = Track(initial=5.0)
    track.run(16.1, vessel=(1.5, 3.0, 0.0))  # in the bay from 0 s; running from 6 s
    assert math.isnan(track.probe[1]) is False and track.bays[0, sk.B_DOCKED] == 1.0
    assert track.bays[0, sk.B_TIMER] == pytest.approx(6.0 + DT)  # entered at the first running step


def test_the_detectors_are_world_axis_aligned_and_touching_counts():
    turned = DockWorld((-20.0, 0.0, 0.32), ("red", "green", "blue"), (10.0, 5.0, 1.0), BAYS3)
    zones = turned.zones()
    c, s = math.cos(1.0), math.sin(1.0)
    assert zones[0, 0, :3] == pytest.approx((10.0 + c * 1.5 - s * 3.0, 5.0 + s * 1.5 + c * 3.0, 0.25))
    assert zones[1, 1, 3:] == pytest.approx((2.75, 0.75, 1.0))  # the external zone's half sizes, world axes
    inner = zones[0, 0]
    along_bay = inner[:3] + 2.5 * np.array([-s, c, 0.0])  # 2.5 m along the bay's width: inside it, turned
    assert not sk.boxes_touch(*along_bay, sk.VESSEL_HALF, inner)  # VRX's box is not turned
    for axis in range(3):  # each axis's edge touches; a nanometre beyond does not
        edge = inner[:3].copy()
        edge[axis] += inner[3 + axis] + sk.VESSEL_HALF
        assert sk.boxes_touch(*edge, sk.VESSEL_HALF, inner)
        edge[axis] += 1e-9
        assert not sk.boxes_touch(*edge, sk.VESSEL_HALF, inner)
    track = Track()
    track.run(2.5)
    track.run(11.0, vessel=(1.5, 3.0, 2.5))  # over the zone (2 m tall, 0.25 m up): a flying vessel is not in it
    assert track.bays[0, sk.B_DOCKED] == 0.0


def test_each_entry_into_a_hole_scores_its_points():
    track = Track()
    holes = track.holes
    big2, small3 = holes[2, :3], holes[5, :3]  # bay 2's big hole, bay 3's small one
    track.run(1.0, ball=big2)  # before running: its entry scores nothing, and is not kept for later
    track.run(1.5)
    assert track.score == 0.0
    track.run(DT, ball=(0.0, 0.0, -5.0))
    track.run(0.5, ball=big2)
    assert track.score == 5.0  # once per entry, however long inside
    track.run(DT, ball=(0.0, 0.0, -5.0))
    track.run(DT, ball=small3)
    track.run(DT, ball=(0.0, 0.0, -5.0))
    track.run(DT, ball=big2)
    assert track.score == 20.0
    assert track.points.tolist() == [5.0, 10.0] * 3


def test_the_right_colours_score_ten_once_and_wrong_ones_nothing():
    right, wrong = Track(), Track()
    for track, flag in ((right, sk.COLOUR_RIGHT), (wrong, sk.COLOUR_WRONG)):
        track.run(2.5)
        track.keeper[sk.K_COLOUR] = flag
        track.run(1.0)
    assert right.score == 10.0 and wrong.score == 0.0
    assert right.keeper[sk.K_COLOUR] == wrong.keeper[sk.K_COLOUR] == sk.COLOUR_DONE


def test_nothing_is_scored_before_running_and_the_end_of_running_finishes():
    track = Track(running=5.0)
    track.run(1.9)
    assert math.isnan(track.probe[1]) and track.probe[0] == 1
    track.run(6.0)
    assert track.score == 0.0 and track.keeper[sk.K_FINISHED] == 1.0 and track.probe[0] == 3


# -- the monitor on a real run: the light, the colour reports, the shooter
@pytest.fixture(scope="module")
def monitored():
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.scan_dock import ScanDockMonitor

    spec = load_task("scan-dock-deliver")
    sim = prepare(spec.run_scenario(0)).simulation
    clock = TaskClock(initial=0.04, ready=0.04, running=300.0)
    return sim, ScanDockMonitor(spec.dock_world(0), sim, clock, 0.02)


def advance(sim, monitor, seconds: float) -> None:
    for _ in range(int(round(seconds / sim.dt))):
        sim.step()
        monitor.observer.after_step(sim)
        monitor.after_step(sim)


def test_only_the_first_three_colours_reported_while_running_count(monitored):
    sim, monitor = monitored
    monitor.report_colours(["red", "green", "yellow"])
    advance(sim, monitor, 0.1)  # read at 0.02 s, still initial; running from 0.08 s
    monitor.report_colours(["red"])
    advance(sim, monitor, 0.02)
    monitor.report_colours(["Red", "GREEN", "yellow"])
    advance(sim, monitor, 0.02)
    monitor.report_colours(["blue", "blue", "blue"])
    advance(sim, monitor, 0.04)
    assert [how for _, _, how in monitor.colour_reports] == ["before running", "not three", "scored",
                                                             "after the first"]  # fmt: skip
    assert monitor.colours_correct is True and monitor.score == 10.0
    with pytest.raises(UsvError, match="list of strings"):
        monitor.report_colours("red green yellow")


def test_a_shot_leaves_the_muzzle_at_6_5_m_s_along_the_launcher_and_four_is_all(monitored):
    from usv_mujoco.physics.frames import quat_to_mat
    from usv_mujoco.tasks.scan_dock import launcher

    sim, monitor = monitored
    before = len(monitor.shots)
    monitor.fire()
    advance(sim, monitor, 0.02)
    q, v = sim.data.qpos, sim.data.qvel
    b, bv = monitor.ball_qpos, monitor.ball_qvel
    rotation = quat_to_mat(q[sim.qpos_address + 3 : sim.qpos_address + 7])
    muzzle, axis = launcher()
    assert monitor.shots[-1][1:] == pytest.approx(tuple(q[sim.qpos_address : sim.qpos_address + 3] + rotation @ muzzle))
    assert v[bv : bv + 3] == pytest.approx(6.5 * (rotation @ axis))
    assert math.degrees(math.asin(axis[2])) == pytest.approx(59.6, abs=0.05)
    assert q[b : b + 3] == pytest.approx(np.array(monitor.shots[-1][1:]), abs=1e-12)
    for _ in range(5):
        monitor.fire()
    advance(sim, monitor, 0.02)
    assert len(monitor.shots) == 4 and before == 0


def test_the_light_cycles_its_colours_then_two_dark_steps(monitored):
    sim, monitor = monitored
    world = monitor.world
    assert [world.light_colour(t) for t in (0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 7.0)] == [
        "red", "green", "yellow", "off", "off", "red", "yellow"]  # fmt: skip
    t = sim.time
    advance(sim, monitor, math.ceil(t) + 1.0 - t)  # into the next step
    colour = world.light_colour(sim.time)
    expected = {"red": (1, 0, 0), "green": (0, 1, 0), "yellow": (1, 1, 0), "off": (0, 0, 0)}[colour]
    assert len(monitor.panels) == 3
    assert all(tuple(sim.model.geom_rgba[g][:3]) == expected for g in monitor.panels)


def test_the_task_file_gives_the_worlds_and_names_its_errors():
    spec = load_task("scan-dock-deliver")
    assert spec.runs() == (0, 1, 2, 3, 4, 5)
    for run in spec.runs():  # VRX's worlds: the correct bay shows the light's first colour
        world = spec.dock_world(run)
        correct = next(b for b in world.bays if b.correct)
        assert correct.colour == world.colours[0]
    assert spec.dock_world(0).dock == (-480.0, 190.0, 1.0)
    base = {"name": "s", "task": {"kind": "scan-dock-deliver", "docks": []}}
    with pytest.raises(UsvError, match="no docks given"):
        task_from_dict(base)
    dock = {"runs": [0], "light": {"x": 0.0, "y": 0.0, "z": 0.3, "colours": ["red", "green", "blue"]},
            "dock": {"x": 10.0, "y": 0.0, "yaw": 0.0}, "bays": ["red_circle", "blue_cross", "green_star"],
            "correct": 1}  # fmt: skip
    with pytest.raises(UsvError, match="shape one of"):
        task_from_dict({**base, "task": {"kind": "scan-dock-deliver", "docks": [dock]}})
    with pytest.raises(UsvError, match="correct bay's number"):
        task_from_dict({**base, "task": {"kind": "scan-dock-deliver", "docks": [
            {**dock, "bays": ["red_circle", "blue_cross", "green_triangle"], "correct": 4}]}})  # fmt: skip
    with pytest.raises(UsvError, match="has no dock"):
        task_from_dict(
            {
                "name": "s",
                "task": {
                    "kind": "wildlife",
                    "docks": [{**dock, "bays": ["red_circle", "blue_cross", "green_triangle"]}],
                },
            }
        )


def test_the_worlds_wind_and_waves():
    from usv_mujoco.tasks.scoring import competition_environment

    assert competition_environment("scan-dock-deliver", 0).wind is None
    two = competition_environment("scan-dock-deliver", 2)
    assert (two.wind.speed, two.waves.gain, two.waves.period, two.seed) == (8.0, 2.0, 2.0, 19)
    assert competition_environment("scan-dock-deliver", 4) == competition_environment("scan-dock-deliver", 1)


# -- a built-in run, rescored from its log
def vrx_scan_dock_score(log, world: DockWorld, reports, clock: TaskClock) -> float:
    """VRX's ScanDockScoringPlugin (with gz-sim's PerformerDetector) restated in plain Python over a log's rows
    (every step logged) and task.json's colour reports."""
    c, s = math.cos(world.dock[2]), math.sin(world.dock[2])

    def centre(x, y, z):
        return world.dock[0] + c * x - s * y, world.dock[1] + s * x + c * y, z

    zones = [[(centre(1.5, y, 0.25), (0.75, 2.0, 1.0)), (centre(-3.5, y, 0.25), (2.75, 0.75, 1.0))]
             for y in (3.0, 9.0, 15.0)]  # fmt: skip
    holes = [
        (centre(5.95, y + dy, 2.83), half, points)
        for y in (3.0, 9.0, 15.0)
        for dy, half, points in ((0.59, (0.25, 0.25, 0.25), 5.0), (-0.61, (0.125, 0.25, 0.125), 10.0))
    ]

    def touch(p, h, box):
        (cx, cy, cz), (hx, hy, hz) = box
        return abs(p[0] - cx) <= h + hx and abs(p[1] - cy) <= h + hy and abs(p[2] - cz) <= h + hz

    scored = [r["t"] for r in reports if r["outcome"] == "scored" and
              [x.lower() for x in r["colours"]] == list(world.colours)]  # fmt: skip
    colour_at = scored[0] if scored else math.inf
    correct = next(i for i, b in enumerate(world.bays) if b.correct)
    t_run, end = clock.initial + clock.ready, clock.end
    timers, inside, docked, entrance = [math.inf] * 3, [False] * 3, [False] * 3, [False] * 3
    in_hole = [False] * 6
    score, colour_done = math.nan, False
    rows = zip(*(log[k].tolist() for k in ("t", "x", "y", "z", "projectile_x", "projectile_y", "projectile_z")))
    for t, x, y, z, bx, by, bz in rows:
        if t == 0.0:
            continue
        running = t_run + 1e-9 < t <= end + 1e-9
        if t > end + 1e-9:
            break
        shot = 0.0
        if running:
            score = 0.0 if math.isnan(score) else score
            for b in range(3):
                now = touch((x, y, z), 1.0, zones[b][0])
                if now and not inside[b]:
                    timers[b] = t
                elif not now and inside[b]:
                    timers[b] = math.inf
                inside[b], entrance[b] = now, touch((x, y, z), 1.0, zones[b][1])
        for h, (box_c, half, points) in enumerate(holes):
            now = touch((bx, by, bz), 0.0285, (box_c, half))
            if now and not in_hole[h]:
                shot = points
            in_hole[h] = now
        if running and not colour_done and t > colour_at:
            score += 10.0
            colour_done = True
        for b in range(3):
            docked[b] = docked[b] or t - timers[b] >= 10.0 - 1e-9
            if docked[b] and entrance[b]:
                return score + 15.0 + (5.0 if b == correct else 0.0)  # finished: that step's shot is lost
        if running:
            score += shot
    return score


@pytest.fixture(scope="module")
def run0():
    from usv_mujoco.tasks.runner import run_task

    return run_task("scan-dock-deliver", run=0)


def test_the_built_in_solution_scores_practice_world_0_and_its_log_rescores(run0):
    d = run0.to_dict()
    assert d["score"] >= 25.0  # the bar: the colours and a dock at least
    assert d["colours_correct"] is True and d["docked_bay"] is not None and d["finished"]
    world = load_task("scan-dock-deliver").dock_world(0)
    rescored = vrx_scan_dock_score(run0.result, world, d["colour_reports"], run0.info.clock)
    assert rescored == pytest.approx(d["score"], abs=1e-9)
    assert d["collisions"] == int(run0.result["collisions"][-1])


@pytest.mark.skipif(not __import__("usv_mujoco.physics.kernel", fromlist=["HAVE_LOOP"]).HAVE_LOOP,
                    reason="needs the compiled loop")  # fmt: skip
def test_the_compiled_observer_scores_what_python_steps_score():
    from usv_mujoco.runs.prepare import prepare
    from usv_mujoco.tasks.scan_dock import ScanDockMonitor

    spec = load_task("scan-dock-deliver")
    world = DockWorld((-20.0, 0.0, 0.32), ("red", "green", "blue"), (-532.0 - 1.5, 162.0 - 3.0, 0.0), BAYS3)
    runs = []
    for compiled in (False, True):
        sim = prepare(spec.run_scenario(0)).simulation
        monitor = ScanDockMonitor(world, sim, TaskClock(initial=0.04, ready=0.04, running=300.0), 0.02)
        monitor.fire()
        advance(sim, monitor, 0.02)  # the shot, from inside bay 1 of a dock placed round the vessel
        probes = []
        for _ in range(60):
            if compiled:
                sim.advance(5, observers=(monitor.observer,))
            else:
                for _ in range(5):
                    sim.step()
                    monitor.observer.after_step(sim)
            probes.append(monitor.probe.copy())
        runs.append((np.array(probes), monitor.keeper.copy(), monitor.bays.copy()))
    (pa, ka, ba), (pb, kb, bb) = runs
    np.testing.assert_array_equal(pa, pb)
    np.testing.assert_array_equal(ka, kb)
    np.testing.assert_array_equal(ba, bb)
    assert ba[0, sk.B_INSIDE] == 1.0 and pa[-1, 5] != pa[0, 5]  # in a bay, the ball flying
