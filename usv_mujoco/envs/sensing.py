"""Observations through the sensors: each vessel's IMU and GPS (the description's, else VRX 2's) and the
GPS/IMU pose estimator of the built-in task controller, instead of the true state.

A :class:`usv_mujoco.sensors.models.SensorSuite` reads a Simulation's time, free-joint addresses, MuJoCo data,
vessel and environment; :class:`FleetVessel` gives it those of one fleet vessel, with the vessel's own
episode clock as its time. The suite is polled after every physics step (each sensor at its own rate),
as in a run; its noise draws from the episode's generator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from usv_mujoco.controllers.estimation import GpsImuEstimator
    from usv_mujoco.sensors.models import SensorSuite

__all__ = ["FleetVessel", "VesselSensors"]


class FleetVessel:
    """What a SensorSuite reads of a Simulation, for vessel ``i`` of ``fleet``."""

    def __init__(self, fleet, i: int) -> None:
        group, j = fleet.locate(i)
        self.data = group.data
        self.qpos_address, self.qvel_address = int(group.qadr[j]), int(group.vadr[j])
        self.vessel, self.environment = fleet.template.vessel, fleet.template.environment
        self._clock, self._i = fleet.state.clock, i

    @property
    def time(self) -> float:
        """The vessel's episode time [s]."""
        return float(self._clock[self._i])


class VesselSensors:
    """One vessel's sensors and pose estimate; :meth:`restart` at each reset, :meth:`poll` every step."""

    def __init__(self, fleet, i: int) -> None:
        from usv_mujoco.sensors.models import VRX2_SENSORS, specs_from_mounts

        self.vessel = FleetVessel(fleet, i)
        self.specs = specs_from_mounts(fleet.template.params.sensors) or VRX2_SENSORS
        self.gps = next((s for s in self.specs if s.kind == "gps"), None)
        self.imu = next((s for s in self.specs if s.kind == "imu"), None)
        self.suite: SensorSuite | None = None
        self.estimator: GpsImuEstimator | None = None
        self.estimate = None

    def restart(self, rng: np.random.Generator, origin) -> None:
        from usv_mujoco.controllers.estimation import GpsImuEstimator
        from usv_mujoco.errors import UsvError
        from usv_mujoco.sensors.models import SensorSuite

        if self.gps is None or self.imu is None:
            raise UsvError("observation='sensors' needs a GPS and an IMU among the vessel's sensors")
        self.suite = SensorSuite(self.vessel, self.specs, np.random.default_rng(int(rng.integers(0, 2**63))))
        self.estimator = GpsImuEstimator(self.gps, self.imu, origin)
        self.estimate = None
        self.poll()

    def poll(self) -> None:
        """Take the samples due now and update the estimate (after :meth:`restart`)."""
        assert self.suite is not None and self.estimator is not None, "restart() first"
        self.suite.poll()
        estimate = self.estimator.update(self.suite.latest)
        if estimate is not None:
            self.estimate = estimate

    def state(self, truth: np.ndarray) -> np.ndarray:
        """(x, y, yaw, u, v, r) as the sensors see it (the true state until both have reported)."""
        e = self.estimate
        return truth[:6] if e is None else np.array([e.x, e.y, e.yaw, e.u, e.v, e.r])
