"""The raw log sample: the one definition of its layout, which the compiled loops write as they go.

A sample copies, at one moment, the time, the hull's free-joint ``qpos`` and ``qvel``, the thruster state,
the world wind and the contents of at most two "probe" arrays (an autopilot's state, its guidance's...): slice
copies, no trigonometry, so that writing one costs nothing in the loop. The log
(:class:`usv_mujoco.runs.log.StateLog`) turns blocks of samples into the log's columns.
"""

from __future__ import annotations

import numpy as np

from usv_mujoco.physics.jit import compiled_unit

__all__ = ["NO_PROBE", "SAMPLE_STATE", "sample_width", "write_sample"]

#: no probe (an empty array in a probe's place in :func:`write_sample`)
NO_PROBE = np.zeros(0)

#: the columns of a raw log sample before its probes: time, free-joint qpos (7) and qvel (6)
SAMPLE_STATE = 14


def sample_width(n_thrusters: int, probe_sizes=()) -> int:
    """Values in a raw sample (:func:`write_sample`) of a vessel with ``n_thrusters``, with probes of these sizes."""
    return SAMPLE_STATE + 4 * n_thrusters + 3 + sum(probe_sizes)


# A unit of its own, called rather than inlined: inlined into the kernel's controlled loop, its copies (run
# only every log_every steps, never in `bench`) made every step of that loop 0.2 us slower (7 % of a step).
@compiled_unit
def write_sample(row, t, qpos, qvel, qa, va, ts, wind, probe_a, probe_b):
    """One raw log sample into ``row``, the one definition of its layout (:func:`sample_width` values):

    time [s]; qpos[qa : qa + 7] (position [m], quaternion); qvel[va : va + 6] (MuJoCo's free-joint velocity);
    the thruster state ``ts`` (4, k) row by row (command, angle, thrust, saturated); the world ``wind`` (3,)
    of the last step [m/s]; then the contents of ``probe_a`` and ``probe_b`` (1-D, possibly empty: e.g. an
    autopilot's and its guidance's state, whose log columns are computed from them later).
    """
    row[0] = t
    for i in range(7):
        row[1 + i] = qpos[qa + i]
    for i in range(6):
        row[8 + i] = qvel[va + i]
    j = SAMPLE_STATE
    for a in range(ts.shape[0]):
        for b in range(ts.shape[1]):
            row[j] = ts[a, b]
            j += 1
    for i in range(3):
        row[j + i] = wind[i]
    j += 3
    for i in range(probe_a.shape[0]):
        row[j + i] = probe_a[i]
    j += probe_a.shape[0]
    for i in range(probe_b.shape[0]):
        row[j + i] = probe_b[i]
