"""MJCF visual geoms → trimesh meshes, and the water-surface grid (no server needed).

Every geom of a compiled ``mujoco.MjModel`` in the visual group (2, the
Menagerie convention; collision geoms are group 3) becomes one
``trimesh.Trimesh`` in its body's frame [m]:

* primitives (box, cylinder, sphere, capsule, ellipsoid, finite plane) are
  built from ``geom_size`` around the geom origin, with MuJoCo's axes
  (cylinder and capsule along the geom's z);
* mesh geoms use ``mesh_vert``/``mesh_face``. MuJoCo re-centres a mesh on its
  inertial frame when compiling and stores the compensating pose in
  ``geom_pos``/``geom_quat``, so vertices + geom pose give the original
  placement;
* then the geom pose (``geom_pos``, ``geom_quat`` wxyz) maps the geom frame
  into the body frame.

Colour: ``geom_rgba``, or the material's ``mat_rgba`` when the geom has a
material and MuJoCo's default geom colour.

The water grid is a square of ``n × n`` vertices around the boat with a skirt
to the horizon; its heights come from an elevation function η(x, y, t) [m] —
the viewer passes the simulation's own ``Simulation.elevation``, the one
that drives buoyancy.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

__all__ = [
    "VISUAL_GROUP",
    "GeomMesh",
    "WaterGrid",
    "geom_local_mesh",
    "geom_transform",
    "visual_geom_ids",
    "visual_meshes",
]

#: MuJoCo geom group holding the visual geoms (Menagerie convention).
VISUAL_GROUP = 2

#: MuJoCo's default geom colour; a geom with a material and this rgba takes the material's colour.
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0])

#: Tessellation: segments around cylinders/capsules, icosphere subdivisions.
_SECTIONS = 32
_SUBDIVISIONS = 3

_GT = mujoco.mjtGeom


@dataclass(frozen=True)
class GeomMesh:
    """One visual geom as a triangle mesh.

    Attributes:
        name: geom name (``geom_<id>`` when unnamed).
        geom_id: geom index in the model.
        body_id: index of the body the geom belongs to.
        body_name: that body's name.
        geom_type: MuJoCo geom type name (``box``, ``cylinder``, ``mesh``...).
        mesh: the triangles in the body frame [m].
        rgba: colour, components in [0, 1].
    """

    name: str
    geom_id: int
    body_id: int
    body_name: str
    geom_type: str
    mesh: trimesh.Trimesh
    rgba: tuple[float, float, float, float]

    @property
    def rgb255(self) -> tuple[int, int, int]:
        """Colour as 0-255 integers (what viser takes)."""
        return tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in self.rgba[:3])  # type: ignore[return-value]


def visual_geom_ids(model: mujoco.MjModel, group: int = VISUAL_GROUP) -> list[int]:
    """Indices of the geoms in ``group`` (default: the visual group 2)."""
    return [i for i in range(model.ngeom) if int(model.geom_group[i]) == group]


def geom_transform(model: mujoco.MjModel, geom_id: int) -> np.ndarray:
    """4x4 homogeneous transform geom frame → body frame (from geom_pos, geom_quat)."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(model.geom_quat[geom_id], dtype=float))
    t = np.eye(4)
    t[:3, :3] = rot.reshape(3, 3)
    t[:3, 3] = model.geom_pos[geom_id]
    return t


def geom_local_mesh(model: mujoco.MjModel, geom_id: int) -> trimesh.Trimesh | None:
    """The geom's triangles in its own frame [m], or None for types without a finite surface.

    Unsupported (None): infinite planes (a size of 0), height fields, SDFs.
    """
    kind = int(model.geom_type[geom_id])
    size = np.asarray(model.geom_size[geom_id], dtype=float)
    if kind == _GT.mjGEOM_BOX:
        return trimesh.creation.box(extents=2.0 * size)
    if kind == _GT.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2.0 * size[1], sections=_SECTIONS)
    if kind == _GT.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=_SUBDIVISIONS, radius=size[0])
    if kind == _GT.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2.0 * size[1], radius=size[0], count=(_SECTIONS, _SECTIONS))
    if kind == _GT.mjGEOM_ELLIPSOID:
        sphere = trimesh.creation.icosphere(subdivisions=_SUBDIVISIONS, radius=1.0)
        return trimesh.Trimesh(vertices=sphere.vertices * size, faces=sphere.faces, process=False)
    if kind == _GT.mjGEOM_PLANE:
        if size[0] <= 0 or size[1] <= 0:
            return None
        hx, hy = size[0], size[1]
        verts = np.array([[-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0], [-hx, hy, 0.0]])
        return trimesh.Trimesh(vertices=verts, faces=np.array([[0, 1, 2], [0, 2, 3]]), process=False)
    if kind == _GT.mjGEOM_MESH:
        mesh_id = int(model.geom_dataid[geom_id])
        if mesh_id < 0:
            return None
        va, vn = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
        fa, fn = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
        verts = np.array(model.mesh_vert[va : va + vn], dtype=float)
        faces = np.array(model.mesh_face[fa : fa + fn], dtype=np.int64)
        return trimesh.Trimesh(vertices=verts, faces=faces, process=False)
    return None


def _geom_rgba(model: mujoco.MjModel, geom_id: int) -> tuple[float, float, float, float]:
    rgba = np.asarray(model.geom_rgba[geom_id], dtype=float)
    mat = int(model.geom_matid[geom_id])
    if mat >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        rgba = np.asarray(model.mat_rgba[mat], dtype=float)
    return (float(rgba[0]), float(rgba[1]), float(rgba[2]), float(rgba[3]))


def visual_meshes(model: mujoco.MjModel, group: int = VISUAL_GROUP) -> list[GeomMesh]:
    """Every geom of ``group`` with a finite surface, as a mesh in its body frame.

    Args:
        model: the compiled model.
        group: geom group to convert (default 2, the visual geoms).

    Returns:
        One GeomMesh per convertible geom, in geom order.
    """
    out = []
    for gid in visual_geom_ids(model, group):
        local = geom_local_mesh(model, gid)
        if local is None:
            continue
        mesh = local.copy()
        mesh.apply_transform(geom_transform(model, gid))
        body = int(model.geom_bodyid[gid])
        out.append(
            GeomMesh(
                name=model.geom(gid).name or f"geom_{gid}",
                geom_id=gid,
                body_id=body,
                body_name=model.body(body).name or f"body_{body}",
                geom_type=_GT(int(model.geom_type[gid])).name.removeprefix("mjGEOM_").lower(),
                mesh=mesh,
                rgba=_geom_rgba(model, gid),
            )
        )
    return out


class WaterGrid:
    """A square grid following a point: ``n × n`` vertices over ``size`` [m], plus a skirt.

    The fine part resolves the waves around the boat; one more row of
    vertices on each side, ``far`` [m] from the centre, stretches the surface
    to the horizon in the same mesh (so no seam shows at the fine part's
    edge). Every vertex, skirt included, takes its height from the same
    elevation function. The grid is re-centred on the followed point snapped
    to the fine spacing, so a travelling boat does not make the pattern swim.

    Args:
        size: side length of the fine part [m] (> 0).
        n: vertices per side of the fine part (>= 2).
        far: half-width of the whole surface [m]; no skirt when <= size/2.
    """

    def __init__(self, size: float = 60.0, n: int = 61, far: float = 400.0) -> None:
        if not size > 0:
            raise ValueError(f"water grid size must be > 0 m, got {size!r}")
        if n < 2:
            raise ValueError(f"water grid needs n >= 2 vertices per side, got {n!r}")
        self.size = float(size)
        self.n = int(n)
        self.spacing = self.size / (self.n - 1)
        ticks = np.linspace(-self.size / 2, self.size / 2, self.n)
        if far > self.size / 2:
            ticks = np.concatenate([[-float(far)], ticks, [float(far)]])
        self.half_width = float(ticks[-1])
        m = len(ticks)
        gx, gy = np.meshgrid(ticks, ticks, indexing="xy")
        self.local_xy = np.column_stack([gx.ravel(), gy.ravel()])
        idx = np.arange(m * m).reshape(m, m)
        a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
        c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
        # counter-clockwise seen from +z (normals up)
        self.faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])]).astype(np.uint32)

    def centre(self, x: float, y: float) -> tuple[float, float]:
        """The grid centre for a followed point (x, y) [m]: snapped to the spacing."""
        s = self.spacing
        return (round(x / s) * s, round(y / s) * s)

    def vertices(
        self,
        elevation: Callable[[np.ndarray, np.ndarray, float], np.ndarray],
        centre: tuple[float, float],
        t: float,
        water_level: float = 0.0,
    ) -> np.ndarray:
        """Vertices (one per grid point, 3) in world ENU [m] relative to ``centre``.

        Heights are ``water_level + elevation(x, y, t)`` at the vertices' world
        (x, y); x and y of the result are relative to ``centre`` (place the
        mesh at ``(cx, cy, 0)``).
        """
        cx, cy = centre
        xs = self.local_xy[:, 0] + cx
        ys = self.local_xy[:, 1] + cy
        z = np.asarray(elevation(xs, ys, t), dtype=float)
        out = np.empty((self.local_xy.shape[0], 3), dtype=np.float32)
        out[:, 0:2] = self.local_xy
        out[:, 2] = water_level + np.broadcast_to(z, xs.shape)
        return out
