"""A fleet's groups stepped on several threads in one compiled call: numba's parallel loop over the groups.

:meth:`usv_mujoco.physics.fleet.Fleet.advance` shares a fleet's groups (its MuJoCo models) out over threads.
A thread pool hands each share to a thread that sleeps between calls, and on a VM waking one takes 80-90 µs
(measured: a pool's round trip of a no-op, after a pause of 0.3 ms): a vector environment's control step
of 25 physics steps for 16 vessels (about 200 µs of work on each of two threads) then gained 1.2-1.5x over
one thread. numba's OpenMP threads spin a while between parallel regions: a call costs about 2 µs, and the
same step gains 1.7-2.0x (a fleet of 16, advance(25): 273-284 µs on one thread, 162-163 µs on two).

Each group's call is :func:`usv_mujoco.physics.kernel.advance`, the one loop, on the arrays of the group's
:func:`group_table` (their addresses and shapes: numba's parallel loop takes arrays, not tuples of them),
so every thread count gives the same trajectory, bit for bit.

Used only where it is safe and faster (:func:`available`): numba's ``omp`` or ``tbb`` threading layer (its
``workqueue`` layer wakes sleeping threads too, and two Python threads in it at once abort the process),
and not in a process forked after this one started them (GNU OpenMP is not fork safe: its parallel loop
would end the child).
"""

from __future__ import annotations

import os
import threading

import numpy as np

from usv_mujoco.physics import jit, kernel

__all__ = ["GROUP_ROWS", "advance_groups", "available", "group_table", "set_observers"]

#: rows of a group's table: the model's and data's addresses, then (address, shape) of each array the loop
#: takes, in :func:`usv_mujoco.physics.kernel.advance`'s order (observers last)
GROUP_ROWS = 18
_OBSERVER_ROW = GROUP_ROWS - 1

#: the safe layers; the process that started numba's threads (empty: not started yet); whether they are safe
_SAFE_LAYERS = ("omp", "tbb")
_STARTED: list[int] = []
_USABLE: list[bool] = []
_THREADS = threading.local()  # the thread count last set from each Python thread


def _row(array: np.ndarray) -> list[int]:
    if not array.flags.c_contiguous:
        raise ValueError("a fleet group's arrays must be C-contiguous")
    return [array.ctypes.data, *array.shape, *([1] * (3 - array.ndim))]


def group_table(m_addr: int, d_addr: int, arrays, observers: np.ndarray) -> np.ndarray:
    """A group's (:data:`GROUP_ROWS`, 4) int64 table: its MuJoCo model and data addresses, then each of
    ``arrays`` (qpos, qvel, xfrc, qadr, vadr, bodies, the kernel state's rows, qacc) and the ``observers``
    table as its data address and shape. The arrays must outlive every call that is given the table."""
    rows = [[m_addr, d_addr, 0, 0], *(_row(a) for a in arrays), _row(observers)]
    if len(rows) != GROUP_ROWS:
        raise ValueError(f"a group table has {GROUP_ROWS} rows, got {len(rows)}")
    return np.array(rows, dtype=np.int64)


def set_observers(table: np.ndarray, observers: np.ndarray) -> None:
    """Point a group's table at another observers table (the (k, 2) int64 table of the call)."""
    table[_OBSERVER_ROW] = _row(observers)


def available(threads: int) -> bool:
    """Whether :func:`advance_groups` runs ``threads`` threads here (module docstring): numba's loop, a safe
    threading layer, this process the one that started it; numba then runs that many (at most its pool)."""
    if not kernel.HAVE_LOOP or os.environ.get("USV_MUJOCO_PARALLEL") == "0":
        return False
    if not _USABLE:
        _USABLE.append(_start())
    if not _USABLE[0] or _STARTED[0] != os.getpid():
        return False
    import numba

    wanted = max(1, min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    if getattr(_THREADS, "count", None) != wanted:  # numba's count is per calling thread; setting it costs µs
        numba.set_num_threads(wanted)
        _THREADS.count = wanted
    return True


def _start() -> bool:
    """Start numba's threads and tell whether their layer is safe (module docstring)."""
    import numba
    from numba.np.ufunc import parallel as numba_parallel

    try:
        numba_parallel._launch_threads()  # what numba's first parallel call does; its layer is then known
        layer = numba.threading_layer()
    except Exception:  # noqa: BLE001 - no parallel backend here: the fleet's thread pool
        return False
    _STARTED.append(os.getpid())
    return layer in _SAFE_LAYERS


if kernel.HAVE_LOOP:
    import numba

    from usv_mujoco.physics.callbacks import float64_array as _f
    from usv_mujoco.physics.callbacks import int64_array as _i

    _advance = kernel.advance

    @numba.njit(cache=jit.CACHE_DIR is not None, nogil=True, parallel=True)
    def advance_groups(mj_step, left, dt, laws, tables, out, floats, triangles, waypoints):
        """Group g of ``tables`` (:func:`group_table`) advanced ``left[g]`` steps
        (:func:`usv_mujoco.physics.kernel.advance`), the groups on numba's threads; ``out[g]`` = (steps done,
        code) of its call; ``floats``, ``triangles``, ``waypoints``: the world's floating objects (a fleet's:
        none, :func:`usv_mujoco.physics.kernel.no_floats`)."""
        for g in numba.prange(tables.shape[0]):
            t = tables[g]
            k, code = _advance(
                mj_step, left[g], t[0, 0], t[0, 1], dt, laws, _f(t[1, 0], t[1, 1]), _f(t[2, 0], t[2, 1]),
                _f(t[3, 0], (t[3, 1], t[3, 2])), _i(t[4, 0], t[4, 1]), _i(t[5, 0], t[5, 1]), _i(t[6, 0], t[6, 1]),
                _f(t[7, 0], (t[7, 1], t[7, 2], t[7, 3])), _f(t[8, 0], t[8, 1]), _f(t[9, 0], (t[9, 1], t[9, 2])),
                _i(t[10, 0], t[10, 1]), _f(t[11, 0], (t[11, 1], t[11, 2], t[11, 3])),
                _f(t[12, 0], (t[12, 1], t[12, 2])), _f(t[13, 0], (t[13, 1], t[13, 2])),
                _f(t[14, 0], (t[14, 1], t[14, 2])), _f(t[15, 0], t[15, 1]), _f(t[16, 0], t[16, 1]),
                _i(t[17, 0], (t[17, 1], t[17, 2])), floats, triangles, waypoints,
            )  # fmt: skip
            out[g, 0] = k
            out[g, 1] = code

else:

    def advance_groups(mj_step, left, dt, laws, tables, out, floats, triangles, waypoints):  # type: ignore[misc]  # noqa: ARG001
        """Without numba's loop there is nothing to run on threads (:func:`available` is False)."""
        raise RuntimeError("no compiled loop in this process")
