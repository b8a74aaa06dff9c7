"""The viser web viewer of a running simulation (``usv-mujoco view``).

The simulation runs in its own thread at real time (or a chosen factor); the
viewer reads its state under one lock and never steps physics itself beyond
driving :meth:`usv_mujoco.physics.simulation.Simulation.step` from that thread. The
simulation never imports the viewer.

Modules, one concept each:

* :mod:`~usv_mujoco.viewer.geometry` — MJCF visual geoms → trimesh meshes, water grid
  (no server needed);
* :mod:`~usv_mujoco.viewer.pilot` — where each step's thruster commands come
  from: open-loop sliders or the autopilot (the library's, or the fallback of
  :mod:`usv_mujoco.controllers.fallback`);
* :mod:`~usv_mujoco.viewer.realtime` — the real-time simulation thread, its
  lock, snapshots and history;
* :mod:`~usv_mujoco.viewer.scene` — viser scene nodes (bodies, water, trail,
  arrows) updated from snapshots;
* :mod:`~usv_mujoco.viewer.panel` — the GUI: controls, status text, plots;
* :mod:`~usv_mujoco.viewer.server` — :class:`ViewerServer`, wiring and lifecycle;
* :mod:`~usv_mujoco.viewer.app` — the ``view`` sub-command.

Names are imported lazily so that ``usv-mujoco`` sub-commands other than
``view`` do not pay for importing viser.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["GeomMesh", "ViewerServer", "WaterGrid", "visual_meshes"]

_LAZY = {
    "GeomMesh": "usv_mujoco.viewer.geometry",
    "WaterGrid": "usv_mujoco.viewer.geometry",
    "visual_meshes": "usv_mujoco.viewer.geometry",
    "ViewerServer": "usv_mujoco.viewer.server",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'usv_mujoco.viewer' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
