"""VRX's pose error, the task life cycle and the running score, compiled: the one definition of each.

:mod:`usv_mujoco.tasks.scoring` states the formulas (poseErr = d + 0.75^d e_ψ, the states' bounds, the two
scores); this module is where they are computed, for a Python caller (:class:`~usv_mujoco.tasks.scoring.ScoreKeeper`,
:class:`~usv_mujoco.tasks.scoring.TaskClock`, :func:`~usv_mujoco.tasks.scoring.pose_error`) and inside the
kernel's compiled loop (:func:`monitor_observer`, a step observer: :mod:`usv_mujoco.physics.callbacks`)
alike, so a task scored in the loop logs the same numbers as one scored in Python.

A **keeper** array holds the score's state: [samples, Σ poseErr of goal 0, the running minimum per goal…];
a **probe** array the log's task columns: [state index, poseErr per goal…, score so far (NaN before the
first running sample)]. The wayfinding score is the mean of the minima summed in NumPy's order (its pairwise
summation, :func:`numpy_sum`), so it equals ``np.mean`` to the last bit.

Units: x, y [m] world ENU, headings [rad], times [s].
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.frames import euler_from_quat, wrap_angle
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sim_time import TIME_SLACK

__all__ = [
    "HEAD_ERROR_BASE",
    "MAX_GOALS",
    "monitor_observer",
    "monitor_step",
    "numpy_sum",
    "pose_error_of",
    "pose_error_rows",
    "score_of",
    "state_observer",
    "state_step",
    "task_state_of",
]

#: VRX's heading weight base: the heading error counts 0.75^d (fully at the goal, fading with distance)
HEAD_ERROR_BASE = 0.75
#: the states' indices (``task_state`` column): initial, ready, running, finished
INITIAL, READY, RUNNING, FINISHED = range(4)
#: NumPy's block of its pairwise summation
PAIRWISE_BLOCK = 128
#: the most goals a keeper scores (their minima summed in one of NumPy's blocks)
MAX_GOALS = PAIRWISE_BLOCK


@compiled
def pose_error_of(x, y, yaw, gx, gy, gyaw, head_error):
    """VRX's poseErr of the pose (x, y, yaw) to the goal (gx, gy, gyaw): d + 0.75^d e_ψ (``head_error``) or d."""
    d = np.hypot(gx - x, gy - y)
    if not head_error:
        return d
    return d + HEAD_ERROR_BASE**d * abs(wrap_angle(gyaw - yaw))


@compiled
def pose_error_rows(x, y, yaw, gx, gy, gyaw, head_error, out):
    """:func:`pose_error_of` of every pose (x[i], y[i], yaw[i]) to one goal into ``out[i]``."""
    for i in range(out.shape[0]):
        out[i] = pose_error_of(x[i], y[i], yaw[i], gx, gy, gyaw, head_error)


@compiled
def task_state_of(t, initial, ready, running):
    """The state index of the step ending at ``t``: a step ending on a bound (within TIME_SLACK) belongs to the
    state before it."""
    if t <= initial + TIME_SLACK:
        return INITIAL
    if t <= initial + ready + TIME_SLACK:
        return READY
    if t <= initial + ready + running + TIME_SLACK:
        return RUNNING
    return FINISHED


@compiled
def numpy_sum(a, start, n):
    """Σ a[start : start + n] in the order of NumPy's pairwise summation of a contiguous float64 run of at most
    :data:`PAIRWISE_BLOCK` values (NaN beyond)."""
    if n < 8:
        res = 0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    if n <= PAIRWISE_BLOCK:  # eight running sums, as NumPy's unrolled loop (scalars: nothing is allocated)
        r0, r1, r2, r3 = a[start], a[start + 1], a[start + 2], a[start + 3]
        r4, r5, r6, r7 = a[start + 4], a[start + 5], a[start + 6], a[start + 7]
        i = 8
        while i < n - n % 8:
            k = start + i
            r0 += a[k]
            r1 += a[k + 1]
            r2 += a[k + 2]
            r3 += a[k + 3]
            r4 += a[k + 4]
            r5 += a[k + 5]
            r6 += a[k + 6]
            r7 += a[k + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += a[start + i]
            i += 1
        return res
    return math.nan  # beyond one block NumPy recurses: the keeper allows no more goals (MAX_GOALS)


@compiled
def score_of(keeper, station):
    """The score so far of a keeper array (module docstring): the mean poseErr of the running samples (station
    keeping) or the mean of the goals' minima (wayfinding); NaN before the first running sample."""
    samples = keeper[0]
    if samples == 0:
        return math.nan
    if station:
        return keeper[1] / samples
    n = keeper.shape[0] - 2
    return numpy_sum(keeper, 2, n) / n


@compiled
def monitor_step(t, x, y, yaw, clock, goals, head_error, station, keeper, probe):
    """Score the pose after the step that ended at ``t`` (``clock``: initial, ready, running durations [s];
    ``goals`` (n, 3)): while running, the keeper counts the sample; the probe gets the state, every goal's
    poseErr and the score so far."""
    state = task_state_of(t, clock[0], clock[1], clock[2])
    n = goals.shape[0]
    for g in range(n):
        probe[1 + g] = pose_error_of(x, y, yaw, goals[g, 0], goals[g, 1], goals[g, 2], head_error)
    if state == RUNNING:
        keeper[0] += 1.0
        keeper[1] += probe[1]
        for g in range(n):
            keeper[2 + g] = min(keeper[2 + g], probe[1 + g])
    probe[0] = state
    probe[1 + n] = score_of(keeper, station)


#: the int64 context of :func:`monitor_observer`: addresses of the clock, the goals (and their count), the
#: keeper and the probe, the head-error flag, station keeping or not
CONTEXT_SIZE = 7


@observer
def monitor_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`monitor_step` on base_link's pose (x, y, ZYX yaw) as an observer of the compiled loop."""
    c = int64_array(context, CONTEXT_SIZE)
    n = c[2]
    clock = float64_array(c[0], 3)
    goals = float64_array(c[1], (n, 3))
    keeper = float64_array(c[3], 2 + n)
    probe = float64_array(c[4], 2 + n)
    qpos = float64_array(qpos_address, qa + 7)
    yaw = euler_from_quat(qpos[qa + 3], qpos[qa + 4], qpos[qa + 5], qpos[qa + 6])[2]
    monitor_step(t, qpos[qa], qpos[qa + 1], yaw, clock, goals, c[5] != 0, c[6] != 0, keeper, probe)
    return 0


@compiled
def state_step(t, clock, finished, probe):
    """probe[0] := the task state index of the step ending at ``t`` (:func:`task_state_of`), FINISHED once
    ``finished[0]`` is set: the log's ``task_state`` of a task scored between the steps (perception)."""
    probe[0] = FINISHED if finished[0] != 0.0 else task_state_of(t, clock[0], clock[1], clock[2])


#: the int64 context of :func:`state_observer`: addresses of the clock (3), the finished flag (1), the probe
STATE_CONTEXT_SIZE = 3


@observer
def state_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`state_step` as an observer of the compiled loop."""
    c = int64_array(context, STATE_CONTEXT_SIZE)
    state_step(t, float64_array(c[0], 3), float64_array(c[1], 1), float64_array(c[2], 1))
    return 0
