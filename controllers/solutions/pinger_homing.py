"""Find an underwater pinger by listening to it, and go to it: the built-in solution of VRX's acoustic perception.

The receiver gives, about once a second, the range r, bearing β and elevation ε of the pinger in the vessel's
frame (VRX's noise: σ 3 m on the range, 0.01 rad on the angles). With the vessel's estimated pose (x, y, ψ)
at that moment (from its GPS and IMU: :mod:`usv_mujoco.controllers.estimation`), a reading is a line in the
horizontal plane: through (x, y), along the world bearing θ = ψ + β. :class:`PingerLocator` keeps the least
squares point of all the lines so far: the p minimising Σ_i (n_iᵀ (p − q_i))² with n_i = (−sin θ_i, cos θ_i)
the lines' normals and q_i their points, i.e. (Σ n_i n_iᵀ) p = Σ n_i n_iᵀ q_i. While the lines are nearly
parallel (the vessel has not moved across them yet) the system is ill-conditioned and the estimate is the
last reading's point at its horizontal range instead, r cos ε along θ. Each line is weighted by 1 / (its
horizontal range)², the inverse variance of its lateral error σ_β r (a far reading places the line less
well).

:class:`PingerHoming` steers for the estimate with an
:class:`~usv_mujoco.controllers.station_keeping.ApproachAndHold` (its goal moved as the estimate moves, the
heading the one it arrives with). Plain math on the readings: no MuJoCo, no true state.

Units SI; world ENU z-up; angles [rad].
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["PingerHoming", "PingerLocator"]

#: the smaller eigenvalue of Σ w n nᵀ, as a share of the larger, below which the lines are nearly parallel
PARALLEL_RATIO = 1e-3


class PingerLocator:
    """The pinger's horizontal position from bearing lines taken at known poses (module docstring)."""

    def __init__(self) -> None:
        self._normal = np.zeros((2, 2))  # Σ w n nᵀ
        self._rhs = np.zeros(2)  # Σ w n nᵀ q
        self.last: tuple[float, float] | None = None  # the last reading's point at its horizontal range
        self.count = 0

    def add(self, x: float, y: float, yaw: float, range_: float, bearing: float, elevation: float) -> None:
        """One reading (range [m], bearing, elevation [rad], receiver frame) taken at the pose (x, y [m], yaw)."""
        theta = yaw + bearing
        horizontal = max(range_ * math.cos(elevation), 1.0)
        n = np.array([-math.sin(theta), math.cos(theta)])
        w = 1.0 / horizontal**2
        outer = w * np.outer(n, n)
        self._normal += outer
        self._rhs += outer @ np.array([x, y])
        self.last = (x + horizontal * math.cos(theta), y + horizontal * math.sin(theta))
        self.count += 1

    def estimate(self) -> tuple[float, float] | None:
        """(x, y) [m] of the pinger: the lines' least-squares point, or while they are nearly parallel the last
        reading's point (None before any reading)."""
        if self.last is None:
            return None
        low, high = np.linalg.eigvalsh(self._normal)
        if high <= 0.0 or low < PARALLEL_RATIO * high:
            return self.last
        px, py = np.linalg.solve(self._normal, self._rhs)
        return float(px), float(py)


class PingerHoming:
    """Go to the pinger a receiver hears (module docstring).

    Args:
        keeper: an :class:`~usv_mujoco.controllers.station_keeping.ApproachAndHold` (its ``goal`` is moved here).
        receiver: the receiver's name among the readings.
    """

    def __init__(self, keeper, receiver: str = "pinger") -> None:
        self.keeper = keeper
        self.receiver = receiver
        self.locator = PingerLocator()
        self._heard: float | None = None  # the time of the last reading taken in

    def commands(self, estimate, readings) -> dict[str, float] | None:
        """Thruster commands for one control period from the pose ``estimate`` (a PlanarEstimate) and the
        sensors' latest ``readings`` (None: nothing heard yet, hold still)."""
        ping = readings.get(self.receiver)
        if ping is not None and ping.t != self._heard:
            self._heard = ping.t
            v = ping.values
            self.locator.add(estimate.x, estimate.y, estimate.yaw, v["range"], v["bearing"], v["elevation"])
        target = self.locator.estimate()
        if target is None:
            return None
        heading = math.atan2(target[1] - estimate.y, target[0] - estimate.x)
        if math.hypot(target[0] - estimate.x, target[1] - estimate.y) < self.keeper.settings.hold_enter:
            heading = self.keeper.goal[2]  # arrived: keep the heading it came with
        self.keeper.goal = (target[0], target[1], heading)
        return self.keeper.commands(estimate)
