"""The observation entries every VRX task's environment ends with, compiled: the one definition the episode
kernels (:mod:`usv_mujoco.envs.episode_kernel`, :mod:`usv_mujoco.envs.path_kernel`) share."""

from __future__ import annotations

from usv_mujoco.physics.jit import compiled

__all__ = ["observation_tail_into"]


@compiled
def observation_tail_into(row, j, u, v, r, running_at, step, task_steps, low, high):
    """The VRX tasks' last five observation entries from ``row[j]`` on, each clipped to ``low``/``high``: u, v
    [m/s], r [rad/s], running (0/1, the state of physics step count ``step``) and the task's time fraction;
    returns the index after them."""
    running = 1.0 if running_at[min(step, running_at.shape[0] - 1)] else 0.0
    tail = (u, v, r, running, step / task_steps)
    for k in range(5):
        row[j] = min(max(tail[k], low[j]), high[j])
        j += 1
    return j
