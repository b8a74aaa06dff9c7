"""Frames of a fleet vessel through MuJoCo's offscreen renderer (headless: ``MUJOCO_GL=egl`` or ``osmesa``).

A chase camera 12 m behind and 5 m above the vessel looks at it along its heading.
"""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.errors import UsvError

__all__ = ["FrameRenderer"]

#: frame size [px]
WIDTH, HEIGHT = 480, 360


class FrameRenderer:
    """RGB frames (HEIGHT, WIDTH, 3) uint8 of the vessels of a :class:`usv_mujoco.fleet.Fleet`."""

    def __init__(self, fleet, width: int = WIDTH, height: int = HEIGHT) -> None:
        import mujoco

        self.fleet = fleet
        self.renderers = {}
        self.size = (height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance, self.camera.elevation = 13.0, -22.0

    def frame(self, i: int) -> np.ndarray:
        import mujoco

        group = self.fleet.locate(i)[0]
        key = id(group.model)
        if key not in self.renderers:
            try:
                self.renderers[key] = mujoco.Renderer(group.model, *self.size)
            except Exception as exc:  # noqa: BLE001 - no OpenGL: say how to get one
                raise UsvError(f"cannot render offscreen ({type(exc).__name__}: {exc}); on a machine without a "
                               "display set MUJOCO_GL=egl (or osmesa) before starting Python") from None  # fmt: skip
        x, y, yaw = self.fleet.planar_states()[i, :3]
        self.camera.lookat[:] = (x, y, 0.5)
        self.camera.azimuth = math.degrees(yaw)
        renderer = self.renderers[key]
        mujoco.mj_kinematics(group.model, group.data)  # poses of the current qpos (nothing else is touched)
        renderer.update_scene(group.data, self.camera)
        return renderer.render().copy()

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()
        self.renderers = {}
