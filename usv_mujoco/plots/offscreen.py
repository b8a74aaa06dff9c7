"""Frames of a fleet vessel through MuJoCo's offscreen renderer (headless: ``MUJOCO_GL=egl`` or ``osmesa``).

Cameras: :data:`usv_mujoco.plots.cameras.CAMERAS` (chase, top, side), all following the vessel.

A ``trail`` (the positions it has been through, world ENU [m]) is drawn on
the water as a line, :data:`TRAIL_HEIGHT` above the surface. The water is
the fleet model's calm visual plane (z = 0); given a wave field
(:class:`usv_mujoco.physics.forces.waves.WaveField`: the one definition of
η that the buoyancy feels), the water around the vessel is drawn as the
surface z = η(x, y, t) of the frame's time instead: :data:`WATER_TILES` ×
:data:`WATER_TILES` tiles, each through η at its four corners (a corner grid
fixed in the world, so that the tiles do not slide with the hull), shaded
from trough to crest, with the calm plane lowered below the lowest trough
beyond them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.plots.cameras import CAMERAS

__all__ = ["CAMERAS", "FrameRenderer", "tiles"]

#: frame size [px]
WIDTH, HEIGHT = 480, 360
#: most segments of a trail drawn (thinned evenly; each costs a capsule, slow in software OpenGL)
MAX_TRAIL = 60
TRAIL_RGBA = (1.0, 0.85, 0.2, 1.0)
#: the trail's height over the water [m] and its radius per metre of camera distance (a few pixels wide in any view)
TRAIL_HEIGHT, TRAIL_RADIUS = 0.15, 0.006
#: tiles a side of the water surface drawn in waves, and their largest and smallest size [m]: an eighth of the
#: peak wave's length within those (3 m tiles, 72 m of water, for a peak period of 4.4 s and longer); each tile
#: costs about 0.1 ms a frame in Mesa's software renderer
WATER_TILES, WATER_CELL, MIN_CELL = 24, 3.0, 0.5
#: the water's colour in a trough and on a crest (RGBA)
TROUGH_RGBA, CREST_RGBA = (0.04, 0.19, 0.35, 1.0), (0.34, 0.59, 0.73, 1.0)


class FrameRenderer:
    """RGB frames (height, width, 3) uint8 of the vessels of a :class:`usv_mujoco.physics.fleet.Fleet`."""

    def __init__(self, fleet, width: int = WIDTH, height: int = HEIGHT, camera: str = "chase", waves=None,
                 objects=()) -> None:  # fmt: skip
        """``waves``: the wave field whose surface is drawn (a
        :class:`~usv_mujoco.physics.forces.waves.WaveField`), or None for the calm plane; ``objects``: the objects
        in the water drawn (:class:`~usv_mujoco.world.objects.WorldObject`), where they were placed unless a
        frame moves them."""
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
        self.waves = waves
        self.objects = tuple(objects)
        if waves is not None:  # tiles of an eighth of the peak wave (WATER_CELL); the calm plane under the troughs
            self.cell = min(WATER_CELL, max(MIN_CELL, 2 * math.pi / float(waves.wavenumbers[1]) / 8))
            self.trough = -float(np.sum(np.abs(waves.amplitudes)))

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

    def frame(self, i: int, trail: Sequence[Sequence[float]] | None = None, t: float = 0.0,
              moved: dict | None = None) -> np.ndarray:  # fmt: skip
        """Vessel ``i`` at its current qpos; ``trail``: (n, 2) positions [m] drawn on the water; ``t``: the time
        [s] of the water surface drawn (with a wave field); ``moved``: object name → its (x, y, z) [m] in this
        frame (the others where they were placed)."""
        return self.compose(i, trail, t, moved).render().copy()

    def compose(self, i: int, trail: Sequence[Sequence[float]] | None = None, t: float = 0.0,
                moved: dict | None = None):  # fmt: skip
        """The ``mujoco.Renderer`` whose scene holds :meth:`frame`'s picture, not yet rendered (its ``scene``:
        the model's geoms, the water surface's tiles, the trail's capsules)."""
        import mujoco

        group = self.fleet.locate(i)[0]
        model, data = group.posed()  # the group's picture model at its current positions
        renderer = self._renderer(model)
        x, y, yaw = self.fleet.planar_states()[i, :3]
        self.camera.lookat[:] = (x, y, 0.5)
        azimuth = self.view[2]
        self.camera.azimuth = (math.degrees(yaw) if azimuth == "heading" else math.degrees(yaw) + 90.0
                               if azimuth == "beam" else azimuth)  # fmt: skip
        renderer.update_scene(data, self.camera)
        scene = renderer.scene
        if self.waves is not None:
            # no mirror image in the calm plane (under the tiles now) and no shadow pass: a quarter of the time
            scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            _lower_plane(scene, model, self.trough - 0.05)
            _draw_surface(scene, *self.surface(x, y, t))
        if trail is not None and len(trail) > 1:
            points = np.asarray(trail, float)
            heights = np.zeros(len(points))
            if self.waves is not None:  # on the surface of the frame's time
                heights = np.asarray(self.waves.elevation(points[:, 0], points[:, 1], t))
            _draw_trail(scene, points, heights, TRAIL_RADIUS * self.camera.distance)
        if self.objects:
            _draw_objects(scene, self.objects, moved or {})
        return renderer

    def surface(self, x: float, y: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The water drawn around world (x, y) [m] at time t [s]: the tile corners' (X, Y, Z) [m], each
        (WATER_TILES + 1, WATER_TILES + 1), Z = η(X, Y, t) of the wave field; the corners on a grid of the
        tile size fixed in the world."""
        cell = self.cell
        half = WATER_TILES // 2
        xs = (math.floor(x / cell) + np.arange(-half, WATER_TILES - half + 1)) * cell
        ys = (math.floor(y / cell) + np.arange(-half, WATER_TILES - half + 1)) * cell
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        return gx, gy, np.asarray(self.waves.elevation(gx, gy, t))

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()
        self.renderers = {}


def _draw_trail(scene, points: np.ndarray, heights: np.ndarray, radius: float) -> None:
    """Capsules of ``radius`` [m] through ``points`` (n, 2), :data:`TRAIL_HEIGHT` over the water's ``heights``
    (n,) [m] there, unlit (their own colour), as many as the scene has room for."""
    import mujoco

    room = min(MAX_TRAIL, scene.maxgeom - scene.ngeom)
    if room < 1:
        return
    step = max(1, math.ceil((len(points) - 1) / room))
    picked = np.column_stack([points, heights + TRAIL_HEIGHT])[::-step][::-1]  # the newest point always included
    if len(picked) < 2:
        return
    rgba = np.array(TRAIL_RGBA, np.float32)
    for a, b in zip(picked[:-1], picked[1:]):
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, radius, a, b)
        _decor(geom)
        geom.emission = 1.0
        scene.ngeom += 1


def _draw_objects(scene, objects, moved: dict) -> None:
    """The objects' shapes (:class:`~usv_mujoco.world.objects.Shape`) as geoms in ``scene``, each at its object's
    pose (its placed yaw; its position from ``moved`` where given), as many as the scene has room for; a
    triangle plate is drawn as the box round it (a scene geom has no mesh of its own)."""
    import mujoco

    from usv_mujoco.physics.frames import euler_zyx_to_quat, quat_to_mat

    kinds = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
             "box": mujoco.mjtGeom.mjGEOM_BOX, "triangle": mujoco.mjtGeom.mjGEOM_BOX}  # fmt: skip
    for o in objects:
        kind = o.kind_of()
        turn = quat_to_mat(euler_zyx_to_quat(0.0, 0.0, o.yaw))
        at = np.asarray(moved.get(o.name, o.position), float)
        for shape in kind.shapes:
            if scene.ngeom >= scene.maxgeom:
                return
            rotation = turn if shape.quat is None else turn @ quat_to_mat(np.asarray(shape.quat, float))
            size = np.array([*shape.size, 0.0, 0.0][:3])
            if shape.kind == "triangle":
                size = np.asarray(shape.size, float) * (1.0, 0.7, 1.0)  # about the triangle's area
            geom = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(geom, kinds[shape.kind], size, at + turn @ np.asarray(shape.position, float),
                                rotation.ravel(), np.asarray(shape.rgba or kind.rgba, np.float32))  # fmt: skip
            _decor(geom)
            scene.ngeom += 1


def _decor(geom) -> None:
    """Mark a geom added to a scene as decoration of no model object (``mjv_initGeom`` leaves what the slot
    held before)."""
    import mujoco

    geom.objtype, geom.objid = mujoco.mjtObj.mjOBJ_UNKNOWN, -1
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR
    geom.segid = -1


def _lower_plane(scene, model, depth: float) -> None:
    """Put the model's calm water plane (the geom ``water``) at z = ``depth`` [m] in ``scene``: under the
    troughs of the surface drawn, and the water beyond it."""
    import mujoco

    water = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "water")
    for k in range(scene.ngeom):
        geom = scene.geoms[k]
        if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM and geom.objid == water:
            geom.pos[2] = depth


def tiles(gx: np.ndarray, gy: np.ndarray, gz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tiles of a surface through corners (X, Y, Z) [m], each (n + 1, m + 1): per tile its centre (k, 3)
    [m], the rotation (k, 3, 3) of its plane (columns: its x and y axes along the slopes, its normal), its
    half-sizes (k, 3) [m] (a little larger than the cell, so that neighbours meet) and its height above the
    calm level at the centre [m] (k,), the mean of its corners."""
    z = 0.25 * (gz[:-1, :-1] + gz[1:, :-1] + gz[:-1, 1:] + gz[1:, 1:])
    dx, dy = gx[1, 0] - gx[0, 0], gy[0, 1] - gy[0, 0]
    sx = 0.5 * ((gz[1:, :-1] + gz[1:, 1:]) - (gz[:-1, :-1] + gz[:-1, 1:])) / dx  # dη/dx
    sy = 0.5 * ((gz[:-1, 1:] + gz[1:, 1:]) - (gz[:-1, :-1] + gz[1:, :-1])) / dy  # dη/dy
    centre = np.stack([0.5 * (gx[:-1, :-1] + gx[1:, 1:]), 0.5 * (gy[:-1, :-1] + gy[1:, 1:]), z], axis=-1)
    ex = np.stack([np.ones_like(sx), np.zeros_like(sx), sx], axis=-1)
    ex /= np.linalg.norm(ex, axis=-1, keepdims=True)
    ey = np.stack([np.zeros_like(sy), np.ones_like(sy), sy], axis=-1)
    ey -= np.sum(ey * ex, axis=-1, keepdims=True) * ex
    ey /= np.linalg.norm(ey, axis=-1, keepdims=True)
    rotation = np.stack([ex, ey, np.cross(ex, ey)], axis=-1)
    size = np.stack([0.51 * dx * np.sqrt(1 + sx**2), 0.51 * dy * np.sqrt(1 + sy**2), np.full_like(sx, 0.01)], axis=-1)
    return centre.reshape(-1, 3), rotation.reshape(-1, 3, 3), size.reshape(-1, 3), z.ravel()


def _draw_surface(scene, gx: np.ndarray, gy: np.ndarray, gz: np.ndarray) -> None:
    """The water surface through corners (X, Y, Z) [m] as thin boxes (:func:`tiles`), shaded by height from
    :data:`TROUGH_RGBA` to :data:`CREST_RGBA`, as many as the scene has room for."""
    import mujoco

    centre, rotation, size, z = tiles(gx, gy, gz)
    span = max(float(np.max(np.abs(gz))), 1e-6)
    shade = np.clip(0.5 + 0.5 * z / span, 0.0, 1.0)[:, None]
    rgba = ((1 - shade) * np.array(TROUGH_RGBA) + shade * np.array(CREST_RGBA)).astype(np.float32)
    box = mujoco.mjtGeom.mjGEOM_BOX
    for k in range(min(len(z), scene.maxgeom - scene.ngeom)):
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, box, size[k], centre[k], rotation[k].ravel(), rgba[k])
        _decor(geom)
        geom.specular = 0.0  # no highlight of the headlight (a ring around the vessel seen from above)
        scene.ngeom += 1
