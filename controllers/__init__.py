"""Controllers for the USV: PID, speed and heading loops, allocation, LOS guidance, autopilot.

Plain Python (no MuJoCo): each controller maps measured state to commands,
so it runs the same against the MuJoCo simulation, the 3-DOF model or a
test plant. Units SI; world ENU z-up; body FLU; yaw CCW from world +x.
"""

from usv_mujoco.controllers.allocation import AllocationResult, TwinThrusterAllocation
from usv_mujoco.controllers.autopilot import Autopilot, AutopilotGains, AutopilotStep
from usv_mujoco.controllers.heading import (
    HeadingController,
    HeadingGains,
    tune_heading_pid,
    wrap_angle,
)
from usv_mujoco.controllers.inverse_thrust import achievable_thrust_range, thrust_to_command
from usv_mujoco.controllers.los import LineOfSightGuidance
from usv_mujoco.controllers.pid import AntiWindup, ControllerError, Pid, PidGains
from usv_mujoco.controllers.speed import (
    SpeedGains,
    SurgeSpeedController,
    surge_feed_forward,
    tune_surge_pi,
)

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
