"""The cameras of :mod:`usv_mujoco.plots.offscreen` by name (no NumPy: ``render --help`` lists them).

All follow the vessel:

- ``chase``: 13 m from it, 22° above the water, looking along its heading;
- ``top``: 45 m straight above it, north up;
- ``side``: 14 m off its starboard beam, 6° above the water.
"""

from __future__ import annotations

__all__ = ["CAMERAS"]

#: camera name → (distance [m], elevation [deg], azimuth: "heading", "beam" or a fixed value [deg])
CAMERAS = {"chase": (13.0, -22.0, "heading"), "top": (45.0, -89.9, 90.0), "side": (14.0, -6.0, "beam")}
