"""Frames of a fleet vessel through MuJoCo's offscreen renderer (headless: ``MUJOCO_GL=egl`` or ``osmesa``).

Cameras (:data:`CAMERAS`), all following the vessel:

- ``chase``: 13 m from it, 22° above the water, looking along its heading;
- ``top``: 45 m straight above it, north up;
- ``side``: 14 m off its starboard beam, 6° above the water.

A ``trail`` (the positions it has been through, world ENU [m]) is drawn on
the water as a line. The water is the fleet model's calm visual plane
(z = 0): in waves the hull is seen rising and falling through it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["CAMERAS", "FrameRenderer"]

#: frame size [px]
WIDTH, HEIGHT = 480, 360
#: camera name → (distance [m], elevation [deg], azimuth: "heading", "beam" or a fixed value [deg])
CAMERAS = {"chase": (13.0, -22.0, "heading"), "top": (45.0, -89.9, 90.0), "side": (14.0, -6.0, "beam")}
#: most segments of a trail drawn (thinned evenly; each costs a capsule, slow in software OpenGL)
MAX_TRAIL = 60
TRAIL_RGBA = (1.0, 0.85, 0.2, 1.0)
#: the trail's height over the water [m] and its radius per metre of camera distance (a few pixels wide in any view)
TRAIL_HEIGHT, TRAIL_RADIUS = 0.15, 0.006


class FrameRenderer:
    """RGB frames (height, width, 3) uint8 of the vessels of a :class:`usv_mujoco.physics.fleet.Fleet`."""

    def __init__(self, fleet, width: int = WIDTH, height: int = HEIGHT, camera: str = "chase") -> None:
        import mujoco

        if camera not in CAMERAS:
            raise UsvError(f"camera must be one of {', '.join(CAMERAS)}, got {camera!r}")
        self.fleet = fleet
        self.renderers: dict[int, Any] = {}
        self.size = (height, width)
        self.view = CAMERAS[camera]
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance, self.camera.elevation = self.view[0], self.view[1]

    def _renderer(self, model):
        import mujoco

        key = id(model)
        if key not in self.renderers:
            try:
                self.renderers[key] = mujoco.Renderer(model, *self.size)
            except Exception as exc:  # noqa: BLE001 - no OpenGL: say how to get one
                raise UsvError(f"cannot render offscreen ({type(exc).__name__}: {exc}); on a machine without a "
                               "display set MUJOCO_GL=egl (or osmesa) before starting Python") from None  # fmt: skip
        return self.renderers[key]

    def frame(self, i: int, trail: Sequence[Sequence[float]] | None = None) -> np.ndarray:
        """Vessel ``i`` at its current qpos; ``trail``: (n, 2) positions [m] drawn on the water."""
        import mujoco

        group = self.fleet.locate(i)[0]
        renderer = self._renderer(group.model)
        x, y, yaw = self.fleet.planar_states()[i, :3]
        self.camera.lookat[:] = (x, y, 0.5)
        azimuth = self.view[2]
        self.camera.azimuth = (math.degrees(yaw) if azimuth == "heading" else math.degrees(yaw) + 90.0
                               if azimuth == "beam" else azimuth)  # fmt: skip
        mujoco.mj_kinematics(group.model, group.data)  # poses of the current qpos (nothing else is touched)
        renderer.update_scene(group.data, self.camera)
        if trail is not None and len(trail) > 1:
            _draw_trail(renderer.scene, np.asarray(trail, float), TRAIL_RADIUS * self.camera.distance)
        return renderer.render().copy()

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()
        self.renderers = {}


def _draw_trail(scene, points: np.ndarray, radius: float) -> None:
    """Capsules of ``radius`` [m] through ``points`` (n, 2) just above the water, unlit (their own colour), as
    many as the scene has room for."""
    import mujoco

    room = min(MAX_TRAIL, scene.maxgeom - scene.ngeom)
    if room < 1:
        return
    step = max(1, math.ceil((len(points) - 1) / room))
    picked = points[::-step][::-1]  # the newest point always included
    if len(picked) < 2:
        return
    rgba = np.array(TRAIL_RGBA, np.float32)
    for a, b in zip(picked[:-1], picked[1:]):
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, np.array([a[0], a[1], TRAIL_HEIGHT]),
                             np.array([b[0], b[1], TRAIL_HEIGHT]))  # fmt: skip
        geom.emission = 1.0
        scene.ngeom += 1
