"""VRX's follow-the-path score: every branch of NavigationScoringPlugin's rule on hand-made tracks (gates in
order, the chain bonus, a skipped gate lost for good, a gate crossed backwards, collisions), and the gate
geometry of VRX's course 0 (red on the starboard side: the course runs towards −x)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.tasks.kernels.path import AFTER, BEFORE, CROSSED, INVALID, OUTSIDE, gate_side, path_step
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING

CLOCK = np.array([10.0, 10.0, 300.0])


def gate_rows(pairs) -> np.ndarray:
    """(n, 6) gate rows of (left, right) marker positions, as the task builds them (VRX's Gate::Update)."""
    rows = []
    for left, right in pairs:
        left, right = np.asarray(left, float), np.asarray(right, float)
        v1 = (left - right) / np.linalg.norm(left - right)
        yaw = math.atan2(v1[0], -v1[1])  # z x v1 = (-v1_y, v1_x, 0)
        middle = (left + right) / 2
        rows.append([middle[0], middle[1], math.cos(yaw), math.sin(yaw), np.linalg.norm(left - right), 0.0])
    return np.array(rows)


#: three gates along +x at x = 10, 20, 30, 10 m wide, left markers at y = -5 (crossed towards +x)
GATES = gate_rows([((10.0, -5.0, 0.0), (10.0, 5.0, 0.2)), ((20.0, -5.0, 0.0), (20.0, 5.0, 0.2)),
                   ((30.0, -5.0, 0.0), (30.0, 5.0, 0.2))])  # fmt: skip


class Run:
    def __init__(self, gates=GATES) -> None:
        self.gates = gates
        self.state = np.zeros(len(gates))
        self.keeper = np.array([math.nan, -1.0, -1e9, 0.0, 0.0, 0.0])
        self.t = 20.0

    def to(self, x: float, y: float = 0.0, collisions: float | None = None) -> np.ndarray:
        if collisions is not None:
            self.keeper[5] = collisions
        self.t += 0.004
        probe = np.zeros(4)
        path_step(self.t, x, y, CLOCK, self.gates, self.state, 10.0, 1.0, 3.0, self.keeper, probe)
        return probe

    def along(self, xs, y: float = 0.0) -> np.ndarray:
        probe = None
        for x in xs:
            probe = self.to(x, y)
        return probe


def test_the_gate_frame_classifies_before_after_and_outside():
    g = GATES[0]
    assert gate_side(*g[:5], 9.0, 0.0) == BEFORE and gate_side(*g[:5], 10.0, 0.0) == AFTER
    assert gate_side(*g[:5], 11.0, 4.9) == AFTER and gate_side(*g[:5], 11.0, 5.2) == OUTSIDE
    assert g[4] == pytest.approx(math.sqrt(100.0 + 0.04))  # the width is the 3-D distance (z 0 and 0.2)


def test_three_gates_in_order_score_thirty_three_and_finish():
    run = Run()
    probe = run.along(np.arange(0.0, 35.0, 0.5))
    assert (probe[0], probe[1], probe[3]) == (FINISHED, 2.0, 33.0)  # 10 + (10 + 1) + (10 + 1) + 1
    assert list(run.state) == [CROSSED] * 3


def test_a_skipped_gate_is_lost_and_the_chain_bonus_needs_consecutive_gates():
    run = Run()
    run.along(np.arange(0.0, 15.0, 0.5))  # gate 0
    run.along(np.arange(15.0, 25.0, 0.5), y=8.0)  # around gate 1, outside it
    probe = run.along(np.arange(25.0, 35.0, 0.5))  # through gate 2
    assert probe[3] == 10.0 + 10.0 + 1.0  # gate 2: no chain bonus (gate 1 skipped), the final bonus
    assert probe[0] == FINISHED and run.state[1] != CROSSED  # never scored


def test_gates_after_the_first_wait_for_it_and_a_backwards_crossing_invalidates():
    run = Run()
    run.along(np.arange(15.0, 25.0, 0.5))  # through gate 1 before gate 0 (already past it: never crossed)
    assert run.keeper[0] == 0.0 and list(run.state) == [AFTER, OUTSIDE, OUTSIDE]
    run = Run()
    run.along(np.arange(0.0, 15.0, 0.5))  # gate 0
    run.along(np.arange(15.0, 22.5, 0.5), y=8.0)  # round gate 1 to its far side
    run.to(22.0, 0.0)  # into it from behind: AFTER
    probe = run.along(np.arange(22.0, 18.0, -0.5))  # and back through it: invalid
    assert run.state[1] == INVALID and run.keeper[2] == -1e9 and probe[3] == 10.0 and probe[0] == RUNNING
    assert run.keeper[1] == 1.0  # the last gate dealt with: gate 1 is never looked at again
    probe = run.along(np.arange(18.0, 35.0, 0.5))  # then through gate 2: no chain bonus; the last: finished
    assert probe[3] == 10.0 + 10.0 + 1.0 and probe[0] == FINISHED


def test_collisions_cost_three_each_never_below_zero_and_only_while_running():
    run = Run()
    assert math.isnan(run.to(0.0)[3]) is False  # running from the first call (t > 20 s)
    run.along(np.arange(0.0, 15.0, 0.5))
    assert run.to(15.0, collisions=2.0)[3] == 10.0 - 6.0
    assert run.to(15.5, collisions=2.0)[3] == 4.0  # counted once
    assert run.to(16.0, collisions=4.0)[3] == 0.0  # max(0, 4 - 6)
    early = Run()
    early.t = 5.0
    probe = early.to(0.0, collisions=3.0)  # before running: nothing changes
    assert math.isnan(probe[3]) and early.keeper[3] == 0.0
    early.t = 20.0
    assert early.to(0.0)[3] == 0.0  # the first running step deducts them from 0


def test_vrx_course_0_is_run_towards_minus_x_with_red_to_starboard():
    """Course 0 in its local frame: red (0, 0) with white (0, -20), then (-30, *), (-60, *): u = -x."""
    gates = gate_rows([((0.0, 0.0, 0.0), (0.0, -20.0, 0.2)), ((-30.0, 0.0, 0.0), (-30.0, -20.0, 0.2)),
                       ((-60.0, 0.0, 0.0), (-60.0, -20.0, 0.2))])  # fmt: skip
    assert gates[0, 2] == pytest.approx(-1.0) and abs(gates[0, 3]) < 1e-12
    run = Run(gates)
    probe = run.along(np.arange(10.0, -70.0, -0.5), y=-10.0)
    assert probe[3] == 33.0
    heading_yaw = math.pi  # travelling -x, red (y = 0) is on the right: starboard
    right = (math.cos(heading_yaw - math.pi / 2), math.sin(heading_yaw - math.pi / 2))
    assert right[1] > 0.99  # starboard points +y, where the red markers are


def test_the_last_gate_crossed_backwards_ends_the_task_without_its_points():
    run = Run(GATES[:2])
    run.along(np.arange(0.0, 15.0, 0.5))
    run.along(np.arange(15.0, 22.5, 0.5), y=8.0)
    run.to(22.0, 0.0)
    probe = run.along(np.arange(22.0, 18.0, -0.5))
    assert (probe[0], probe[3]) == (FINISHED, 10.0)
    assert run.to(0.0, collisions=5.0)[3] == 10.0  # finished: nothing changes the score any more


def test_a_yawed_gate_its_edge_and_leaving_a_gate_sideways():
    diagonal = gate_rows([((0.0, 0.0, 0.0), (10.0, 10.0, 0.0))])  # crossed towards (1, -1)/sqrt(2)
    g = diagonal[0]
    assert g[2] == pytest.approx(math.sqrt(0.5)) and g[3] == pytest.approx(-math.sqrt(0.5))
    assert gate_side(*g[:5], 6.0, 4.0) == AFTER and gate_side(*g[:5], 4.0, 6.0) == BEFORE
    assert gate_side(*g[:5], 12.0, 10.0) == OUTSIDE  # beyond the right marker
    square = gate_rows([((0.0, -5.0, 0.0), (0.0, 5.0, 0.0))])[0]  # 10 m wide, crossed towards +x
    assert gate_side(*square[:5], 1.0, 5.0) == AFTER and gate_side(*square[:5], -1.0, -5.0) == BEFORE  # the edge
    assert gate_side(*square[:5], 1.0, 5.0 + 1e-9) == OUTSIDE
    run = Run()
    run.along(np.arange(0.0, 15.0, 0.5))  # gate 0
    run.along(np.arange(15.0, 22.5, 0.5), y=8.0)
    run.to(22.0, 0.0)  # into gate 1 from behind
    run.to(22.0, 8.0)  # out sideways: no crossing either way
    assert run.state[1] == OUTSIDE
    run.along(np.arange(22.0, 15.0, -0.5), y=8.0)
    probe = run.along(np.arange(15.0, 25.0, 0.5))  # then through it the right way: crossed, chain bonus
    assert run.state[1] == CROSSED and probe[3] == 10.0 + 11.0


def vrx_rule(t, x, y, gate_rows_, collisions_at, clock, points=10.0, bonus=1.0, penalty=3.0) -> float:
    """VRX's NavigationScoringPlugin re-stated in plain Python, independently of the compiled law: the score of
    a logged track (one row per physics step) with collisions counted at the times ``collisions_at``."""
    n = len(gate_rows_)
    state = ["outside"] * n
    last, last_good, penalised, score, done = -1, -(10**9), 0, 0.0, False
    for ti, xi, yi in zip(t, x, y):
        if done or not (clock.start + 1e-9 < ti <= clock.end + 1e-9):
            continue
        count = sum(1 for c in collisions_at if c <= ti - 1e-9)
        if count > penalised:
            score = max(0.0, score - (count - penalised) * penalty)
            penalised = count
        for i in range(last + 1, n):
            mx, my, c, s, w, _ = gate_rows_[i]
            along, across = c * (xi - mx) + s * (yi - my), -s * (xi - mx) + c * (yi - my)
            side = "outside" if abs(across) > w / 2 else ("after" if along >= 0 else "before")
            if i and state[0] != "crossed":
                break
            if state[i] in ("crossed", "invalid"):
                continue
            if side == "after" and state[i] == "before":
                state[i] = "crossed"
                score += points + (bonus if i and i == last_good + 1 else 0.0)
                last = last_good = i
                if i == n - 1:
                    score, done = score + bonus, True
                break
            if i and side == "before" and state[i] == "after":
                state[i], last_good, last = "invalid", -(10**9), i
                done = i == n - 1
                break
            state[i] = side
    return score


@pytest.fixture(scope="module")
def course0(tmp_path_factory):
    from usv_mujoco.tasks.runner import run_task

    log = tmp_path_factory.mktemp("fp0") / "log.csv"
    return run_task("follow-path", run=0, log_path=log), log


def test_the_built_in_solution_runs_practice_course_0_through_every_gate(course0):
    outcome, _ = course0
    assert outcome.score >= 30.0 and outcome.gates == 3 and outcome.finish_time is not None
    report = outcome.to_dict()
    assert report["gates_crossed"] == 3 and report["collisions"] == 0
    assert outcome.info.goals == () and not hasattr(outcome.info, "course")  # only the lidar tells it
    assert any(s.kind == "lidar" for s in outcome.info.sensors)


def test_the_score_recomputed_from_log_csv_with_vrxs_rule_is_the_reported_one(course0):
    outcome, path = course0
    log = np.genfromtxt(path, delimiter=",", names=True)
    score = vrx_rule(log["t"], log["x"], log["y"], outcome.course.gate_rows(), outcome.collisions,
                     outcome.info.clock)  # fmt: skip
    assert outcome.score == pytest.approx(score, abs=1e-9)
    assert log["score"][-1] == outcome.score and log["gate"][-1] == 2.0
    assert log["task_state"][-1] == FINISHED and log["task_state"][1] == 0.0  # finished only at the end


def test_collisions_are_counted_at_five_hertz_at_most_once_in_three_seconds():
    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.world.contacts import COLLISION_BUFFER, CollisionCounter, hull_geoms
    from usv_mujoco.world.objects import ObjectKind, Shape, WorldObject
    from usv_mujoco.world.scene import with_objects

    pier = ObjectKind("pier", (Shape("box", (1.0, 4.0, 1.0)),), (0.5, 0.5, 0.5, 1.0), 1000.0)
    vessel = with_objects(load_vessel("wamv"), [WorldObject(pier, "pier", (6.0, 0.0, 0.0))])
    sim = Simulation(vessel)
    watched = [sim.model.geom(g).name for g in hull_geoms(sim.model, sim.body)]
    assert len(watched) == 7 and all(n.startswith("base_link_collision_") for n in watched)  # VRX's 7, not the
    # batteries' and engines' boxes the converter merged into the hull body
    out = np.zeros(6)
    counter = CollisionCounter(sim, out, 5)
    for _ in range(int(12.0 / sim.dt)):  # full ahead into a pier 6 m ahead, pressed against it
        sim.step({"left": 1.0, "right": 1.0})
        counter.after_step(sim)
    times = np.array(counter.times)
    assert counter.count >= 2 and out[5] == counter.count
    assert np.all(np.diff(times) > COLLISION_BUFFER + 0.1)  # 3 s to the step is not more than 3 s: the next tick
    assert np.all(np.diff(times) < COLLISION_BUFFER + 0.2 + 1e-9)
    assert np.allclose(np.round(times / 0.2) * 0.2, times, atol=1e-9)  # at the sensor's 5 Hz updates
    open_water = Simulation(load_vessel("wamv"))
    clear = CollisionCounter(open_water)
    for _ in range(500):  # nothing to touch: the hull's own geoms and the water are no contacts
        open_water.step({"left": 1.0, "right": 1.0})
        clear.after_step(open_water)
    assert clear.count == 0


def test_course_tables_are_checked_in_words():
    from usv_mujoco.errors import UsvError
    from usv_mujoco.tasks.task import load_task, task_from_dict

    spec = load_task("follow-path")
    assert spec.runs() == (0, 1, 2, 3) and len(spec.course(2).gates) == 9
    assert spec.course(3).obstacles == ((-40, -10),)
    base = {"task": {"kind": "follow-path", "courses": [{"runs": [0], "pose": [0, 0, 0],
                                                          "gates": [{"red": [0, 0], "other": [0, -20]}]}]}}  # fmt: skip
    assert task_from_dict(base).course(0).gate_rows()[0, 4] == pytest.approx(math.sqrt(400.04))
    bad = [({"courses": []}, "no courses given"),
           ({"courses": [{"runs": [0], "pose": [0, 0], "gates": []}]}, r"pose must be \[x, y, yaw_rad\]"),
           ({"courses": [{"runs": [0], "pose": [0, 0, 0], "gates": [{"red": [0, 0]}]}]}, "a course gate is"),
           ({"pingers": [{"runs": [0], "position": [0, 0, 0]}]}, "courses, not goals or pingers"),
           ({"courses": [{**base["task"]["courses"][0], "obstacles": 5}]}, "obstacles must be a list"),
           ({"courses": [{**base["task"]["courses"][0], "pose": [True, 0, 0]}]}, "pose must be"),
           ({"courses": [{**base["task"]["courses"][0], "pose": [math.nan, 0, 0]}]}, "pose must be"),
           ({"courses": [{**base["task"]["courses"][0], "gates": [{"red": [0, 0], "other": [0, 0.5]}]}]},
            "at least 1.0 m apart")]  # fmt: skip
    for change, message in bad:
        with pytest.raises(UsvError, match=message):
            task_from_dict({"task": {**base["task"], **change}})
    acoustic = {"task": {"kind": "acoustic-perception", "pingers": [{"runs": [0], "position": [0, 0, -2]}],
                         "courses": base["task"]["courses"]}}  # fmt: skip
    with pytest.raises(UsvError, match="acoustic-perception has no courses"):
        task_from_dict(acoustic)


def test_the_small_scans_clustering_is_the_graphs_connected_components():
    """A scan's few points are clustered by their pairwise distances; the groups, numbered by their first point,
    are the connected components of the k-d tree's pairs within the radius (what larger sets use)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from usv_mujoco.controllers.solutions.gate_runner import PAIRWISE, cluster_labels

    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(1, PAIRWISE + 1))
        points = rng.uniform(0.0, rng.uniform(2.0, 60.0), (n, 2))
        pairs = cKDTree(points).query_pairs(1.0, output_type="ndarray")
        links = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        count, labels = connected_components(links, directed=False)
        got = cluster_labels(points, 1.0)
        assert got[0] == count and np.array_equal(got[1], labels)
    chain = np.column_stack([np.arange(50) * 0.9, np.zeros(50)])[::-1]  # linked end to end, listed backwards
    assert cluster_labels(chain, 1.0)[0] == 1 and cluster_labels(np.zeros((0, 2)))[0] == 0
