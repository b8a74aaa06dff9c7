"""The hull's collisions with objects in the water, counted as VRX counts them (VRX_TASKS_MORE.md §0).

VRX's WAM-V carries a contact sensor on base_link, updated at 5 Hz, watching the hull's collision shapes; a
contact counts when one of its two shapes is a hull collision and more than 3 s have passed since the last
counted one (the worlds' ``<collision_buffer>`` is never read: the buffer is 3 s), in every state of the
task. Here MuJoCo's own collision detection finds the contacts; every 0.2 s (the sensor's period, from the
first one period in) the counter looks at the contacts of that moment: any between one of base_link's collision
geoms (:func:`hull_geoms`) and anything else counts, under the same 3 s rule (times compared to within
:data:`usv_mujoco.sim_time.TIME_SLACK`: 750 steps of 4 ms are 3 s, not more).

A periodic sampler of the step loop (:class:`usv_mujoco.runs.drivers.Observed`), like the lidar: it writes
the count into ``out[slot]`` as well (a task's compiled score reads it there: follow the path's penalty).
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.sim_time import TIME_SLACK, Ticks

__all__ = ["CONTACT_SENSOR_RATE", "COLLISION_BUFFER", "CollisionCounter", "hull_geoms"]

#: VRX's contact sensor update rate [Hz] and the least time between two counted collisions [s]
CONTACT_SENSOR_RATE = 5.0
COLLISION_BUFFER = 3.0


#: the name that marks base_link's own collision shapes in a converted model (``<link>_collision_<i>``)
BASE_LINK_COLLISION = "base_link_collision_"


def hull_geoms(model, hull_body: int) -> np.ndarray:
    """The ids of the collision geoms VRX's contact sensor watches: base_link's own collision shapes (VRX: its 7
    ``base_link`` collisions; the converter merges the fixed links into the hull body, so the batteries' and
    engines' boxes are there too, and are left out by name); a model without such names: every collision geom
    (contype or conaffinity set) of the hull body."""
    colliding = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == hull_body
                 and (model.geom_contype[g] or model.geom_conaffinity[g])]  # fmt: skip
    own = [g for g in colliding if (model.geom(g).name or "").startswith(BASE_LINK_COLLISION)]
    return np.array(own or colliding, dtype=np.int64)


class CollisionCounter:
    """VRX's collision count of the hull of ``sim`` (module docstring); ``out``: an array whose ``slot`` gets
    the count too (None: none)."""

    def __init__(self, sim, out: np.ndarray | None = None, slot: int = 0) -> None:
        self.hull = hull_geoms(sim.model, sim.body)
        self.ticks = Ticks(sim.time, 1.0 / CONTACT_SENSOR_RATE)  # its first update one period in (as the lidar's)
        self.last: float = -math.inf
        self.count = 0
        #: the times [s] of the collisions counted
        self.times: list[float] = []
        self.out, self.slot = out, slot

    def steps_to_next(self, sim) -> int:
        """Physics steps until the sensor's next update (0: now)."""
        return self.ticks.steps_to_next(sim.time, sim.dt)

    def after_step(self, sim) -> None:
        t = sim.time
        if not self.ticks.due(t):
            return
        data = sim.data
        n = data.ncon
        touching = n > 0 and bool(np.any(np.isin(data.contact.geom1[:n], self.hull)
                                         | np.isin(data.contact.geom2[:n], self.hull)))  # fmt: skip
        if touching and t - self.last > COLLISION_BUFFER + TIME_SLACK:  # 3 s to the step is not more than 3 s
            self.count += 1
            self.last = t
            self.times.append(float(t))
            if self.out is not None:
                self.out[self.slot] = self.count
