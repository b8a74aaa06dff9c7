"""Read hydrodynamic, buoyancy, thruster and wind parameters from Gazebo plugin blocks (the sensors are
:mod:`usv_mujoco.description.sensor_mounts`'s).

One parser for both VRX lines and for our own description:

* VRX 1 (Gazebo classic): ``libusv_gazebo_dynamics_plugin.so`` (damping,
  added mass, hullRadius/boatLength/boatWidth/length_n buoyancy grid) and
  ``libusv_gazebo_thrust_plugin.so`` with ``<thruster>`` entries.
* VRX 2 (Gazebo Sim): ``vrx::Surface`` (``libSurface.so``, buoyancy points),
  ``vrx::SimpleHydrodynamics`` and ``gz-sim-thruster-system``.
* Optional ``libusv_gazebo_wind_plugin.so`` with ``<wind_obj><coeff_vector>``.

Defaults for missing tags (the plugins' own defaults):

* dynamics (VRX 1 usv_gazebo_dynamics_plugin, also used for a VRX 2
  SimpleHydrodynamics block that leaves a tag out): xU = yV = zW = kP = mQ =
  nR = 20, every quadratic term (xUU, yVV, zWW, kPP, mQQ, nRR) 0, xDotU =
  yDotV = 5, nDotR = 1, zDotW = kDotP = mDotQ = 0.1;
* VRX 1 buoyancy grid: hullRadius 0.213, boatLength 1.35, boatWidth 1.0,
  length_n 2, waterDensity 997.7735, waterLevel 0.5;
* VRX 1 thrust plugin ``<thruster>``: mappingType 0 (linear), maxCmd 1,
  maxForceFwd 250, maxForceRev -100, maxAngle π/2 (0 unless enableAngle is
  true), timeConstant 0;
* gz Thruster: max_thrust_cmd 1000, min_thrust_cmd -1000;
* VRX 2 Surface: hull_length 10, hull_radius 0.2, fluid_density 997.7735,
  fluid_level 0;
* wind coefficients 0.5 0.5 0.33.

Gravity in buoyancy: 9.815 in VRX 1 (the plugin's constant), 9.8 in VRX 2
(Gazebo Sim's default world gravity).

Plugin filenames are matched without their ``lib`` prefix, ``.so`` suffix and
Gazebo release number, so ``libgz-sim8-thruster-system.so`` and
``ignition-gazebo-thruster-system`` name the same plugin as
``gz-sim-thruster-system``.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from usv_mujoco.description.gazebo_names import numbers_of, plugin_key
from usv_mujoco.description.gazebo_names import xml_number as _number
from usv_mujoco.description.params import (
    Buoyancy,
    Hydrodynamics,
    Thruster,
    ThrustMapping,
    VesselParams,
    WindCoefficients,
)
from usv_mujoco.description.thruster_frames import FrameLookup
from usv_mujoco.errors import DescriptionError

VRX1_DYNAMICS = "libusv_gazebo_dynamics_plugin.so"
VRX1_THRUST = "libusv_gazebo_thrust_plugin.so"
VRX1_WIND = "libusv_gazebo_wind_plugin.so"
VRX2_SURFACE = "libSurface.so"
VRX2_HYDRO = "libSimpleHydrodynamics.so"
VRX2_THRUSTER = "gz-sim-thruster-system"
VRX2_GRAVITY = 9.8

#: VRX tag → Hydrodynamics field.
_HYDRO_TAGS = {
    "xU": "x_u", "xUU": "x_uu", "yV": "y_v", "yVV": "y_vv", "zW": "z_w", "zWW": "z_ww",
    "kP": "k_p", "kPP": "k_pp", "mQ": "m_q", "mQQ": "m_qq", "nR": "n_r", "nRR": "n_rr",
    "xDotU": "x_dot_u", "yDotV": "y_dot_v", "zDotW": "z_dot_w", "kDotP": "k_dot_p",
    "mDotQ": "m_dot_q", "nDotR": "n_dot_r",
}  # fmt: skip


def _plugins(root: ET.Element, filename: str) -> list[ET.Element]:
    key = plugin_key(filename)
    return [p for p in root.iter("plugin") if plugin_key(p.get("filename", "")) == key]


def _text(el: ET.Element, tag: str) -> str | None:
    child = el.find(tag)
    return child.text.strip() if child is not None and child.text else None


def _hydrodynamics(plugin: ET.Element, where: str) -> Hydrodynamics:
    defaults = Hydrodynamics()
    values = {field: _number(plugin, tag, getattr(defaults, field), where) for tag, field in _HYDRO_TAGS.items()}
    return Hydrodynamics(**values)


def _thruster_name(topic: str | None, fallback: str) -> str:
    if not topic:
        return fallback
    base = topic.rstrip("/").rsplit("/", 1)[-1]
    for suffix in ("_thrust_cmd", "_thrust"):
        if base.endswith(suffix):
            return base[: -len(suffix)]
    if base == "thrust":  # VRX 2 topic thrusters/<name>/thrust
        parts = topic.rstrip("/").split("/")
        if len(parts) >= 2:
            return parts[-2]
    return base


def parse_vessel_params(urdf_text: str, name: str, frames: FrameLookup, source: str = "") -> VesselParams:
    """Build :class:`VesselParams` (without sensors) from the plugin blocks of an expanded URDF.

    Args:
        urdf_text: expanded URDF XML.
        name: vessel name.
        frames: kinematics lookup for thruster positions, directions and pivots.
        source: where the description came from (for the record).

    The sensors are read apart (:func:`usv_mujoco.description.sensor_mounts.parse_sensors`; the converter
    puts them into the parameters).
    """
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise DescriptionError(f"malformed URDF XML: {exc}") from None

    vrx1 = _plugins(root, VRX1_DYNAMICS)
    surfaces = _plugins(root, VRX2_SURFACE)
    hydro2 = _plugins(root, VRX2_HYDRO)
    if not vrx1 and not (surfaces or hydro2):
        raise DescriptionError(
            f'no dynamics plugin block found: expected <plugin filename="{VRX1_DYNAMICS}"> '
            f'or "{VRX2_SURFACE}"/"{VRX2_HYDRO}"'
        )

    if vrx1:
        hydro, buoyancy, wind_model = (
            _hydrodynamics(vrx1[0], f"plugin {VRX1_DYNAMICS}"),
            _vrx1_buoyancy(vrx1[0]),
            "body",
        )
    else:
        hydro = _hydrodynamics(hydro2[0], f"plugin {VRX2_HYDRO}") if hydro2 else Hydrodynamics()
        if not surfaces:
            raise DescriptionError(f'no buoyancy block: expected <plugin filename="{VRX2_SURFACE}">')
        buoyancy, wind_model = _vrx2_buoyancy(surfaces), "apparent"

    thrusters = _vrx1_thrusters(root, frames) + _vrx2_thrusters(root, frames)
    if not thrusters:
        raise DescriptionError("no thrusters found in the description's thrust plugin blocks")
    wind = _wind(root, wind_model)
    return VesselParams(
        name=name,
        hydrodynamics=hydro,
        buoyancy=buoyancy,
        thrusters=tuple(thrusters),
        wind=wind,
        source=source,
    )


def _vrx1_buoyancy(p: ET.Element) -> Buoyancy:
    """The strip buoyancy of a VRX 1 dynamics plugin block: ``length_n`` slices of each hull on a grid."""
    where = f"plugin {VRX1_DYNAMICS}"
    length = _number(p, "boatLength", 1.35, where)
    width = _number(p, "boatWidth", 1.0, where)
    n = _number(p, "length_n", 2, where)
    if n != int(n) or n < 1:
        raise DescriptionError(f"{where}: <length_n> must be a positive integer, got {n}")
    return Buoyancy(
        hull_radius=_number(p, "hullRadius", 0.213, where),
        slice_length=length / int(n),
        points=Buoyancy.vrx1_points(length, width, int(n)),
        fluid_density=_number(p, "waterDensity", 997.7735, where),
        water_level=_number(p, "waterLevel", 0.5, where),
        layout="vrx1",
    )


def _vrx2_buoyancy(surfaces: list[ET.Element]) -> Buoyancy:
    """The strip buoyancy of VRX 2's Surface plugin blocks (one per hull): their points, which must agree on
    hull length (per point), radius, fluid density and level."""
    points: list[tuple[float, float, float]] = []
    slice_lengths, radii, densities, levels = set(), set(), set(), set()
    for s in surfaces:
        where = f"plugin {VRX2_SURFACE}"
        pts = [numbers_of(pt.text or "", 3, f"{where}: <point>") for pt in s.iter("point")]
        if not pts:
            raise DescriptionError(f"{where}: no <points><point> given")
        length = _number(s, "hull_length", 10.0, where)
        slice_lengths.add(round(length / len(pts), 12))
        radii.add(_number(s, "hull_radius", 0.2, where))
        densities.add(_number(s, "fluid_density", 997.7735, where))
        levels.add(_number(s, "fluid_level", 0.0, where))
        points.extend(tuple(p) for p in pts)  # type: ignore[misc]
    if len(slice_lengths) > 1 or len(radii) > 1 or len(densities) > 1 or len(levels) > 1:
        raise DescriptionError("the Surface plugins disagree on hull length/radius/density/level")
    return Buoyancy(
        hull_radius=radii.pop(),
        slice_length=slice_lengths.pop(),
        points=tuple(points),
        fluid_density=densities.pop(),
        gravity=VRX2_GRAVITY,
        water_level=levels.pop(),
        layout="vrx2",
    )


def _vrx1_thrusters(root: ET.Element, frames: FrameLookup) -> list[Thruster]:
    out = []
    for plugin in _plugins(root, VRX1_THRUST):
        for i, t in enumerate(plugin.iter("thruster")):
            where = f"plugin {VRX1_THRUST} <thruster> #{i + 1}"
            link = _text(t, "linkName")
            if not link:
                raise DescriptionError(f"{where}: <linkName> is required")
            name = _thruster_name(_text(t, "cmdTopic"), link.rsplit("/", 1)[-1].replace("_propeller_link", ""))
            mapping_type = _number(t, "mappingType", 0, where)
            if mapping_type not in (0, 1):
                raise DescriptionError(f"{where}: <mappingType> must be 0 (linear) or 1 (GLF), got {mapping_type}")
            mapping = ThrustMapping(
                kind="glf" if mapping_type == 1 else "linear",
                max_cmd=_number(t, "maxCmd", 1.0, where),
                max_forward=_number(t, "maxForceFwd", 250.0, where),
                max_reverse=_number(t, "maxForceRev", -100.0, where),
            )
            enable = (_text(t, "enableAngle") or "false").lower() in ("1", "true")
            f = frames(link, _text(t, "propJointName"), _text(t, "engineJointName"))
            out.append(
                Thruster(
                    name=name,
                    mapping=mapping,
                    position=f.position,
                    pivot=f.pivot,
                    direction=f.direction,
                    max_angle=_number(t, "maxAngle", math.pi / 2, where) if enable else 0.0,
                    time_constant=_number(t, "timeConstant", 0.0, where),
                    link=f.link,
                )
            )
    return out


def _vrx2_thrusters(root: ET.Element, frames: FrameLookup) -> list[Thruster]:
    out = []
    for i, t in enumerate(_plugins(root, VRX2_THRUSTER)):
        where = f"plugin {VRX2_THRUSTER} #{i + 1}"
        joint = _text(t, "joint_name")
        if not joint:
            raise DescriptionError(f"{where}: <joint_name> is required")
        name = _text(t, "name") or _thruster_name(_text(t, "topic"), joint.rsplit("/", 1)[-1])
        mapping = ThrustMapping(
            kind="newtons",
            max_forward=_number(t, "max_thrust_cmd", 1000.0, where),
            max_reverse=_number(t, "min_thrust_cmd", -1000.0, where),
        )
        f = frames(None, joint, None)
        out.append(
            Thruster(
                name=name,
                mapping=mapping,
                position=f.position,
                pivot=f.pivot,
                direction=f.direction,
                link=f.link,
            )
        )
    return out


def _wind(root: ET.Element, model: str) -> WindCoefficients:
    for plugin in _plugins(root, VRX1_WIND):
        for obj in plugin.iter("wind_obj"):
            text = _text(obj, "coeff_vector")
            if text:
                cx, cy, cn = numbers_of(text, 3, f"plugin {VRX1_WIND}: <coeff_vector>")
                return WindCoefficients(cx=cx, cy=cy, cn=cn, model=model)
    return WindCoefficients(model=model)
