"""Acoustic perception scored every physics step: the task's monitor and its score recomputed from a log.

:class:`AcousticMonitor` is the step observer of an acoustic perception run (as
:class:`usv_mujoco.tasks.runner.TaskMonitor` is of the pose tasks): after every physics step, in Python or
inside the kernel's compiled loop, the one definition (:func:`usv_mujoco.tasks.kernels.acoustic.acoustic_step`)
updates the score and the log's task columns: ``task_state`` (3 from the step the task finished),
``pinger_distance`` [m] (3-D, base_link's origin) and ``score`` [s]. It is also the run's end condition
(``finished``): the run stops at the end of the control period in which the vessel came within the tolerance.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from usv_mujoco.tasks.kernels.acoustic import acoustic_step
from usv_mujoco.tasks.kernels.score import FINISHED
from usv_mujoco.tasks.scoring import STATES, TaskClock

__all__ = ["AcousticMonitor", "finish_time"]


class AcousticMonitor:
    """The score of acoustic perception (module docstring) for a pinger at ``pinger`` (x, y, z [m] world ENU),
    finished within ``tolerance`` [m], on the life cycle ``clock``."""

    columns = ("task_state", "pinger_distance", "score")

    def __init__(self, pinger, tolerance: float, clock: TaskClock) -> None:
        from usv_mujoco.runs.log import LogExtras

        self.pinger = tuple(float(c) for c in pinger)
        self.tolerance = float(tolerance)
        self._clock = clock.as_array()
        self._target = np.array([*self.pinger, self.tolerance])
        #: [finished (0/1), score so far (NaN before running)]
        self.keeper = np.array([0.0, math.nan])
        #: the task columns now: state index, distance [m], score [s]
        self.probe = np.array([0.0, math.nan, math.nan])
        self.log_extras = LogExtras.of_probe(self.columns, self.probe)
        self._observer: Any = None

    @property
    def finished(self) -> bool:
        """Whether the task has finished (the run's end condition)."""
        return self.keeper[0] != 0.0

    @property
    def score(self) -> float:
        """The score so far [s]: the running time elapsed, frozen when the task finished (NaN before running)."""
        return float(self.keeper[1])

    @property
    def state(self) -> str:
        return STATES[int(self.probe[0])]

    def after_step(self, sim) -> None:
        x, y, z = (float(c) for c in sim.data.qpos[sim.qpos_address : sim.qpos_address + 3])
        acoustic_step(sim.time, x, y, z, self._clock, self._target[:3], self.tolerance, self.keeper, self.probe)

    def compiled_observer(self, sim, n_steps: int):
        if self._observer is None:
            from usv_mujoco.physics.callbacks import CompiledControl
            from usv_mujoco.tasks.kernels.acoustic import acoustic_observer

            self._observer = CompiledControl.over(acoustic_observer.address, self._clock, self._target, self.keeper,
                                                  self.probe)  # fmt: skip
        return self._observer

    def collect(self, sim) -> None:
        pass


def finish_time(t, states) -> float | None:
    """The time [s] of the first logged step in state ``finished`` (the log's ``t`` and ``task_state``), else
    None (the task ran to its end without finishing)."""
    done = np.flatnonzero(np.asarray(states) == FINISHED)
    return float(np.asarray(t)[done[0]]) if done.size else None
