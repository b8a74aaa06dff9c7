"""PPO from Stable-Baselines3 on a usv-mujoco environment (for users who have it; not run in CI).

    pip install stable-baselines3 torch
    python examples/ppo_stable_baselines3.py [--env usv_mujoco/StationKeeping-v0] [--steps 200000]

SB3 takes Gymnasium environments as they are; ``make_vec_env`` runs its own copies (use
``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`` with a VecEnv adapter if you want
the one-fleet vector environment instead).
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import usv_mujoco.envs  # noqa: F401 - registers the environments


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="usv_mujoco/SpeedTracking-v0")
    parser.add_argument("--steps", type=int, default=200_000, help="environment steps to train for")
    parser.add_argument("--envs", type=int, default=8, help="parallel copies")
    parser.add_argument("--out", default="ppo_usv", help="where to save the policy")
    args = parser.parse_args()
    try:
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env
    except ImportError:
        raise SystemExit("this example needs stable-baselines3: pip install stable-baselines3 torch") from None
    envs = make_vec_env(args.env, n_envs=args.envs, seed=0)
    model = PPO("MlpPolicy", envs, verbose=1, n_steps=256, batch_size=256, gamma=0.995)
    model.learn(total_timesteps=args.steps)
    model.save(args.out)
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
