"""The follow-the-path environment's compiled parts: each vessel's VRX score after every physics step, its
collisions as VRX's contact sensor counts them, and its observation.

After each physics step each active vessel of a fleet group is scored by the one definition of VRX's rule,
:func:`usv_mujoco.tasks.kernels.path.path_step`, at its own clock (its episode's time), and then, when its
contact sensor is due (every :data:`usv_mujoco.world.contacts.CONTACT_SENSOR_RATE`-th of a second of its clock,
the first one period in), counts a collision when one of its watched hull geoms touches anything and more than
:data:`usv_mujoco.world.contacts.COLLISION_BUFFER` s have passed since the last one counted: the rule of
:class:`usv_mujoco.world.contacts.CollisionCounter`, whose count the next step's score takes, as in a task run.
:func:`path_episode_observer` does the same inside a fleet group's compiled loop.

Per vessel i: ``gate_state[i]`` (gates,) the gates' states, ``keeper[i]`` (6,) and ``probe[i]`` (4,) as
:mod:`usv_mujoco.tasks.kernels.path` has them, ``touch_next[i]`` / ``touch_last[i]`` [s] its contact sensor's
next update and last collision counted, ``score[i]`` its score so far (0 before running). Units SI, world ENU.
"""

from __future__ import annotations

import math

from usv_mujoco.envs.observation_kernel import observation_tail_into
from usv_mujoco.physics.callbacks import float64_array, int64_array, observer
from usv_mujoco.physics.jit import compiled
from usv_mujoco.sim_time import TIME_SLACK
from usv_mujoco.tasks.kernels.path import CROSSED, INVALID, K_COLLISIONS, K_LAST, K_SCORE, path_step

__all__ = ["PATH_EPISODE_CONTEXT_SIZE", "lidar_sectors", "next_gate", "path_episode_observer", "path_episode_step",
           "path_observations_into", "tick_due"]  # fmt: skip


@compiled
def tick_due(next_times, i, t, period):
    """Whether vessel ``i``'s periodic sensor is due at its time ``t`` [s] (the first step at or after its next
    tick ``next_times[i]``, within TIME_SLACK); if so its next tick is set past ``t`` (``period`` [s] on): the
    rule of :class:`usv_mujoco.sim_time.Ticks`, compiled, on an array of vessels."""
    if t + TIME_SLACK < next_times[i]:
        return False
    while next_times[i] <= t + TIME_SLACK:
        next_times[i] += period
    return True


@compiled
def path_episode_step(first, qpos, qadr, sensordata, touch, active, clock, gates, gate_state, constants, phases,
                      keeper, probe, touch_next, touch_last, touch_period, buffer, score):  # fmt: skip
    """Score and count the collisions (module docstring) of vessels ``first`` … ``first + len(qadr) - 1`` of a
    fleet group after a step: their free joints at qpos[qadr[j]], their contact sensors' readings at
    ``sensordata[touch[j, k]]``; ``constants`` VRX's (P, B, C), ``phases`` the life cycle's (initial, ready,
    running) [s], ``touch_period`` / ``buffer`` the contact sensor's period and VRX's collision buffer [s]."""
    for j in range(qadr.shape[0]):
        i = first + j
        if active[i] == 0:
            continue
        t = clock[i]
        path_step(t, qpos[qadr[j]], qpos[qadr[j] + 1], phases, gates, gate_state[i], constants[0], constants[1],
                  constants[2], keeper[i], probe[i])  # fmt: skip
        s = keeper[i, K_SCORE]
        score[i] = 0.0 if math.isnan(s) else s
        if not tick_due(touch_next, i, t, touch_period):
            continue
        touching = False
        for k in range(touch.shape[1]):
            if sensordata[touch[j, k]] > 0.0:
                touching = True
        if touching and t - touch_last[i] > buffer + TIME_SLACK:  # 3 s to the step is not more than 3 s
            keeper[i, K_COLLISIONS] += 1.0
            touch_last[i] = t


#: the int64 context of :func:`path_episode_observer`
PATH_EPISODE_CONTEXT_SIZE = 21


@observer
def path_episode_observer(context, t, qpos_address, qvel_address, qacc_address, qa, va):
    """:func:`path_episode_step` of one fleet group as an observer of its compiled loop; the context: first
    vessel, vessels in the group, total vessels, gates, watched geoms, sensordata's length, then the addresses
    of qadr, sensordata, touch, active, clock, gates, gate_state, constants, phases, keeper, probe, touch_next,
    touch_last, (touch period, buffer) and score, and the group's qpos size."""
    c = int64_array(context, PATH_EPISODE_CONTEXT_SIZE)
    first, count, n, g, k, nsensor = c[0], c[1], c[2], c[3], c[4], c[5]
    qadr = int64_array(c[6], count)
    sensordata = float64_array(c[7], max(nsensor, 1))
    touch = int64_array(c[8], (count, k))
    active = int64_array(c[9], n)
    clock = float64_array(c[10], n)
    gates = float64_array(c[11], (g, 6))
    gate_state = float64_array(c[12], (n, g))
    constants = float64_array(c[13], 3)
    phases = float64_array(c[14], 3)
    keeper = float64_array(c[15], (n, 6))
    probe = float64_array(c[16], (n, 4))
    touch_next = float64_array(c[17], n)
    touch_last = float64_array(c[18], n)
    timing = float64_array(c[19], 2)
    score = float64_array(c[20], n)
    qpos = float64_array(qpos_address, qadr[count - 1] + 7)
    path_episode_step(first, qpos, qadr, sensordata, touch, active, clock, gates, gate_state, constants, phases,
                      keeper, probe, touch_next, touch_last, timing[0], timing[1], score)  # fmt: skip
    return 0


@compiled
def next_gate(gate_state, keeper_last):
    """The gate a vessel is to cross next: the first after the last crossed or invalidated (``keeper_last``) that
    is neither; −1 when none is left."""
    for g in range(int(keeper_last) + 1, gate_state.shape[0]):
        if gate_state[g] != CROSSED and gate_state[g] != INVALID:
            return g
    return -1


@compiled
def lidar_sectors(ranges, cos_elevation, sector_of, high, out):
    """``out[s]``: the least horizontal distance [m] (range · cos elevation) of the scan's hits (``ranges``
    (beams, samples) [m], +inf: none) whose azimuth sample falls in sector s (``sector_of`` (samples,)), ``high``
    where there is none."""
    for s in range(out.shape[0]):
        out[s] = high
    for b in range(ranges.shape[0]):
        for a in range(ranges.shape[1]):
            r = ranges[b, a]
            if math.isfinite(r):
                d = min(r * cos_elevation[b], high)
                out[sector_of[a]] = min(out[sector_of[a]], d)


@compiled
def path_observations_into(seen, gates, gate_state, keeper, sectors, running_at, steps, task_steps, low, high, out):
    """The observation rows (float32 ``out`` (N, entries), clipped to ``low``/``high``) of the planar states
    ``seen`` (N, ≥ 6: x, y [m], yaw [rad], u, v [m/s], r [rad/s]): the next gate's centre in body axes [m] and
    the sine and cosine of its crossing direction less the heading (0, 0, 0, 1 once none is left), the lidar's
    sectors (N, S) [m], then u, v, r, running (0/1) and the task's time fraction
    (:func:`usv_mujoco.envs.observation_kernel.observation_tail_into`)."""
    for i in range(seen.shape[0]):
        x, y, yaw, u, v, r = seen[i, 0], seen[i, 1], seen[i, 2], seen[i, 3], seen[i, 4], seen[i, 5]
        row = out[i]
        g = next_gate(gate_state[i], keeper[i, K_LAST])
        if g < 0:
            values = (0.0, 0.0, 0.0, 1.0)
        else:
            c, s = math.cos(yaw), math.sin(yaw)
            ex, ey = gates[g, 0] - x, gates[g, 1] - y
            # the crossing direction's yaw (cos, sin) less the heading
            ch, sh = gates[g, 2] * c + gates[g, 3] * s, gates[g, 3] * c - gates[g, 2] * s
            values = (c * ex + s * ey, -s * ex + c * ey, sh, ch)
        j = 0
        for k in range(4):
            row[j] = min(max(values[k], low[j]), high[j])
            j += 1
        for k in range(sectors.shape[1]):
            row[j] = min(max(sectors[i, k], low[j]), high[j])
            j += 1
        observation_tail_into(row, j, u, v, r, running_at, steps[i], task_steps, low, high)
