"""A vessel's model with objects in the water: each object a static body of collision geoms in its own geom
group (:data:`OBJECT_GROUP`), so that the lidar sees the objects and nothing else (not the water, group 1; not
the hull, groups 2-3) and MuJoCo's collision detection finds the hull's contacts with them.

The objects' bodies come after the vessel's: its bodies' and joints' indices, its ``qpos`` and ``qvel`` are
those of the vessel alone, and with no object the model is the vessel's own.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco

from usv_mujoco.errors import UsvError
from usv_mujoco.physics.frames import euler_zyx_to_quat

__all__ = ["OBJECT_GROUP", "with_objects"]

#: the geom group of the objects in the water
OBJECT_GROUP = 5
_GEOMS = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
          "box": mujoco.mjtGeom.mjGEOM_BOX}  # fmt: skip


def with_objects(vessel, objects):
    """``vessel`` (a :class:`~usv_mujoco.description.model.VesselModel`) with ``objects``
    (:class:`~usv_mujoco.world.objects.WorldObject`) fixed in its world; the vessel itself when there are none."""
    objects = tuple(objects)
    if not objects:
        return vessel
    spec = mujoco.MjSpec.from_file(str(vessel.path))
    names = set()
    for o in objects:
        if o.name in names:
            raise UsvError(f"two objects are named {o.name!r}")
        names.add(o.name)
        kind = o.kind_of()
        body = spec.worldbody.add_body(name=f"object_{o.name}", pos=list(o.position),
                                       quat=list(euler_zyx_to_quat(0.0, 0.0, o.yaw)))  # fmt: skip
        for i, shape in enumerate(kind.shapes):
            size = [*shape.size, 0.0, 0.0][:3]
            body.add_geom(name=f"object_{o.name}_{i}", type=_GEOMS[shape.kind], size=size, pos=list(shape.position),
                          rgba=list(kind.rgba), group=OBJECT_GROUP)  # fmt: skip
    model = spec.compile()
    model.opt.timestep = vessel.model.opt.timestep
    if model.body(vessel.body_id).name != vessel.model.body(vessel.body_id).name:  # the objects come after it
        raise UsvError(f"{vessel.path}: the hull body moved when the objects were added")
    return replace(vessel, model=model)
