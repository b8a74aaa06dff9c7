"""The catalogue of objects in the water, as VRX's models give them (VRX_TASKS_MORE.md), and their placement.

Each kind has its collision shapes in its own frame (z up, the origin at the waterline where VRX places the
model), a colour and a mass:

- ``mb_marker_buoy_{red,green,white,black}``: a cylinder of radius 0.15 m and length 1.15 m and a skirt of
  radius 0.325 m and length 0.1 m at z = −0.3 m; 20 kg (VRX's Gazebo-classic copy; the gz models are fetched
  at run time and are not in VRX's repository);
- ``mb_round_buoy_{orange,black}``: a sphere of radius 0.25 m; 3.5 kg.

A :class:`WorldObject` places one kind at a world ENU position [m] with a yaw [rad] (counter-clockwise from
east). Objects are fixed where they are placed (static bodies): floating objects, their buoyancy and drag,
are not modelled yet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_mujoco.errors import UsvError

__all__ = ["CATALOGUE", "ObjectKind", "Shape", "WorldObject"]

SHAPE_KINDS = ("sphere", "cylinder", "box")


@dataclass(frozen=True)
class Shape:
    """One collision shape: ``kind`` sphere (size: radius), cylinder (radius, half length) or box (half sizes),
    centred at ``position`` [m] in the object's frame (a cylinder's axis along z)."""

    kind: str
    size: tuple[float, ...]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class ObjectKind:
    """A kind of object: its ``shapes``, colour ``rgba`` (0-1) and ``mass`` [kg]."""

    name: str
    shapes: tuple[Shape, ...]
    rgba: tuple[float, float, float, float]
    mass: float


def _marker(colour: str, rgb: tuple[float, float, float]) -> ObjectKind:
    return ObjectKind(f"mb_marker_buoy_{colour}", (Shape("cylinder", (0.15, 0.575)),
                                                   Shape("cylinder", (0.325, 0.05), (0.0, 0.0, -0.3))),
                      (*rgb, 1.0), 20.0)  # fmt: skip


def _round(colour: str, rgb: tuple[float, float, float]) -> ObjectKind:
    return ObjectKind(f"mb_round_buoy_{colour}", (Shape("sphere", (0.25,)),), (*rgb, 1.0), 3.5)


#: every kind by name
CATALOGUE: dict[str, ObjectKind] = {k.name: k for k in (
    _marker("red", (0.8, 0.05, 0.05)), _marker("green", (0.05, 0.6, 0.1)), _marker("white", (0.92, 0.92, 0.92)),
    _marker("black", (0.06, 0.06, 0.06)), _round("orange", (1.0, 0.45, 0.0)), _round("black", (0.06, 0.06, 0.06)),
)}  # fmt: skip


@dataclass(frozen=True)
class WorldObject:
    """One object of kind ``kind`` (a :data:`CATALOGUE` name, or an :class:`ObjectKind`) named ``name``, at
    ``position`` (x, y, z) [m] world ENU with ``yaw`` [rad]."""

    kind: str | ObjectKind
    name: str
    position: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.kind, str) and self.kind not in CATALOGUE:
            raise UsvError(f"object {self.name!r}: unknown kind {self.kind!r}; known: {', '.join(CATALOGUE)}")
        if not self.name or not isinstance(self.name, str):
            raise UsvError(f"an object needs a name, got {self.name!r}")
        if len(self.position) != 3 or not all(isinstance(c, (int, float)) and math.isfinite(c) for c in
                                              self.position):  # fmt: skip
            raise UsvError(f"object {self.name!r}: position must be 3 finite numbers [m], got {self.position!r}")
        if not math.isfinite(self.yaw):
            raise UsvError(f"object {self.name!r}: yaw must be finite [rad], got {self.yaw!r}")
        shapes = self.kind_of().shapes
        if any(s.kind not in SHAPE_KINDS for s in shapes):
            raise UsvError(f"object {self.name!r}: shapes must be {', '.join(SHAPE_KINDS)}")

    def kind_of(self) -> ObjectKind:
        """The object's kind."""
        return CATALOGUE[self.kind] if isinstance(self.kind, str) else self.kind
