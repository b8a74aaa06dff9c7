"""Vessel descriptions shipped with usv-mujoco (package data).

Each sub-folder is a Menagerie-style model folder: ``<name>.urdf.xacro``
(the description), ``<name>.xml`` (generated MJCF, vessel only),
``<name>.params.json`` (generated hydrodynamic/thruster parameters),
``scene.xml`` and ``assets/``.
"""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
