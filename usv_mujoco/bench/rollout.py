"""``bench --rollout``: MuJoCo's own batching (``mujoco.rollout``) against the fleet, for N vessels and 1-2 threads.

``mujoco.rollout`` steps a batch of models (here the fleet's groups of GROUP_SIZE WAM-Vs, one MuJoCo
model each) in C over a thread pool, open loop: its inputs are fixed before the call. The hydrodynamics
depend on the state at every step, so rollout can carry them only one step per call. Three rates are
measured, each in vessel-steps/s, median of the repeats:

* ``fleet``: :meth:`usv_mujoco.physics.fleet.Fleet.advance`, the full force model, one thread (what ships);
* ``rollout_open_loop``: rollout of the same group models for the whole block, no applied forces at all
  (the hulls fall freely: contacts are off). The upper bound of what rollout could give, physics aside;
* ``rollout_feedback``: the full force model through rollout, ``Fleet(threads=k)``: per step, the compiled
  kernel writes every vessel's wrench, rollout steps all groups one step with those wrenches as its control
  (``mjSTATE_XFRC_APPLIED``) on k threads, and the states come back into the groups' data for the next
  step (at one thread the fleet's own loop runs: the row's ratio is then 1 by construction, up to noise).

Rollout wins only where ``rollout_feedback`` beats ``fleet``: with more than one thread and more than
one full group.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import mujoco
import numpy as np

#: threaded rollout is called faster only beyond this ratio to the one-thread fleet
ADOPT_MARGIN = 1.05


def _rate(fn, steps: int, repeat: int, n: int) -> float:
    rates = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(steps)
        rates.append(n * steps / (time.perf_counter() - start))
    return statistics.median(rates)


def rollout_table(vessel, environment, sizes, threads=(1, 2), steps: int = 200, repeat: int = 3) -> dict[str, Any]:
    """One row per (N, threads): the three rates of the module docstring and feedback over fleet."""
    from mujoco import rollout

    from usv_mujoco.physics.fleet import GROUP_SIZE, Fleet

    rows = []
    for n in sizes:
        fleet = Fleet(n, vessel, environment)
        for i in range(n):
            fleet.set_commands(i, {"left": 0.3 + 0.5 * i / n, "right": 0.6})
        block = max(20, steps * 64 // n)
        fleet.advance(5)
        fleet_rate = _rate(fleet.advance, block, repeat, n)
        models = [g.model for g in fleet.groups]
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        initial = np.array([_state_of(g, spec) for g in fleet.groups])
        for k in threads:
            datas = [mujoco.MjData(models[0]) for _ in range(k)]
            rollout.rollout(models, datas, initial, nstep=2)

            def open_loop(m: int, datas=datas) -> None:
                rollout.rollout(models, datas, initial, nstep=m, skip_checks=True)

            fleet.threads = k  # 1: the groups one after the other, > 1: through mujoco.rollout
            fleet.advance(2)
            open_rate = _rate(open_loop, block, repeat, n)
            feedback_rate = _rate(fleet.advance, block, repeat, n)
            rows.append({"n": n, "threads": k, "fleet_vessel_steps_per_s": fleet_rate,
                         "rollout_open_loop_vessel_steps_per_s": open_rate,
                         "rollout_feedback_vessel_steps_per_s": feedback_rate,
                         "feedback_over_fleet": feedback_rate / fleet_rate})  # fmt: skip
        del fleet
    threaded = [r for r in rows if r["threads"] > 1 and r["n"] > GROUP_SIZE] or rows
    best = max(threaded, key=lambda r: r["feedback_over_fleet"])
    # at one thread (or one group) the fleet runs its own loop either way: only threaded rows decide, and
    # by more than the noise between two timings of the same code (a few per cent)
    faster = best["feedback_over_fleet"] > ADOPT_MARGIN and best["threads"] > 1
    adopted = f"Fleet(threads={best['threads']})" if faster else "Fleet(threads=1)"
    return {"rows": rows, "best_feedback_over_fleet": best["feedback_over_fleet"], "best_threads": best["threads"],
            "best_n": best["n"], "adopted": adopted}  # fmt: skip


def _state_of(group, spec) -> np.ndarray:
    out = np.empty(mujoco.mj_stateSize(group.model, spec))
    mujoco.mj_getState(group.model, group.data, out, spec)
    return out
