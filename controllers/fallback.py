"""The viewer's fallback control law, and the choice of the autopilot it drives with.

:func:`viewer_autopilot` gives the library's :class:`~usv_mujoco.controllers.autopilot.Autopilot` for a
vessel it accepts (two fixed stern thrusters), else :class:`FallbackAutopilot`: a proportional surge loop and
a heading PD for any number of thrusters, enough to steer a vessel by hand in the viewer. Units SI, angles
in radians (yaw ENU, counter-clockwise from +x), commands in each thruster's range.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import wrap_angle

__all__ = ["AUTOPILOT_DESCRIPTION", "FallbackAutopilot", "viewer_autopilot"]

#: what drives the closed loop, as the viewer's panel names the library's autopilot
AUTOPILOT_DESCRIPTION = "Built-in autopilot: PI surge speed, pole-placement heading, LOS waypoints"


class FallbackAutopilot:
    """Proportional surge-speed loop + heading PD, for any number of thrusters.

    Normalised surge demand ``s = U/speed_scale + speed_gain (U - u)`` and yaw
    demand ``n = heading_gain wrap(ψ_d - ψ) - yaw_rate_gain r`` (n = -k_r r
    without a heading setpoint), both dimensionless; thruster i gets
    ``s - sign(y_i) n`` (port thrusters, y > 0, push less to turn
    counter-clockwise), clipped to [-1, 1] and scaled into its command range.

    Args:
        lateral_positions: body-y of each thruster relative to the CoM [m], by name.
        command_ranges: (low, high) command range per name.
        speed_scale: speed [m/s] reached at full forward demand (feed-forward).
        speed_gain: surge gain [1/(m/s)]; heading_gain [1/rad]; yaw_rate_gain [s/rad].
    """

    def __init__(
        self,
        lateral_positions: Mapping[str, float],
        command_ranges: Mapping[str, tuple[float, float]],
        speed_scale: float = 2.2,
        speed_gain: float = 1.0,
        heading_gain: float = 0.8,
        yaw_rate_gain: float = 1.5,
    ) -> None:
        if set(lateral_positions) != set(command_ranges):
            raise UsvError("fallback autopilot: lateral_positions and command_ranges name different thrusters")
        self.names = tuple(lateral_positions)
        self._side = {n: float(np.sign(lateral_positions[n])) for n in self.names}
        self._ranges = {n: (float(command_ranges[n][0]), float(command_ranges[n][1])) for n in self.names}
        self.speed_scale = speed_scale
        self.speed_gain = speed_gain
        self.heading_gain = heading_gain
        self.yaw_rate_gain = yaw_rate_gain
        self.speed: float | None = None
        self.heading: float | None = None

    def set_speed(self, speed: float | None) -> None:
        """Surge speed setpoint [m/s]; None: no surge demand."""
        self.speed = None if speed is None else float(speed)

    def set_heading(self, heading: float | None) -> None:
        """Heading setpoint [rad] (ENU, CCW from +x); None: yaw-rate damping only."""
        self.heading = None if heading is None else float(heading)

    def reset(self) -> None:
        """No internal state to forget (kept for interface parity)."""

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]:
        del t, x, y, v
        surge = 0.0 if self.speed is None else self.speed / self.speed_scale + self.speed_gain * (self.speed - u)
        if self.heading is None:
            turn = -self.yaw_rate_gain * r
        else:
            turn = self.heading_gain * wrap_angle(self.heading - yaw) - self.yaw_rate_gain * r
        out = {}
        for name in self.names:
            demand = min(max(surge - self._side[name] * turn, -1.0), 1.0)
            lo, hi = self._ranges[name]
            out[name] = demand * hi if demand >= 0 else -demand * lo
        return out


def viewer_autopilot(params, center_of_mass: Sequence[float]):
    """The controller library's Autopilot for this vessel, else the fallback (a vessel it does not accept).

    Args:
        params: the vessel's VesselParams.
        center_of_mass: CoM in body axes relative to base_link [m].

    Returns:
        (autopilot, description) — description names which one and why.
    """
    from usv_mujoco.controllers.autopilot import Autopilot

    try:
        return Autopilot.from_params(params, center_of_mass), AUTOPILOT_DESCRIPTION
    except UsvError as exc:  # not two fixed stern thrusters (the X layout...)
        reason = str(exc)
    com_y = float(center_of_mass[1])
    fallback = FallbackAutopilot(
        {t.name: t.position[1] - com_y for t in params.thrusters},
        {t.name: t.mapping.command_range for t in params.thrusters},
    )
    return fallback, f"viewer fallback P/PD autopilot: {reason}"
