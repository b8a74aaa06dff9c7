"""Vessel parameters read from the description's Gazebo plugin blocks.

Frozen, validated dataclasses; every number in SI units. Frames: body FLU
(x forward, y port, z up) with origin at ``base_link``.

Sign convention: hydrodynamic coefficients are the *positive magnitudes*
used by VRX (``xU``, ``xUU``, ``xDotU`` ...), i.e. the damping force in surge is
``-(x_u + x_uu |u|) u`` and the surge added mass is ``x_dot_u`` [kg]
(Fossen's ``X_u̇ = -x_dot_u``).

The parameters travel with the generated MJCF as a JSON sidecar
(``<model>.params.json``, see :func:`VesselParams.to_json`).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from usv_mujoco.errors import DescriptionError

PARAMS_FORMAT_VERSION = 1

#: VRX 1 usv_gazebo_dynamics_plugin uses this constant for g in buoyancy [m/s^2].
VRX1_BUOYANCY_GRAVITY = 9.815

#: Mapping kinds: VRX 1 mappingType 0 (linear), 1 (generalised logistic), VRX 2 newtons.
THRUST_MAPPINGS = ("linear", "glf", "newtons")
WIND_MODELS = ("body", "apparent")


#: the hull body of a converted model (all links fused into it)
HULL_BODY = "hull"


def params_path_for(mjcf_path: Path) -> Path:
    """Sidecar parameter file of an MJCF file (``X.xml`` → ``X.params.json``)."""
    return mjcf_path.with_name(mjcf_path.stem + ".params.json")


def _check_finite(owner: str, name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DescriptionError(f"{owner}.{name} must be a finite number, got {value!r}")


def _check_nonneg(owner: str, name: str, value: float) -> None:
    _check_finite(owner, name, value)
    if value < 0:
        raise DescriptionError(f"{owner}.{name} must be >= 0, got {value!r}")


def _check_positive(owner: str, name: str, value: float) -> None:
    _check_finite(owner, name, value)
    if value <= 0:
        raise DescriptionError(f"{owner}.{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class Hydrodynamics:
    """6-DOF damping and added mass, body frame.

    Linear coefficients in [N s/m] (translation) or [N m s/rad] (rotation);
    quadratic ones in [N s^2/m^2] or [N m s^2/rad^2]; added mass in [kg] or
    [kg m^2]. All are positive magnitudes (see module docstring).
    Defaults are VRX 1's plugin defaults for missing tags.
    """

    x_u: float = 20.0
    x_uu: float = 0.0
    y_v: float = 20.0
    y_vv: float = 0.0
    z_w: float = 20.0
    z_ww: float = 0.0
    k_p: float = 20.0
    k_pp: float = 0.0
    m_q: float = 20.0
    m_qq: float = 0.0
    n_r: float = 20.0
    n_rr: float = 0.0
    x_dot_u: float = 5.0
    y_dot_v: float = 5.0
    z_dot_w: float = 0.1
    k_dot_p: float = 0.1
    m_dot_q: float = 0.1
    n_dot_r: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            _check_nonneg("hydrodynamics", f.name, getattr(self, f.name))

    @property
    def linear(self) -> tuple[float, ...]:
        """Linear damping per DOF [u, v, w, p, q, r]."""
        return (self.x_u, self.y_v, self.z_w, self.k_p, self.m_q, self.n_r)

    @property
    def quadratic(self) -> tuple[float, ...]:
        """Quadratic damping per DOF [u, v, w, p, q, r]."""
        return (self.x_uu, self.y_vv, self.z_ww, self.k_pp, self.m_qq, self.n_rr)

    @property
    def added_mass(self) -> tuple[float, ...]:
        """Diagonal added mass per DOF [u, v, w, p, q, r] (positive magnitudes)."""
        return (self.x_dot_u, self.y_dot_v, self.z_dot_w, self.k_dot_p, self.m_dot_q, self.n_dot_r)


@dataclass(frozen=True)
class Buoyancy:
    """Strip-method buoyancy geometry (PHYSICS.md §5).

    Attributes:
        hull_radius: radius R of each hull's circular section [m].
        slice_length: length of hull each point stands for [m] (L/n).
        points: buoyancy points in body FLU [m], one per slice.
        fluid_density: water density [kg/m^3].
        gravity: g used in the buoyancy force [m/s^2] (VRX 1: 9.815).
        water_level: calm water height in world z [m].
        layout: ``"vrx1"`` (grid from length/width/length_n) or ``"vrx2"`` (Surface points).
        full_submersion: a slice may sink to 2R below the surface (fully under) instead of R, where VRX
            clamps it; an option of the law, not read from the description (a run sets it:
            ``vessel.full_submersion``); written to the sidecar only when on.
    """

    hull_radius: float = 0.213
    slice_length: float = 2.45
    points: tuple[tuple[float, float, float], ...] = ()
    fluid_density: float = 997.7735
    gravity: float = VRX1_BUOYANCY_GRAVITY
    water_level: float = 0.0
    layout: str = "vrx1"
    full_submersion: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.full_submersion, bool):
            raise DescriptionError(f"buoyancy.full_submersion must be true or false, got {self.full_submersion!r}")
        _check_positive("buoyancy", "hull_radius", self.hull_radius)
        _check_positive("buoyancy", "slice_length", self.slice_length)
        _check_positive("buoyancy", "fluid_density", self.fluid_density)
        _check_positive("buoyancy", "gravity", self.gravity)
        _check_finite("buoyancy", "water_level", self.water_level)
        if not self.points:
            raise DescriptionError("buoyancy.points must hold at least one point")
        for p in self.points:
            if len(p) != 3:
                raise DescriptionError(f"buoyancy.points entries need 3 coordinates, got {p!r}")
            for c in p:
                _check_finite("buoyancy", "points", c)
        if self.layout not in ("vrx1", "vrx2"):
            raise DescriptionError(f"buoyancy.layout must be 'vrx1' or 'vrx2', got {self.layout!r}")

    @property
    def depth_limit(self) -> float:
        """The deepest a slice counts as submerged [m]: the radius R (VRX), or 2R with :attr:`full_submersion`."""
        return 2 * self.hull_radius if self.full_submersion else self.hull_radius

    @staticmethod
    def vrx1_points(length: float, width: float, length_n: int) -> tuple[tuple[float, float, float], ...]:
        """VRX 1 point layout: ``length_n`` slice centres on each hull at y = ±width/2."""
        if length_n < 1:
            raise DescriptionError(f"buoyancy length_n must be >= 1, got {length_n}")
        pts = []
        for side in (1.0, -1.0):
            for i in range(length_n):
                x = -length / 2 + length / (2 * length_n) + i * length / length_n
                pts.append((x, side * width / 2, 0.0))
        return tuple(pts)


@dataclass(frozen=True)
class ThrustMapping:
    """Command → thrust mapping of one thruster (PHYSICS.md §3).

    Attributes:
        kind: ``"glf"`` (VRX 1 mappingType 1), ``"linear"`` (mappingType 0) or
            ``"newtons"`` (VRX 2: the command is the thrust in [N]).
        max_cmd: commands are clamped to ±max_cmd (newtons: unused, the
            thrust limits bound the command).
        max_forward: largest forward thrust [N] (> 0).
        max_reverse: most negative thrust [N] (< 0).
        curve_forward, curve_reverse: factors on the GLF or newton curve's forward / reverse thrust [-]
            (1: the description's curve; :meth:`scaled` sets them, e.g. from ``usv-mujoco identify``).
    """

    kind: str = "glf"
    max_cmd: float = 1.0
    max_forward: float = 250.0
    max_reverse: float = -100.0
    curve_forward: float = 1.0
    curve_reverse: float = 1.0

    def scaled(self, forward: float = 1.0, reverse: float = 1.0) -> ThrustMapping:
        """The whole curve scaled: every forward thrust by ``forward``, every reverse one by ``reverse``,
        limits included (the linear mapping's curve is its limits; a GLF gets curve factors too; newtons,
        where the command is the thrust, only have their limits scaled)."""
        from dataclasses import replace

        limits = replace(self, max_forward=self.max_forward * forward, max_reverse=self.max_reverse * reverse)
        if self.kind in ("linear", "newtons"):
            return limits
        return replace(limits, curve_forward=self.curve_forward * forward, curve_reverse=self.curve_reverse * reverse)

    def __post_init__(self) -> None:
        if self.kind not in THRUST_MAPPINGS:
            raise DescriptionError(f"thruster mapping must be one of {', '.join(THRUST_MAPPINGS)}, got {self.kind!r}")
        _check_positive("thruster", "max_cmd", self.max_cmd)
        _check_positive("thruster", "max_forward", self.max_forward)
        _check_finite("thruster", "max_reverse", self.max_reverse)
        if self.max_reverse >= 0:
            raise DescriptionError(f"thruster.max_reverse must be < 0, got {self.max_reverse!r}")
        _check_positive("thruster", "curve_forward", self.curve_forward)
        _check_positive("thruster", "curve_reverse", self.curve_reverse)

    @property
    def command_range(self) -> tuple[float, float]:
        """Valid command interval (low, high)."""
        if self.kind == "newtons":
            return (self.max_reverse, self.max_forward)
        return (-self.max_cmd, self.max_cmd)


@dataclass(frozen=True)
class Thruster:
    """One steerable thruster.

    Attributes:
        name: short name (basename of the command topic, e.g. ``left``).
        mapping: command → thrust mapping.
        position: propeller origin in body FLU at engine angle 0 [m].
        pivot: engine steering pivot in body FLU [m].
        direction: unit thrust direction in body FLU at engine angle 0.
        max_angle: engine angle limit [rad] (0 when steering is disabled).
        time_constant: first-order thrust lag [s]; 0 = instantaneous.
        link: URDF link of the propeller (for the record and the viewer).
    """

    name: str
    mapping: ThrustMapping = field(default_factory=ThrustMapping)
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    pivot: tuple[float, float, float] = (0.0, 0.0, 0.0)
    direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    max_angle: float = math.pi / 2
    time_constant: float = 0.0
    link: str = ""

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").isalnum():
            raise DescriptionError(f"thruster name must be alphanumeric/underscore, got {self.name!r}")
        for vec_name in ("position", "pivot", "direction"):
            vec = getattr(self, vec_name)
            if len(vec) != 3:
                raise DescriptionError(f"thruster {self.name}.{vec_name} needs 3 coordinates")
            for c in vec:
                _check_finite(f"thruster {self.name}", vec_name, c)
        n = math.sqrt(sum(c * c for c in self.direction))
        if abs(n - 1.0) > 1e-6:
            raise DescriptionError(f"thruster {self.name}.direction must be a unit vector")
        _check_nonneg(f"thruster {self.name}", "max_angle", self.max_angle)
        if self.max_angle > math.pi:
            raise DescriptionError(f"thruster {self.name}.max_angle must be <= pi, got {self.max_angle}")
        _check_nonneg(f"thruster {self.name}", "time_constant", self.time_constant)


@dataclass(frozen=True)
class WindCoefficients:
    """Wind force coefficients (PHYSICS.md §4).

    Attributes:
        cx, cy: force coefficients [N s^2/m^2]; cn: yaw coefficient [N m s^2/m^2].
        model: ``"body"`` (VRX 1 / seed: body axes, boat velocity ignored) or
            ``"apparent"`` (VRX 2: relative wind V_wind - V_boat).
    """

    cx: float = 0.5
    cy: float = 0.5
    cn: float = 0.33
    model: str = "body"

    def __post_init__(self) -> None:
        for n in ("cx", "cy", "cn"):
            _check_nonneg("wind", n, getattr(self, n))
        if self.model not in WIND_MODELS:
            raise DescriptionError(f"wind.model must be one of {', '.join(WIND_MODELS)}, got {self.model!r}")


#: sensor kinds a description can declare (gz ``imu``, ``navsat``/``gps``; the odometry plugins)
SENSOR_KINDS = ("imu", "gps", "odometry", "pinger", "lidar", "camera")
#: a lidar's scan keys (:attr:`SensorMount.scan`)
LIDAR_SCAN_KEYS = ("beams", "samples", "min_vertical", "max_vertical", "min_horizontal", "max_horizontal",
                   "min_range", "max_range")  # fmt: skip
#: a camera's image keys (:attr:`SensorMount.image`)
CAMERA_IMAGE_KEYS = ("width", "height", "horizontal_fov", "near", "far")
#: the gz-sensors Gaussian noise fields of a noise block (usv_mujoco/sensors/noise.py)
NOISE_FIELDS = ("mean", "stddev", "bias_mean", "bias_stddev", "dynamic_bias_stddev",
                "dynamic_bias_correlation_time", "precision")  # fmt: skip


@dataclass(frozen=True)
class SensorMount:
    """A sensor declared by the description (its ``<sensor>`` block or odometry plugin).

    Attributes:
        name: unique name (``imu``, ``gps``, ``odometry``; ``imu_2`` ... for more of a kind).
        kind: one of :data:`SENSOR_KINDS`.
        rate: update rate [Hz].
        position: sensor origin in base_link, body FLU [m] (its link's pose and the block's ``<pose>``).
        rpy: sensor axes in base_link, ZYX roll, pitch, yaw [rad].
        noise: noise block per channel (``angular_velocity``, ``linear_acceleration`` of an IMU;
            ``horizontal``, ``vertical`` of a GPS; ``range``, ``angles`` (bearing and elevation) of a pinger
            receiver), each {field of :data:`NOISE_FIELDS`: value}.
        link: the URDF link the sensor is on (for the record).
        target: a pinger receiver's pinger, world ENU [m], until a task moves it (empty: none declared).
        scan: a lidar's fan: ``beams``, ``samples``, ``min_vertical``, ``max_vertical``, ``min_horizontal``,
            ``max_horizontal`` [rad], ``min_range``, ``max_range`` [m] (empty: not a lidar).
        image: a camera's ``width``, ``height`` [px], ``horizontal_fov`` [rad], clip ``near``, ``far`` [m]
            (empty: not a camera); its noise is the ``pixel`` channel (on intensities in [0, 1]).
    """

    name: str
    kind: str
    rate: float
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    noise: dict[str, dict[str, float]] = field(default_factory=dict)
    link: str = ""
    target: tuple[float, ...] = ()
    scan: dict[str, float] = field(default_factory=dict)
    image: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in SENSOR_KINDS:
            kinds = ", ".join(SENSOR_KINDS)
            raise DescriptionError(f"sensor {self.name}: kind must be one of {kinds}, got {self.kind!r}")
        _check_positive(f"sensor {self.name}", "rate", self.rate)
        for vec_name in ("position", "rpy"):
            vec = getattr(self, vec_name)
            if len(vec) != 3:
                raise DescriptionError(f"sensor {self.name}.{vec_name} needs 3 numbers")
            for c in vec:
                _check_finite(f"sensor {self.name}", vec_name, c)
        for channel, block in self.noise.items():
            unknown = set(block) - set(NOISE_FIELDS)
            if unknown:
                raise DescriptionError(f"sensor {self.name} noise {channel}: unknown field(s) {sorted(unknown)}")
            for k, v in block.items():
                _check_finite(f"sensor {self.name} noise {channel}", k, v)
        if self.kind == "lidar":
            missing = sorted(set(LIDAR_SCAN_KEYS) - set(self.scan))
            if missing:
                raise DescriptionError(f"sensor {self.name}: a lidar's scan needs {', '.join(missing)}")
            for k in LIDAR_SCAN_KEYS:
                _check_finite(f"sensor {self.name} scan", k, self.scan[k])
        if self.kind == "camera":
            missing = sorted(set(CAMERA_IMAGE_KEYS) - set(self.image))
            if missing:
                raise DescriptionError(f"sensor {self.name}: a camera's image needs {', '.join(missing)}")
            for k in CAMERA_IMAGE_KEYS:
                _check_positive(f"sensor {self.name} image", k, self.image[k])
        if self.target:
            if len(self.target) != 3:
                raise DescriptionError(f"sensor {self.name}.target needs 3 numbers")
            for c in self.target:
                _check_finite(f"sensor {self.name}", "target", c)


@dataclass(frozen=True)
class VesselParams:
    """Everything the force models need that MuJoCo does not own."""

    name: str
    hydrodynamics: Hydrodynamics
    buoyancy: Buoyancy
    thrusters: tuple[Thruster, ...]
    wind: WindCoefficients = field(default_factory=WindCoefficients)
    source: str = ""
    engine_geoms: dict[str, tuple[str, ...]] = field(default_factory=dict)
    sensors: tuple[SensorMount, ...] = ()

    def __post_init__(self) -> None:
        names = [t.name for t in self.thrusters]
        if len(set(names)) != len(names):
            raise DescriptionError(f"thruster names must be unique, got {names}")
        sensor_names = [s.name for s in self.sensors]
        if len(set(sensor_names)) != len(sensor_names):
            raise DescriptionError(f"sensor names must be unique, got {sensor_names}")

    @property
    def thruster_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self.thrusters)

    def thruster(self, name: str) -> Thruster:
        for t in self.thrusters:
            if t.name == name:
                return t
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["format"] = PARAMS_FORMAT_VERSION
        for t in d["thrusters"]:  # a curve as described is written as before (the factors are optional keys)
            for key in ("curve_forward", "curve_reverse"):
                if t["mapping"][key] == 1.0:
                    del t["mapping"][key]
        if not d["buoyancy"]["full_submersion"]:  # an option of the law, not of the description: only when on
            del d["buoyancy"]["full_submersion"]
        for m in d["sensors"]:  # only a pinger receiver has a target, a lidar a scan, a camera an image
            for key in ("target", "scan", "image"):
                if not m[key]:
                    del m[key]
        return d

    def to_json(self) -> str:
        """Deterministic JSON (sorted keys, fixed indentation): byte-stable output."""
        return json.dumps(self.to_dict(), indent=2, sort_keys=True) + "\n"

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> VesselParams:
        try:
            if d.get("format") != PARAMS_FORMAT_VERSION:
                raise DescriptionError(
                    f"unsupported parameter file format {d.get('format')!r} "
                    f"(expected {PARAMS_FORMAT_VERSION}); regenerate it with 'usv-mujoco convert'"
                )
            b = dict(d["buoyancy"])
            b["points"] = tuple(tuple(float(c) for c in p) for p in b["points"])
            thrusters = []
            for t in d["thrusters"]:
                t = dict(t)
                t["mapping"] = ThrustMapping(**t["mapping"])
                for k in ("position", "pivot", "direction"):
                    t[k] = tuple(t[k])
                thrusters.append(Thruster(**t))
            return cls(
                name=d["name"],
                hydrodynamics=Hydrodynamics(**d["hydrodynamics"]),
                buoyancy=Buoyancy(**b),
                thrusters=tuple(thrusters),
                wind=WindCoefficients(**d["wind"]),
                source=d.get("source", ""),
                engine_geoms={k: tuple(v) for k, v in d.get("engine_geoms", {}).items()},
                sensors=tuple(
                    SensorMount(
                        **{
                            **m,
                            "position": tuple(m["position"]),
                            "rpy": tuple(m["rpy"]),
                            "target": tuple(m.get("target", ())),
                        }
                    )  # fmt: skip
                    for m in d.get("sensors", [])
                ),
            )
        except (KeyError, TypeError) as exc:
            raise DescriptionError(f"parameter file is incomplete or malformed: {exc}") from None

    @classmethod
    def from_json(cls, text: str) -> VesselParams:
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise DescriptionError(f"parameter file is not valid JSON: {exc}") from None
        return cls.from_dict(d)
