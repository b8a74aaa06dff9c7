"""What a second thread gives on this machine at this moment: the ceiling of ``bench``'s thread scaling.

On a VM the second core comes and goes with the neighbours: two CPU-bound processes ran 1.62-2.09x as fast
as one, three times in a row, on the 2-core VM the README's figures come from. A fleet's gain on two threads
(:func:`usv_mujoco.bench.measure._thread_scaling`) cannot exceed what the machine gives any work then, so
``bench`` measures that too, back to back with the fleet in each repeat: the same amount of pure
arithmetic (a chain of square roots, no memory traffic, no lock: :func:`spin` releases Python's lock) as two
shares on one thread and on two threads. Their ratio is the machine's, not the code's.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor

from usv_mujoco.physics import jit

__all__ = ["SHARE_ITERATIONS", "spin", "two_over_one"]

#: square roots per share: about 70 ms of one core (as long as a share of the fleet's block on its thread)
SHARE_ITERATIONS = 10_000_000


def _spin(n: int) -> float:
    """``n`` dependent square roots: x ← √(x + 1) from x = 1 (tends to the golden ratio; never overflows)."""
    x = 1.0
    for _ in range(n):
        x = math.sqrt(x + 1.0)
    return x


if jit.ENABLED:
    import numba

    spin = numba.njit(cache=jit.CACHE_DIR is not None, nogil=True)(_spin)
else:  # pragma: no cover - without numba the loop holds Python's lock: no ceiling to measure
    spin = _spin  # type: ignore[assignment]  # the same function, uncompiled


def two_over_one(pool: ThreadPoolExecutor, n: int = SHARE_ITERATIONS) -> float:
    """Two shares of ``n`` square roots on one thread over the same two on the two threads of ``pool``: the
    wall-time ratio (2.0: a whole second core; 1.0: none)."""
    spin(10)  # compiled (or loaded) before it is timed
    start = time.perf_counter()
    spin(n)
    spin(n)
    one = time.perf_counter() - start
    start = time.perf_counter()
    for job in [pool.submit(spin, n), pool.submit(spin, n)]:
        job.result()
    two = time.perf_counter() - start
    return one / two
