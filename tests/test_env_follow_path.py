"""The follow-the-path environment: its lidar sectors against the buoys' geometry, its return against VRX's rule
recomputed from every physics step's pose, the compiled loop against Python steps, and a hull that hits a buoy:
stopped by it, the collision counted and its penalty paid."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usv_mujoco.envs  # noqa: E402, F401 - registers the ids
from usv_mujoco.errors import UsvError  # noqa: E402

ENV_ID = "usv_mujoco/FollowPath-v0"


def test_lidar_sectors_are_the_nearest_horizontal_hit_of_each_sector():
    from usv_mujoco.envs.path_kernel import lidar_sectors

    ranges = np.full((2, 6), math.inf)
    ranges[0, 1], ranges[1, 1], ranges[1, 4], ranges[0, 5] = 10.0, 9.0, 200.0, 3.0
    cos_elevation = np.array([1.0, 0.5])
    out = np.zeros(3)
    lidar_sectors(ranges, cos_elevation, np.array([0, 0, 1, 1, 2, 2]), 130.0, out)
    # sector 0: min(10 · 1, 9 · 0.5); sector 1: nothing; sector 2: min(200 · 0.5 → 100, 3 · 1)
    assert out.tolist() == [4.5, 130.0, 3.0]


@pytest.mark.parametrize(("period", "dt"), [(0.2, 0.004), (0.1, 0.004), (0.1, 0.003), (0.25, 0.01)])
def test_a_vessels_sensor_ticks_are_the_step_loops_ticks(period: float, dt: float):
    """tick_due on a vessel's own clock (0 + dt + dt ...) is due on exactly the steps where the step loop's
    Ticks (usv_mujoco.sim_time) is due: the first step at or after each tick, within TIME_SLACK."""
    from usv_mujoco.envs.path_kernel import tick_due
    from usv_mujoco.sim_time import Ticks

    ticks, next_times = Ticks(0.0, period), np.array([5.0, period])  # vessel 1's; vessel 0's is never due
    t, loop, vessel = 0.0, [], []
    for _ in range(int(3.0 / dt)):
        t += dt
        loop.append(ticks.due(t))
        vessel.append(tick_due(next_times, 1, t, period))
    assert vessel == loop and sum(loop) == round(3.0 / period)  # one per period, none lost to rounding
    assert next_times[0] == 5.0


def test_the_lidar_sectors_see_each_buoy_at_its_surfaces_distance():
    """At the start of course 0: no sector reads nearer than the surface of the nearest buoy that reaches into
    it (less 3σ of noise; sectors no buoy reaches read the maximum range), and the sector of each buoy within
    25 m (where the 2° beams cannot pass over or under a 1.15 m marker) reads its surface's distance."""
    env = gym.make(ENV_ID, start_noise=(0.0, 0.0)).unwrapped
    obs, _ = env.reset(seed=0)
    path, fleet = env.batch.path, env.batch.fleet
    origin, axes = path.lidar.origin_and_axes(fleet.qpos(0))
    bounds = path.sector_bounds()
    sectors = obs[4 : 4 + len(bounds)]
    assert np.array_equal(sectors, path.sectors[0].astype(np.float32))
    nearest = np.full(len(bounds), 130.0)
    near = 0
    for o in env.batch.task.scenario.objects:
        radius = 0.15 if o.kind.startswith("mb_marker") else 0.25
        local = axes.T @ (np.array(o.position) - origin)  # in the lidar's frame
        d = math.hypot(local[0], local[1])
        bearing, half = math.atan2(local[1], local[0]), math.asin(radius / d)
        reached = (bounds[:, 1] >= bearing - half) & (bounds[:, 0] <= bearing + half)
        nearest[reached] = np.minimum(nearest[reached], d - radius)
        if d < 25.0:
            k = int(np.searchsorted(bounds[:, 1], bearing, side="right"))
            assert sectors[k] == pytest.approx(d - radius, abs=0.06), o.name  # a cylinder's nearest ray, 0.19° apart
            near += 1
    assert near >= 2
    assert np.all(sectors >= nearest - 0.03)
    assert np.all(sectors[nearest == 130.0] == 130.0)


def test_the_observation_holds_the_next_gate_in_body_axes_and_its_heading_error():
    """At the start, in the truth: the first gate's centre seen from the vessel in body axes (x ahead, y to
    port) and the sine and cosine of its crossing yaw less the vessel's yaw, then u, v, r at rest."""
    env = gym.make(ENV_ID, start_noise=(3.0, 0.5)).unwrapped
    obs, info = env.reset(seed=7)
    gx, gy, c, s = env.batch.task.course.gate_rows()[0, :4]
    yaw, dx, dy = info["yaw"], gx - info["x"], gy - info["y"]
    expected = [math.cos(yaw) * dx + math.sin(yaw) * dy, -math.sin(yaw) * dx + math.cos(yaw) * dy,
                math.sin(math.atan2(s, c) - yaw), math.cos(math.atan2(s, c) - yaw)]  # fmt: skip
    np.testing.assert_allclose(obs[:4], expected, atol=1e-5)
    assert abs(expected[2]) > 0.3 and abs(expected[3]) > 0.3  # both terms are tested, not a zero
    names = env.observation_names
    assert names[-5:] == ("u", "v", "r", "running", "time_fraction") and np.all(obs[-5:-2] == 0.0)


def seek_gate(obs: np.ndarray) -> np.ndarray:
    """Full ahead, turning towards the next gate's centre (the observation's first two entries)."""
    bearing = math.atan2(obs[1], obs[0])
    return np.clip([0.6 - 0.8 * bearing, 0.6 + 0.8 * bearing], -1.0, 1.0)


def run_course(monkeypatch=None):
    """Course 0 run by :func:`seek_gate` to its end: (observations and rewards per step, infos, every physics
    step's (t, x, y) when stepped in Python: ``monkeypatch`` given)."""
    from usv_mujoco.envs.core import EpisodeBatch

    track: list[tuple[float, float, float]] = []
    if monkeypatch is not None:
        monkeypatch.setattr(EpisodeBatch, "compiled", property(lambda self: None))
        after = EpisodeBatch.after_step

        def recording(self, sim):
            after(self, sim)
            track.append((float(self.fleet.state.clock[0]), *map(float, self.fleet.qpos(0)[:2])))

        monkeypatch.setattr(EpisodeBatch, "after_step", recording)
    env = gym.make(ENV_ID).unwrapped
    obs, info = env.reset(seed=1)
    rows, infos = [], []
    for _ in range(2000):
        obs, reward, terminated, truncated, info = env.step(seek_gate(obs))
        rows.append(np.r_[obs.astype(float), reward])
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(rows), infos, np.array(track), env


def test_a_course_run_returns_the_vrx_score_recomputed_from_every_physics_steps_pose(monkeypatch):
    from test_follow_path import vrx_rule

    stepped, infos, track, env = run_course(monkeypatch)
    final = infos[-1]
    assert final["gates_crossed"] == 3 and final["collisions"] == 0 and final["gate"] == 2
    score = vrx_rule(track[:, 0], track[:, 1], track[:, 2], env.batch.task.course.gate_rows(), [],
                     env.batch.task.clock)  # fmt: skip
    assert score == 33.0 and final["score"] == score
    assert stepped[:, -1].sum() == pytest.approx(score, abs=1e-9)  # the return is the score
    assert sorted(set(stepped[:, -1])) == [0.0, 10.0, 11.0, 12.0]  # +10, +10 +1 chained, +10 +1 +1 last
    assert len(track) == round(final["t"] / env.batch.dt)  # every physics step recorded
    assert final["t"] < 300.0  # terminated by the last gate, long before the task's time ran out
    assert stepped[-1, :4].tolist() == [0.0, 0.0, 0.0, 1.0]  # no gate left to observe
    monkeypatch.undo()
    compiled, _, _, _ = run_course()
    np.testing.assert_array_equal(compiled, stepped)  # the compiled loop scores as the Python steps do


def test_a_hull_that_rams_a_buoy_is_stopped_and_pays_the_collision():
    """Through gate 0 (+10), then full ahead at gate 1's red marker: the contact sensor counts the collisions
    and each costs 3 points, paid on the step after it is counted (as in a task run)."""
    env = gym.make(ENV_ID, start_noise=(0.0, 0.0)).unwrapped
    obs, info = env.reset(seed=0)
    red_1 = env.batch.task.course.markers()[1][0]
    rewards, counted = [], []
    for _ in range(1500):
        if info["gates_crossed"] == 0:
            action = seek_gate(obs)
        else:
            bearing = math.atan2(red_1[1] - info["y"], red_1[0] - info["x"]) - info["yaw"]
            bearing = math.atan2(math.sin(bearing), math.cos(bearing))
            action = np.clip([0.8 - 1.5 * bearing, 0.8 + 1.5 * bearing], -1.0, 1.0)
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(reward)
        if info["collisions"] > len(counted):
            counted.append(info["last_collision_t"])
        if info["collisions"] >= 3 or terminated or truncated:
            break
    obs, reward, *_, info = env.step(np.zeros(2))  # the step after the count pays it
    rewards.append(reward)
    assert info["collisions"] == 3 and 10.0 in rewards and rewards.count(-3.0) == 3
    gained = sum(r for r in rewards if r > 0)
    assert info["score"] == gained - 9.0 == pytest.approx(sum(rewards), abs=1e-9)
    times = np.array(counted)  # at the sensor's 5 Hz updates, more than 3 s apart: pressed against the marker
    assert np.allclose(np.round(times / 0.2) * 0.2, times, atol=1e-9)  # for a while, the next update past 3 s
    assert np.all(np.diff(times) > 3.0 + 0.1) and np.any(np.diff(times) < 3.0 + 0.2 + 1e-9)


def test_a_fleets_scenery_stops_the_hull_that_hits_it_and_no_other():
    """A pier 6 m ahead of vessel 0 of a fleet of three, full ahead for 8 s: vessel 0 is held by it, its contact
    sensors read contacts, while vessel 1 (15 m to the side) runs free, as vessel 0 does without the pier; vessel 2
    sits on vessel 0's spot from the start and goes through it (hulls never touch): it is held as vessel 0 is."""
    import functools

    from usv_mujoco.description.load import load_vessel
    from usv_mujoco.envs.path_episodes import watched_geoms
    from usv_mujoco.physics.fleet import Fleet
    from usv_mujoco.world.objects import ObjectKind, Shape, WorldObject
    from usv_mujoco.world.scene import add_objects

    vessel = load_vessel("wamv")
    pier = ObjectKind("pier", (Shape("box", (1.0, 4.0, 1.0)),), (0.5, 0.5, 0.5, 1.0), 1000.0)
    scenery = functools.partial(add_objects, objects=(WorldObject(pier, "pier", (6.0, 0.0, 0.0)),))

    def run(**options) -> tuple[Fleet, np.ndarray]:
        fleet = Fleet(3, vessel, spacing=15.0, threads=1, **options)
        fleet.reset_vessel(2, (-fleet.origins[2, 0], -fleet.origins[2, 1], 0.0))  # on vessel 0's spot
        fleet.set_all_commands(np.ones((3, 2)))
        touched = np.zeros(3)
        for _ in range(40):
            fleet.advance(50)
            for g in fleet.groups:
                touched[g.start : g.stop] += g.data.sensordata[g.touch].sum(axis=1) > 0
        return fleet, touched

    held, touched = run(scenery=scenery, watched=watched_geoms(vessel))
    free, _ = run()
    x_held, x_free = held.planar_states()[:, 0], free.planar_states()[:, 0]
    assert x_free[0] > 12.0 and x_held[0] < 6.0 - 1.0  # the pier's face is at x = 5 m; the bow stops before it
    assert x_held[1] == x_free[1] and touched[1] == 0  # the pier is 15 m from vessel 1's track
    assert touched[0] > 10 and touched[2] > 10 and abs(x_held[2] - x_held[0]) < 0.5
    with pytest.raises(UsvError, match="only with scenery"):
        Fleet(1, vessel, watched=("base_link_collision_0",))


def test_each_vessel_of_a_vector_environment_is_scored_on_its_own():
    """Three vessels in one fleet, the middle one runs the course, the others idle at the start: its score is
    the single environment's (same seed, same actions), theirs stay 0, and the flags and infos are per vessel."""
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    single = gym.make(ENV_ID).unwrapped
    obs, _ = vec.reset(seed=4)
    one, _ = single.reset(seed=5)
    done = False
    for _ in range(2000):
        action = seek_gate(obs[1])
        obs, reward, terminated, truncated, info = vec.step(np.stack([np.zeros(2), action, np.zeros(2)]))
        one, r, one_done, _, one_info = single.step(action)
        assert reward[1] == r and np.array_equal(obs[1], one)
        if terminated[1]:
            done = True
            break
    assert done and one_done and one_info["score"] == 33.0
    assert info["score"].tolist() == [0.0, 33.0, 0.0] and info["gates_crossed"].tolist() == [0, 3, 0]
    assert info["gate"].tolist() == [-1, 2, -1] and not terminated[[0, 2]].any()
    vec.close()


def test_the_hulls_of_a_vector_environment_pass_through_each_other_but_not_through_buoys():
    from usv_mujoco.physics.fleet import HULL_CONTACT

    vec = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    model = vec.unwrapped.batch.fleet.groups[0].model
    hull = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    buoys = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0 and model.body(model.geom_bodyid[g])
             .name.startswith("object_")]  # fmt: skip
    hull = sorted(set(hull) - set(buoys))
    assert {int(model.geom_contype[g]) for g in hull} == {HULL_CONTACT} and not model.geom_conaffinity[hull].any()
    assert not model.geom_contype[buoys].any() and {int(model.geom_conaffinity[g]) for g in buoys} == {HULL_CONTACT}
    vec.close()


@pytest.mark.parametrize(("option", "message"), [({"lidar_sectors": 0}, "lidar_sectors must be an integer"),
                                                 ({"lidar_sectors": 2.5}, "lidar_sectors must be an integer"),
                                                 ({"lidar_samples": True}, "lidar_samples must be an integer"),
                                                 ({"run": 5}, "no course for run 5")])  # fmt: skip
def test_bad_follow_path_options_are_refused_in_words(option, message):
    with pytest.raises(UsvError, match=message):
        gym.make(ENV_ID, **option)


def test_fewer_lidar_samples_give_a_coarser_fan_and_the_same_sectors_layout():
    env = gym.make(ENV_ID, lidar_samples=361, lidar_sectors=8).unwrapped
    assert env.batch.path.lidar.directions.shape == (16 * 361, 3)
    assert env.observation_names[4:12] == tuple(f"lidar_sector_{k:02d}" for k in range(8))
    assert env.observation_space.high[4] == 130.0


def test_a_frame_shows_the_course_buoys_where_they_are():
    """rgb_array, 6 s towards gate 0: its red marker (to starboard, VRX's rule) is drawn right of the hull; the
    same view drawn without the objects has no red."""
    from usv_mujoco.plots.offscreen import FrameRenderer

    env = gym.make(ENV_ID, render_mode="rgb_array", start_noise=(0.0, 0.0))
    obs, _ = env.reset(seed=0)
    for _ in range(60):
        obs, *_ = env.step(seek_gate(obs))
    try:
        frame = env.render().astype(int)
    except UsvError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")

    def red(f):
        return (f[..., 0] > 150) & (f[..., 1] < 70) & (f[..., 2] < 70)

    assert red(frame)[:, 300:].sum() >= 10 and red(frame)[:, :180].sum() == 0
    bare = FrameRenderer(env.unwrapped.batch.fleet)
    assert not red(bare.frame(0).astype(int)).any()
    bare.close()
    env.close()
