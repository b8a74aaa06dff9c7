"""Stable-Baselines3's ``VecEnv`` over one vector environment: N episodes on one fleet, stepped by one
compiled call per physics step, instead of ``DummyVecEnv``'s N single environments stepped one by one.

:class:`SameStepVecEnv` is SB3's vector-environment protocol written without SB3 (``reset`` → observations,
``step_async`` / ``step_wait`` → observations, rewards, dones, infos; ``seed``, ``get_attr``, ``set_attr``,
``env_method``, ``env_is_wrapped``, ``get_images``, ``close``) over a
:class:`usv_mujoco.envs.vector.UsvVectorEnv`. :func:`sb3_vec_env` makes it an SB3 ``VecEnv`` subclass
(stable_baselines3 is imported there, so this module imports without it).

The two autoreset conventions: the vector environment resets a finished sub-environment on the *next*
step (Gymnasium's default); SB3 resets it in the *same* step: the step's observation of a finished
sub-environment is the first of its next episode, the last one of the ended episode is in
``infos[i]["terminal_observation"]``, and ``infos[i]["TimeLimit.truncated"]`` says the episode was cut by
its length rather than terminated. :meth:`SameStepVecEnv.step_wait` restarts the finished ones at once
(:meth:`UsvVectorEnv.restart`: the episode the next-step reset would have started, from the same
generator), so sub-environment i seeded s follows exactly ``DummyVecEnv`` of single environments
``gymnasium.make(id)`` seeded s + i. Observations are float32, rewards float32 and dones bool (N,), as
``DummyVecEnv`` returns them; infos are one dict per sub-environment (the vector environment's: score so
far, t [s], x, y [m], yaw [rad], u, v [m/s], r [rad/s], commands in the thrusters' units).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from functools import cache
from typing import Any

import numpy as np

from usv_mujoco.envs import ENV_IDS
from usv_mujoco.envs.vector import UsvVectorEnv
from usv_mujoco.errors import UsvError

__all__ = ["SameStepVecEnv", "sb3_vec_env", "usv_vector_env"]

#: what to install where stable_baselines3 is missing
INSTALL_HINT = "pip install 'usv-mujoco[rl]'"


def usv_vector_env(env_id_or_options: str | Mapping[str, Any], n_envs: int, **options: Any) -> UsvVectorEnv:
    """The vector environment of ``n_envs`` sub-environments of a registered id (``ENV_IDS``, its default
    options updated by ``options``) or of options alone (:class:`usv_mujoco.envs.core.EnvConfig`'s fields,
    ``render_mode`` too)."""
    if isinstance(env_id_or_options, str):
        if env_id_or_options not in ENV_IDS:
            raise UsvError(f"unknown environment {env_id_or_options!r}: one of {', '.join(ENV_IDS)}")
        merged = {**ENV_IDS[env_id_or_options], **options}
    else:
        merged = {**env_id_or_options, **options}
    if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
        raise UsvError(f"n_envs must be a whole number of environments >= 1, got {n_envs!r}")
    return UsvVectorEnv(num_envs=int(n_envs), **merged)


class SameStepVecEnv:
    """SB3's vector-environment protocol over one :class:`UsvVectorEnv` (module docstring), without SB3.

    Every sub-environment is a vessel of the one vector environment: ``get_attr`` gives its attribute for
    each index asked; ``set_attr`` and ``env_method`` act on it once, so they take all indices (None) only.
    """

    def __init__(self, venv: UsvVectorEnv) -> None:
        self.venv = venv
        self.num_envs = venv.num_envs
        self.observation_space = venv.single_observation_space
        self.action_space = venv.single_action_space
        self.render_mode = venv.render_mode
        self.reset_infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        self._seeds: list[int | None] = [None] * self.num_envs
        self._actions: np.ndarray | None = None

    # ------------------------------------------------------------------ stepping
    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seeds s + i for the next :meth:`reset` (None: a random s), as SB3's ``VecEnv.seed``."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._seeds = [int(seed) + i for i in range(self.num_envs)]
        return list(self._seeds)

    def reset(self) -> np.ndarray:
        """Every sub-environment's first observation (N, entries) float32, seeded by the last :meth:`seed`
        (once; later resets continue each sub-environment's generator)."""
        seeds = [s for s in self._seeds if s is not None]  # all of them after seed(), else none
        obs, values = self.venv.reset(seed=seeds if len(seeds) == self.num_envs else None)
        self._seeds = [None] * self.num_envs
        self.reset_infos = self._per_env(values)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Keep (N, thrusters) actions in [-1, 1] for :meth:`step_wait`."""
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """One control step of every vessel: (observations, rewards, dones, infos), finished episodes
        restarted in the same step (module docstring)."""
        if self._actions is None:
            raise UsvError("step_wait() needs a step_async(actions) before it")
        actions, self._actions = self._actions, None
        obs, reward, terminated, truncated, values = self.venv.step(actions)
        dones = terminated | truncated
        infos = self._per_env(values)
        for info, cut in zip(infos, (truncated & ~terminated).tolist()):
            info["TimeLimit.truncated"] = cut
        ended = np.flatnonzero(dones)
        if ended.size:
            for i in ended:
                infos[i]["terminal_observation"] = obs[i]
            obs, values = self.venv.restart(ended)
            first = self._per_env(values)
            for i in ended:
                self.reset_infos[i] = first[i]
        return obs, reward.astype(np.float32), dones, infos

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """:meth:`step_async` then :meth:`step_wait`."""
        self.step_async(actions)
        return self.step_wait()

    def _per_env(self, values: Mapping[str, np.ndarray]) -> list[dict[str, Any]]:
        """The vector environment's infos (a dict of (N, ...) arrays and their ``_name`` masks) as one dict
        of Python values per sub-environment."""
        columns = {k: v.tolist() for k, v in values.items() if not k.startswith("_")}
        return [dict(zip(columns, row)) for row in zip(*columns.values())]

    # ------------------------------------------------------------------ attributes, rendering
    def _indices(self, indices: None | int | Iterable[int]) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [int(indices)] if isinstance(indices, (int, np.integer)) else [int(i) for i in indices]

    def _all(self, indices: None | int | Iterable[int], what: str) -> None:
        if sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise UsvError(f"the {self.num_envs} sub-environments are one vector environment: {what} acts on all "
                           "of them (indices=None)")  # fmt: skip

    def get_attr(self, attr_name: str, indices: None | int | Iterable[int] = None) -> list[Any]:
        """The vector environment's attribute, once per index (AttributeError where it has none)."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: None | int | Iterable[int] = None) -> None:
        """Set the vector environment's attribute (all sub-environments at once)."""
        self._all(indices, "set_attr")
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: None | int | Iterable[int] = None,
                   **method_kwargs) -> list[Any]:  # fmt: skip
        """Call the vector environment's method once; its result for each sub-environment."""
        self._all(indices, "env_method")
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * self.num_envs

    def env_is_wrapped(self, wrapper_class: type, indices: None | int | Iterable[int] = None) -> list[bool]:
        """False for each: the sub-environments are vessels of one vector environment, wrapped in nothing."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> list[np.ndarray | None]:
        """One rgb_array frame (H, W, 3) uint8 per sub-environment (``render_mode="rgb_array"``), else Nones."""
        frames = self.venv.render()
        return [None] * self.num_envs if frames is None else list(frames)

    def close(self) -> None:
        self.venv.close()


@cache
def _vec_env_class() -> type:
    """:class:`SameStepVecEnv` as a ``stable_baselines3`` ``VecEnv`` (rendering, wrappers and the checks of
    SB3's algorithms from its base class)."""
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError:
        raise ImportError(f"the Stable-Baselines3 adapter needs stable-baselines3 and torch: {INSTALL_HINT}") from None

    class UsvSb3VecEnv(SameStepVecEnv, VecEnv):
        """A ``stable_baselines3`` ``VecEnv`` of one usv-mujoco vector environment (:mod:`usv_mujoco.envs.sb3`)."""

        def __init__(self, venv: UsvVectorEnv) -> None:
            SameStepVecEnv.__init__(self, venv)
            VecEnv.__init__(self, venv.num_envs, venv.single_observation_space, venv.single_action_space)

    return UsvSb3VecEnv


def sb3_vec_env(env_id_or_options: str | Mapping[str, Any], n_envs: int, seed: int | None = None,
                **options: Any):  # fmt: skip
    """A ``stable_baselines3`` ``VecEnv`` of ``n_envs`` sub-environments on one fleet (:func:`usv_vector_env`'s
    arguments), seeded s + i at its first reset when ``seed`` is given (an algorithm's own ``seed=`` reseeds it).

    Raises:
        ImportError: stable-baselines3 is not installed (the line names ``pip install 'usv-mujoco[rl]'``).
    """
    cls = _vec_env_class()
    env = cls(usv_vector_env(env_id_or_options, n_envs, **options))
    if seed is not None:
        env.seed(seed)
    return env
