"""PPO from Stable-Baselines3 on a usv-mujoco environment, all sub-environments in one fleet (not run in CI).

    pip install 'usv-mujoco[rl]'        # or: pip install stable-baselines3 torch
    python examples/ppo_stable_baselines3.py [--env usv_mujoco/StationKeeping-v0] [--steps 200000] [--envs 16]

``sb3_vec_env`` (usv_mujoco.envs.sb3) is an SB3 ``VecEnv`` over the vector environment: the N vessels are
stepped together by one compiled call per physics step, instead of ``make_vec_env``'s N single environments
one after the other (13x the environment steps per second of ``DummyVecEnv`` at 16 environments of
StationKeeping-v0, 10x of SpeedTracking-v0, on a loaded 2-core machine: ``benchmarks/sb3_throughput.py``).
Sub-environment i, seeded s, follows exactly the single environment seeded s + i, finished episodes restarted
in the same step as SB3 expects.

Torch runs on one thread by default here: PPO's MlpPolicy is small, and torch's threads contend with the
simulation for the cores (PPO's learn was 3-17x faster with 1 thread than with torch's default 2 on a loaded
2-core machine; ``--torch-threads 0`` keeps torch's default).
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import usv_mujoco.envs  # noqa: F401 - registers the environments
from usv_mujoco.envs.sb3 import sb3_vec_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="usv_mujoco/SpeedTracking-v0")
    parser.add_argument("--steps", type=int, default=200_000, help="environment steps to train for")
    parser.add_argument("--envs", type=int, default=16, help="sub-environments (vessels of one fleet)")
    parser.add_argument("--torch-threads", type=int, default=1, help="torch's threads (0: torch's default)")
    parser.add_argument("--out", default="ppo_usv", help="where to save the policy")
    args = parser.parse_args()
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import VecMonitor
    except ImportError:
        raise SystemExit("this example needs stable-baselines3 and torch: pip install 'usv-mujoco[rl]'") from None
    if args.torch_threads > 0:
        torch.set_num_threads(args.torch_threads)
    envs = VecMonitor(sb3_vec_env(args.env, args.envs, seed=0))  # episode returns and lengths in the log
    model = PPO("MlpPolicy", envs, verbose=1, n_steps=256, batch_size=256, gamma=0.995, seed=0)
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
    envs.close()
    env = gym.make(args.env)
    obs, _ = env.reset(seed=123)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    print(f"{args.env}: return {total:.3f} (score so far {info['score']:.3f}); policy saved to {args.out}.zip")


if __name__ == "__main__":
    main()
