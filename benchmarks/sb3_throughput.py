"""Stable-Baselines3 throughput: the one-fleet adapter (usv_mujoco.envs.sb3) against SB3's own ``DummyVecEnv`` of
single environments (``gymnasium.make`` of the registered id), in the same run.

    pip install 'usv-mujoco[rl]'
    python benchmarks/sb3_throughput.py [--env usv_mujoco/StationKeeping-v0] [--envs 16] [--repeat 7] [--ppo] [--json]

Env stepping: both vector environments seeded alike, warmed up, then stepped ``--steps`` control steps with
the same uniform random actions, alternating ``--repeat`` times; the rates are environment steps per second
(sub-environments × control steps / wall time), medians, and the ratio adapter / DummyVecEnv is the median of
the per-repeat ratios. ``--ppo``: PPO's ``learn`` (rollouts of 64 steps per sub-environment, 4 epochs of
minibatches of 256, the MlpPolicy) on the adapter with torch on 1 thread and on its default
(``torch.get_num_threads()``), and on DummyVecEnv with 1 thread, as timesteps per second of ``learn``, each
warmed up once and repeated alternately.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import gymnasium as gym
import numpy as np

import usv_mujoco.envs  # noqa: F401 - registers the environments
from usv_mujoco.envs.sb3 import sb3_vec_env


def vec_envs(env_id: str, n: int, seed: int) -> dict:
    from stable_baselines3.common.vec_env import DummyVecEnv

    dummy = DummyVecEnv([lambda: gym.make(env_id) for _ in range(n)])
    dummy.seed(seed)
    return {"adapter": sb3_vec_env(env_id, n, seed=seed), "dummy_vec_env": dummy}


def steps_per_s(env, actions: np.ndarray) -> float:
    start = time.perf_counter()
    for a in actions:
        env.step(a)
    return actions.size / actions.shape[-1] / (time.perf_counter() - start)


def stepping(env_id: str, n: int, steps: int, repeat: int) -> dict:
    envs = vec_envs(env_id, n, seed=0)
    shape = (steps, n, *envs["adapter"].action_space.shape)
    actions = np.random.default_rng(0).uniform(-1, 1, shape).astype(np.float32)
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for name, env in envs.items():  # warm-up: the compiled kernel and the first allocations
        env.reset()
        steps_per_s(env, actions[: max(1, steps // 4)])
    for _ in range(repeat):
        for name, env in envs.items():
            rates[name].append(steps_per_s(env, actions))
    ratios = [a / d for a, d in zip(rates["adapter"], rates["dummy_vec_env"])]
    for env in envs.values():
        env.close()
    return {"env_steps_per_s": {name: statistics.median(r) for name, r in rates.items()},
            "ratio": statistics.median(ratios), "ratio_range": [min(ratios), max(ratios)]}  # fmt: skip


def ppo(env_id: str, n: int, repeat: int) -> dict:
    import torch
    from stable_baselines3 import PPO

    default_threads = torch.get_num_threads()
    one, many, dummy = "adapter_torch_1_thread", f"adapter_torch_default_{default_threads}_threads", \
        "dummy_vec_env_torch_1_thread"  # fmt: skip
    cases = {one: ("adapter", 1), many: ("adapter", default_threads), dummy: ("dummy_vec_env", 1)}
    envs = vec_envs(env_id, n, seed=0)
    n_steps = 64
    models = {case: PPO("MlpPolicy", envs[kind], n_steps=n_steps, batch_size=256, n_epochs=4, seed=0, verbose=0)
              for case, (kind, _) in cases.items()}  # fmt: skip
    rates: dict[str, list[float]] = {case: [] for case in cases}
    for rep in range(repeat + 1):  # the first round warms up
        for case, (_, threads) in cases.items():
            torch.set_num_threads(threads)
            start = time.perf_counter()
            models[case].learn(total_timesteps=2 * n * n_steps, reset_num_timesteps=rep == 0)
            if rep:
                rates[case].append(2 * n * n_steps / (time.perf_counter() - start))
    torch.set_num_threads(default_threads)
    for env in envs.values():
        env.close()
    med = {case: statistics.median(r) for case, r in rates.items()}
    return {"learn_timesteps_per_s": med, "torch_1_thread_over_default": med[one] / med[many],
            "adapter_over_dummy": med[one] / med[dummy]}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="usv_mujoco/StationKeeping-v0")
    parser.add_argument("--envs", type=int, default=16, help="sub-environments")
    parser.add_argument("--steps", type=int, default=200, help="control steps per repeat")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--ppo", action="store_true", help="also time PPO's learn (torch 1 thread vs default)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    out = {"env": args.env, "envs": args.envs, "stepping": stepping(args.env, args.envs, args.steps, args.repeat)}
    if args.ppo:
        out["ppo"] = ppo(args.env, args.envs, max(1, args.repeat // 2))
    if args.json:
        print(json.dumps(out, indent=2))
        return
    s = out["stepping"]
    print(f"{args.env}, {args.envs} environments, random actions, env steps/s (medians of {args.repeat}):")
    for name, rate in s["env_steps_per_s"].items():
        print(f"  {name:16s} {rate:10.0f}")
    print(f"  adapter / DummyVecEnv: {s['ratio']:.2f} (per repeat {s['ratio_range'][0]:.2f}-{s['ratio_range'][1]:.2f})")
    if args.ppo:
        p = out["ppo"]
        print("PPO learn, timesteps/s:")
        for case, rate in p["learn_timesteps_per_s"].items():
            print(f"  {case:32s} {rate:10.0f}")
        print(f"  torch 1 thread / default: {p['torch_1_thread_over_default']:.2f}; adapter / DummyVecEnv (1 thread): "
              f"{p['adapter_over_dummy']:.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
