"""The single Gymnasium environment: one vessel's episode (an :class:`EpisodeBatch` of one)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from usv_mujoco.envs.core import EnvConfig, EpisodeBatch
from usv_mujoco.errors import UsvError
from usv_mujoco.plots.offscreen import FrameRenderer

__all__ = ["UsvEnv"]


class UsvEnv(gym.Env):
    """A VRX task or the speed-tracking experiment for one vessel (README "Gymnasium environments").

    Actions: ``Box(-1, 1)`` per thruster (:meth:`EpisodeBatch.commands_of`); observations: float32 in
    finite bounds (``observation_names``); ``info``: the score so far and the unscaled state.
    ``terminated``: the task finished, the vessel capsized or left the arena; ``truncated``: the episode
    length ran out. Keyword options: the fields of :class:`usv_mujoco.envs.core.EnvConfig`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise gym.error.Error(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = EnvConfig(**options)
        self.batch = EpisodeBatch(self.config, 1)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.batch.control_period)}
        n = len(self.batch.thruster_names)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        low, high = self.batch.observation_bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.observation_names = self.batch.observation_names()
        self._renderer: FrameRenderer | None = None
        self._done = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.batch.reset(0, self.np_random)
        self._done = False
        return self.batch.observations()[0], self.batch.info(0)

    def step(self, action):
        if self._done:
            raise gym.error.ResetNeeded("the episode is over: call reset() before step()")
        shape = self.action_space.shape
        if action is None or np.shape(action) != shape:  # the batch checks values; a single env's shape here
            raise UsvError(f"action must have shape {shape} (one value per thruster), got "
                           f"{'None' if action is None else f'shape {np.shape(action)}'}")  # fmt: skip
        reward, terminated, truncated = self.batch.step(np.asarray(action)[None, :])
        self._done = bool(terminated[0] or truncated[0])
        return self.batch.observations()[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), \
            self.batch.info(0)  # fmt: skip

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = FrameRenderer(self.batch.fleet, objects=self.batch.task.scenario.objects)
        return self._renderer.frame(0)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
