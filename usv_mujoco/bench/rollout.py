"""The fleet's force model carried by ``mujoco.rollout``, one step per call: what ``bench --rollout`` measures
against the fleet's own compiled loops (:func:`usv_mujoco.bench.measure.rollout_table`).

Each step the fleet's kernel writes every vessel's wrench (:meth:`usv_mujoco.physics.fleet.Fleet.write_forces`),
rollout steps the groups one step with those wrenches as its control on k threads, and the states come back
into the groups' data. The fleet itself steps its groups in parallel through its own loops
(:meth:`~usv_mujoco.physics.fleet.Fleet.advance`); this is the alternative the benchmark keeps measuring.
"""

from __future__ import annotations

import mujoco
import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["RolloutFeedback"]


class RolloutFeedback:
    """Groups of equal size stepped one step together by ``mujoco.rollout`` on a pool of threads.

    Each step the groups' full physics state goes in, their ``xfrc_applied`` (just written by the force
    kernel) is the control of that step, and the state that comes out is written back into each group's
    data, where the kernel reads it next.
    """

    def __init__(self, groups, threads: int) -> None:
        from mujoco import rollout

        if not hasattr(rollout, "Rollout"):
            raise UsvError(f"fleet threads > 1 need mujoco.rollout.Rollout, which MuJoCo {mujoco.__version__} lacks")

        self.groups = groups
        self.threads = threads
        self.models = [g.model for g in groups]
        self.spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        size = mujoco.mj_stateSize(self.models[0], self.spec)
        self.states = np.empty((len(groups), size))
        self.out = np.empty((len(groups), 1, size))
        self.control = np.empty((len(groups), 1, groups[0].data.xfrc_applied.size))
        self.pool = rollout.Rollout(nthread=threads)
        self.datas = [mujoco.MjData(self.models[0]) for _ in range(threads)]

    def step(self) -> None:
        for j, g in enumerate(self.groups):
            mujoco.mj_getState(g.model, g.data, self.states[j], self.spec)
            self.control[j, 0] = g.data.xfrc_applied.reshape(-1)
        self.pool.rollout(self.models, self.datas, self.states, self.control,
                          control_spec=mujoco.mjtState.mjSTATE_XFRC_APPLIED, nstep=1, state=self.out,
                          skip_checks=True)  # fmt: skip
        for j, g in enumerate(self.groups):
            mujoco.mj_setState(g.model, g.data, self.out[j, 0], self.spec)

    def advance(self, fleet, n_steps: int) -> None:
        """``n_steps`` steps of ``fleet``'s groups (all of equal size, those given at construction)."""
        for _ in range(n_steps):
            fleet.write_forces(self.groups)
            self.step()
