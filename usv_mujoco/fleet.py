"""A fleet: N independent vessels in one MuJoCo model, their forces in one kernel call.

The vessel MJCF is attached N times (``MjSpec.attach``, prefixes ``v0_`` …)
on a grid ``spacing`` metres apart, so one ``mj_step`` advances all of them
and :func:`usv_mujoco.fastpath.fleet_forces` evaluates every vessel's force
model in one compiled loop. Vessels share the parameters, the water (the
same wave field) and the mean wind; each has its own thruster commands and
its own gust process (generators spawned from the seed). The vessels are
independent: contacts are disabled in the fleet model, so hulls pass through
each other instead of colliding (a single hull has no contact partner anyway).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np

from usv_mujoco import fastpath, jit
from usv_mujoco.errors import UsvError
from usv_mujoco.forces.thrusters import ThrusterBank
from usv_mujoco.frames import euler_zyx_to_quat
from usv_mujoco.mjcf import HULL_BODY
from usv_mujoco.model import VesselModel, load_vessel
from usv_mujoco.simulation import Environment, Simulation


def vessel_mjcf(vessel: VesselModel) -> Path:
    """The vessel-only MJCF of a loaded vessel (``scene.xml`` → its ``<name>.xml``)."""
    if vessel.path.name == "scene.xml":
        candidate = vessel.path.with_name(f"{vessel.params.name}.xml")
        if candidate.is_file():
            return candidate
    return vessel.path


class Fleet:
    """N vessels stepped together (requires the compiled backend)."""

    def __init__(
        self,
        n: int,
        vessel: str | Path | VesselModel = "wamv",
        environment: Environment | None = None,
        spacing: float = 15.0,
    ) -> None:
        if not fastpath.HAVE_LOOP:
            raise UsvError("a fleet needs numba and MuJoCo's C library (pip install numba)")
        if not isinstance(n, int) or not 1 <= n <= 4096:
            raise UsvError(f"fleet size must be an integer in [1, 4096], got {n!r}")
        base = vessel if isinstance(vessel, VesselModel) else load_vessel(vessel)
        self.template = Simulation(base, environment)  # parameters, equilibrium, the laws' record
        self._laws = jit.buffer(self.template.laws)
        self.dt = self.template.dt
        self.n = n
        spec = mujoco.MjSpec()
        spec.copy_during_attach = True
        spec.option.timestep = base.model.opt.timestep
        spec.option.integrator = base.model.opt.integrator
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        # independent vessels: no contacts between them (and none exist within one hull body)
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        child = mujoco.MjSpec.from_file(str(vessel_mjcf(base)))
        cols = max(1, math.ceil(math.sqrt(n)))
        for i in range(n):
            frame = spec.worldbody.add_frame(pos=[spacing * (i % cols), spacing * (i // cols), 0.0])
            spec.attach(child, frame=frame, prefix=f"v{i}_")
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.bodies = np.array(
            [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"v{i}_{HULL_BODY}") for i in range(n)],
            dtype=np.int64,
        )
        joints = self.model.body_jntadr[self.bodies]
        self.qadr = self.model.jnt_qposadr[joints].astype(np.int64)
        self.vadr = self.model.jnt_dofadr[joints].astype(np.int64)
        self.state = fastpath.KernelState(n, len(base.params.thrusters))
        self.thrusters = [ThrusterBank(base.params.thrusters, state=self.state.ts[i]) for i in range(n)]
        seed = self.template.environment.seed
        self.rngs = np.random.default_rng(seed).spawn(n)
        self.steps = 0
        self.reset()

    def reset(self) -> None:
        """All vessels at rest at their hydrostatic equilibrium, commands zero."""
        mujoco.mj_resetData(self.model, self.data)
        eq = self.template.equilibrium
        quat = euler_zyx_to_quat(0.0, eq.pitch, 0.0)
        for i in range(self.n):
            qa = self.qadr[i]
            self.data.qpos[qa + 2] = eq.z  # the grid offset lives in the attachment frame
            self.data.qpos[qa + 3 : qa + 7] = quat
        self.state.ts[:] = 0.0
        self.state.restart_gusts()
        self.steps = 0
        mujoco.mj_forward(self.model, self.data)

    def set_commands(self, i: int, commands: Mapping[str, float], angles: Mapping[str, float] | None = None) -> None:
        """Thruster commands/angles of vessel ``i`` by name."""
        self.thrusters[i].set_commands(commands, angles)

    def advance(self, n_steps: int) -> None:
        """Advance every vessel ``n_steps`` steps (compiled loop)."""
        gust_gain = self.template.wind.gust_gain
        done = 0
        while done < n_steps:
            self.state.refill(self.rngs, gust_gain)
            k, code = fastpath.advance(
                n_steps - done, self.model._address, self.data._address, self.data.time, self.dt, self._laws,
                self.data.qpos, self.data.qvel, self.data.xfrc_applied, self.qadr, self.vadr, self.bodies,
                *self.state.arrays(),
            )  # fmt: skip
            done += k
            self.steps += k
            if code >= 0:
                raise UsvError(f"fleet vessel {code} diverged at t = {self.data.time:.3f} s (step {self.steps})")

    def positions(self) -> np.ndarray:
        """(n, 3) base_link positions in the world [m]."""
        return self.data.xpos[self.bodies].copy()
