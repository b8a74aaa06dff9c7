"""Gymnasium environments: Gymnasium's own checker on every id, seeded determinism, the vector environment
equal bit for bit to single ones (autoreset included), returns that are −(the VRX score), and a controller
that beats random actions."""

from __future__ import annotations

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import usv_mujoco  # noqa: E402, F401 - registers the ids (gymnasium is imported)
from usv_mujoco.envs import ENV_IDS  # noqa: E402
from usv_mujoco.errors import UsvError  # noqa: E402

IDS = sorted(ENV_IDS)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasiums_checker_passes_unwrapped_and_through_make(env_id: str):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, episode_length=3.0)
    check_env(env.unwrapped, skip_render_check=True)
    with pytest.warns(UserWarning, match="different from the unwrapped"):  # its advice, not a failure
        check_env(env, skip_render_check=True)
    env.close()


def rollout(env, seed: int, steps: int, action_seed: int = 5):
    actions = np.random.default_rng(action_seed).uniform(-1, 1, (steps, *env.action_space.shape))
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append(np.r_[obs.astype(float), reward, info["score"]])
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_a_seed_gives_the_same_episode_and_another_seed_another(env_id: str):
    """In run 1 (gusty wind) the seed draws the start noise and the gusts."""
    env = gym.make(env_id, episode_length=4.0, run=1).unwrapped
    a, b, c = rollout(env, 3, 30), rollout(env, 3, 30), rollout(env, 4, 30)
    assert all(np.array_equal(x, y) for x, y in zip(a, b)) and len(a) == len(b)
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_steps_return_copies_and_float32_inside_the_bounds():
    env = gym.make("usv_mujoco/Wayfinding-v0", episode_length=2.0).unwrapped
    obs, info = env.reset(seed=1)
    kept = obs.copy()
    obs2, *_, info2 = env.step(np.ones(2, dtype=np.float32))
    assert np.array_equal(obs, kept) and obs2.dtype == np.float32 and obs2 in env.observation_space
    info2["commands"]["left"] = 99.0
    assert env.step(np.zeros(2))[4]["commands"]["left"] == 0.0  # the info is a copy too
    assert len(env.observation_names) == env.observation_space.shape[0]


def test_actions_map_to_each_thrusters_range_with_zero_as_no_thrust(convert_cached):
    env = gym.make("usv_mujoco/SpeedTracking-v0", model=str(convert_cached("vrx2").mjcf_path)).unwrapped
    env.reset(seed=0)
    info = env.step(np.array([1.0, -0.5]))[4]
    assert info["commands"] == {"left": pytest.approx(2353.53383667818), "right": pytest.approx(-500.0)}
    info = env.step(np.array([0.0, 7.0]))[4]  # out of the Box: clipped
    assert info["commands"]["left"] == 0.0 and info["commands"]["right"] == pytest.approx(2353.53383667818)
    from conftest import SHARED, VRX_ENTRY, VRX_LINES

    x_layout = gym.make("usv_mujoco/StationKeeping-v0", model=str(SHARED / "vrx_wamv" / VRX_LINES["vrx2"] / VRX_ENTRY),
                        xacro_args={"thruster_config": "X"}, episode_length=1.0)  # fmt: skip
    assert x_layout.action_space.shape == (4,)
    assert set(x_layout.unwrapped.batch.thruster_names) == {"left_rear", "right_rear", "left_front", "right_front"}


@pytest.mark.parametrize("env_id", ["usv_mujoco/StationKeeping-v0", "usv_mujoco/SpeedTracking-v0",
                                    "usv_mujoco/FollowPath-v0"])  # fmt: skip
def test_the_vector_environment_is_single_environments_bit_for_bit_through_autoresets(env_id: str):
    """Sub-environment i (seed 7 + i) equals a single environment with seed 7 + i: the same observations,
    rewards, flags, each time, across two autoresets (episodes of 1.5 s, 15 steps, run for 40 steps), and a
    later reset without a seed continues each one's generator as the single environment's does."""
    n, steps, length = 3, 40, 1.5
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", episode_length=length,
                       run=1)  # fmt: skip
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    actions = np.random.default_rng(2).uniform(-1, 1, (steps, n, 2))
    obs, first = vec.reset(seed=7)
    vec_log = [[obs[i]] for i in range(n)]
    singles = []
    for a in actions:
        obs, reward, terminated, truncated, _ = vec.step(a)
        for i in range(n):
            vec_log[i].append(np.r_[obs[i], reward[i], terminated[i], truncated[i]])
    for i in range(n):
        env = gym.make(env_id, episode_length=length, run=1).unwrapped
        obs, _ = env.reset(seed=7 + i)
        single = [obs]
        ended = False
        for a in actions[:, i]:
            if ended:  # next-step autoreset: the vector environment resets here, its action unused
                obs, _ = env.reset()
                single.append(np.r_[obs.astype(float), 0.0, False, False])
                ended = False
                continue
            obs, reward, terminated, truncated, _ = env.step(a)
            single.append(np.r_[obs.astype(float), reward, terminated, truncated])
            ended = terminated or truncated
        assert sum(row[-1] for row in single[1:]) == 2  # two episodes truncated within the 40 steps
        for k, (x, y) in enumerate(zip(vec_log[i], single)):
            assert np.array_equal(x, y), f"sub-environment {i} differs at step {k}"
        singles.append(env)
    again, info = vec.reset()  # unseeded: the start noise comes from where each generator stands
    for i, env in enumerate(singles):
        obs, single_info = env.reset()
        assert np.array_equal(again[i], obs) and info["x"][i] == single_info["x"], f"sub-environment {i}"
    assert info["x"][0] != first["x"][0]  # a new start, not the seeded one again
    vec.close()


def test_a_station_keeping_episode_returns_minus_the_vrx_score():
    """A whole task (its 300 s of running, where an episode starts by default): the sum of the rewards is
    −score, which is VRX's mean of d + 0.75^d e_ψ over the 75 000 running physics steps (recomputed here
    from a log of every physics step)."""
    from usv_mujoco.tasks.scoring import pose_error

    env = gym.make("usv_mujoco/StationKeeping-v0", run=3, control_period=0.2).unwrapped
    env.reset(seed=11)
    goal = env.batch.task.goals[0]
    errors, total, info = [], 0.0, {}
    action = np.array([0.15, 0.22])
    while True:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        errors.append(float(pose_error(info["x"], info["y"], info["yaw"], goal)))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["task_state"] == "running" and info["samples"] == 75000
    assert total == pytest.approx(-info["score"], rel=1e-12)
    # the score is the mean over physics steps; the control-step samples agree to their spacing
    assert info["score"] == pytest.approx(np.mean(errors), rel=0.02)


def test_wayfinding_returns_minus_the_mean_of_the_minima():
    env = gym.make("usv_mujoco/Wayfinding-v0", run=0, episode_length=40.0).unwrapped
    env.reset(seed=2)
    total = 0.0
    for _ in range(400):
        _, reward, terminated, truncated, info = env.step(np.array([0.6, 0.55]))
        total += reward
        if terminated or truncated:
            break
    assert truncated and len(info["minima"]) == 3
    assert total == pytest.approx(-np.mean(info["minima"]), rel=1e-12)
    assert info["score"] == pytest.approx(np.mean(info["minima"]), rel=1e-12)


def speed_policy(obs: np.ndarray) -> np.ndarray:
    """A proportional speed controller on the observation: both thrusters at k × (speed error)."""
    command = np.clip(0.25 + 0.8 * obs[4], -1.0, 1.0)
    return np.array([command, command], dtype=np.float32)


def episode_return(env, policy, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += reward
        if terminated or truncated:
            return total


def test_a_speed_controller_returns_more_than_random_actions():
    env = gym.make("usv_mujoco/SpeedTracking-v0").unwrapped
    rng = np.random.default_rng(0)
    controlled = episode_return(env, speed_policy, 1)
    random = [episode_return(env, lambda _obs: rng.uniform(-1, 1, 2), s) for s in range(3)]
    assert controlled > max(random) + 10.0  # at least 10 m less integrated speed error in the 60 s


def test_the_built_in_station_keeper_returns_more_than_random_actions():
    """The approach-and-hold of the tasks, as a policy from ``info``'s state: a higher return (a lower
    score so far) than random actions after 60 s (40 s of running)."""
    from usv_mujoco.controllers.autopilot import Autopilot, AutopilotGains
    from usv_mujoco.controllers.estimation import PlanarEstimate
    from usv_mujoco.controllers.speed import SpeedGains
    from usv_mujoco.controllers.station_keeping import ApproachAndHold

    env = gym.make("usv_mujoco/StationKeeping-v0", run=0, episode_length=60.0).unwrapped
    sim = env.batch.fleet.template
    gains = AutopilotGains(speed=SpeedGains(reference_time_constant=None))
    autopilot = Autopilot.from_params(sim.params, sim.com, gains)
    keeper = ApproachAndHold(autopilot, env.batch.task.goals[0])
    low, high = env.batch.command_low, env.batch.command_high

    def run(policy) -> float:
        env.reset(seed=4)
        info = env.batch.info(0)
        total = 0.0
        while True:
            _, reward, terminated, truncated, info = env.step(policy(info))
            total += reward
            if terminated or truncated:
                return total

    def built_in(info):
        e = PlanarEstimate(info["t"], info["x"], info["y"], info["yaw"], info["u"], info["v"], info["r"])
        commands = keeper.commands(e)
        c = np.array([commands[n] for n in env.batch.thruster_names])
        return np.where(c >= 0, c / high, -c / low)

    rng = np.random.default_rng(1)
    assert run(built_in) > run(lambda _info: rng.uniform(-1, 1, 2))


def test_bad_options_are_refused_with_the_field():
    with pytest.raises(UsvError, match="task must be one of"):
        gym.make("usv_mujoco/StationKeeping-v0", task="racing")
    with pytest.raises(UsvError, match="run must be a VRX 2023 run 0-5"):
        gym.make("usv_mujoco/Wayfinding-v0", run=9)
    with pytest.raises(UsvError, match="control_period must be"):
        gym.make("usv_mujoco/SpeedTracking-v0", control_period=-1)
    with pytest.raises(UsvError, match="start_noise"):
        gym.make("usv_mujoco/SpeedTracking-v0", start_noise=(1.0, math.nan))
    env = gym.make("usv_mujoco/SpeedTracking-v0").unwrapped
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2))


@pytest.mark.parametrize(("option", "message"), [
    ({"episode_length": 1e12}, "episode_length must be a number of seconds in (0, 86400]"),
    ({"control_period": 1e9}, "control_period must be a number of seconds in (0, 60]"),
    ({"head_error": "yes"}, "head_error must be True or False, got 'yes'"),
    ({"start_noise": (1e9, 0.1)}, "start_noise must be (radius in [0, 250] m"),
])  # fmt: skip
def test_options_have_bounds_and_types(option: dict, message: str):
    """A 1e12 s episode asked for its per-step arrays at once, a 1e9 s control period never returned, and
    "yes" was taken as True."""
    with pytest.raises(UsvError) as err:
        gym.make("usv_mujoco/StationKeeping-v0", **option)
    assert message in str(err.value)


@pytest.mark.parametrize(("action", "message"), [
    (0.5, "action must have shape (2,) (one value per thruster), got shape ()"),
    (None, "action must have shape (2,) (one value per thruster), got None"),
    ([0.1, 0.2, 0.3], "got shape (3,)"),
    ([[0.1, 0.2]], "got shape (1, 2)"),
    ([0.1, math.nan], "action of environment 0, thruster 1 is nan: actions must be finite"),
])  # fmt: skip
def test_a_wrong_action_is_refused_in_words_and_moves_nothing(action, message: str):
    env = gym.make("usv_mujoco/StationKeeping-v0").unwrapped
    env.reset(seed=0)
    before = env.batch.state.copy()
    with pytest.raises(UsvError) as err:
        env.step(action)
    assert message in str(err.value)
    assert np.array_equal(env.batch.state, before)


def test_one_nan_action_in_the_vector_environment_disturbs_no_vessel():
    """A NaN made MuJoCo reset the whole shared fleet (every hull back at (0, 0), every episode ended); now
    it is refused before any vessel moves, naming the environment, and the next good step goes on."""
    envs = gym.make_vec("usv_mujoco/StationKeeping-v0", num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=1)
    envs.step(np.full((3, 2), 0.3))
    before = envs.unwrapped.batch.state.copy()
    bad = np.full((3, 2), 0.3)
    bad[1, 0] = math.nan
    with pytest.raises(UsvError, match="action of environment 1, thruster 0 is nan"):
        envs.step(bad)
    assert np.array_equal(envs.unwrapped.batch.state, before)
    with pytest.raises(
        UsvError, match=r"actions must have shape \(3, 2\) \(environments, thrusters\), got shape \(2, 2\)"
    ):
        envs.step(np.zeros((2, 2)))
    _, _, terminated, truncated, _ = envs.step(np.full((3, 2), 0.3))
    assert not terminated.any() and not truncated.any()
    assert np.all(np.hypot(*envs.unwrapped.batch.state[:, :2].T) > 0.1)  # nobody teleported to the origin
    envs.close()


def test_rgb_array_frames_show_the_vessel():
    env = gym.make("usv_mujoco/StationKeeping-v0", render_mode="rgb_array", episode_length=2.0)
    env.reset(seed=0)
    try:
        frame = env.render()
    except UsvError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    assert frame.shape == (360, 480, 3) and frame.dtype == np.uint8
    fleet = env.unwrapped.batch.fleet
    qpos = fleet.qpos(0)
    qpos[2] -= 50.0  # the hull far under the water: the same view without it
    empty = env.render()
    qpos[2] += 50.0
    assert np.array_equal(env.render(), frame)
    centre = np.s_[120:240, 160:320]
    changed = np.any(np.abs(frame[centre].astype(int) - empty[centre].astype(int)) > 30, axis=2)
    assert changed.mean() > 0.05, changed.mean()  # a hull on the water, in the middle of the frame
    plain = gym.make("usv_mujoco/StationKeeping-v0", episode_length=2.0)
    plain.reset(seed=0)
    for _ in range(5):  # drawing a frame does not change the run
        env.render()
        assert np.array_equal(env.step(np.array([0.5, 0.3]))[0], plain.step(np.array([0.5, 0.3]))[0])
    env.close()


def test_sensor_observations_are_the_noisy_estimate_near_the_truth_and_vector_equals_single():
    """observation="sensors": the GPS/IMU estimate (VRX 2's noise) is not the true state but within a
    metre and a few degrees of it; the vector environment still equals single ones bit for bit."""
    options = {"observation": "sensors", "episode_length": 1.0, "run": 1}
    truth = gym.make("usv_mujoco/StationKeeping-v0", **{**options, "observation": "truth"}).unwrapped
    seen = gym.make("usv_mujoco/StationKeeping-v0", **options).unwrapped
    a, b = truth.reset(seed=5)[0], seen.reset(seed=5)[0]
    for _ in range(8):
        a = truth.step(np.array([0.4, 0.2]))[0]
        b = seen.step(np.array([0.4, 0.2]))[0]
    assert not np.array_equal(a, b)
    assert np.abs(a[:2] - b[:2]).max() < 1.0 and np.abs(a[2:4] - b[2:4]).max() < 0.1
    vec = gym.make_vec("usv_mujoco/StationKeeping-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       **options)  # fmt: skip
    obs, _ = vec.reset(seed=5)
    single = gym.make("usv_mujoco/StationKeeping-v0", **options).unwrapped
    first = single.reset(seed=5)[0]
    assert np.array_equal(obs[0], first)
    for k in range(14):  # through one autoreset (10 steps per episode)
        obs, *_ = vec.step(np.tile([0.4, 0.2], (2, 1)))
        expected = single.reset()[0] if k == 10 else single.step(np.array([0.4, 0.2]))[0]
        assert np.array_equal(obs[0], expected), k
    from gymnasium.utils.env_checker import check_env

    check_env(seen, skip_render_check=True)


@pytest.mark.parametrize("env_id", ["usv_mujoco/StationKeeping-v0", "usv_mujoco/Wayfinding-v0"])
def test_episodes_start_running_by_default_and_the_full_life_cycle_on_request(env_id: str):
    """By default the first step is scored (a negative reward: the goal is metres away); with
    start="initial" the 10 s initial and 10 s ready phases come first, rewarded 0, then running."""
    env = gym.make(env_id, run=0, control_period=1.0).unwrapped
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(2))
    assert info["task_state"] == "running" and reward < 0.0
    full = gym.make(env_id, run=0, control_period=1.0, start="initial").unwrapped
    full.reset(seed=0)
    steps = [full.step(np.zeros(2)) for _ in range(21)]
    assert [s[1] for s in steps[:20]] == [0.0] * 20 and steps[20][1] < 0.0
    assert [s[4]["task_state"] for s in steps[::10]] == ["initial", "ready", "running"]
    with pytest.raises(UsvError, match="start must be one of 'running', 'initial', got 'ready'"):
        gym.make(env_id, start="ready")
