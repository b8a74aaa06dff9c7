"""Vessel descriptions shipped with usv-mujoco (package data).

Each sub-folder is a Menagerie-style model folder: ``<name>.urdf.xacro``
(the description), ``<name>.xml`` (generated MJCF, vessel only),
``<name>.params.json`` (generated hydrodynamic/thruster parameters),
``scene.xml`` and ``assets/``.
"""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent


def builtin_model_dir(name: str) -> Path:
    """Folder of a built-in model (e.g. ``"wamv"``)."""
    return MODELS_DIR / name
