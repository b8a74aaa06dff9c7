"""VRX's acoustic perception score, compiled: the one definition (VRX_TASKS_MORE.md §5, VRX's
``AcousticPerceptionScoringPlugin``).

A pinger sits at a fixed world point under the water; the vessel has to come within ``goal_tolerance`` (3 m)
of it, in three dimensions, from base_link's origin (the model pose VRX measures from). After the physics
step that ended at time t (its state by :func:`usv_mujoco.tasks.kernels.score.task_state_of`, as every task
here scores it):

- while running and not finished, the score is the elapsed running time, t − (initial + ready) [s];
- in any state, once the 3-D distance is within the tolerance the task finishes: the score stays at its
  last value (0 if running had not started: VRX's score starts at 0);
- running to its end without that, the score is the running duration's elapsed time (VRX: ≈ 300).

Lower is better; there is no collision penalty and nothing to report. A **keeper** array holds
[finished (0/1), score (NaN before running)]; a **probe** array the log's task columns: [state index
(3 once finished), distance to the pinger [m], score so far]. The same function runs after a Python step and
inside the kernel's compiled loop (:func:`acoustic_observer`).

Units: positions [m] world ENU, times [s].
"""

from __future__ import annotations

import math

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING, task_state_of

__all__ = ["ACOUSTIC_CONTEXT_SIZE", "acoustic_observer", "acoustic_step"]


@compiled
def acoustic_step(t, x, y, z, clock, pinger, tolerance, keeper, probe):
    """Score base_link's origin (x, y, z) after the step that ended at ``t`` (module docstring); ``clock``:
    initial, ready, running durations [s]; ``pinger`` (3,) its world position [m]; ``tolerance`` [m]."""
    state = task_state_of(t, clock[0], clock[1], clock[2])
    dx, dy, dz = x - pinger[0], y - pinger[1], z - pinger[2]
    distance = math.sqrt(dx * dx + dy * dy + dz * dz)
    if keeper[0] == 0.0:
        if state == RUNNING:
            keeper[1] = t - (clock[0] + clock[1])
        if distance <= tolerance or state == FINISHED:
            keeper[0] = 1.0
            if math.isnan(keeper[1]):
                keeper[1] = 0.0
    probe[0] = FINISHED if keeper[0] != 0.0 else state
    probe[1] = distance
    probe[2] = keeper[1]


#: the int64 context of :func:`acoustic_observer`: addresses of the clock (3), the pinger and tolerance (4),
#: the keeper (2) and the probe (3)
ACOUSTIC_CONTEXT_SIZE = 4


@observer
def acoustic_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`acoustic_step` on base_link's origin as an observer of the compiled loop."""
    c = int64_array(context, ACOUSTIC_CONTEXT_SIZE)
    clock = float64_array(c[0], 3)
    target = float64_array(c[1], 4)
    keeper = float64_array(c[2], 2)
    probe = float64_array(c[3], 3)
    qpos = float64_array(qpos_address, qa + 7)
    acoustic_step(t, qpos[qa], qpos[qa + 1], qpos[qa + 2], clock, target[0:3], target[3], keeper, probe)
    return 0
