"""Follow the path in an episode batch: each vessel's course score, collisions and lidar.

:class:`PathEpisodes` keeps what :class:`usv_mujoco.envs.core.EpisodeBatch` needs beyond its common bookkeeping
for ``task="follow-path"``: the course's buoys as the fleet's scenery (every vessel runs the same course; the
hulls touch the buoys, never each other), each vessel's VRX score and collision count
(:mod:`usv_mujoco.envs.path_kernel`, after every physics step, in the fleet's compiled loop or in Python), and
each vessel's lidar: a scan of the vessel's (VRX's 16 beams by default) through ``mj_multiRay``, seeing the
buoys only (not the water, not any hull), at its rate on the vessel's own clock and once at each reset, reduced
to the nearest hit's horizontal distance in each of ``sectors`` equal azimuth sectors of the lidar's frame
(:meth:`PathEpisodes.sector_bounds`; azimuth 0 ahead, positive to port: VRX's fan starts astern at −π, so
sector 0 is astern, the sectors turn through starboard to ahead and on through port).

Units SI; world ENU; body FLU; angles [rad].
"""

from __future__ import annotations

import functools
import math

import numpy as np

from usv_mujoco.envs.path_kernel import (
    lidar_sectors,
    path_episode_observer,
    path_episode_step,
    path_observations_into,
    tick_due,
)
from usv_mujoco.errors import UsvError
from usv_mujoco.tasks.kernels.path import CROSSED, K_COLLISIONS, K_FINISHED, K_LAST, KEEPER_START, PROBE_START
from usv_mujoco.world.contacts import COLLISION_BUFFER, CONTACT_SENSOR_RATE

__all__ = ["PathEpisodes", "fleet_scenery", "watched_geoms"]


def fleet_scenery(objects):
    """The fleet's ``scenery`` hook that adds the course's buoys (fixed objects only) to a group's spec."""
    from usv_mujoco.world.scene import add_objects

    for o in objects:
        if o.movable or o.buoyancy_of() is not None:
            raise UsvError(f"object {o.name!r}: an environment's objects must be fixed (it floats or moves)")
    return functools.partial(add_objects, objects=tuple(objects))


def watched_geoms(vessel) -> tuple[str, ...]:
    """The names of the hull geoms VRX's contact sensor watches (:func:`usv_mujoco.world.contacts.hull_geoms`)."""
    from usv_mujoco.world.contacts import hull_geoms

    return tuple(vessel.model.geom(int(g)).name for g in hull_geoms(vessel.model, vessel.body_id))


class PathEpisodes:
    """Follow the path's per-vessel state of a batch of ``n`` on ``fleet`` (module docstring).

    Args:
        task: the batch's :class:`usv_mujoco.envs.core.TaskDefinition` (its ``course``, ``clock``, ``points``,
            ``bonus``, ``penalty``).
        lidar: the vessel's :class:`usv_mujoco.sensors.lidar.LidarSpec`.
        sectors: azimuth sectors of the observation's lidar part.
        arrays: the batch's bookkeeping arrays (``active``, ``clock``, ``score``: shared, updated in place).
    """

    def __init__(self, task, fleet, n: int, lidar, sectors: int, arrays: dict) -> None:
        from usv_mujoco.sensors.lidar import Lidar

        self.fleet, self.n, self.arrays = fleet, n, arrays
        self.gates = np.ascontiguousarray(task.course.gate_rows(), dtype=float)
        self.gate_state = np.zeros((n, len(self.gates)))
        self.keeper = np.zeros((n, 6))
        self.probe = np.zeros((n, 4))
        self.constants = np.array([task.points, task.bonus, task.penalty], dtype=float)
        self.phases = task.clock.as_array()
        #: the contact sensor's period and VRX's collision buffer [s] (an array: the compiled observer's too)
        self.timing = np.array([1.0 / CONTACT_SENSOR_RATE, COLLISION_BUFFER])
        self.touch_next = np.zeros(n)
        self.touch_last = np.zeros(n)
        self.lidar = Lidar(lidar)
        self.lidar_period = 1.0 / lidar.rate
        self.lidar_next = np.zeros(n)
        self.lidar_rngs = [np.random.default_rng(0) for _ in range(n)]
        self.max_range = float(lidar.range[1])
        self.sectors = np.full((n, sectors), self.max_range)
        low, high = lidar.horizontal
        azimuths = lidar.azimuths()
        width = (high - low) / sectors if high > low else 1.0
        self.sector_of = np.minimum(np.floor((azimuths - low) / width), sectors - 1).astype(np.int64).clip(0)
        self.cos_elevation = np.cos(lidar.elevations())
        self._observers: dict[int, object] = {}
        for i in range(n):
            self._clear(i)

    def sector_bounds(self) -> np.ndarray:
        """(sectors, 2) azimuth bounds [rad] of each sector in the lidar's frame (0 ahead, positive to port)."""
        low, high = self.lidar.spec.horizontal
        edges = np.linspace(low, high, self.sectors.shape[1] + 1)
        return np.stack([edges[:-1], edges[1:]], axis=1)

    def _clear(self, i: int) -> None:
        self.gate_state[i] = 0.0
        self.keeper[i] = KEEPER_START
        self.probe[i] = PROBE_START
        self.touch_next[i] = self.timing[0]  # the contact sensor's first update one period in
        self.touch_last[i] = -math.inf
        self.lidar_next[i] = self.lidar_period
        self.sectors[i] = self.max_range

    def observer(self, group):
        """The compiled observer of ``group``'s loop (:func:`path_episode_observer`; made once per group)."""
        made = self._observers.get(id(group))
        if made is None:
            from usv_mujoco.physics.callbacks import CompiledControl

            a = self.arrays
            made = self._observers[id(group)] = CompiledControl.over(
                path_episode_observer.address, group.start, len(group.qadr), self.n, len(self.gates),
                group.touch.shape[1], len(group.data.sensordata), group.qadr, group.data.sensordata,
                np.ascontiguousarray(group.touch), a["active"], a["clock"], self.gates, self.gate_state,
                self.constants, self.phases, self.keeper, self.probe, self.touch_next, self.touch_last, self.timing,
                a["score"],
            )  # fmt: skip
        return made

    def reset(self, i: int, rng: np.random.Generator) -> None:
        """Vessel ``i``'s course from the start, its lidar's noise from ``rng``, and a first scan (the vessel
        already at its start)."""
        self._clear(i)
        self.lidar_rngs[i] = np.random.default_rng(int(rng.integers(0, 2**63)))
        self._scan(i)

    def after_step(self) -> None:
        """The scoring of every vessel after a physics step stepped in Python (the one definition)."""
        a = self.arrays
        for g in self.fleet.groups:
            path_episode_step(g.start, g.data.qpos, g.qadr, g.data.sensordata, g.touch, a["active"], a["clock"],
                              self.gates, self.gate_state, self.constants, self.phases, self.keeper, self.probe,
                              self.touch_next, self.touch_last, self.timing[0], self.timing[1],
                              a["score"])  # fmt: skip

    def after_control_step(self, active: np.ndarray) -> None:
        """The scans due on each active vessel's clock (taken at the end of the control step they fall in)."""
        clock = self.arrays["clock"]
        for i in np.nonzero(active)[0]:
            if tick_due(self.lidar_next, i, clock[i], self.lidar_period):
                self._scan(int(i))

    def _scan(self, i: int) -> None:
        group, j = self.fleet.locate(i)
        self.lidar.rng = self.lidar_rngs[i]
        ranges = self.lidar.scan(group.model, group.data, int(group.qadr[j]))
        lidar_sectors(ranges, self.cos_elevation, self.sector_of, self.max_range, self.sectors[i])

    def finished(self) -> np.ndarray:
        """(n,) int64: whether each vessel's course is over (its last gate crossed or invalidated)."""
        return (self.keeper[:, K_FINISHED] != 0.0).astype(np.int64)

    # ------------------------------------------------------------ observations
    def names(self) -> tuple[str, ...]:
        return ("gate_dx_body", "gate_dy_body", "gate_sin_heading_error", "gate_cos_heading_error",
                *(f"lidar_sector_{k:02d}" for k in range(self.sectors.shape[1])))  # fmt: skip

    def bounds(self, distance: float) -> tuple[list[float], list[float]]:
        """(low, high) of :meth:`names`' entries (``distance`` [m]: the gate offsets' bound)."""
        s = self.sectors.shape[1]
        return [-distance, -distance, -1.0, -1.0, *([0.0] * s)], [distance, distance, 1.0, 1.0, *([self.max_range] * s)]

    def observations_into(self, seen, running_at, steps, task_steps, low, high, out) -> None:
        path_observations_into(seen, self.gates, self.gate_state, self.keeper, self.sectors, running_at, steps,
                               task_steps, low, high, out)  # fmt: skip

    def infos(self) -> dict[str, np.ndarray]:
        """:meth:`info` of every vessel, as arrays (the vector environment's ``info``)."""
        return {"gates_crossed": np.count_nonzero(self.gate_state == CROSSED, axis=1),
                "gate": self.keeper[:, K_LAST].astype(np.int64),
                "collisions": self.keeper[:, K_COLLISIONS].astype(np.int64),
                "last_collision_t": self.touch_last.copy()}  # fmt: skip

    def info(self, i: int) -> dict:
        """Vessel ``i``'s course so far: gates crossed, the last gate crossed or invalidated (−1: none),
        collisions counted and the time of the last one [s] on its clock (−inf: none yet; not NaN, which is
        unequal to itself: Gymnasium's checker compares two infos)."""
        return {"gates_crossed": int(np.count_nonzero(self.gate_state[i] == CROSSED)),
                "gate": int(self.keeper[i, K_LAST]), "collisions": int(self.keeper[i, K_COLLISIONS]),
                "last_collision_t": float(self.touch_last[i])}  # fmt: skip
