"""VRX's acoustic tracking score, compiled: the one definition (VRX_TASKS_MORE.md §6, VRX's
``AcousticTrackingScoringPlugin``).

A pinger swims a loop; the vessel has to stay near it. After every physics step while running (the state of
:func:`usv_mujoco.tasks.kernels.score.task_state_of`) the 2-D distance e_k from base_link's origin to the
pinger's is added to a sum and the score is the mean so far, Σ e_k / k [m]. The task ends only at the end of
running: after its last step (or, past it, at once) the score becomes S + p·n (n the collisions VRX counted,
in any state; p = 1, VRX's ``obstacle_penalty``) if that is above 0. Lower is better.

A **keeper** holds [sum of e_k [m], samples k, score (NaN before running), finished (0/1), collisions counted
(written by the collision counter)]; a **probe** the log's columns [state index (3 once finished), pinger x,
pinger y [m], e [m], collisions, score so far].
"""

from __future__ import annotations

import math

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sim_time import TIME_SLACK
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING, task_state_of

__all__ = ["TRACKING_CONTEXT_SIZE", "tracking_observer", "tracking_step"]

#: keeper slots
K_SUM, K_SAMPLES, K_SCORE, K_FINISHED, K_COLLISIONS = range(5)


@compiled
def _timed_out(penalty, keeper):
    keeper[K_FINISHED] = 1.0
    if not math.isnan(keeper[K_SCORE]):
        late = keeper[K_SCORE] + penalty * keeper[K_COLLISIONS]
        if late > 0.0:
            keeper[K_SCORE] = late


@compiled
def tracking_step(t, qpos, qa, pa, clock, penalty, keeper, probe):
    """Score base_link's origin (``qpos[qa:qa+2]``) against the pinger's (``qpos[pa:pa+2]``) after the step that
    ended at ``t`` (module docstring); ``clock``: initial, ready, running [s]; ``penalty``: p per collision."""
    phase = task_state_of(t, clock[0], clock[1], clock[2])
    dx, dy = qpos[pa] - qpos[qa], qpos[pa + 1] - qpos[qa + 1]
    e = math.sqrt(dx * dx + dy * dy)
    if phase == RUNNING and keeper[K_FINISHED] == 0.0:
        keeper[K_SUM] += e
        keeper[K_SAMPLES] += 1.0
        keeper[K_SCORE] = keeper[K_SUM] / keeper[K_SAMPLES]
        if t >= clock[0] + clock[1] + clock[2] - TIME_SLACK:  # the last running step: timed out
            _timed_out(penalty, keeper)
    elif phase == FINISHED and keeper[K_FINISHED] == 0.0:
        _timed_out(penalty, keeper)
    probe[0] = FINISHED if keeper[K_FINISHED] != 0.0 else phase
    probe[1] = qpos[pa]
    probe[2] = qpos[pa + 1]
    probe[3] = e
    probe[4] = keeper[K_COLLISIONS]
    probe[5] = keeper[K_SCORE]


#: the int64 context of :func:`tracking_observer`: addresses of the clock (3), the constants (pinger's qpos
#: address, p, nq), the keeper (5) and the probe (6)
TRACKING_CONTEXT_SIZE = 4


@observer
def tracking_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`tracking_step` as an observer of the compiled loop (the whole ``qpos``: the pinger's too)."""
    c = int64_array(context, TRACKING_CONTEXT_SIZE)
    clock = float64_array(c[0], 3)
    constants = float64_array(c[1], 3)
    keeper = float64_array(c[2], 5)
    probe = float64_array(c[3], 6)
    qpos = float64_array(qpos_address, int(constants[2]))
    tracking_step(t, qpos, qa, int(constants[0]), clock, constants[1], keeper, probe)
    return 0
