"""Follow the path scored every physics step: the task's monitor (the one definition is
:func:`usv_mujoco.tasks.kernels.path.path_step`, in Python or inside the kernel's compiled loop).

The log gains ``task_state`` (3 once the last gate is dealt with), ``gate`` (the last gate crossed or
invalidated, −1: none), ``collisions`` (VRX's count: :class:`usv_mujoco.world.contacts.CollisionCounter`, which
writes it into the monitor's keeper) and ``score``. The monitor is the run's end condition (``finished``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from usv_mujoco.tasks.kernels.path import K_COLLISIONS, KEEPER_START, PROBE_START, path_step
from usv_mujoco.tasks.scoring import STATES, TaskClock

__all__ = ["PathMonitor"]


class PathMonitor:
    """The score of follow the path on the gates of ``course`` (:class:`usv_mujoco.tasks.course.Course`) with
    VRX's ``points``, ``bonus`` and ``penalty``, on the life cycle ``clock``."""

    columns = ("task_state", "gate", "collisions", "score")

    def __init__(self, course, clock: TaskClock, points: float, bonus: float, penalty: float) -> None:
        from usv_mujoco.runs.log import LogExtras

        self.course = course
        self._clock = clock.as_array()
        self.gates = np.ascontiguousarray(course.gate_rows())
        self.state = np.zeros(len(self.gates))
        self._constants = np.array([points, bonus, penalty], dtype=float)
        #: [score, last gate, last gate crossed correctly, collisions penalised, finished, collisions counted]
        self.keeper = np.array(KEEPER_START)
        self.probe = np.array(PROBE_START)
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        self._observer: Any = None

    #: where the collision counter writes its count
    collision_slot = K_COLLISIONS

    @property
    def finished(self) -> bool:
        return self.keeper[4] != 0.0

    @property
    def score(self) -> float:
        return float(self.keeper[0])

    @property
    def gates_crossed(self) -> int:
        from usv_mujoco.tasks.kernels.path import CROSSED

        return int(np.count_nonzero(self.state == CROSSED))

    @property
    def task_state(self) -> str:
        return STATES[int(self.probe[0])]

    def after_step(self, sim) -> None:
        x, y = (float(c) for c in sim.data.qpos[sim.qpos_address : sim.qpos_address + 2])
        c = self._constants
        path_step(sim.time, x, y, self._clock, self.gates, self.state, c[0], c[1], c[2], self.keeper, self.probe)

    def compiled_observer(self, sim, n_steps: int):
        if self._observer is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.path import path_observer

            self._observer = CompiledControl.over(path_observer.address, self._clock, self.gates, len(self.gates),
                                                  self.state, self._constants, self.keeper, self.probe)  # fmt: skip
        return self._observer

    def collect(self, sim) -> None:
        pass
