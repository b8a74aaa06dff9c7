"""Follow VRX's path with the lidar in the loop: a gate-seeking policy, blind and with a lidar reflex.

    python examples/follow_path_lidar.py [--runs 0,1,2,3] [--envs 4] [--seed 0]

``usv_mujoco/FollowPath-v0``'s observation starts with the next gate's centre in body axes (dx, dy [m]);
then come the lidar's sectors, the nearest hit's horizontal distance [m] in each of 36 azimuth sectors
(sector 0 astern, turning through starboard to ahead and on through port). The blind policy turns towards
the gate (the turn is the gate's bearing, split as differential thrust); the one with the reflex adds a turn
away from every buoy closer than 8 m within 50° of the bow, the more the closer. Each course runs in one
vectorised environment of ``--envs`` vessels (sub-environment i seeded with seed + i: a different start
each), and the table shows each policy's mean return (the VRX score: +10 a gate, +1 chained, +1 the last,
−3 a collision) and the collisions counted.
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import usv_mujoco.envs  # noqa: F401 - registers the environments

ENV_ID = "usv_mujoco/FollowPath-v0"
#: a buoy nearer than this [m], within CONE of the bow, turns the boat away
REFLEX_RANGE, CONE = 8.0, math.radians(50.0)


def policy(obs: np.ndarray, sectors: np.ndarray, reflex: float) -> np.ndarray:
    """Actions (N, 2) for the observations (N, entries): turn = the gate's bearing [rad] + ``reflex`` × the
    lidar's push; thrust 0.6 ∓ 0.8 turn on the left and right thrusters. ``sectors``: each lidar sector's
    middle azimuth [rad] (0 ahead, positive to port)."""
    bearing = np.arctan2(obs[:, 1], obs[:, 0])
    ranges = obs[:, 4 : 4 + len(sectors)]
    ahead = np.abs(sectors) < CONE
    closeness = np.clip(REFLEX_RANGE - ranges[:, ahead], 0.0, None) / REFLEX_RANGE
    push = (closeness * -np.sign(sectors[ahead])).sum(axis=1)  # a buoy to port turns the bow to starboard
    turn = bearing + reflex * push
    return np.clip(np.stack([0.6 - 0.8 * turn, 0.6 + 0.8 * turn], axis=1), -1.0, 1.0)


def episode(run: int, envs: int, seed: int, reflex: float) -> tuple[np.ndarray, np.ndarray]:
    """One episode of each of ``envs`` vessels on course ``run``: (returns, collisions)."""
    env = gym.make_vec(ENV_ID, num_envs=envs, vectorization_mode="vector_entry_point", run=run)
    bounds = env.unwrapped.batch.path.sector_bounds()
    sectors = bounds.mean(axis=1)
    obs, info = env.reset(seed=seed)
    total, collisions, alive = np.zeros(envs), np.zeros(envs, dtype=int), np.ones(envs, dtype=bool)
    while alive.any():
        obs, reward, terminated, truncated, info = env.step(policy(obs, sectors, reflex))
        total += np.where(alive, reward, 0.0)
        collisions = np.where(alive, info["collisions"], collisions)
        alive &= ~(terminated | truncated)
    env.close()
    return total, collisions


def main(runs=(0, 1, 2, 3), envs: int = 4, seed: int = 0) -> dict[tuple[int, str], tuple[float, int]]:
    """The table (printed): per course and policy, the mean return and the collisions of all vessels."""
    results = {}
    print(f"{'course':>6}  {'policy':<12} {'mean return':>11}  {'collisions':>10}")
    for run in runs:
        for name, reflex in (("blind", 0.0), ("lidar reflex", 0.6)):
            total, collisions = episode(run, envs, seed, reflex)
            results[(run, name)] = (float(total.mean()), int(collisions.sum()))
            print(f"{run:>6}  {name:<12} {total.mean():>11.1f}  {collisions.sum():>10d}")
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", default="0,1,2,3", help="courses (VRX 2023 runs 0-3), comma-separated")
    parser.add_argument("--envs", type=int, default=4, help="vessels per course, each its own start (default 4)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first vessel's start (default 0)")
    args = parser.parse_args()
    main(tuple(int(r) for r in args.runs.split(",")), args.envs, args.seed)
