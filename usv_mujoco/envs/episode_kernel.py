"""An episode batch's bookkeeping after every physics step, compiled: the one definition of its running sums.

After each physics step every vessel of a fleet group counts the step, gets its planar state (x, y [m] world
ENU, yaw [rad], u, v [m/s] body, r [rad/s], up) and, while its episode is active, adds to its task's running
quantities: speed tracking the integral of |u − u_set| [m], station keeping the sum of VRX's pose error
(:func:`usv_mujoco.tasks.kernels.score.pose_error_of`) over its running steps, wayfinding each goal's minimum
(follow the path's score: :mod:`usv_mujoco.envs.path_kernel`, an observer after this one).
:class:`usv_mujoco.envs.core.EpisodeBatch` calls :func:`episode_step` after a Python step of its fleet, and
:func:`episode_observer` (a step observer of the fleet group's compiled loop, :mod:`usv_mujoco.physics.callbacks`)
does the same inside the loop: one control step of the fleet is then one compiled call per group.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.envs.observation_kernel import observation_tail_into
from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.physics.kernel import planar_state_of
from usv_mujoco.tasks.kernels.score import numpy_sum, pose_error_of

__all__ = [
    "CONTEXT_SIZE",
    "KIND_PATH",
    "KIND_SPEED",
    "KIND_STATION",
    "KIND_WAYFINDING",
    "commands_into",
    "control_step_end",
    "episode_observer",
    "episode_step",
    "observations_into",
    "setpoint_at",
    "setpoints_into",
]

KIND_STATION, KIND_WAYFINDING, KIND_SPEED, KIND_PATH = 0, 1, 2, 3
#: slack of a speed setpoint's start time [s] (a step ending just before it already has it)
SETPOINT_SLACK = 1e-9


@compiled
def commands_into(actions, active, low, high, out):
    """Each vessel's thruster commands from its actions in [-1, 1] (clipped): ``a · high`` for a ≥ 0, ``−a · low``
    below, in each thruster's units (``low``, ``high``: its command range); 0 for an inactive vessel (``active``
    false). Returns False, ``out`` unfinished, when any action is not finite (nothing is to move then)."""
    for i in range(actions.shape[0]):
        for j in range(actions.shape[1]):
            if not math.isfinite(actions[i, j]):
                return False
    for i in range(actions.shape[0]):
        for j in range(actions.shape[1]):
            a = min(max(actions[i, j], -1.0), 1.0)
            if not active[i]:
                out[i, j] = 0.0
            elif a >= 0.0:
                out[i, j] = a * high[j]
            else:
                out[i, j] = -a * low[j]
    return True


@compiled
def setpoint_at(setpoints, t):
    """The speed setpoint [m/s] at time ``t`` [s] of the (m, 2) table of (start time [s], speed [m/s])."""
    value = setpoints[0, 1]
    for j in range(1, setpoints.shape[0]):
        if t >= setpoints[j, 0] - SETPOINT_SLACK:
            value = setpoints[j, 1]
    return value


@compiled
def setpoints_into(setpoints, clock, out):
    """``out[i]`` = :func:`setpoint_at` of each vessel's time ``clock[i]`` [s]."""
    for i in range(out.shape[0]):
        out[i] = setpoint_at(setpoints, clock[i])


@compiled
def episode_step(first, qpos, qvel, qadr, vadr, active, steps, state, running_at, kind, goals, head_error, samples,
                 sums, minima, score, dt, setpoints, clock):  # fmt: skip
    """The bookkeeping (module docstring) of vessels ``first`` … ``first + len(qadr) - 1`` after a step: their
    free joints at qadr[j], vadr[j] of qpos, qvel; ``active`` (n,) int64 flags, ``steps`` (n,) step counts,
    ``state`` (n, 7), ``running_at`` (table of whether step count k is running), ``goals`` (g, 3), ``samples``
    (n,), ``sums`` (n,), ``minima`` (n, g), ``score`` (n,), ``dt`` [s], ``setpoints`` (m, 2), ``clock`` (n,) [s]."""
    last = running_at.shape[0] - 1
    for j in range(qadr.shape[0]):
        i = first + j
        steps[i] += 1
        row = planar_state_of(qpos, qvel, qadr[j], vadr[j])
        for c in range(7):
            state[i, c] = row[c]
        if active[i] == 0:
            continue
        if kind == KIND_SPEED:
            score[i] += abs(state[i, 3] - setpoint_at(setpoints, clock[i])) * dt
            continue
        if kind == KIND_PATH:  # scored by its own observer
            continue
        if not running_at[min(steps[i], last)]:
            continue
        samples[i] += 1
        for g in range(goals.shape[0]):
            e = pose_error_of(state[i, 0], state[i, 1], state[i, 2], goals[g, 0], goals[g, 1], goals[g, 2], head_error)
            if kind == KIND_STATION:
                sums[i] += e
                break
            if e < minima[i, g] or math.isnan(e):  # NumPy's minimum: the smaller, NaN when one is
                minima[i, g] = e


#: the int64 context of :func:`episode_observer` (addresses and sizes of :func:`episode_step`'s arrays)
CONTEXT_SIZE = 22


@observer
def episode_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`episode_step` of one fleet group as an observer of its compiled loop; the context: first vessel,
    vessels in the group, total vessels, goals, setpoints, the running table's length, the kind, the head-error
    flag, then the addresses of qadr, vadr, active, steps, state, running_at, goals, samples, sums, minima,
    score, dt (one float), setpoints, clock, and the group's qpos and qvel sizes."""
    c = int64_array(context, CONTEXT_SIZE)
    first, count, n, g, m, length, kind, head_error = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7] != 0
    qadr = int64_array(c[8], count)
    vadr = int64_array(c[9], count)
    active = int64_array(c[10], n)
    steps = int64_array(c[11], n)
    state = float64_array(c[12], (n, 7))
    running_at = int64_array(c[13], length)
    goals = float64_array(c[14], (g, 3))
    samples = int64_array(c[15], n)
    sums = float64_array(c[16], n)
    minima = float64_array(c[17], (n, max(g, 1)))
    score = float64_array(c[18], n)
    dt = float64_array(c[19], 1)[0]
    setpoints = float64_array(c[20], (m, 2))
    clock = float64_array(c[21], n)
    qpos = float64_array(qpos_address, qadr[count - 1] + 7)
    qvel = float64_array(qvel_address, vadr[count - 1] + 6)
    episode_step(first, qpos, qvel, qadr, vadr, active, steps, state, running_at, kind, goals, head_error, samples,
                 sums, minima, score, dt, setpoints, clock)  # fmt: skip
    return 0


def episode_context(first: int, group_qadr, group_vadr, arrays: dict) -> np.ndarray:
    """The :func:`episode_observer` context of a group whose first vessel is ``first``; ``arrays``: the batch's
    arrays by name (active, steps, state, running_at, goals, samples, sums, minima, score, dt, setpoints, clock),
    which must live as long as the context is used."""
    a = arrays
    return np.array(
        [first, len(group_qadr), len(a["steps"]), len(a["goals"]), len(a["setpoints"]), len(a["running_at"]),
         a["kind"], int(a["head_error"]), group_qadr.ctypes.data, group_vadr.ctypes.data, a["active"].ctypes.data,
         a["steps"].ctypes.data, a["state"].ctypes.data, a["running_at"].ctypes.data, a["goals"].ctypes.data,
         a["samples"].ctypes.data, a["sums"].ctypes.data, a["minima"].ctypes.data, a["score"].ctypes.data,
         a["dt"].ctypes.data, a["setpoints"].ctypes.data, a["clock"].ctypes.data],
        dtype=np.int64,
    )  # fmt: skip


@compiled
def control_step_end(kind, active, samples, sums, minima, score, before, sums_before, samples_total, state,
                     start_poses, steps, task_steps, max_steps, arena_radius, capsize_up, done, reward, terminated,
                     truncated):  # fmt: skip
    """After a control step: each vessel's score so far (station keeping: its mean running pose error;
    wayfinding: the mean of the goals' minima; 0 before running; speed tracking and follow the path: kept by
    their step observers), its reward (station keeping −Σ of this step's pose errors / the task's running
    samples, follow the path +(the score's change: higher is better), else −(the score's change); 0 when
    inactive) and whether its episode terminated (the task's end or its own finish, ``done`` (n,) nonzero:
    the last gate dealt with; capsized: the body z axis' up component below ``capsize_up``, or farther than
    ``arena_radius`` [m] from its start) or was truncated (``max_steps`` physics steps)."""
    g = minima.shape[1]
    for i in range(score.shape[0]):
        if kind == KIND_STATION:
            score[i] = sums[i] / max(samples[i], 1) if samples[i] > 0 else 0.0
        elif kind == KIND_WAYFINDING:
            score[i] = numpy_sum(minima[i], 0, g) / g if samples[i] > 0 else 0.0
        if kind == KIND_STATION:
            r = -(sums[i] - sums_before[i]) / max(samples_total, 1)
        elif kind == KIND_PATH:
            r = score[i] - before[i]
        else:
            r = -(score[i] - before[i])
        reward[i] = r if active[i] else 0.0
        far = np.hypot(state[i, 0] - start_poses[i, 0], state[i, 1] - start_poses[i, 1]) > arena_radius
        finished = (kind != KIND_SPEED and steps[i] >= task_steps) or done[i] != 0
        terminated[i] = (finished or state[i, 6] < capsize_up or far) and active[i]
        truncated[i] = steps[i] >= max_steps and not terminated[i] and active[i]


@compiled
def observations_into(kind, seen, goals, minima, running_at, steps, task_steps, max_steps, setpoint, error_bound,
                      low, high, out):  # fmt: skip
    """The observation rows (float32 ``out`` (N, entries), clipped to ``low``/``high``) of the planar states
    ``seen`` (N, ≥ 6: x, y [m], yaw [rad], u, v [m/s], r [rad/s]; true or as the sensors see them): per goal
    its offset in body axes [m], the sine and cosine of the heading error (and, wayfinding, its minimum so far,
    ``error_bound`` before the first), then u, v, r, running (0/1) and the task's time fraction; speed tracking
    u, v, r, the setpoint [m/s], its error and the episode's time fraction."""
    for i in range(seen.shape[0]):
        x, y, yaw, u, v, r = seen[i, 0], seen[i, 1], seen[i, 2], seen[i, 3], seen[i, 4], seen[i, 5]
        row = out[i]
        j = 0
        if kind == KIND_SPEED:
            values = (u, v, r, setpoint[i], setpoint[i] - u, steps[i] / max_steps)
            for k in range(6):
                row[k] = min(max(values[k], low[k]), high[k])
            continue
        c, s = math.cos(yaw), math.sin(yaw)
        for gi in range(goals.shape[0]):
            ex, ey = goals[gi, 0] - x, goals[gi, 1] - y
            per_goal = (c * ex + s * ey, -s * ex + c * ey, math.sin(goals[gi, 2] - yaw), math.cos(goals[gi, 2] - yaw))
            for k in range(4):
                row[j] = min(max(per_goal[k], low[j]), high[j])
                j += 1
            if kind == KIND_WAYFINDING:
                m = minima[i, gi] if math.isfinite(minima[i, gi]) else error_bound
                row[j] = min(max(m, low[j]), high[j])
                j += 1
        observation_tail_into(row, j, u, v, r, running_at, steps[i], task_steps, low, high)
