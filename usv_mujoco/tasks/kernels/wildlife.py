"""VRX's wildlife encounter score, compiled: the one definition (VRX_TASKS_MORE.md §3, VRX's
``WildlifeScoringPlugin``).

Each animal has a goal: avoid (a crocodile), circle clockwise (a platypus) or counter-clockwise (a turtle),
and a state: never engaged, engaged, not engaged (any more) or circled. After every physics step while
running (the state of :func:`usv_mujoco.tasks.kernels.score.task_state_of`) and not finished, the score is
S = min(running, t − t_run) [s], and for every animal in turn:

1. a collision counted since the last step (VRX: any, in any state) sets its gate count to 0;
2. a circled animal is left as it is; with d the 3-D distance from base_link's origin to the animal's origin:
   never or not engaged → engaged when d <= r (nothing else that step); engaged → not engaged when d > r (the
   count back to 0); an engaged animal to avoid is left there; an engaged animal to circle has 8 virtual gates
   from its centre out to r at the angles α_j = jπ/4, whose crossing direction is the counter-clockwise
   tangent (yaw α_j + π/2, :func:`usv_mujoco.tasks.kernels.path.gate_side` on the gate's middle and width r):
   a BEFORE → AFTER transition counts +1 for a counter-clockwise goal (0 for a clockwise one), AFTER → BEFORE
   +1 for a clockwise goal (0 for the other); at 8 the animal is circled. A gate remembers its last state
   (CROSSED after a crossing), updated only while its animal is engaged.

When every animal to circle is circled the task finishes: S := S − bonus, bonus = b (30 s) for each animal
to avoid never engaged and each animal circled. After the last running step (the step that ends at the end of
running: timed out), S := S − bonus if that is above 0. Lower is better.

Arrays: ``animals`` (n,) int64 the animals' ``qpos`` addresses; ``goals`` (n,) :data:`AVOID`, :data:`CLOCKWISE`
or :data:`COUNTER_CLOCKWISE`; ``gates`` (8, 4) each gate's middle offset from the animal (x, y) [m] and
(cos, sin) of its yaw (:func:`virtual_gates`); ``status`` (n, 10) per animal its state, its gate count and its
8 gates' states; a **keeper** [score (NaN before running), finished (0/1), collisions counted (written by the
collision counter), collisions seen]; a **probe** of the log's columns [state index (3 once finished), score
so far, collisions, then per animal its x, y, z [m], state, gate count].
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sim_time import TIME_SLACK
from usv_mujoco.tasks.kernels.path import AFTER, BEFORE, CROSSED, gate_side
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING, task_state_of

__all__ = ["AVOID", "CIRCLED", "CLOCKWISE", "COUNTER_CLOCKWISE", "ENGAGED", "GATES", "NEVER_ENGAGED",
           "NOT_ENGAGED", "WILDLIFE_CONTEXT_SIZE", "virtual_gates", "wildlife_bonus", "wildlife_observer",
           "wildlife_step"]  # fmt: skip

AVOID, CLOCKWISE, COUNTER_CLOCKWISE = range(3)
NEVER_ENGAGED, ENGAGED, NOT_ENGAGED, CIRCLED = range(4)
#: the virtual gates around an animal to circle
GATES = 8
#: keeper slots
K_SCORE, K_FINISHED, K_COLLISIONS, K_SEEN = range(4)
#: probe columns before the animals', and per animal
PROBE_HEAD, PROBE_PER_ANIMAL = 3, 5


def virtual_gates(radius: float) -> np.ndarray:
    """(8, 4) the gates of an animal circled within ``radius`` [m]: gate j from the animal's centre to
    radius (cos α_j, sin α_j), α_j = jπ/4: its middle's offset (x, y) [m] and (cos, sin) of its crossing yaw,
    the yaw VRX takes of ẑ × (left − right) (the counter-clockwise tangent)."""
    rows = np.zeros((GATES, 4))
    for j in range(GATES):
        alpha = 2.0 * math.pi / GATES * j
        ox, oy = radius * math.cos(alpha), radius * math.sin(alpha)
        yaw = math.atan2(ox, -oy)  # v1 = -(ox, oy) normalised, v2 = -ẑ × v1 = (v1_y, -v1_x)
        rows[j] = (ox / 2.0, oy / 2.0, math.cos(yaw), math.sin(yaw))
    return rows


@compiled
def wildlife_bonus(goals, status, bonus):
    """The time bonus [s]: ``bonus`` per animal to avoid never engaged and per animal circled."""
    total = 0.0
    for i in range(goals.shape[0]):
        if (goals[i] == AVOID and status[i, 0] == NEVER_ENGAGED) or (goals[i] != AVOID and status[i, 0] == CIRCLED):
            total += bonus
    return total


@compiled
def timed_out(goals, status, bonus, keeper):
    """The end of running without finishing: the score less the bonus where that stays above 0 (VRX's timeout
    score), finished."""
    keeper[K_FINISHED] = 1.0
    if not math.isnan(keeper[K_SCORE]):
        late = keeper[K_SCORE] - wildlife_bonus(goals, status, bonus)
        if late > 0.0:
            keeper[K_SCORE] = late


@compiled
def wildlife_step(t, qpos, qa, clock, animals, goals, gates, radius, bonus, status, keeper, probe):
    """Score base_link's origin (``qpos[qa:qa+3]``) after the step that ended at ``t`` (module docstring);
    ``clock``: initial, ready, running [s]; ``radius``: the engagement distance r [m]; ``bonus``: b [s]."""
    phase = task_state_of(t, clock[0], clock[1], clock[2])
    x, y, z = qpos[qa], qpos[qa + 1], qpos[qa + 2]
    n = animals.shape[0]
    if phase == RUNNING and keeper[K_FINISHED] == 0.0:
        keeper[K_SCORE] = min(clock[2], t - (clock[0] + clock[1]))
        collided = keeper[K_COLLISIONS] > keeper[K_SEEN]
        keeper[K_SEEN] = keeper[K_COLLISIONS]
        completed = True
        for i in range(n):
            s = status[i]
            if collided:
                s[1] = 0.0
            a = animals[i]
            ax, ay = qpos[a], qpos[a + 1]
            if s[0] != CIRCLED:
                dx, dy, dz = x - ax, y - ay, z - qpos[a + 2]
                d = math.sqrt(dx * dx + dy * dy + dz * dz)
                if s[0] == NEVER_ENGAGED or s[0] == NOT_ENGAGED:
                    if d <= radius:
                        s[0] = ENGAGED
                elif d > radius:
                    s[0] = NOT_ENGAGED
                    s[1] = 0.0
                elif goals[i] != AVOID:
                    for j in range(GATES):
                        g = gates[j]
                        side = gate_side(ax + g[0], ay + g[1], g[2], g[3], radius, x, y)
                        last = s[2 + j]
                        if side == AFTER and last == BEFORE:
                            side = CROSSED
                            s[1] = s[1] + 1.0 if goals[i] == COUNTER_CLOCKWISE else 0.0
                        elif side == BEFORE and last == AFTER:
                            side = CROSSED
                            s[1] = s[1] + 1.0 if goals[i] == CLOCKWISE else 0.0
                        if s[1] == GATES:
                            s[0] = CIRCLED
                        s[2 + j] = side
            if goals[i] != AVOID and s[0] != CIRCLED:
                completed = False
        if completed:
            keeper[K_SCORE] -= wildlife_bonus(goals, status, bonus)
            keeper[K_FINISHED] = 1.0
        elif t >= clock[0] + clock[1] + clock[2] - TIME_SLACK:  # the last running step: timed out
            timed_out(goals, status, bonus, keeper)
    elif phase == FINISHED and keeper[K_FINISHED] == 0.0:  # past the end unscored (no running step): timed out
        timed_out(goals, status, bonus, keeper)
    probe[0] = FINISHED if keeper[K_FINISHED] != 0.0 else phase
    probe[1] = keeper[K_SCORE]
    probe[2] = keeper[K_COLLISIONS]
    for i in range(n):
        a = animals[i]
        k = PROBE_HEAD + PROBE_PER_ANIMAL * i
        probe[k] = qpos[a]
        probe[k + 1] = qpos[a + 1]
        probe[k + 2] = qpos[a + 2]
        probe[k + 3] = status[i, 0]
        probe[k + 4] = status[i, 1]


#: the int64 context of :func:`wildlife_observer`: addresses of the clock (3), the animals' addresses (n) and
#: n, the goals (n), the gates (8, 4), the constants (r, b), the status (n, 10), the keeper (4), the probe
WILDLIFE_CONTEXT_SIZE = 9


@observer
def wildlife_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`wildlife_step` as an observer of the compiled loop (the whole ``qpos``: the animals' too)."""
    c = int64_array(context, WILDLIFE_CONTEXT_SIZE)
    n = c[2]
    clock = float64_array(c[0], 3)
    animals = int64_array(c[1], n)
    goals = float64_array(c[3], n)
    gates = float64_array(c[4], (GATES, 4))
    constants = float64_array(c[5], 3)
    status = float64_array(c[6], (n, 2 + GATES))
    keeper = float64_array(c[7], 4)
    probe = float64_array(c[8], PROBE_HEAD + PROBE_PER_ANIMAL * n)
    qpos = float64_array(qpos_address, int(constants[2]))
    wildlife_step(t, qpos, qa, clock, animals, goals, gates, constants[0], constants[1], status, keeper, probe)
    return 0
