"""Gymnasium environments (README "Gymnasium environments"): ``usv_mujoco/StationKeeping-v0``,
``usv_mujoco/Wayfinding-v0``, ``usv_mujoco/SpeedTracking-v0`` and ``usv_mujoco/FollowPath-v0`` (the lidar in
its observation), single and vectorised.

Importing this module registers them (Gymnasium 1.x loads no plugins by itself); so does importing
``usv_mujoco`` once ``gymnasium`` is imported, and ``gymnasium.make("usv_mujoco.envs:usv_mujoco/...")``.
"""

from __future__ import annotations

import os
import sys

__all__ = ["ENV_IDS", "register_envs"]

#: id → the task it runs and its default options
ENV_IDS: dict[str, dict[str, object]] = {
    "usv_mujoco/StationKeeping-v0": {"task": "station-keeping", "run": 0},
    "usv_mujoco/Wayfinding-v0": {"task": "wayfinding", "run": 0},
    "usv_mujoco/SpeedTracking-v0": {"task": "speed-tracking", "run": None},
    "usv_mujoco/FollowPath-v0": {"task": "follow-path", "run": 0},
}


def register_envs() -> None:
    """Register every id with Gymnasium (once; later calls do nothing)."""
    from gymnasium.envs.registration import register, registry

    for env_id, defaults in ENV_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point="usv_mujoco.envs.single:UsvEnv",
                     vector_entry_point="usv_mujoco.envs.vector:UsvVectorEnv", kwargs=dict(defaults),
                     disable_env_checker=False)  # fmt: skip


# rgb_array frames on a machine without a display: MuJoCo picks its OpenGL platform when it is imported
if "mujoco" not in sys.modules and not os.environ.get("DISPLAY") and not os.environ.get("MUJOCO_GL"):
    os.environ["MUJOCO_GL"] = "egl"

register_envs()
