"""Controllers for the USV: PID, speed and heading loops, allocation, LOS guidance, autopilot, pose keepers.

Each controller maps a measured state to thruster commands, with no simulator in it, so it runs the same
against the MuJoCo simulation, the 3-DOF model or a test plant (the compiled laws come from
:mod:`usv_mujoco.physics.jit`; the one thrust curve from :mod:`usv_mujoco.physics.forces.thrusters`). Their
settings are plain values in :mod:`usv_mujoco.controllers.gains`. Units SI; world ENU z-up; body FLU; yaw CCW
from world +x. Light import: the names below load their modules on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name → module that defines it
_EXPORTS = {
    "AllocationResult": "allocation",
    "TwinThrusterAllocation": "allocation",
    "Autopilot": "autopilot",
    "AutopilotStep": "autopilot",
    "AutopilotGains": "gains",
    "AntiWindup": "gains",
    "ControllerError": "gains",
    "HeadingGains": "gains",
    "PidGains": "gains",
    "SpeedGains": "gains",
    "tune_heading_pid": "gains",
    "tune_surge_pi": "gains",
    "HeadingController": "heading",
    "achievable_thrust_range": "inverse_thrust",
    "thrust_to_command": "inverse_thrust",
    "LineOfSightGuidance": "los",
    "Pid": "pid",
    "SurgeSpeedController": "speed",
    "surge_feed_forward": "speed",
    "wrap_angle": "heading",
}

__all__ = [
    "AllocationResult",
    "AntiWindup",
    "Autopilot",
    "AutopilotGains",
    "AutopilotStep",
    "ControllerError",
    "HeadingController",
    "HeadingGains",
    "LineOfSightGuidance",
    "Pid",
    "PidGains",
    "SpeedGains",
    "SurgeSpeedController",
    "TwinThrusterAllocation",
    "achievable_thrust_range",
    "surge_feed_forward",
    "thrust_to_command",
    "tune_heading_pid",
    "tune_surge_pi",
    "wrap_angle",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'usv_mujoco.controllers' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"usv_mujoco.controllers.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
