"""What a second thread gives MuJoCo itself on this machine at this moment: the ceiling of ``bench``'s
fleet thread scaling.

On the 2-core VM the README's figures come from, a thread running alone is sometimes much faster than each
of two running together: a fleet of 64 on one thread ran 0.82 M vessel-steps/s in some repeats and 1.31-1.37
M in others, minutes apart, while on two threads it ran 1.6-1.8 M throughout, so its gain over one thread
read 1.9-2.0 in the first case and 1.2-1.4 in the second, with the same code (a chain of square roots, by
contrast, gained 1.8-2.0 throughout: latency-bound work shares a core's execution units where stepping
physics does not). The ceiling is therefore measured on the same work without our code: bare ``mj_step`` of
copies of the fleet's own group models (no force model, no Python: :func:`usv_mujoco.physics.kernel.bare_steps`,
which releases Python's lock), all groups one after the other on one thread and then one share per thread,
back to back with the fleet's pair in each repeat. The fleet's ratio over it is what our code keeps of what
the machine gives.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

import mujoco

from usv_mujoco.physics import kernel

__all__ = ["BareGroups"]


class BareGroups:
    """Copies of a fleet's group models' data at its poses (the fleet's own data are not touched), stepped bare."""

    def __init__(self, fleet) -> None:
        self.models = [g.model for g in fleet.groups]
        self._starts = [g.data.qpos.copy() for g in fleet.groups]
        #: the copies' data, one per group (stepped by :meth:`two_over_one`)
        self.datas = [mujoco.MjData(m) for m in self.models]

    def _step(self, groups, n: int) -> None:
        for g in groups:
            kernel.bare_steps(kernel.MJ_STEP_ADDRESS, n, self.models[g]._address, self.datas[g]._address)

    def two_over_one(self, pool: ThreadPoolExecutor, n: int) -> float:
        """``n`` bare steps of every group on this thread, over the same steps with the groups shared out over
        the two threads of ``pool`` as the fleet shares them: the wall-time ratio (2.0: a second core's worth;
        1.0: nothing). Each timing starts from the fleet's poses at rest (the hulls then fall freely: a
        group's contacts are off)."""
        shares = [range(k, len(self.models), 2) for k in range(2)]
        timings = []
        for parallel in (False, True):
            for data, start in zip(self.datas, self._starts):
                data.qpos[:] = start
                data.qvel[:] = 0.0
                data.time = 0.0
            begin = time.perf_counter()
            if parallel:
                for job in [pool.submit(self._step, share, n) for share in shares]:
                    job.result()
            else:
                self._step(range(len(self.models)), n)
            timings.append(time.perf_counter() - begin)
        return timings[0] / timings[1]
