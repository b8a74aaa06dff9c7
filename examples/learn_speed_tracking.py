"""Learn a speed controller from rewards alone: cross-entropy search over a linear policy, no deep learning.

    python examples/learn_speed_tracking.py [--iterations 12] [--population 24] [--out learning.png]

The policy maps the observation of ``usv_mujoco/SpeedTracking-v0`` (u, v, r, setpoint, speed error,
time fraction) linearly to the two thruster actions, a = clip(W o + b, -1, 1): 14 numbers. Each
iteration draws a population of them from a Gaussian, runs them all at once in one vectorised
environment (one fleet, one candidate per vessel, the same seed for all so they are compared on the
same gusts), keeps the best quarter and refits the Gaussian to it. The plot shows the return
(−∫|u − u_setpoint| dt [m]) of the mean and of the best candidate per iteration, against random actions.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import usv_mujoco.envs  # noqa: F401 - registers the environments

ENV_ID = "usv_mujoco/SpeedTracking-v0"


def evaluate(env, weights: np.ndarray, seed: int) -> np.ndarray:
    """Return of one episode per candidate (rows of ``weights``: W (2 x 6) and b (2) flattened)."""
    n = weights.shape[0]
    w, b = weights[:, :12].reshape(n, 2, 6), weights[:, 12:]
    obs, _ = env.reset(seed=[seed] * n)
    total, alive = np.zeros(n), np.ones(n, dtype=bool)
    while alive.any():
        actions = np.clip(np.einsum("kij,kj->ki", w, obs) + b, -1.0, 1.0)
        obs, reward, terminated, truncated, _ = env.step(actions)
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
    return total


def random_returns(env, seed: int, rng: np.random.Generator) -> np.ndarray:
    """Returns of uniformly random actions (one episode per sub-environment)."""
    obs, _ = env.reset(seed=[seed] * env.num_envs)
    total, alive = np.zeros(env.num_envs), np.ones(env.num_envs, dtype=bool)
    while alive.any():
        obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        total += np.where(alive, reward, 0.0)
        alive &= ~(terminated | truncated)
    return total


def main(iterations: int = 12, population: int = 24, episode_length: float | None = None, seed: int = 0,
         out: str | None = "learning.png") -> dict:  # fmt: skip
    """Run the search; returns the history (mean and best return per iteration, the random baseline)."""
    options = {} if episode_length is None else {"episode_length": episode_length}
    env = gym.make_vec(ENV_ID, num_envs=population, vectorization_mode="vector_entry_point", run=1, **options)
    rng = np.random.default_rng(seed)
    mean, std = np.zeros(14), np.full(14, 0.5)
    elite = max(2, population // 4)
    history = {"mean": [], "best": [], "random": float(np.mean(random_returns(env, seed, rng)))}
    for it in range(iterations):
        candidates = mean + std * rng.standard_normal((population, 14))
        candidates[0] = mean  # the current mean is always evaluated: its return is the curve
        returns = evaluate(env, candidates, seed)
        best = candidates[np.argsort(returns)[-elite:]]
        mean, std = best.mean(axis=0), best.std(axis=0) + 0.02
        history["mean"].append(float(returns[0]))
        history["best"].append(float(returns.max()))
        print(f"iteration {it + 1:2d}: return of the mean {returns[0]:8.2f}, best {returns.max():8.2f} "
              f"(random actions {history['random']:.2f})", flush=True)  # fmt: skip
    env.close()
    history["policy"] = mean.tolist()
    if out:
        plot(history, out)
        print(f"wrote {out}")
    return history


def plot(history: dict, out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    its = np.arange(1, len(history["mean"]) + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(its, history["mean"], "o-", label="policy mean")
    ax.plot(its, history["best"], "s--", label="best candidate")
    ax.axhline(history["random"], color="tab:red", ls=":", label="random actions")
    ax.set_xlabel("iteration")
    ax.set_ylabel("return = −∫|u − u_setpoint| dt [m]")
    ax.set_title("cross-entropy search on SpeedTracking-v0 (VRX run 1: wind and gusts)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--iterations", type=int, default=12)
    parser.add_argument("--population", type=int, default=24)
    parser.add_argument("--episode-length", type=float, default=None, help="seconds (default: the 60 s task)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="learning.png", help="the plot (PNG)")
    args = parser.parse_args()
    main(args.iterations, args.population, args.episode_length, args.seed, args.out)
