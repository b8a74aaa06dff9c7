"""The Stable-Baselines3 adapter's protocol (usv_mujoco.envs.sb3), checked without SB3: same-step autoresets
over the vector environment's next-step ones, and sub-environment i equal to SB3's ``DummyVecEnv`` of single
environments seeded s + i."""

from __future__ import annotations

import sys

import gymnasium as gym
import numpy as np
import pytest

import usv_mujoco.envs  # noqa: F401 - registers the environments
from usv_mujoco.envs import sb3
from usv_mujoco.envs.sb3 import SameStepVecEnv, usv_vector_env
from usv_mujoco.envs.vector import UsvVectorEnv
from usv_mujoco.errors import UsvError

N, STEPS, LENGTH, SEED = 3, 12, 0.5, 5  # episodes of 5 control steps: two ends within the 12 steps


def dummy_vec_env_steps(env_id: str, actions: np.ndarray) -> list[tuple]:
    """What SB3's DummyVecEnv does with single environments (gymnasium.make, seeds SEED + i): per step the
    observations, rewards, dones and, for the finished ones, the terminal observation and the truncation flag;
    the observation of a finished one is its reset's."""
    envs = [gym.make(env_id, episode_length=LENGTH, run=1) for _ in range(N)]
    obs = np.stack([env.reset(seed=SEED + i)[0] for i, env in enumerate(envs)])
    out = [(obs, None, None, None)]
    for a in actions:
        rows, rewards, dones, ends = [], [], [], {}
        for i, env in enumerate(envs):
            o, r, terminated, truncated, _ = env.step(a[i])
            if terminated or truncated:
                ends[i] = (o, truncated and not terminated)
                o, _ = env.reset()
            rows.append(o)
            rewards.append(r)
            dones.append(terminated or truncated)
        out.append((np.stack(rows), np.array(rewards, dtype=np.float32), np.array(dones), ends))
    return out


@pytest.mark.parametrize("env_id", ["usv_mujoco/StationKeeping-v0", "usv_mujoco/SpeedTracking-v0",
                                    "usv_mujoco/FollowPath-v0"])  # fmt: skip
def test_the_adapter_is_dummy_vec_env_of_single_environments_through_episode_ends(env_id: str):
    """Observations, rewards, dones, terminal observations and TimeLimit.truncated bit for bit, two episode
    ends included; dtypes as DummyVecEnv's."""
    actions = np.random.default_rng(3).uniform(-1, 1, (STEPS, N, 2)).astype(np.float32)
    env = SameStepVecEnv(usv_vector_env(env_id, N, episode_length=LENGTH, run=1))
    env.seed(SEED)
    expected = dummy_vec_env_steps(env_id, actions)
    obs = env.reset()
    assert obs.dtype == np.float32 and np.array_equal(obs, expected[0][0])
    ends = 0
    for a, (want_obs, want_reward, want_done, want_ends) in zip(actions, expected[1:]):
        obs, reward, done, infos = env.step(a)
        assert obs.dtype == np.float32 and reward.dtype == np.float32 and done.dtype == bool
        assert np.array_equal(obs, want_obs) and np.array_equal(reward, want_reward)
        assert np.array_equal(done, want_done) and len(infos) == N
        for i, info in enumerate(infos):
            assert ("terminal_observation" in info) == (i in want_ends)
            if i in want_ends:
                terminal, cut = want_ends[i]
                assert np.array_equal(info["terminal_observation"], terminal)
                assert info["TimeLimit.truncated"] is cut is True
                ends += 1
            else:
                assert info["TimeLimit.truncated"] is False
    assert ends == 2 * N
    env.close()


def test_the_first_observation_after_an_end_is_the_vector_environments_next_step_reset():
    """The same-step restart starts the episode the vector environment's own next-step autoreset starts; the
    terminal observation is the one the vector environment returned at the end."""
    env_id = "usv_mujoco/StationKeeping-v0"
    actions = np.random.default_rng(4).uniform(-1, 1, (7, N, 2))
    adapter = SameStepVecEnv(usv_vector_env(env_id, N, episode_length=LENGTH, run=1))
    adapter.seed(SEED)
    adapter.reset()
    raw = UsvVectorEnv(N, **{**usv_mujoco.envs.ENV_IDS[env_id], "episode_length": LENGTH, "run": 1})
    raw.reset(seed=SEED)
    for a in actions[:5]:
        obs, _, done, infos = adapter.step(a)
        raw_obs, _, terminated, truncated, _ = raw.step(a)
    assert done.all() and np.array_equal(done, terminated | truncated)
    assert all(np.array_equal(info["terminal_observation"], raw_obs[i]) for i, info in enumerate(infos))
    raw_obs, reward, terminated, truncated, _ = raw.step(actions[5])  # the next-step autoreset: reward 0
    assert not reward.any() and not (terminated | truncated).any()
    assert np.array_equal(obs, raw_obs)
    assert adapter.reset_infos[0]["t"] == 0.0 and adapter.reset_infos[0]["score"] == 0.0
    _, _, done, infos = adapter.step(actions[6])  # no second reset on the step after: the new episode goes on
    assert not done.any() and all(info["t"] > 0.0 for info in infos)
    adapter.close()
    raw.close()


def test_seeds_attributes_and_methods_follow_sb3s_vec_env():
    env = SameStepVecEnv(usv_vector_env("usv_mujoco/SpeedTracking-v0", 2, start_noise=(5.0, 1.0)))
    assert env.seed(10) == [10, 11]

    def starts() -> list[float]:  # the start noise's poses (speed tracking observes no position)
        env.reset()
        return [info[k] for info in env.reset_infos for k in ("x", "y", "yaw")]

    first = starts()
    assert starts() != first  # the seeds are used once
    env.seed(10)
    assert starts() == first
    assert len(env.seed()) == 2  # None: a random base seed, still s + i
    with pytest.raises(UsvError, match="step_async"):
        env.step_wait()
    assert env.get_attr("render_mode") == [None, None] and env.get_attr("num_envs", 1) == [2]
    with pytest.raises(AttributeError):
        env.get_attr("no_such_attribute")
    env.set_attr("note", "shared")
    assert env.get_attr("note", [0, 1]) == ["shared", "shared"]
    with pytest.raises(UsvError, match="indices=None"):
        env.set_attr("note", "one", indices=0)
    with pytest.raises(UsvError, match="indices=None"):
        env.env_method("render", indices=[1])
    assert env.env_method("render") == [None, None] and env.get_images() == [None, None]
    assert env.env_is_wrapped(gym.Wrapper) == [False, False]
    assert env.observation_space == env.venv.single_observation_space
    assert env.action_space.shape == (2,)
    env.close()


def test_without_stable_baselines3_the_factory_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import stable_baselines3 raises ImportError
    sb3._vec_env_class.cache_clear()
    try:
        with pytest.raises(ImportError, match=r"pip install 'usv-mujoco\[rl\]'"):
            sb3.sb3_vec_env("usv_mujoco/SpeedTracking-v0", 2)
    finally:
        sb3._vec_env_class.cache_clear()
    with pytest.raises(UsvError, match="unknown environment"):
        usv_vector_env("usv_mujoco/Racing-v0", 2)
    with pytest.raises(UsvError, match="n_envs"):
        usv_vector_env("usv_mujoco/SpeedTracking-v0", 0)
