"""URDF (yourdfpy) → MJCF: one free-floating hull body.

Every link of the URDF (fixed, revolute and continuous joints alike, taken
at joint angle 0) is fused into a single rigid body named ``hull`` whose
frame is the URDF root link (``base_link``). Mass properties are combined
exactly (parallel-axis theorem, full inertia tensor about the combined CoM).
Keeping the hull one rigid body is what lets the added-mass solution be
exact (see :mod:`usv_mujoco.physics.forces.added_mass`); the engine angle is handled
by the thruster force model and by the viewer.

Sites: ``thruster_<name>`` at each propeller origin with x along the thrust,
``engine_<name>`` at each steering pivot, ``imu`` at the base_link origin.
Visual geoms: class ``visual`` (group 2, no contacts); collision geoms: class
``collision`` (group 3).
"""

from __future__ import annotations

import io
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

from usv_mujoco.description.meshes import binary_stl_bytes, load_mesh, quiet_loggers
from usv_mujoco.description.packages import PackageResolver
from usv_mujoco.description.params import HULL_BODY, VesselParams
from usv_mujoco.description.thruster_frames import FrameLookup, ThrusterFrames, unit
from usv_mujoco.errors import DescriptionError
from usv_mujoco.physics.frames import euler_zyx_to_quat, mat_to_quat

DEFAULT_TIMESTEP = 0.004


def fmt(x: float) -> str:
    """Deterministic short float text (no ``-0``)."""
    if abs(x) < 1e-12:
        x = 0.0
    return f"{x:.9g}"


def fmt_vec(v) -> str:
    return " ".join(fmt(float(c)) for c in v)


def short_name(name: str) -> str:
    """Link/joint name without its namespace, usable as an MJCF name."""
    return name.rsplit("/", 1)[-1].replace(" ", "_")


def attr(text: str) -> str:
    """``text`` escaped for a double-quoted XML attribute."""
    return escape(str(text), {'"': "&quot;"})


@dataclass
class Geom:
    name: str
    kind: str  # box | cylinder | sphere | mesh
    klass: str  # visual | collision
    pose: np.ndarray  # 4x4 in base_link
    size: tuple[float, ...] = ()
    mesh: str | None = None
    rgba: tuple[float, float, float, float] | None = None
    link: str = ""  # the URDF link it came from


@dataclass
class FusedBody:
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 about the CoM, base_link axes
    geoms: list[Geom] = field(default_factory=list)
    meshes: dict[str, Path] = field(default_factory=dict)  # mesh name -> written file


class UrdfModel:
    """Kinematic tree of a URDF at zero joint angles."""

    def __init__(self, urdf_text: str) -> None:
        import yourdfpy

        try:
            root_el = ET.fromstring(urdf_text)
        except ET.ParseError as exc:
            raise DescriptionError(f"malformed URDF XML: {exc}") from None
        if root_el.tag != "robot":
            raise DescriptionError(f"the URDF's root element must be <robot>, got <{root_el.tag}>")
        try:
            with quiet_loggers("yourdfpy", "yourdfpy.urdf"):
                self.urdf = yourdfpy.URDF.load(
                    io.BytesIO(urdf_text.encode()),
                    load_meshes=False,
                    build_scene_graph=False,
                    filename_handler=lambda f: f,
                )
        except Exception as exc:  # yourdfpy/lxml raise various types
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise DescriptionError(f"cannot read the URDF: {msg}") from None
        robot = self.urdf.robot
        self.links = {link.name: link for link in robot.links}
        if not self.links:
            raise DescriptionError("the URDF has no <link>")
        self.joints = {j.name: j for j in robot.joints}
        self.parent_joint: dict[str, yourdfpy.Joint] = {}
        for j in robot.joints:
            for role, link in (("parent", j.parent), ("child", j.child)):
                if link not in self.links:
                    raise DescriptionError(f"joint {j.name!r}: {role} link {link!r} is not in the URDF")
            if j.child in self.parent_joint:
                raise DescriptionError(f"link {j.child!r} is the child of two joints")
            self.parent_joint[j.child] = j
        roots = [n for n in self.links if n not in self.parent_joint]
        if len(roots) != 1:
            raise DescriptionError(f"the URDF must have exactly one root link, found {roots}")
        self.root = roots[0]
        self.transforms: dict[str, np.ndarray] = {}
        for name in self.links:
            self.transforms[name] = self._transform(name, set())

    def _transform(self, link: str, seen: set[str]) -> np.ndarray:
        if link in self.transforms:
            return self.transforms[link]
        if link == self.root:
            return np.eye(4)
        if link in seen:
            raise DescriptionError(f"kinematic loop at link {link}")
        seen.add(link)
        joint = self.parent_joint[link]
        origin = joint.origin if joint.origin is not None else np.eye(4)
        t = self._transform(joint.parent, seen) @ origin
        self.transforms[link] = t
        return t

    def subtree(self, link: str) -> list[str]:
        out = [link]
        for j in self.joints.values():
            if j.parent == link:
                out.extend(self.subtree(j.child))
        return out

    def thruster_frames(self, link: str | None, prop_joint: str | None, engine_joint: str | None) -> ThrusterFrames:
        """Position, thrust direction and steering pivot of a thruster (see FrameLookup)."""
        if prop_joint is not None and prop_joint not in self.joints:
            raise DescriptionError(f"thruster joint {prop_joint!r} is not in the URDF")
        if link is None:
            if prop_joint is None:
                raise DescriptionError("thruster needs a link or a joint name")
            link = self.joints[prop_joint].child
        if link not in self.links:
            raise DescriptionError(f"thruster link {link!r} is not in the URDF")
        t = self.transforms[link]
        direction = t[:3, 0]
        if prop_joint is not None:
            j = self.joints[prop_joint]
            axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=float)
            direction = t[:3, :3] @ axis
        if engine_joint is not None and engine_joint in self.joints:
            pivot = self.transforms[self.joints[engine_joint].child][:3, 3]
        else:
            # the joint that carries the propeller's parent link (the engine)
            parent = self.parent_joint.get(link)
            engine = self.parent_joint.get(parent.parent) if parent is not None else None
            if engine is not None and engine.type in ("revolute", "continuous"):
                pivot = self.transforms[engine.child][:3, 3]
            else:
                pivot = t[:3, 3]
        return ThrusterFrames(
            position=tuple(float(c) for c in t[:3, 3]),  # type: ignore[arg-type]
            direction=unit(direction),
            pivot=tuple(float(c) for c in pivot),  # type: ignore[arg-type]
            link=link,
        )

    def engine_links(self, prop_link: str) -> list[str]:
        """Links that steer with a thruster: the subtree of its revolute engine joint."""
        parent = self.parent_joint.get(prop_link)
        if parent is None:
            return [prop_link]
        engine = self.parent_joint.get(parent.parent)
        if engine is not None and engine.type in ("revolute", "continuous"):
            return self.subtree(engine.child)
        return self.subtree(prop_link)

    def frame_lookup(self) -> FrameLookup:
        return self.thruster_frames

    def link_pose(self, link: str) -> np.ndarray:
        """4×4 pose of ``link`` in the root link (base_link) at zero joint angles."""
        if link not in self.transforms:
            raise DescriptionError(f"link {link!r} (named by a sensor) is not in the URDF")
        return self.transforms[link]


def _check_inertial(link_name: str, mass: float, inertia: np.ndarray) -> None:
    if not math.isfinite(mass) or mass < 0:
        raise DescriptionError(f"link {link_name}: mass must be >= 0, got {mass}")
    if not np.all(np.isfinite(inertia)):
        raise DescriptionError(f"link {link_name}: inertia must be finite")
    d = np.diag(inertia)
    if np.any(d < 0):
        raise DescriptionError(f"link {link_name}: inertia diagonal must be >= 0, got {d.tolist()}")
    eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    if eig.min() < -1e-9 * max(1.0, float(eig.max())):
        raise DescriptionError(f"link {link_name}: inertia is not positive semi-definite")


def _check_fused_inertia(inertia: np.ndarray) -> None:
    eig = np.sort(np.linalg.eigvalsh(inertia))
    tol = 1e-9 * max(1.0, float(eig[-1]))
    if eig[0] < -tol or eig[0] + eig[1] < eig[2] - tol:
        raise DescriptionError(
            "the fused inertia is not physical (principal moments "
            f"{', '.join(fmt(float(e)) for e in eig)} kg m^2 violate A + B >= C): "
            "check the links' <inertia>"
        )


def _geom_prefixes(links: list[str]) -> dict[str, str]:
    """MJCF name prefix per link: its short name, or the full name where short names clash."""
    shorts = [short_name(n) for n in links]
    out = {}
    for name, short in zip(links, shorts):
        if shorts.count(short) > 1:
            short = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
        out[name] = short
    return out


def fuse(
    model: UrdfModel,
    resolver: PackageResolver,
    base_dir: Path,
    asset_dir: Path,
    final_asset_dir: Path | None = None,
    apply_up_axis: bool = False,
) -> FusedBody:
    """Fuse every link into one body; write mesh assets into ``asset_dir``.

    ``apply_up_axis`` rotates Collada meshes by their ``<up_axis>`` (off: Gazebo's behaviour).

    Args:
        model: the URDF at zero joint angles.
        resolver: answers ``package://`` mesh URIs.
        base_dir: folder that relative mesh paths are relative to.
        asset_dir: where the converted meshes (binary STL) are written.
        final_asset_dir: where the assets will finally live (default
            ``asset_dir``). A source mesh that already *is* the STL that
            would be written there is referenced in place, and no converted
            mesh is ever named after another source file in that folder, so
            converting a description into its own folder never overwrites
            its inputs.
    """
    body = _fused_inertia(model)
    pending = _fused_geoms(model, body, resolver, base_dir)
    final_dir = Path(final_asset_dir if final_asset_dir is not None else asset_dir)
    sources = {path.resolve() for _, path, _ in pending}
    names: dict[tuple[Path, tuple[float, ...] | None], str] = {}
    for geom, path, scale in pending:
        key = (path.resolve(), scale)
        if key not in names:
            names[key] = _write_mesh(
                path, scale, asset_dir=asset_dir, final_dir=final_dir, sources=sources, body=body,
                apply_up_axis=apply_up_axis,
            )  # fmt: skip
        geom.mesh = names[key]
    return body


def _fused_inertia(model: UrdfModel) -> FusedBody:
    """The one body of every link's inertial: total mass, CoM, and inertia about the CoM (parallel axes)."""
    total_mass = 0.0
    first_moment = np.zeros(3)
    parts: list[tuple[float, np.ndarray, np.ndarray]] = []
    for name, link in model.links.items():
        inertial = link.inertial
        if inertial is None or inertial.mass is None:
            continue
        mass = float(inertial.mass)
        inertia = np.asarray(inertial.inertia if inertial.inertia is not None else np.zeros((3, 3)), dtype=float)
        _check_inertial(name, mass, inertia)
        t = model.transforms[name] @ (inertial.origin if inertial.origin is not None else np.eye(4))
        r = t[:3, :3]
        parts.append((mass, t[:3, 3].copy(), r @ inertia @ r.T))
        total_mass += mass
        first_moment += mass * t[:3, 3]
    if total_mass <= 0:
        raise DescriptionError("the description has no mass (no <inertial> with mass > 0)")
    com = first_moment / total_mass
    inertia = np.zeros((3, 3))
    for mass, c, i_rot in parts:
        d = c - com
        inertia += i_rot + mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    inertia = 0.5 * (inertia + inertia.T)
    _check_fused_inertia(inertia)
    return FusedBody(mass=total_mass, com=com, inertia=inertia)


def _fused_geoms(model: UrdfModel, body: FusedBody, resolver: PackageResolver,
                 base_dir: Path) -> list[tuple[Geom, Path, tuple[float, ...] | None]]:  # fmt: skip
    """Every link's visual and collision geometry into ``body`` at its pose in base_link; returns the mesh
    geoms still to be written: (geom, source file, scale)."""
    prefixes = _geom_prefixes(list(model.links))
    pending: list[tuple[Geom, Path, tuple[float, ...] | None]] = []
    for link_name, link in model.links.items():
        t_link = model.transforms[link_name]
        for klass, items in (("visual", link.visuals), ("collision", link.collisions)):
            for i, item in enumerate(items):
                g = item.geometry
                pose = t_link @ (item.origin if item.origin is not None else np.eye(4))
                gname = f"{prefixes[link_name]}_{klass}_{i}"
                if g.box is not None:
                    size = tuple(float(s) / 2 for s in g.box.size)
                    body.geoms.append(Geom(gname, "box", klass, pose, size, link=link_name))
                elif g.cylinder is not None:
                    size = (float(g.cylinder.radius), float(g.cylinder.length) / 2)
                    body.geoms.append(Geom(gname, "cylinder", klass, pose, size, link=link_name))
                elif g.sphere is not None:
                    body.geoms.append(Geom(gname, "sphere", klass, pose, (float(g.sphere.radius),), link=link_name))
                elif g.mesh is not None:
                    scale = None
                    if g.mesh.scale is not None:
                        scale = tuple(float(c) for c in np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), 3))
                    geom = Geom(gname, "mesh", klass, pose, link=link_name)
                    body.geoms.append(geom)
                    pending.append((geom, resolver.resolve_uri(g.mesh.filename, base_dir), scale))
    for geom in body.geoms:
        if geom.kind != "mesh" and not all(math.isfinite(c) and c > 0 for c in geom.size):
            raise DescriptionError(
                f"link {geom.link}: {geom.kind} {geom.klass} size must be > 0, got {list(geom.size)}"
            )
    return pending


def _write_mesh(
    path: Path,
    scale: tuple[float, ...] | None,
    *,
    asset_dir: Path,
    final_dir: Path,
    sources: set[Path],
    body: FusedBody,
    apply_up_axis: bool = False,
) -> str:
    """Convert one mesh to binary STL; return its MJCF asset name."""
    vertices, faces = load_mesh(path, scale, apply_up_axis=apply_up_axis)  # type: ignore[arg-type]
    data = binary_stl_bytes(vertices, faces)
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in path.stem) or "mesh"
    k = 1
    name = stem
    while True:
        if name not in body.meshes:
            final = (final_dir / f"{name}.stl").resolve()
            if final not in sources:
                break
            if final == path.resolve() and final.read_bytes() == data:
                body.meshes[name] = final  # already this model's asset: reference it in place
                return name
        k += 1
        name = f"{stem}_{k}"
    target = asset_dir / f"{name}.stl"
    try:  # the staging copy (asset_dir is convert's temporary folder): an error names the file it becomes
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(data)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(final_dir / target.name)) from None
    body.meshes[name] = target
    return name


_RGBA = {"visual": "0.85 0.85 0.88 1", "collision": "0.9 0.3 0.2 0.4"}


def emit_mjcf(model_name: str, body: FusedBody, params: VesselParams, asset_prefix: str) -> str:
    """MJCF text of the vessel (no world): the hull body with geoms and sites."""
    model = attr(model_name)
    lines = [
        f'<mujoco model="{model}">',
        "  <!-- Generated by usv-mujoco convert; do not edit. Parameters: "
        f"{escape(model_name).replace('--', '-')}.params.json -->",
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>',
        f'  <option timestep="{fmt(DEFAULT_TIMESTEP)}" integrator="Euler"/>',
        "  <default>",
        f'    <default class="{model}_visual">',
        f'      <geom group="2" contype="0" conaffinity="0" density="0" rgba="{_RGBA["visual"]}"/>',
        "    </default>",
        f'    <default class="{model}_collision">',
        f'      <geom group="3" rgba="{_RGBA["collision"]}"/>',
        "    </default>",
        "  </default>",
    ]
    if body.meshes:
        lines.append("  <asset>")
        for name in sorted(body.meshes):
            file = attr(asset_prefix + body.meshes[name].name)
            lines.append(f'    <mesh name="{attr(name)}" file="{file}"/>')
        lines.append("  </asset>")
    i = body.inertia
    lines += [
        "  <worldbody>",
        f'    <body name="{HULL_BODY}">',
        f'      <freejoint name="{HULL_BODY}_free"/>',
        f'      <inertial pos="{fmt_vec(body.com)}" mass="{fmt(body.mass)}" '
        f'fullinertia="{fmt_vec([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])}"/>',
    ]
    for g in body.geoms:
        pos = fmt_vec(g.pose[:3, 3])
        quat = fmt_vec(mat_to_quat(g.pose[:3, :3]))
        klass = f"{model}_{g.klass}"
        shape = f'mesh="{attr(g.mesh or "")}"' if g.kind == "mesh" else f'size="{fmt_vec(g.size)}"'
        lines.append(
            f'      <geom name="{attr(g.name)}" class="{klass}" type="{g.kind}" {shape} pos="{pos}" quat="{quat}"/>'
        )
    for sensor in params.sensors:  # one site per sensor, its axes the sensor's
        quat = fmt_vec(euler_zyx_to_quat(*sensor.rpy))
        lines.append(
            f'      <site name="sensor_{attr(sensor.name)}" pos="{fmt_vec(sensor.position)}" quat="{quat}" '
            'size="0.04" group="4"/>'
        )
    for t in params.thrusters:
        d = np.asarray(t.direction)
        # site x along the thrust direction (rotation about z then pitch)
        x = d
        z0 = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        y = np.cross(z0, x)
        y /= np.linalg.norm(y)
        z = np.cross(x, y)
        quat = fmt_vec(mat_to_quat(np.column_stack([x, y, z])))
        lines.append(
            f'      <site name="thruster_{t.name}" pos="{fmt_vec(t.position)}" quat="{quat}" size="0.05" group="4"/>'
        )
        lines.append(f'      <site name="engine_{t.name}" pos="{fmt_vec(t.pivot)}" size="0.05" group="4"/>')
    lines += ["    </body>", "  </worldbody>", "</mujoco>", ""]
    return "\n".join(lines)
