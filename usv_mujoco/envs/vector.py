"""The vectorised Gymnasium environment: N episodes on one fleet, stepped by one compiled call per group.

Gymnasium's next-step autoreset (``metadata["autoreset_mode"]``): the step after a sub-environment's
episode ended resets it (its action is ignored, reward 0, neither flag set) and returns its first
observation. ``reset(seed=s)`` seeds sub-environment i with s + i, as ``SyncVectorEnv`` does, so
sub-environment i follows exactly the single environment reset with seed s + i; a later ``reset()`` without
a seed continues each sub-environment's generator, as the single environment's ``reset()`` does.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from usv_mujoco.envs.core import EnvConfig, EpisodeBatch
from usv_mujoco.plots.offscreen import FrameRenderer

__all__ = ["UsvVectorEnv"]


class UsvVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`usv_mujoco.envs.single.UsvEnv` with the same options, in one fleet."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise gym.error.Error(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.config = EnvConfig(**options)
        self.num_envs = int(num_envs)
        self.batch = EpisodeBatch(self.config, self.num_envs)
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.batch.control_period)}
        n = len(self.batch.thruster_names)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        low, high = self.batch.observation_bounds()
        self.single_observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.observation_names = self.batch.observation_names()
        self._generators: list[np.random.Generator] = []
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._renderer: FrameRenderer | None = None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise gym.error.Error(f"reset needs {self.num_envs} seeds, got {len(seeds)}")
        # a sub-environment without a seed continues its generator, as a single environment reset without one
        # does (SyncVectorEnv, SB3's DummyVecEnv): seeded once, every later episode is reproducible
        kept = self._generators if len(self._generators) == self.num_envs else [None] * self.num_envs
        self._generators = [gym.utils.seeding.np_random(s)[0] if s is not None or g is None else g
                            for s, g in zip(seeds, kept)]  # fmt: skip
        for i, rng in enumerate(self._generators):
            self.batch.reset(i, rng)
        self._autoreset[:] = False
        return self.batch.observations(), self._infos()

    def step(self, actions):
        if not self._generators:
            raise gym.error.ResetNeeded("call reset() before step()")
        restart = self._autoreset.copy()
        reward, terminated, truncated = self.batch.step(np.asarray(actions, dtype=float), active=~restart)
        for i in np.nonzero(restart)[0]:  # moved unscored with the others this step: now its new episode
            self.batch.reset(int(i), self._generators[i])
        self._autoreset = terminated | truncated
        return self.batch.observations(), reward, terminated, truncated, self._infos()

    def restart(self, indices) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Start the next episode of each sub-environment in ``indices`` now, from its own generator, instead
        of on the next step (a same-step autoreset, as Stable-Baselines3 has it: :mod:`usv_mujoco.envs.sb3`);
        the next step steps them as any other. The episode is the one the next-step autoreset would start.

        Returns ``reset``'s (observations, infos) of all sub-environments.
        """
        if not self._generators:
            raise gym.error.ResetNeeded("call reset() before restart()")
        for i in np.asarray(indices, dtype=int).reshape(-1):
            self.batch.reset(int(i), self._generators[i])
            self._autoreset[i] = False
        return self.batch.observations(), self._infos()

    def _infos(self) -> dict[str, np.ndarray]:
        b = self.batch
        values = {"score": b.score.copy(), "t": b.fleet.state.clock.copy(), "x": b.state[:, 0].copy(),
                  "y": b.state[:, 1].copy(), "yaw": b.state[:, 2].copy(), "u": b.state[:, 3].copy(),
                  "v": b.state[:, 4].copy(), "r": b.state[:, 5].copy(), "commands": b.commands.copy()}  # fmt: skip
        if b.path is not None:
            values.update(b.path.infos())
        mask = np.ones(self.num_envs, dtype=bool)
        return {**values, **{f"_{k}": mask for k in values}}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = FrameRenderer(self.batch.fleet, objects=self.batch.task.scenario.objects)
        return np.stack([self._renderer.frame(i) for i in range(self.num_envs)])

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
