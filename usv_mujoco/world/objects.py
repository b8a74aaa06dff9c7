"""The catalogue of objects in the water, as VRX's models give them (VRX_TASKS_MORE.md), and their placement.

Each kind has its collision shapes in its own frame (z up, the origin at the waterline where VRX places the
model), a colour and a mass:

- ``mb_marker_buoy_{red,green,white,black}``: a cylinder of radius 0.15 m and length 1.15 m and a skirt of
  radius 0.325 m and length 0.1 m at z = −0.3 m; 20 kg (VRX's Gazebo-classic copy; the gz models are fetched
  at run time and are not in VRX's repository);
- ``mb_round_buoy_{orange,black}``: a sphere of radius 0.25 m; 3.5 kg;
- the animals of the wildlife task, which float: ``crocodile`` (collision box 0.80 x 0.40 x 0.15 m, buoyancy
  box of the same size at the origin), ``platypus`` (box 0.75 x 0.35 x 0.16 m; buoyancy the same), ``turtle``
  (collision cylinder of radius 0.35 m and length 0.23 m; buoyancy a sphere of radius 0.35 m 0.2 m up); 20 kg
  each (VRX's Gazebo-classic models; the gz models are fetched at run time), with the 2023 worlds' buoyancy
  shapes, fluid density 1000 kg/m³, linear drag 25 and angular drag 2. The CoM is at the origin and the
  inertia that of the solid collision shape: the classic models' CoM 2 m under the origin (inertia 1, 1,
  0.1 kg m²) with these drags, which act at the submerged centroid, damps their roll at ~800/s, which no
  4 ms step integrates (it diverges in a second);
- ``pinger``: acoustic tracking's moving pinger (VRX's world model): no collision, 20 kg, its CoM 0.3 m under
  the origin, inertia (0.24683, 0.98016, 1.14166) kg m², afloat on a 0.75 x 0.35 x 0.16 m buoyancy box;
- scan-dock-deliver's ``dock_2022`` (22 blocks of 2 x 2 x 0.4 m), ``dock_2022_placard_<colour>_<shape>`` (a
  bay's placard: its board, the frame of its two holes, its symbol), ``robotx_light_buoy`` (its base, its
  tower and three panels the task lights) and ``blue_projectile`` (the ball shooter's floating ball).

A :class:`WorldObject` places one kind at a world ENU position [m] with a yaw [rad] (counter-clockwise from
east). The buoys are fixed where they are placed (static bodies); a kind with a :class:`Buoyancy` floats (a
free body under VRX's buoyancy and drag, :mod:`usv_mujoco.physics.forces.floating`), and an object with a
:class:`Follower` swims its waypoints as VRX's animals do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_mujoco.errors import UsvError

__all__ = [
    "CATALOGUE",
    "Buoyancy",
    "Follower",
    "ObjectKind",
    "Shape",
    "WorldObject",
    "buoyancy_from_table",
    "follower_from_table",
    "motion_table",
]

SHAPE_KINDS = ("sphere", "cylinder", "box", "triangle")


@dataclass(frozen=True)
class Shape:
    """One shape: ``kind`` sphere (size: radius), cylinder (radius, half length), box (half sizes) or triangle (a
    thin plate: half thickness along x, half base along y, half height along z, its apex up), centred at
    ``position`` [m] in the object's frame (a cylinder's axis along z), turned by ``quat`` (w, x, y, z; None: not
    turned). ``rgba``: its own colour (None: its kind's); ``collides``: False for a shape only seen (a placard's
    symbol, a light's panel: cameras and the lidar see it, nothing touches it)."""

    kind: str
    size: tuple[float, ...]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] | None = None
    collides: bool = True
    quat: tuple[float, float, float, float] | None = None


@dataclass(frozen=True)
class Buoyancy:
    """What makes a kind float (VRX's ``PolyhedraBuoyancyDrag``): the buoyancy ``shape`` (a :class:`Shape`, in
    the object's frame), the water's ``density`` [kg/m³] and level [m], the ``linear_drag`` [1/s] and
    ``angular_drag`` [1/s] coefficients."""

    shape: Shape
    density: float = 1000.0
    linear_drag: float = 25.0
    angular_drag: float = 2.0
    level: float = 0.0


@dataclass(frozen=True)
class Follower:
    """VRX's trajectory follower (gz-sim's ``TrajectoryFollower``): the ``waypoints`` (x, y) [m] world ENU visited
    in order (again from the first when ``loop``), a push ``force`` [N] along the body x axis once the bearing is
    within ``bearing_tolerance`` [deg], else a ``torque`` [N m] about the body z axis; a waypoint is reached
    within ``range_tolerance`` [m]."""

    waypoints: tuple[tuple[float, float], ...]
    force: float = 60.0
    torque: float = 50.0
    loop: bool = True
    range_tolerance: float = 0.5
    bearing_tolerance: float = 2.0

    def __post_init__(self) -> None:
        if not self.waypoints or not all(len(w) == 2 and all(isinstance(c, (int, float)) and math.isfinite(c)
                                                             for c in w) for w in self.waypoints):  # fmt: skip
            raise UsvError(f"a follower needs waypoints [[x, y], ...] (m, world ENU), got {self.waypoints!r}")
        for name in ("force", "torque", "range_tolerance", "bearing_tolerance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise UsvError(f"follower {name} must be a number >= 0, got {value!r}")


@dataclass(frozen=True)
class ObjectKind:
    """A kind of object: its collision ``shapes``, colour ``rgba`` (0-1) and ``mass`` [kg]; a floating kind its
    ``buoyancy``, CoM ``com`` [m] and principal ``inertia`` [kg m²] (object frame; None: a static object)."""

    name: str
    shapes: tuple[Shape, ...]
    rgba: tuple[float, float, float, float]
    mass: float
    buoyancy: Buoyancy | None = None
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[float, float, float] | None = None


def _marker(colour: str, rgb: tuple[float, float, float]) -> ObjectKind:
    return ObjectKind(f"mb_marker_buoy_{colour}", (Shape("cylinder", (0.15, 0.575)),
                                                   Shape("cylinder", (0.325, 0.05), (0.0, 0.0, -0.3))),
                      (*rgb, 1.0), 20.0)  # fmt: skip


def _round(colour: str, rgb: tuple[float, float, float]) -> ObjectKind:
    return ObjectKind(f"mb_round_buoy_{colour}", (Shape("sphere", (0.25,)),), (*rgb, 1.0), 3.5)


#: an animal's mass [kg] (VRX's Gazebo-classic models)
ANIMAL_MASS = 20.0


def solid_inertia(shape: Shape, mass: float) -> tuple[float, float, float]:
    """The principal inertia [kg m²] of a solid box, sphere or cylinder (axis z) ``shape`` of ``mass`` [kg] about
    its centre."""
    if shape.kind == "box":
        a, b, c = (2.0 * s for s in shape.size)
        return mass * (b * b + c * c) / 12.0, mass * (a * a + c * c) / 12.0, mass * (a * a + b * b) / 12.0
    if shape.kind == "sphere":
        moment = 0.4 * mass * shape.size[0] ** 2
        return moment, moment, moment
    r, length = shape.size[0], 2.0 * shape.size[1]
    side = mass * (3.0 * r * r + length * length) / 12.0
    return side, side, mass * r * r / 2.0


def _animal(name: str, collision: Shape, buoyancy: Shape, rgb: tuple[float, float, float]) -> ObjectKind:
    return ObjectKind(name, (collision,), (*rgb, 1.0), ANIMAL_MASS, Buoyancy(buoyancy), (0.0, 0.0, 0.0),
                      solid_inertia(collision, ANIMAL_MASS))  # fmt: skip


#: every kind by name
CATALOGUE: dict[str, ObjectKind] = {k.name: k for k in (
    _marker("red", (0.8, 0.05, 0.05)), _marker("green", (0.05, 0.6, 0.1)), _marker("white", (0.92, 0.92, 0.92)),
    _marker("black", (0.06, 0.06, 0.06)), _round("orange", (1.0, 0.45, 0.0)), _round("black", (0.06, 0.06, 0.06)),
    _animal("crocodile", Shape("box", (0.40, 0.20, 0.075), (0.0, 0.0, 0.06)), Shape("box", (0.40, 0.20, 0.075)),
            (0.25, 0.4, 0.15)),
    _animal("platypus", Shape("box", (0.375, 0.175, 0.08), (0.02, 0.0, 0.05)), Shape("box", (0.375, 0.175, 0.08)),
            (0.45, 0.3, 0.15)),
    _animal("turtle", Shape("cylinder", (0.35, 0.115), (0.08, 0.0, 0.05)), Shape("sphere", (0.35,), (0.0, 0.0, 0.2)),
            (0.2, 0.5, 0.35)),
    ObjectKind("pinger", (), (1.0, 1.0, 1.0, 1.0), 20.0, Buoyancy(Shape("box", (0.375, 0.175, 0.08))), (0.0, 0.0, -0.3),
               (0.24683, 0.98016, 1.14166)),
)}  # fmt: skip


#: scan-dock-deliver's dock (VRX's ``dock_2022``, dock frame: x into the bays, z up): its blocks' centres (x, y) [m]
#: (piers at y = 0, 6, 12, 18 from x = 0 to 4, the back wall at x = 6), each 2 x 2 x 0.4 m centred 0.25 m up
DOCK_BLOCKS = tuple((x, y) for y in (0.0, 6.0, 12.0, 18.0) for x in (0.0, 2.0, 4.0)) + tuple(
    (6.0, 2.0 * k) for k in range(10)
)
#: the bays' centre lines y_c [m] (dock frame) and where a bay's placard stands (x [m], dock frame; its frame is
#: the dock's turned, at the dock's height)
BAY_Y, PLACARD_X = (3.0, 9.0, 15.0), 5.75
#: the pure colours of VRX's light buoy and placards (0-1)
SIGNAL_COLOURS = {"red": (1.0, 0.0, 0.0), "green": (0.0, 1.0, 0.0), "blue": (0.0, 0.0, 1.0), "yellow": (1.0, 1.0, 0.0)}
#: a placard's symbols (VRX's ``dock_2022`` visuals, seen from -x: the plate's normal along x), centred at its
#: symbol's place (:data:`SYMBOL_AT`, placard frame)
SYMBOL_AT = (-0.07, 0.0, 1.5)
_THIN = 0.001
_SYMBOLS = {
    "circle": (Shape("cylinder", (0.5, _THIN), SYMBOL_AT, quat=(math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)),),
    "cross": (Shape("box", (_THIN, 0.495, 0.165), SYMBOL_AT), Shape("box", (_THIN, 0.165, 0.495), SYMBOL_AT)),
    "rectangle": (Shape("box", (_THIN, 0.5, 0.375), SYMBOL_AT),),
    "triangle": (Shape("triangle", (_THIN, 0.5, 0.5), SYMBOL_AT),),
}
SYMBOL_SHAPES = tuple(_SYMBOLS)
#: a placard's holes (the ball shooter's targets), placard frame: their centres (x, y, z) [m]
HOLES = {"big": (0.2, 0.59, 2.83), "small": (0.2, -0.61, 2.83)}
_BLACK, _WHITE, _GREY = (0.05, 0.05, 0.05, 1.0), (0.95, 0.95, 0.95, 1.0), (0.45, 0.45, 0.42, 1.0)


def _placard(colour: str, symbol: str) -> ObjectKind:
    """A bay's placard (VRX's ``placard_2022``): its board (collision 2.0 x 0.5 x 2.33 m, 0.2 m behind the placard's
    origin), the frame of its two holes above it (seen, not touched: the ball goes through), the holes and its
    symbol."""
    rgba = (*SIGNAL_COLOURS[colour], 1.0)
    symbol_shapes = tuple(Shape(s.kind, s.size, s.position, rgba, False, s.quat) for s in _SYMBOLS[symbol])
    holes = (Shape("box", (_THIN, 0.25, 0.25), (-0.051, 0.59, 2.83), _BLACK, False),
             Shape("box", (_THIN, 0.25, 0.125), (-0.051, -0.61, 2.83), _BLACK, False))  # fmt: skip
    board = Shape("box", (0.25, 1.0, 1.164), (0.2, 0.0, 1.414))
    frame = Shape("box", (0.25, 1.0, 0.33), (0.2, 0.0, 2.91), None, False)
    return ObjectKind(f"dock_2022_placard_{colour}_{symbol}", (board, frame, *holes, *symbol_shapes), _WHITE, 100.0)


#: the light buoy's three panels (VRX's ``robotx_light_buoy``): the bearing [rad] of each from its axis, at
#: :data:`PANEL_HEIGHT` [m] on the tower's surface (VRX's panels sit at r 0.1 m inside a mesh narrower than the
#: 0.4 m collision cylinder, which would hide them here)
PANEL_BEARINGS, PANEL_HEIGHT, PANEL_RADIUS = (2.070, -2.118, -0.024), 1.3, 0.41


def _light_buoy() -> ObjectKind:
    """The light buoy: a 1.5 x 1.5 x 0.4 m base 0.2 m down and a 0.4 m x 1.75 m tower 0.85 m up (collision), three
    0.192 x 0.386 m panels, dark ("off") until the task lights them; 67.15 kg."""
    panels = []
    for bearing in PANEL_BEARINGS:
        yaw = bearing + math.pi / 2.0  # the panel's width along the tangent, its face outwards
        at = (PANEL_RADIUS * math.cos(bearing), PANEL_RADIUS * math.sin(bearing), PANEL_HEIGHT)
        turn = (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))
        panels.append(Shape("box", (0.096, 0.005, 0.193), at, (0.0, 0.0, 0.0, 1.0), False, turn))
    return ObjectKind("robotx_light_buoy", (Shape("box", (0.75, 0.75, 0.2), (0.0, 0.0, -0.2)),
                                            Shape("cylinder", (0.4, 0.875), (0.0, 0.0, 0.85)), *panels),
                      _GREY, 67.15)  # fmt: skip


#: the ball shooter's projectile (VRX's ``blue_projectile``): a 0.0285 m, 0.04 kg ball that floats (VRX's
#: buoyancy sphere 0.02 m under its centre); seen, not touched (a simplification: VRX's bounces)
PROJECTILE = "blue_projectile"
_BALL = Shape("sphere", (0.0285,), rgba=(0.1, 0.2, 1.0, 1.0), collides=False)
_BLOCKS = tuple(Shape("box", (1.0, 1.0, 0.2), (x, y, 0.25)) for x, y in DOCK_BLOCKS)
_BALL_BUOYANCY = Buoyancy(Shape("sphere", (0.0285,), (0.0, 0.0, -0.02)))
CATALOGUE.update({k.name: k for k in (
    ObjectKind("dock_2022", _BLOCKS, _GREY, 1000.0),
    *(_placard(c, s) for c in SIGNAL_COLOURS for s in SYMBOL_SHAPES), _light_buoy(),
    ObjectKind(PROJECTILE, (_BALL,), (0.1, 0.2, 1.0, 1.0), 0.04, _BALL_BUOYANCY, (0.0, 0.0, 0.0),
               solid_inertia(_BALL, 0.04)),
)})  # fmt: skip


@dataclass(frozen=True)
class WorldObject:
    """One object of kind ``kind`` (a :data:`CATALOGUE` name, or an :class:`ObjectKind`) named ``name``, at
    ``position`` (x, y, z) [m] world ENU with ``yaw`` [rad]."""

    kind: str | ObjectKind
    name: str
    position: tuple[float, float, float]
    yaw: float = 0.0
    follower: Follower | None = None
    #: the buoyancy of a floating object where it is not its kind's (VRX's worlds set it per object)
    buoyancy: Buoyancy | None = None
    #: a static object moved during the run (a MuJoCo mocap body: perception's objects, teleported into view)
    movable: bool = False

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
        kind = self.kind_of()
        if any(s.kind not in SHAPE_KINDS for s in kind.shapes):
            raise UsvError(f"object {self.name!r}: shapes must be {', '.join(SHAPE_KINDS)}")
        if self.buoyancy is not None and kind.buoyancy is None:
            raise UsvError(f"object {self.name!r}: a {kind.name} is fixed where it is placed; it has no buoyancy")
        if self.movable and self.buoyancy_of() is not None:
            raise UsvError(
                f"object {self.name!r}: a floating {kind.name} moves by itself; only a fixed kind is movable"
            )
        if self.follower is not None and kind.buoyancy is None:
            raise UsvError(
                f"object {self.name!r}: a {kind.name} is fixed where it is placed; only a floating kind "
                f"({', '.join(k for k, v in CATALOGUE.items() if v.buoyancy)}) can follow waypoints"
            )

    def kind_of(self) -> ObjectKind:
        """The object's kind."""
        return CATALOGUE[self.kind] if isinstance(self.kind, str) else self.kind

    def buoyancy_of(self) -> Buoyancy | None:
        """What makes it float: its own buoyancy, else its kind's (None: a static object)."""
        return self.buoyancy or self.kind_of().buoyancy


#: the keys of an object's follower and buoyancy in a file (a scenario's [[objects]], a task's animals)
FOLLOWER_KEYS = ("waypoints", "force", "torque", "loop")


def follower_from_table(table, name: str) -> Follower | None:
    """The follower of an object's file table (``waypoints = [[x, y], ...]`` [m] world ENU, ``force`` [N],
    ``torque`` [N m], ``loop``), None without waypoints."""
    if "waypoints" not in table:
        if any(k in table for k in FOLLOWER_KEYS):
            raise UsvError(f"object {name!r}: force, torque and loop need waypoints = [[x, y], ...] (m, world ENU)")
        return None
    waypoints = table["waypoints"]
    if not isinstance(waypoints, list) or not all(isinstance(w, list) for w in waypoints):
        raise UsvError(f"object {name!r}: waypoints must be [[x, y], ...] (m, world ENU), got {waypoints!r}")
    loop = table.get("loop", True)
    if not isinstance(loop, bool):
        raise UsvError(f"object {name!r}: loop must be true or false, got {loop!r}")
    return Follower(tuple(tuple(w) for w in waypoints), force=table.get("force", 60.0),
                    torque=table.get("torque", 50.0), loop=loop)  # fmt: skip


def buoyancy_from_table(value, name: str) -> Buoyancy:
    """A buoyancy shape of a file, in VRX's sizes [m]: ``{ shape = "sphere", radius = ..., z = ... }`` or
    ``{ shape = "box", size = [x, y, z], z = ... }`` (z: its centre above the object's origin)."""
    from collections.abc import Mapping

    shape = value.get("shape") if isinstance(value, Mapping) else None
    z = value.get("z", 0.0) if isinstance(value, Mapping) else None
    if shape == "sphere" and set(value) <= {"shape", "radius", "z"} and isinstance(value.get("radius"), (int, float)):
        sizes: tuple[float, ...] = (float(value["radius"]),)
    elif shape == "box" and set(value) <= {"shape", "size", "z"} and isinstance(value.get("size"), list) \
            and len(value["size"]) == 3 and all(isinstance(c, (int, float)) for c in value["size"]):  # fmt: skip
        sizes = tuple(float(c) / 2.0 for c in value["size"])
    else:
        raise UsvError(f"object {name!r}: buoyancy must be {{ shape = \"sphere\", radius = ..., z = ... }} or "
                       f"{{ shape = \"box\", size = [x, y, z], z = ... }} (m), got {value!r}")  # fmt: skip
    if not all(math.isfinite(c) and c > 0 for c in sizes) or isinstance(z, bool) or not isinstance(z, (int, float)) \
            or not math.isfinite(z):  # fmt: skip
        raise UsvError(f"object {name!r}: buoyancy sizes must be > 0 m and z finite, got {value!r}")
    return Buoyancy(Shape(shape, sizes, (0.0, 0.0, float(z))))


def motion_table(o: WorldObject) -> dict:
    """The file keys of ``o``'s follower and buoyancy (what :func:`follower_from_table` and
    :func:`buoyancy_from_table` read back; none for a static object)."""
    out: dict = {}
    f = o.follower
    if f is not None:
        out.update(waypoints=[list(w) for w in f.waypoints], force=f.force, torque=f.torque, loop=f.loop)
    b = o.buoyancy
    if b is not None:
        s = b.shape
        z = s.position[2]
        out["buoyancy"] = ({"shape": "sphere", "radius": s.size[0], "z": z} if s.kind == "sphere" else
                           {"shape": "box", "size": [2.0 * c for c in s.size], "z": z})  # fmt: skip
    return out
