"""A vessel's model with objects in the water: each object a body of collision geoms in its own geom group
(:data:`OBJECT_GROUP`), so that the lidar sees the objects and nothing else (not the water, group 1; not the
hull, groups 2-3) and MuJoCo's collision detection finds the hull's contacts with them.

A buoy is a static body (a mocap body when ``movable``: placed during the run through ``data.mocap_pos``); a
floating kind (an animal) a free body with its kind's mass, CoM and inertia, and a
row of the floating laws' arrays (:mod:`usv_mujoco.physics.forces.floating`: its buoyancy shape, as a sphere
or a triangle mesh, VRX's water constants, its follower's waypoints), which the kernel evaluates every step.

The objects' bodies come after the vessel's: its bodies' and joints' indices, its ``qpos`` and ``qvel`` are
those of the vessel alone (the floating objects' free joints follow), and with no object the model is the
vessel's own.
"""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces import floating as fl
from usv_mujoco.physics.frames import euler_zyx_to_quat

__all__ = ["CYLINDER_SIDES", "OBJECT_GROUP", "add_objects", "floating_rows", "shape_mesh", "with_objects"]

#: the sides of a cylinder's buoyancy mesh (VRX's)
CYLINDER_SIDES = 20

#: the geom group of the objects in the water
OBJECT_GROUP = 5
_GEOMS = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
          "box": mujoco.mjtGeom.mjGEOM_BOX}  # fmt: skip


def with_objects(vessel, objects, cameras=()):
    """``vessel`` (a :class:`~usv_mujoco.description.model.VesselModel`) with ``objects``
    (:class:`~usv_mujoco.world.objects.WorldObject`) in its world and ``cameras``
    (:class:`~usv_mujoco.sensors.camera.MujocoCamera`) on its hull; the vessel itself when there are neither."""
    objects, cameras = tuple(objects), tuple(cameras)
    if not objects and not cameras:
        return vessel
    spec = mujoco.MjSpec.from_file(str(vessel.path))
    if cameras:
        hull = spec.body(vessel.model.body(vessel.body_id).name)
        for c in cameras:
            hull.add_camera(name=c.name, pos=list(c.position), quat=list(c.quat), fovy=c.fovy)
    add_objects(spec, objects)
    model = spec.compile()
    model.opt.timestep = vessel.model.opt.timestep
    if cameras:  # the offscreen buffer as large as the largest image; MuJoCo's clip planes as shares of its extent
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, *(c.width for c in cameras))
        model.vis.global_.offheight = max(model.vis.global_.offheight, *(c.height for c in cameras))
        model.vis.map.znear = min(c.near for c in cameras) / model.stat.extent
        model.vis.map.zfar = max(c.far for c in cameras) / model.stat.extent
    if model.body(vessel.body_id).name != vessel.model.body(vessel.body_id).name:  # the objects come after it
        raise UsvError(f"{vessel.path}: the hull body moved when the objects were added")
    floating = tuple(o for o in objects if o.buoyancy_of() is not None)
    return replace(vessel, model=model, floating=floating_rows(model, floating) if floating else None)


def add_objects(spec, objects) -> None:
    """Each of ``objects`` as a body of ``spec``'s world (module docstring): fixed, a mocap body when movable, a
    free body with its kind's mass when it floats; its shapes as geoms of :data:`OBJECT_GROUP`."""
    names = set()
    for o in objects:
        if o.name in names:
            raise UsvError(f"two objects are named {o.name!r}")
        names.add(o.name)
        kind = o.kind_of()
        body = spec.worldbody.add_body(name=f"object_{o.name}", pos=list(o.position),
                                       quat=list(euler_zyx_to_quat(0.0, 0.0, o.yaw)))  # fmt: skip
        if o.movable:
            body.mocap = True
        if o.buoyancy_of() is not None:
            body.add_freejoint(name=f"object_{o.name}_free")
            body.explicitinertial = True
            body.mass = kind.mass
            body.ipos = list(kind.com)
            body.inertia = list(kind.inertia or (1.0, 1.0, 1.0))
        for i, shape in enumerate(kind.shapes):
            _add_shape(spec, body, f"object_{o.name}_{i}", shape, kind.rgba)


def _add_shape(spec, body, name: str, shape, rgba) -> None:
    """One shape of an object as a geom of ``body`` (a triangle as a mesh of its own); a shape only seen touches
    nothing (contype and conaffinity 0)."""
    extra: dict = {}
    if shape.kind == "triangle":
        t, b, h = shape.size
        vertices = [[x, y, z] for x in (-t, t) for y, z in ((-b, -h), (b, -h), (0.0, h))]
        spec.add_mesh(name=f"{name}_mesh", uservert=[c for v in vertices for c in v])
        extra = {"type": mujoco.mjtGeom.mjGEOM_MESH, "meshname": f"{name}_mesh"}
    else:
        extra = {"type": _GEOMS[shape.kind], "size": [*shape.size, 0.0, 0.0][:3]}
    if shape.quat is not None:
        extra["quat"] = list(shape.quat)
    if not shape.collides:
        extra.update(contype=0, conaffinity=0)
    body.add_geom(name=name, pos=list(shape.position), rgba=list(shape.rgba or rgba), group=OBJECT_GROUP, **extra)


def shape_mesh(shape) -> np.ndarray:
    """The closed triangle mesh (k, 9) of a box or cylinder :class:`~usv_mujoco.world.objects.Shape` in its own
    frame (centred at 0: its position is the floating row's offset), each triangle counter-clockwise seen from
    outside."""
    if shape.kind == "box":
        sx, sy, sz = shape.size
        corners = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
        quads: tuple[tuple[int, int, int, int], ...] = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6),
                                                        (0, 2, 6, 4), (1, 5, 7, 3))  # fmt: skip
    elif shape.kind == "cylinder":
        r, h = shape.size[0], shape.size[1]
        angles = [2.0 * math.pi * i / CYLINDER_SIDES for i in range(CYLINDER_SIDES)]
        ring = [[r * math.cos(a), r * math.sin(a)] for a in angles]
        corners = np.array([[x, y, -h] for x, y in ring] + [[x, y, h] for x, y in ring] + [[0, 0, -h], [0, 0, h]])
        n = CYLINDER_SIDES
        quads = tuple((i, (i + 1) % n, n + (i + 1) % n, n + i) for i in range(n))
        caps = [(2 * n, (i + 1) % n, i) for i in range(n)] + [(2 * n + 1, n + i, n + (i + 1) % n) for i in range(n)]
    else:
        raise UsvError(f"a {shape.kind} has no mesh (a sphere's buoyancy is its own closed form)")
    triangles = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    if shape.kind == "cylinder":
        triangles += caps
    mesh = corners[np.array(triangles)].astype(float)
    normal = np.cross(mesh[:, 1] - mesh[:, 0], mesh[:, 2] - mesh[:, 0])
    inward = np.einsum("ij,ij->i", normal, mesh[:, 0]) < 0  # convex around its centre: outward faces away from it
    mesh[inward] = mesh[inward][:, ::-1]
    return np.ascontiguousarray(mesh.reshape(-1, 9))


def floating_rows(model, objects) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (floats, triangles, waypoints) arrays of the floating ``objects`` in ``model``
    (:mod:`usv_mujoco.physics.forces.floating`)."""
    rows, meshes, waypoints = [], [], []
    n_triangles = n_waypoints = 0
    for o in objects:
        kind = o.kind_of()
        b = o.buoyancy_of()
        body = model.body(f"object_{o.name}").id
        joint = int(model.body_jntadr[body])
        f = np.zeros(fl.FLOAT_COLUMNS)
        f[fl.F_BODY], f[fl.F_QA], f[fl.F_VA] = body, model.jnt_qposadr[joint], model.jnt_dofadr[joint]
        f[fl.F_MASS] = kind.mass
        f[fl.F_COM_X : fl.F_COM_Z + 1] = kind.com
        shape = b.shape
        f[fl.F_OFF_X : fl.F_OFF_Z + 1] = shape.position
        if shape.kind == "sphere":
            r = shape.size[0]
            f[fl.F_SHAPE], f[fl.F_RADIUS] = fl.SHAPE_SPHERE, r
            f[fl.F_VOLUME], f[fl.F_LENGTH] = 4.0 / 3.0 * math.pi * r**3, 2.0 * r
        else:
            mesh = shape_mesh(shape)
            f[fl.F_SHAPE], f[fl.F_TRI0], f[fl.F_TRIN] = fl.SHAPE_MESH, n_triangles, len(mesh)
            meshes.append(mesh)
            n_triangles += len(mesh)
            if shape.kind == "box":
                sides = [2.0 * c for c in shape.size]
                f[fl.F_VOLUME], f[fl.F_LENGTH] = sides[0] * sides[1] * sides[2], sum(sides) / 3.0
            else:  # VRX: the cylinder's volume, not its mesh's
                r, length = shape.size[0], 2.0 * shape.size[1]
                f[fl.F_VOLUME], f[fl.F_LENGTH] = math.pi * r * r * length, (2.0 * r + length) / 2.0
        f[fl.F_DENSITY], f[fl.F_LINEAR], f[fl.F_ANGULAR], f[fl.F_LEVEL] = (b.density, b.linear_drag, b.angular_drag,
                                                                          b.level)  # fmt: skip
        follower = o.follower
        if follower is not None:
            f[fl.F_WP0], f[fl.F_WPN], f[fl.F_WPLEFT] = n_waypoints, len(follower.waypoints), len(follower.waypoints)
            f[fl.F_LOOP], f[fl.F_FORCE], f[fl.F_TORQUE] = float(follower.loop), follower.force, follower.torque
            f[fl.F_RANGE], f[fl.F_BEARING] = follower.range_tolerance, follower.bearing_tolerance
            waypoints.extend(follower.waypoints)
            n_waypoints += len(follower.waypoints)
        rows.append(f)
    triangles = np.ascontiguousarray(np.concatenate(meshes)) if meshes else np.zeros((0, 9))
    return (np.ascontiguousarray(np.array(rows)), triangles,
            np.ascontiguousarray(np.array(waypoints, dtype=float).reshape(-1, 2)))  # fmt: skip
