"""VRX's scan-dock-deliver score, compiled: the one definition (VRX_TASKS_MORE.md §4, VRX's
``ScanDockScoringPlugin`` with gz-sim's ``PerformerDetector``).

The detectors are world-axis-aligned boxes (gz-sim ignores their yaw and the dock's; only their centres turn with
the dock), each a row (centre x, y, z, half sizes x, y, z) [m]; a performer is "in" while its own box (the vessel:
2 x 2 x 2 m around base_link's origin; the projectile: 0.057 m around its centre) touches the detector's
(gz-math's ``AxisAlignedBox::Intersects``, touching counts). After every physics step, unless finished:

1. while running (the vessel is registered as a performer when running starts), per bay its internal zone: on
   entering, its timer := t; on leaving, its timer := ∞; and its external zone's state ("at the entrance");
2. the holes (always: the projectile is a performer from the start): entering hole h sets the pending shooting
   bonus to its points (the last hole entered in a step);
3. a colour submission received (running: VRX listens from then on) and not yet processed: +10 if correct;
4. per bay in order: docked latches once t − timer >= the minimum dock time (10 s; VRX's whole nanoseconds: here
   within :data:`~usv_mujoco.sim_time.TIME_SLACK` of it); a docked bay at the entrance
   scores +15, +5 more if it is the correct bay, and finishes the task (one dock only);
5. the pending shooting bonus is added unless the task has just finished (and cleared).

The score changes only while running (VRX's ``SetScore``); it is NaN before, and the task finishes at the end of
running. Arrays: ``zones`` (n, 2, 6) each bay's internal and external zone; ``holes`` (m, 6) the hole detectors,
``points`` (m,) their bonuses; ``bays`` (n, 4) per bay its timer [s], docked (0/1), inside (0/1), at the entrance
(0/1); ``inside`` (m,) each hole's last state; the **keeper** [score, finished, colour (0 none, 1 correct, 2
wrong: pending; 3 processed), docked bay (1-based; 0 none), pending shooting bonus, correct bay (1-based),
collisions (VRX counts them here, scores none: written by the collision counter)]; the
**constants** [minimum dock time, colour, dock, correct dock points, nq]; a **probe** of the log's columns [state
index (3 once finished), score, docked bay, the projectile's x, y, z, collisions].
"""

from __future__ import annotations

import math

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sim_time import TIME_SLACK
from usv_mujoco.tasks.kernels.score import FINISHED, RUNNING, task_state_of

__all__ = ["SCAN_DOCK_CONTEXT_SIZE", "boxes_touch", "scan_dock_observer", "scan_dock_step"]

#: keeper slots
K_SCORE, K_FINISHED, K_COLOUR, K_DOCKED, K_SHOT, K_CORRECT, K_COLLISIONS = range(7)
#: colour states
NO_COLOUR, COLOUR_RIGHT, COLOUR_WRONG, COLOUR_DONE = range(4)
#: per-bay status columns
B_TIMER, B_DOCKED, B_INSIDE, B_ENTRANCE = range(4)
#: constants' slots
C_DOCK_TIME, C_COLOUR, C_DOCK, C_CORRECT, C_NQ = range(5)
#: the performers' half sizes [m]: the vessel's box (gz-sim's 2 m) and the projectile's (0.057 m)
VESSEL_HALF, BALL_HALF = 1.0, 0.0285
#: the probe's columns
PROBE_SIZE = 7


@compiled
def boxes_touch(x, y, z, half, box):
    """Whether the cube of half size ``half`` [m] around (x, y, z) touches the axis-aligned ``box`` (centre, half
    sizes)."""
    return (abs(x - box[0]) <= half + box[3] and abs(y - box[1]) <= half + box[4]
            and abs(z - box[2]) <= half + box[5])  # fmt: skip


@compiled
def scan_dock_step(t, qpos, qa, pa, clock, zones, holes, points, constants, bays, inside, keeper, probe):
    """Score the step that ended at ``t`` (module docstring): the vessel's base_link origin at ``qpos[qa:qa+3]``,
    the projectile's centre at ``qpos[pa:pa+3]``; ``clock``: initial, ready, running [s]."""
    phase = task_state_of(t, clock[0], clock[1], clock[2])
    px, py, pz = qpos[pa], qpos[pa + 1], qpos[pa + 2]
    if keeper[K_FINISHED] == 0.0:
        running = phase == RUNNING
        if running:
            if math.isnan(keeper[K_SCORE]):
                keeper[K_SCORE] = 0.0
            x, y, z = qpos[qa], qpos[qa + 1], qpos[qa + 2]
            for b in range(zones.shape[0]):
                now = boxes_touch(x, y, z, VESSEL_HALF, zones[b, 0])
                if now and bays[b, B_INSIDE] == 0.0:
                    bays[b, B_TIMER] = t
                elif not now and bays[b, B_INSIDE] != 0.0:
                    bays[b, B_TIMER] = math.inf
                bays[b, B_INSIDE] = 1.0 if now else 0.0
                bays[b, B_ENTRANCE] = 1.0 if boxes_touch(x, y, z, VESSEL_HALF, zones[b, 1]) else 0.0
        for h in range(holes.shape[0]):
            now = boxes_touch(px, py, pz, BALL_HALF, holes[h])
            if now and inside[h] == 0.0:
                keeper[K_SHOT] = points[h]
            inside[h] = 1.0 if now else 0.0
        if keeper[K_COLOUR] == COLOUR_RIGHT or keeper[K_COLOUR] == COLOUR_WRONG:
            if running and keeper[K_COLOUR] == COLOUR_RIGHT:
                keeper[K_SCORE] += constants[C_COLOUR]
            keeper[K_COLOUR] = COLOUR_DONE
        for b in range(zones.shape[0]):
            if bays[b, B_DOCKED] == 0.0 and t - bays[b, B_TIMER] >= constants[C_DOCK_TIME] - TIME_SLACK:
                bays[b, B_DOCKED] = 1.0
            if bays[b, B_DOCKED] != 0.0 and bays[b, B_ENTRANCE] != 0.0:
                if running:
                    keeper[K_SCORE] += constants[C_DOCK]
                    if keeper[K_CORRECT] == b + 1:
                        keeper[K_SCORE] += constants[C_CORRECT]
                keeper[K_DOCKED] = b + 1
                keeper[K_FINISHED] = 1.0
                break
        if keeper[K_SHOT] > 0.0:
            if running and keeper[K_FINISHED] == 0.0:  # VRX: SetScore does nothing once finished
                keeper[K_SCORE] += keeper[K_SHOT]
            keeper[K_SHOT] = 0.0
        if phase == FINISHED:  # the end of running
            keeper[K_FINISHED] = 1.0
    probe[0] = FINISHED if keeper[K_FINISHED] != 0.0 else phase
    probe[1] = keeper[K_SCORE]
    probe[2] = keeper[K_DOCKED]
    probe[3], probe[4], probe[5] = px, py, pz
    probe[6] = keeper[K_COLLISIONS]


#: the int64 context of :func:`scan_dock_observer`: addresses of the clock (3), the zones (n, 2, 6) and n, the holes
#: (m, 6) and m, the points (m), the constants (5), the bays (n, 4), the hole states (m), the keeper (7), the probe,
#: and the projectile's qpos address
SCAN_DOCK_CONTEXT_SIZE = 12


@observer
def scan_dock_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`scan_dock_step` as an observer of the compiled loop (the whole ``qpos``: the projectile's too)."""
    c = int64_array(context, SCAN_DOCK_CONTEXT_SIZE)
    n, m = c[2], c[4]
    clock = float64_array(c[0], 3)
    zones = float64_array(c[1], (n, 2, 6))
    holes = float64_array(c[3], (m, 6))
    points = float64_array(c[5], m)
    constants = float64_array(c[6], 5)
    bays = float64_array(c[7], (n, 4))
    inside = float64_array(c[8], m)
    keeper = float64_array(c[9], 7)
    probe = float64_array(c[10], PROBE_SIZE)
    qpos = float64_array(qpos_address, int(constants[C_NQ]))
    scan_dock_step(t, qpos, qa, c[11], clock, zones, holes, points, constants, bays, inside, keeper, probe)
    return 0
