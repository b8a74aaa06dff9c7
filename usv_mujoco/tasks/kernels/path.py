"""VRX's follow-the-path score, compiled: the one definition (VRX_TASKS_MORE.md §2, VRX's
``NavigationScoringPlugin``).

A gate k joins its left marker L (red) and right marker R (world positions): its centre m = (L + R)/2, its
width w = |L − R| (3-D), its crossing direction the yaw of ẑ × (L − R). The vessel's position p (base_link's
origin) in the gate's frame, e = R_z(yaw)ᵀ (p − m): OUTSIDE when |e_y| > w/2, else AFTER when e_x ≥ 0, else
BEFORE. After every physics step while running (the state of :func:`usv_mujoco.tasks.kernels.score.task_state_of`)
and not finished:

1. new collisions since the last step cost C each: S := max(0, S − C·Δn);
2. the gates after the last crossed (or invalidated) one are visited in order, gates k ≥ 1 only once gate 0
   is crossed; a gate crossed or invalid is passed over; a BEFORE → AFTER transition crosses it: +P, +B when
   k ≥ 1 follows the last gate crossed correctly, +B more and the task finished when it is the last gate;
   an AFTER → BEFORE transition of a gate k ≥ 1 invalidates it (the bonus chain broken; the last gate:
   finished); either ends the visit; otherwise the gate's state is its classification.

A skipped gate is never scored later. VRX's worlds: P = 10, B = 1, C = 3. Arrays: ``gates`` (n, 6) rows of
[m_x, m_y, cos yaw, sin yaw, w, 0]; ``state`` (n,) each gate's state (:data:`OUTSIDE` ...); a **keeper**
[score, last gate crossed (−1: none), last gate crossed correctly (−1e9: none), collisions penalised,
finished (0/1), collisions counted (written by the collision counter)]; a **probe** of the log's columns
[state index (3 once finished), last gate crossed, collisions, score so far (NaN before running)].
"""

from __future__ import annotations

import math

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING, task_state_of

__all__ = ["AFTER", "BEFORE", "CROSSED", "INVALID", "KEEPER_START", "OUTSIDE", "PATH_CONTEXT_SIZE", "PROBE_START",
           "gate_side", "path_observer",
           "path_step"]  # fmt: skip

OUTSIDE, BEFORE, AFTER, CROSSED, INVALID = range(5)
#: keeper slots
K_SCORE, K_LAST, K_LAST_GOOD, K_PENALISED, K_FINISHED, K_COLLISIONS = range(6)
#: VRX's "no gate crossed correctly yet" (its INT_MIN)
NO_GATE = -1e9
#: a keeper and a probe before the task starts: no score yet (NaN until running), no gate, no collision
KEEPER_START = (math.nan, -1.0, NO_GATE, 0.0, 0.0, 0.0)
PROBE_START = (0.0, -1.0, 0.0, math.nan)


@compiled
def gate_side(gx, gy, cos_yaw, sin_yaw, width, x, y):
    """OUTSIDE, BEFORE or AFTER of the point (x, y) [m] for a gate centred at (gx, gy) with crossing yaw
    (cos, sin) and ``width`` [m] (module docstring)."""
    ex, ey = x - gx, y - gy
    along = cos_yaw * ex + sin_yaw * ey
    across = -sin_yaw * ex + cos_yaw * ey
    if abs(across) <= width / 2.0:
        return AFTER if along >= 0.0 else BEFORE
    return OUTSIDE


@compiled
def path_step(t, x, y, clock, gates, state, points, bonus, penalty, keeper, probe):
    """Score base_link's position (x, y) after the step that ended at ``t`` (module docstring); ``clock``:
    initial, ready, running [s]; ``points``, ``bonus``, ``penalty``: P, B, C."""
    phase = task_state_of(t, clock[0], clock[1], clock[2])
    if phase == RUNNING and keeper[K_FINISHED] == 0.0:
        if math.isnan(keeper[K_SCORE]):
            keeper[K_SCORE] = 0.0
        fresh = keeper[K_COLLISIONS] - keeper[K_PENALISED]
        if fresh > 0.0:
            keeper[K_SCORE] = max(0.0, keeper[K_SCORE] - fresh * penalty)
            keeper[K_PENALISED] = keeper[K_COLLISIONS]
        n = gates.shape[0]
        for i in range(int(keeper[K_LAST]) + 1, n):
            g = gates[i]
            side = gate_side(g[0], g[1], g[2], g[3], g[4], x, y)
            if i != 0 and state[0] != CROSSED:
                break
            if state[i] == INVALID or state[i] == CROSSED:
                continue
            if side == AFTER and state[i] == BEFORE:
                state[i] = CROSSED
                keeper[K_SCORE] += points
                if i != 0 and i == keeper[K_LAST_GOOD] + 1:
                    keeper[K_SCORE] += bonus
                keeper[K_LAST] = i
                keeper[K_LAST_GOOD] = i
                if i == n - 1:
                    keeper[K_SCORE] += bonus
                    keeper[K_FINISHED] = 1.0
                break
            if i != 0 and side == BEFORE and state[i] == AFTER:
                state[i] = INVALID
                keeper[K_LAST_GOOD] = NO_GATE
                keeper[K_LAST] = i
                if i == n - 1:
                    keeper[K_FINISHED] = 1.0
                break
            state[i] = side
    probe[0] = FINISHED if keeper[K_FINISHED] != 0.0 else phase
    probe[1] = keeper[K_LAST]
    probe[2] = keeper[K_COLLISIONS]
    probe[3] = keeper[K_SCORE]


#: the int64 context of :func:`path_observer`: addresses of the clock (3), the gates (n, 6) and n, the gates'
#: states (n), the constants (P, B, C), the keeper (6) and the probe (4)
PATH_CONTEXT_SIZE = 7


@observer
def path_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`path_step` on base_link's position as an observer of the compiled loop."""
    c = int64_array(context, PATH_CONTEXT_SIZE)
    n = c[2]
    clock = float64_array(c[0], 3)
    gates = float64_array(c[1], (n, 6))
    state = float64_array(c[3], n)
    constants = float64_array(c[4], 3)
    keeper = float64_array(c[5], 6)
    probe = float64_array(c[6], 4)
    qpos = float64_array(qpos_address, qa + 2)
    path_step(t, qpos[qa], qpos[qa + 1], clock, gates, state, constants[0], constants[1], constants[2], keeper,
              probe)  # fmt: skip
    return 0
