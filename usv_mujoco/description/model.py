"""A converted vessel: the MuJoCo model compiled from an MJCF ``convert`` wrote, with its parameter sidecar.

:func:`vessel_from_mjcf` compiles an MJCF (or a scene including one) and reads the parameters from the
``X.params.json`` sidecar beside it (or the only ``*.params.json`` in its folder); loading a converted model
never needs the converter (:mod:`usv_mujoco.description.load` converts a description on the fly). MuJoCo
owns mass, inertia, geometry and the time step; they are read back from the compiled model here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from usv_mujoco.description.params import HULL_BODY, VesselParams, params_path_for
from usv_mujoco.errors import DescriptionError


@dataclass
class VesselModel:
    """A compiled vessel and what the force models need from it.

    Attributes:
        model: the MuJoCo model.
        params: hydrodynamic/thruster/wind parameters.
        path: the MJCF file it was compiled from.
        body_id: id of the hull body.
        mass: total mass [kg].
        com: CoM in body axes relative to base_link [m].
        inertia_com: 3x3 inertia about the CoM in body axes [kg m²].
    """

    model: mujoco.MjModel
    params: VesselParams
    path: Path
    body_id: int
    mass: float
    com: np.ndarray
    inertia_com: np.ndarray
    #: keeps a temporary conversion folder (and so ``path``) alive as long as the model
    workdir: object = None
    #: the floating objects of its world (floats, triangles, waypoints: :mod:`usv_mujoco.physics.forces.floating`;
    #: :func:`usv_mujoco.world.scene.with_objects`), None: none
    floating: tuple | None = None

    @property
    def gravity(self) -> float:
        """Magnitude of MuJoCo's gravity [m/s²]."""
        return float(np.linalg.norm(self.model.opt.gravity))

    def site_position(self, name: str) -> np.ndarray:
        """Position of a site in body axes relative to base_link [m]."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise DescriptionError(f"the model has no site {name!r}")
        return self.model.site_pos[sid].copy()

    def with_full_submersion(self, on: bool) -> VesselModel:
        """This vessel with its buoyancy's ``full_submersion`` option set (a slice may sink to 2R)."""
        if self.params.buoyancy.full_submersion == on:
            return self
        buoyancy = replace(self.params.buoyancy, full_submersion=on)
        return replace(self, params=replace(self.params, buoyancy=buoyancy))

    def thruster_lever_arms(self) -> dict[str, np.ndarray]:
        """Thruster site positions relative to the CoM, body axes [m]."""
        return {t.name: self.site_position(f"thruster_{t.name}") - self.com for t in self.params.thrusters}


def _find_params(mjcf: Path) -> Path:
    direct = params_path_for(mjcf)
    if direct.is_file():
        return direct
    candidates = sorted(mjcf.parent.glob("*.params.json"))
    if len(candidates) == 1:
        return candidates[0]
    raise DescriptionError(
        f"no parameter file for {mjcf}: expected {direct.name} beside it "
        "(write it with 'usv-mujoco convert DESCRIPTION -o MODEL.xml')"
    )


def compile_mjcf(path: Path) -> mujoco.MjModel:
    """Compile an MJCF file; errors become one DescriptionError line."""
    if not path.is_file():
        raise DescriptionError(f"model file not found: {path}")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        msg = " ".join(str(exc).split())
        raise DescriptionError(f"MuJoCo cannot compile {path}: {msg}") from None


def vessel_from_mjcf(path: Path, params: VesselParams | None = None) -> VesselModel:
    """Compile ``path`` and pair it with its parameters."""
    path = Path(path)
    model = compile_mjcf(path)
    if params is None:
        params_file = _find_params(path)
        params = VesselParams.from_json(params_file.read_text())
    body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, HULL_BODY)
    if body_id < 0:
        raise DescriptionError(f"{path} has no body named {HULL_BODY!r} (was it written by usv-mujoco convert?)")
    mass = float(model.body_mass[body_id])
    if mass <= 0:
        raise DescriptionError(f"hull mass must be > 0, got {mass}")
    com = model.body_ipos[body_id].copy()
    q = model.body_iquat[body_id]
    flat = np.zeros(9)
    mujoco.mju_quat2Mat(flat, q)
    rot = flat.reshape(3, 3)
    inertia = rot @ np.diag(model.body_inertia[body_id]) @ rot.T
    for t in params.thrusters:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"thruster_{t.name}") < 0:
            raise DescriptionError(f"{path} has no site thruster_{t.name} for thruster {t.name!r}")
    return VesselModel(model=model, params=params, path=path, body_id=body_id, mass=mass, com=com, inertia_com=inertia)


def builtin_names() -> list[str]:
    from usv_mujoco.models import MODELS_DIR

    return sorted(p.name for p in MODELS_DIR.iterdir() if (p / "scene.xml").is_file())
