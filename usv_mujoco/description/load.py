"""Load a vessel by name or path: a built-in model, a converted MJCF, or a description converted on the fly.

Accepted ``model`` values:

* ``"wamv"`` (or another folder name under the packaged ``models/``): its ``scene.xml`` (water, light,
  cameras) with the generated vessel;
* a path to an MJCF ``.xml`` written by ``usv-mujoco convert`` (or a scene including one): its parameters
  from the sidecar beside it (:func:`usv_mujoco.description.model.vessel_from_mjcf`);
* a path to a ``.xacro`` / ``.urdf`` description: converted into a temporary folder
  (:func:`usv_mujoco.description.convert.convert_description`), then loaded.
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from usv_mujoco.description.model import VesselModel, builtin_names, vessel_from_mjcf
from usv_mujoco.errors import DescriptionError

__all__ = ["load_vessel"]


def load_vessel(
    model: str | Path = "wamv",
    packages: Mapping[str, Path] | None = None,
    xacro_args: Mapping[str, str] | None = None,
    search_roots: Sequence[Path] = (),
) -> VesselModel:
    """Load a built-in vessel by name or a description/MJCF by path (see module docstring)."""
    from usv_mujoco.models import MODELS_DIR

    text = str(model)
    if "/" not in text and "." not in text:
        folder = MODELS_DIR / text
        if not (folder / "scene.xml").is_file():
            raise DescriptionError(f"unknown built-in model {text!r}; built-in: {', '.join(builtin_names())}")
        if xacro_args:
            return load_vessel(folder / f"{text}.urdf.xacro", packages, xacro_args, search_roots)
        return vessel_from_mjcf(folder / "scene.xml")
    path = Path(text).expanduser()
    if not path.exists():
        raise DescriptionError(f"model file not found: {path}")
    if path.is_dir():
        raise DescriptionError(
            f"model {path} is a folder, not a model file: give the .urdf.xacro, .urdf or MJCF .xml inside it"
        )
    if path.suffix == ".xml":
        if xacro_args:
            raise DescriptionError(
                f"{path} is an MJCF model: xacro arguments ({', '.join(xacro_args)}) apply to a .xacro description"
            )
        return vessel_from_mjcf(path)
    workdir = tempfile.TemporaryDirectory(prefix="usv-mujoco-")
    stem = path.name.split(".")[0] or "vessel"
    try:
        from usv_mujoco.description.convert import convert_description

        result = convert_description(path, Path(workdir.name) / f"{stem}.xml", packages, xacro_args, search_roots)
        vessel = vessel_from_mjcf(result.mjcf_path, result.params)
    except BaseException:
        workdir.cleanup()
        raise
    vessel.workdir = workdir
    return vessel
