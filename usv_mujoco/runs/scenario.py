"""A run written down: the :class:`Scenario` value and its TOML file.

A scenario is a frozen, validated tree: the vessel, the environment, the
initial state, what drives the boat (fixed commands and engine angles, or the
autopilot with speed/heading setpoints, a schedule of setpoint steps,
waypoints), the duration, time step, control period and logging rate.

Units: SI; every angle is in degrees and says so in its name (``yaw_deg``,
``direction_deg``): the file and the command line are for people. Directions
are ENU, counter-clockwise from +x (east), the way the wind/waves/current
travel towards. Positions are base_link in world ENU [m].

File format (TOML; every key optional, defaults as in the dataclasses)::

    name = "speed-steps"
    duration = 60.0            # [s]
    dt = 0.004                 # [s]; omitted: the model's
    control_period = 0.02      # [s] autopilot period
    log_every = 5              # log every N-th step; omitted: a row per control period (0.02 s)
    sensors = false            # sample the VRX 2 IMU, GPS and odometry -> sensors.csv

    [vessel]
    model = "wamv"             # built-in name, or a description / MJCF path
    full_submersion = false
    args = { hull_mass = "180" }              # xacro arguments
    packages = { wamv_gazebo = "/path/to/pkg" }
    scale = { x_u = 1.2, n_dot_r = 0.8, thrust_forward = 0.9 }   # relative factors on the description's values

    [environment]
    seed = 0
    wind = { speed = 5.0, direction_deg = 90.0, gust_gain = 1.0, gust_tau = 2.0 }
    waves = { period = 5.0, gain = 0.3, direction_deg = 0.0 }
    current = { speed = 0.3, direction_deg = 45.0 }

    [initial]
    x = 0.0
    y = 0.0
    yaw_deg = 0.0
    speed = 0.0                # surge [m/s]; z, roll_deg, pitch_deg also (z, pitch: equilibrium if omitted)

    [drive]
    commands = { left = 0.5, right = 0.5 }    # open loop (thruster command units)
    angles_deg = { left = 10.0 }
    speed = 1.5                # autopilot surge setpoint [m/s]
    heading_deg = 45.0         # autopilot heading setpoint
    waypoints = [[30.0, 0.0], [30.0, 30.0]]   # LOS guidance, world ENU [m]
    steps = [ { t = 0.0, speed = 0.5 }, { t = 20.0, speed = 1.0, heading_deg = 90.0 } ]
    # or an open-loop schedule: steps = [ { t = 0.0, commands = { left = 0.5, right = 0.5 } }, ... ]

    [autopilot]                # gains of the closed loop; omitted: the built-in WAM-V design
    speed_kp = 300.0           # [N per m/s]; speed_ki [N per m], speed_kd [N s per m/s]
    heading_kp = 450.0         # [N m per rad]; heading_ki, heading_kd, yaw_rate_damping [N m s/rad]
    lookahead = 4.0            # LOS guidance [m]; acceptance_radius [m]

``vessel.scale`` multiplies hydrodynamic coefficients of the description
(``x_u`` … ``n_rr`` damping, ``x_dot_u`` … ``n_dot_r`` added mass, by their
names in the sidecar) and the thrust curve of every thruster
(``thrust_forward``: every forward thrust, ``thrust_reverse``: every reverse
one, the limits included: :meth:`usv_mujoco.description.params.ThrustMapping.scaled`). It changes the
simulated boat only: the autopilot keeps the description's values for its
feed-forward and allocation (a controller knows the nominal model).

A run with any of ``speed``, ``heading_deg``, ``waypoints`` or setpoint
``steps`` is closed loop (the autopilot sets the commands); steps with
``commands`` are an open-loop schedule (each step changes the thrusters it names).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from usv_mujoco.errors import UsvError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "BUILTIN_SCENARIOS",
    "AutopilotSpec",
    "CurrentSpec",
    "Drive",
    "EnvironmentSpec",
    "InitialSpec",
    "Scenario",
    "SetpointStep",
    "VesselSpec",
    "WavesSpec",
    "WindSpec",
    "builtin_scenario",
]

#: shipped scenario files (``usv-mujoco run --scenario NAME``), in ``usv_mujoco/runs/scenario_files``
SCENARIO_DIR = Path(__file__).resolve().parent / "scenario_files"
BUILTIN_SCENARIOS = ("speed-steps", "heading-step", "sysid")
#: the vessel and the seed of a scenario that names none (also the defaults of the command line's flags)
DEFAULT_MODEL = "wamv"
DEFAULT_SEED = 0
MAX_DURATION = 48 * 3600.0
#: largest waypoint coordinate accepted [m] (1000 km: beyond it the log's precision is lost)
MAX_WAYPOINT_COORDINATE = 1e6


def _number(where: str, value: Any, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UsvError(f"{where} must be a number, got {value!r}")
    if not (math.isfinite(value) and low <= value <= high):
        if math.isinf(low) and math.isinf(high):
            raise UsvError(f"{where} must be a finite number, got {value!r}")
        raise UsvError(f"{where} must be in [{low:g}, {high:g}]{' ' + unit if unit else ''}, got {value!r}")
    return float(value)


def _optional(where: str, value: Any, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float | None:
    return None if value is None else _number(where, value, low, high, unit)


#: the factors ``vessel.scale`` accepts besides the hydrodynamic coefficients
THRUST_SCALES = ("thrust_forward", "thrust_reverse")
#: a relative factor must lie in [1/MAX_SCALE, MAX_SCALE]
MAX_SCALE = 100.0


def scale_names() -> tuple[str, ...]:
    """Every name ``vessel.scale`` accepts: the hydrodynamic coefficients, then :data:`THRUST_SCALES`."""
    from dataclasses import fields as dataclass_fields

    from usv_mujoco.description.params import Hydrodynamics

    return tuple(f.name for f in dataclass_fields(Hydrodynamics)) + THRUST_SCALES


@dataclass(frozen=True)
class VesselSpec:
    """Which vessel: ``model`` a built-in name or a path; xacro ``args`` and ROS ``packages`` for descriptions;
    ``scale``: relative factors on its coefficients (module docstring)."""

    model: str = DEFAULT_MODEL
    args: tuple[tuple[str, str], ...] = ()
    packages: tuple[tuple[str, str], ...] = ()
    full_submersion: bool = False
    scale: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or not self.model.strip():
            raise UsvError(f"vessel.model must be a built-in name or a path, got {self.model!r}")
        if not isinstance(self.full_submersion, bool):
            raise UsvError(f"vessel.full_submersion must be true or false, got {self.full_submersion!r}")
        valid = scale_names()
        for name, factor in self.scale:
            if name not in valid:
                raise UsvError(f"vessel.scale: unknown coefficient {name!r}; valid: {', '.join(valid)}")
            _number(f"vessel.scale.{name}", factor, 1 / MAX_SCALE, MAX_SCALE)

    def load(self):
        """The :class:`usv_mujoco.description.model.VesselModel` of this spec (its xacro args and packages applied)."""
        from usv_mujoco.description.model import load_vessel

        packages = {name: Path(folder) for name, folder in self.packages}
        return load_vessel(self.model, packages or None, dict(self.args) or None)

    def scaled(self, params):
        """``params`` (VesselParams) with :attr:`scale` applied."""
        from dataclasses import replace

        factors = dict(self.scale)
        if not factors:
            return params
        hydro = {k: getattr(params.hydrodynamics, k) * f for k, f in factors.items() if k not in THRUST_SCALES}
        forward, reverse = factors.get("thrust_forward", 1.0), factors.get("thrust_reverse", 1.0)
        thrusters = tuple(replace(t, mapping=t.mapping.scaled(forward, reverse)) for t in params.thrusters)
        return replace(params, hydrodynamics=replace(params.hydrodynamics, **hydro), thrusters=thrusters)


@dataclass(frozen=True)
class AutopilotSpec:
    """Closed-loop gains; None: the built-in WAM-V design (``controllers/speed.py``, ``heading.py``).

    speed_kp [N per m/s], speed_ki [N per m], speed_kd [N s per m/s]; speed_feed_forward (the damping and
    inertia feed-forward on or off); speed_reference_time: the setpoint reference model's time constant [s]
    (0: the PID acts on the raw setpoint, the seed's plain PID); heading_kp [N m per rad],
    heading_ki [N m per rad s], heading_kd [N m s per rad], yaw_rate_damping [N m s/rad];
    lookahead and acceptance_radius of the LOS guidance [m]; corner_speed [m/s] and slowdown_distance [m]:
    the speed at a waypoint where the path turns 90° or more, and how far before it the speed starts to
    come down (0: no slowing).
    """

    speed_kp: float | None = None
    speed_ki: float | None = None
    speed_kd: float | None = None
    speed_feed_forward: bool | None = None
    speed_reference_time: float | None = None
    heading_kp: float | None = None
    heading_ki: float | None = None
    heading_kd: float | None = None
    yaw_rate_damping: float | None = None
    lookahead: float | None = None
    acceptance_radius: float | None = None
    corner_speed: float | None = None
    slowdown_distance: float | None = None

    def __post_init__(self) -> None:
        if self.speed_feed_forward is not None and not isinstance(self.speed_feed_forward, bool):
            raise UsvError(f"autopilot.speed_feed_forward must be true or false, got {self.speed_feed_forward!r}")
        for f in fields(self):
            if f.name != "speed_feed_forward":
                _optional(f"autopilot.{f.name}", getattr(self, f.name), 0.0, 1e7)
        for name in ("lookahead", "acceptance_radius"):
            if getattr(self, name) == 0.0:
                raise UsvError(f"autopilot.{name} must be > 0 m, got 0")

    def gains(self):
        """The :class:`AutopilotGains` (defaults where a field is None)."""
        from dataclasses import replace

        from usv_mujoco.controllers.autopilot import AutopilotGains

        g = AutopilotGains()
        pick = lambda name, default: default if getattr(self, name) is None else getattr(self, name)  # noqa: E731
        speed_pid = replace(g.speed.pid, kp=pick("speed_kp", g.speed.pid.kp), ki=pick("speed_ki", g.speed.pid.ki),
                            kd=pick("speed_kd", g.speed.pid.kd))  # fmt: skip
        heading_pid = replace(g.heading.pid, kp=pick("heading_kp", g.heading.pid.kp),
                              ki=pick("heading_ki", g.heading.pid.ki),
                              kd=pick("heading_kd", g.heading.pid.kd))  # fmt: skip
        return replace(
            g,
            speed=replace(g.speed, pid=speed_pid, feed_forward=pick("speed_feed_forward", g.speed.feed_forward),
                          reference_time_constant=g.speed.reference_time_constant if self.speed_reference_time is None
                          else self.speed_reference_time or None),
            heading=replace(g.heading, pid=heading_pid,
                            yaw_rate_damping=pick("yaw_rate_damping", g.heading.yaw_rate_damping)),
            lookahead=pick("lookahead", g.lookahead),
            acceptance_radius=pick("acceptance_radius", g.acceptance_radius),
            corner_speed=pick("corner_speed", g.corner_speed),
            slowdown_distance=pick("slowdown_distance", g.slowdown_distance),
        )  # fmt: skip


@dataclass(frozen=True)
class WindSpec:
    """Mean wind ``speed`` [m/s] towards ``direction_deg``; OU gusts: std ``gust_gain`` [m/s], time ``gust_tau`` [s]."""

    speed: float = 0.0
    direction_deg: float = 0.0
    gust_gain: float = 0.0
    gust_tau: float = 2.0

    def __post_init__(self) -> None:
        self.params()  # validates (WindParams names the field and range)

    def params(self):
        from usv_mujoco.physics.forces.wind import WindParams

        return WindParams(self.speed, math.radians(_number("wind.direction_deg", self.direction_deg)), self.gust_gain,
                          self.gust_tau)  # fmt: skip


@dataclass(frozen=True)
class WavesSpec:
    """Pierson–Moskowitz waves: peak ``period`` [s], amplitude ``gain`` [-], travelling towards ``direction_deg``."""

    period: float = 5.0
    gain: float = 0.0
    direction_deg: float = 0.0

    def __post_init__(self) -> None:
        self.params()

    def params(self):
        from usv_mujoco.physics.forces.waves import WaveParams

        return WaveParams(period=self.period, gain=self.gain,
                          direction=math.radians(_number("waves.direction_deg", self.direction_deg)))  # fmt: skip


@dataclass(frozen=True)
class CurrentSpec:
    """Uniform current ``speed`` [m/s] flowing towards ``direction_deg``."""

    speed: float = 0.0
    direction_deg: float = 0.0

    def __post_init__(self) -> None:
        self.params()

    def params(self):
        from usv_mujoco.physics.forces.current import CurrentParams

        return CurrentParams(self.speed, math.radians(_number("current.direction_deg", self.direction_deg)))


@dataclass(frozen=True)
class EnvironmentSpec:
    """Wind, waves, current (each optional) and the ``seed`` of gusts and wave phases."""

    wind: WindSpec | None = None
    waves: WavesSpec | None = None
    current: CurrentSpec | None = None
    seed: int = DEFAULT_SEED

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise UsvError(f"environment.seed must be an integer >= 0, got {self.seed!r}")

    def environment(self):
        """The :class:`usv_mujoco.physics.simulation.Environment` of this specification."""
        from usv_mujoco.physics.simulation import Environment

        return Environment(
            wind=None if self.wind is None else self.wind.params(),
            waves=None if self.waves is None else self.waves.params(),
            current=None if self.current is None else self.current.params(),
            seed=self.seed,
        )


@dataclass(frozen=True)
class InitialSpec:
    """Initial pose and surge ``speed`` [m/s]; ``z`` [m] and ``pitch_deg`` None: the hydrostatic equilibrium."""

    x: float = 0.0
    y: float = 0.0
    z: float | None = None
    roll_deg: float = 0.0
    pitch_deg: float | None = None
    yaw_deg: float = 0.0
    speed: float = 0.0

    def __post_init__(self) -> None:
        self.state()

    def state(self):
        """The :class:`usv_mujoco.physics.simulation.InitialState` (radians) of this specification."""
        from usv_mujoco.physics.simulation import InitialState

        for name in ("x", "y", "z", "roll_deg", "pitch_deg", "yaw_deg", "speed"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                raise UsvError(f"initial {name} must be a number, got {v!r}")
        return InitialState(
            x=self.x,
            y=self.y,
            z=self.z,
            roll=math.radians(self.roll_deg),
            pitch=None if self.pitch_deg is None else math.radians(self.pitch_deg),
            yaw=math.radians(self.yaw_deg),
            speed=self.speed,
        )


@dataclass(frozen=True)
class SetpointStep:
    """From time ``t`` [s] on: autopilot ``speed`` [m/s] and/or ``heading_deg`` setpoints, or open-loop
    thruster ``commands`` by name (None / empty: unchanged). A schedule is either kind, not both."""

    t: float
    speed: float | None = None
    heading_deg: float | None = None
    commands: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        _number("drive.steps t", self.t, 0.0, MAX_DURATION, "s")
        _optional("drive.steps speed", self.speed, -10.0, 10.0, "m/s")
        _optional("drive.steps heading_deg", self.heading_deg)
        for name, value in self.commands:
            _number(f"drive.steps commands {name}", value)
        setpoint = self.speed is not None or self.heading_deg is not None
        if not setpoint and not self.commands:
            raise UsvError(f"drive.steps at t = {self.t:g} s sets none of speed, heading_deg, commands")
        if setpoint and self.commands:
            raise UsvError(f"drive.steps at t = {self.t:g} s mixes autopilot setpoints and open-loop commands")


@dataclass(frozen=True)
class Drive:
    """What drives the boat: open-loop ``commands``/``angles_deg`` by thruster name, or the autopilot."""

    commands: tuple[tuple[str, float], ...] = ()
    angles_deg: tuple[tuple[str, float], ...] = ()
    speed: float | None = None
    heading_deg: float | None = None
    waypoints: tuple[tuple[float, float], ...] = ()
    steps: tuple[SetpointStep, ...] = ()

    def __post_init__(self) -> None:
        for what, values in (("drive.commands", self.commands), ("drive.angles_deg", self.angles_deg)):
            for name, value in values:
                _number(f"{what} {name}", value)
        _optional("drive.speed", self.speed, -10.0, 10.0, "m/s")
        _optional("drive.heading_deg", self.heading_deg)
        for x, y in self.waypoints:
            _number("drive.waypoints coordinate", x, -MAX_WAYPOINT_COORDINATE, MAX_WAYPOINT_COORDINATE, "m")
            _number("drive.waypoints coordinate", y, -MAX_WAYPOINT_COORDINATE, MAX_WAYPOINT_COORDINATE, "m")
        times = [s.t for s in self.steps]
        if times != sorted(times):
            raise UsvError(f"drive.steps must be in time order, got t = {times}")
        if self.command_schedule and (self.closed_loop or any(not s.commands for s in self.steps)):
            raise UsvError("drive: open-loop command steps cannot be mixed with autopilot setpoints or waypoints")

    @property
    def command_schedule(self) -> bool:
        """The steps change open-loop commands (a time schedule of commands)."""
        return any(s.commands for s in self.steps)

    @property
    def closed_loop(self) -> bool:
        """The autopilot drives (setpoints, setpoint steps or waypoints)."""
        setpoint_steps = any(s.speed is not None or s.heading_deg is not None for s in self.steps)
        return self.speed is not None or self.heading_deg is not None or bool(self.waypoints) or setpoint_steps


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs (module docstring). Build it in Python, or :meth:`load` a TOML file."""

    name: str = ""
    vessel: VesselSpec = field(default_factory=VesselSpec)
    environment: EnvironmentSpec = field(default_factory=EnvironmentSpec)
    initial: InitialSpec = field(default_factory=InitialSpec)
    drive: Drive = field(default_factory=Drive)
    autopilot: AutopilotSpec = field(default_factory=AutopilotSpec)
    duration: float = 30.0
    dt: float | None = None
    control_period: float | None = None
    log_every: int | None = None
    sensors: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.sensors, bool):
            raise UsvError(f"sensors must be true or false, got {self.sensors!r}")
        if not isinstance(self.duration, (int, float)) or not math.isfinite(self.duration) or self.duration <= 0:
            raise UsvError(f"duration must be > 0 s, got {self.duration!r}")
        if self.duration > MAX_DURATION:
            raise UsvError(f"duration must be at most 48 h (172800 s), got {self.duration} s")
        _optional("dt", self.dt, 1e-5, 0.05, "s")
        _optional("control_period", self.control_period, 1e-5, 1.0, "s")
        if self.log_every is not None and (
            isinstance(self.log_every, bool) or not isinstance(self.log_every, int) or self.log_every < 1
        ):
            raise UsvError(f"log_every must be an integer >= 1, got {self.log_every!r}")

    # ------------------------------------------------------------ files
    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a scenario file (TOML); errors name the file and the field."""
        path = Path(path)
        data = read_toml(path, "scenario file")
        try:
            return cls.from_dict(data)
        except UsvError as exc:
            raise UsvError(f"{path}: {exc}") from None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scenario:
        """The scenario of a nested dict (the TOML layout); unknown keys are refused with the valid ones."""
        d = _fields(data, cls, "scenario", nested=("vessel", "environment", "initial", "drive", "autopilot"))
        v = _fields(d.pop("vessel", {}), VesselSpec, "vessel")
        for key in ("args", "packages"):
            if key in v:
                v[key] = tuple((str(k), str(val)) for k, val in _table(v[key], f"vessel.{key}").items())
        if "scale" in v:
            v["scale"] = tuple((str(k), val) for k, val in _table(v["scale"], "vessel.scale").items())
        e = _fields(d.pop("environment", {}), EnvironmentSpec, "environment")
        for key, spec in (("wind", WindSpec), ("waves", WavesSpec), ("current", CurrentSpec)):
            if key in e:
                e[key] = spec(**_fields(e[key], spec, f"environment.{key}"))
        dr = _fields(d.pop("drive", {}), Drive, "drive")
        for key in ("commands", "angles_deg"):
            if key in dr:
                dr[key] = tuple((str(k), val) for k, val in _table(dr[key], f"drive.{key}").items())
        if "waypoints" in dr:
            dr["waypoints"] = _waypoints(dr["waypoints"])
        if "steps" in dr:
            if not isinstance(dr["steps"], list):
                raise UsvError("drive.steps must be a list of { t = ..., speed = ..., heading_deg = ... }")
            steps = []
            for s in dr["steps"]:
                fields_ = _fields(s, SetpointStep, "drive.steps")
                if "commands" in fields_:
                    table = _table(fields_["commands"], "drive.steps commands")
                    fields_["commands"] = tuple((str(k), v) for k, v in table.items())
                steps.append(SetpointStep(**fields_))
            dr["steps"] = tuple(steps)
        return cls(
            vessel=VesselSpec(**v),
            environment=EnvironmentSpec(**e),
            initial=InitialSpec(**_fields(d.pop("initial", {}), InitialSpec, "initial")),
            drive=Drive(**dr),
            autopilot=AutopilotSpec(**_fields(d.pop("autopilot", {}), AutopilotSpec, "autopilot")),
            **d,
        )

    def to_dict(self) -> dict[str, Any]:
        """Nested dict of the TOML layout (None values left out)."""
        d = _drop_none(asdict(self))
        v = d["vessel"]
        v["args"], v["packages"] = dict(self.vessel.args), dict(self.vessel.packages)
        v["scale"] = dict(self.vessel.scale)
        dr = d["drive"]
        dr["commands"], dr["angles_deg"] = dict(self.drive.commands), dict(self.drive.angles_deg)
        dr["waypoints"] = [list(p) for p in self.drive.waypoints]
        for step, original in zip(dr["steps"], self.drive.steps):
            if original.commands:
                step["commands"] = dict(original.commands)
            else:
                step.pop("commands")
        return d

    def to_toml(self) -> str:
        """The scenario as a TOML file (every value written; reads back to an equal Scenario)."""
        d = self.to_dict()
        lines = ["# usv-mujoco scenario (units: SI, angles in degrees; see usv_mujoco/runs/scenario.py)"]
        top = {k: v for k, v in d.items() if not isinstance(v, dict)}
        lines += [f"{k} = {_toml_value(v)}" for k, v in top.items()]
        for section in ("vessel", "environment", "initial", "drive", "autopilot"):
            lines += ["", f"[{section}]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in d[section].items()]
        return "\n".join(lines) + "\n"


def builtin_scenario(name: str) -> Scenario:
    """A shipped scenario by name (see :data:`BUILTIN_SCENARIOS`)."""
    if name not in BUILTIN_SCENARIOS:
        raise UsvError(f"unknown scenario {name!r}; built-in: {', '.join(BUILTIN_SCENARIOS)}")
    return Scenario.load(SCENARIO_DIR / f"{name}.toml")


# ------------------------------------------------------------------ helpers
def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The tables of a TOML file; one UsvError line naming ``what`` and the file when it cannot be read."""
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise UsvError(f"{what} not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UsvError(f"cannot read {what} {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise UsvError(f"{what} {path} is not valid TOML: {exc}") from None


def _fields(data: Any, cls: type, where: str, nested: tuple[str, ...] = ()) -> dict[str, Any]:
    table = dict(_table(data, where))
    valid = [f.name for f in fields(cls)]
    unknown = sorted(set(table) - set(valid))
    if unknown:
        raise UsvError(f"{where}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(valid)}")
    for key in nested:
        if key in table and not isinstance(table[key], Mapping):
            raise UsvError(f"{where}.{key} must be a table")
    return table


def _table(data: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise UsvError(f"{where} must be a table (key = value pairs), got {data!r}")
    return data


def _waypoints(value: Any) -> tuple[tuple[float, float], ...]:
    ok = isinstance(value, list) and all(isinstance(p, list) and len(p) == 2 for p in value)
    if not ok:
        raise UsvError(f"drive.waypoints must be a list of [x, y] pairs, got {value!r}")
    return tuple((p[0], p[1]) for p in value)


def _drop_none(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_drop_none(v) for v in value]
    return value


def _toml_value(value: Any) -> str:
    """TOML text of a value: strings, booleans, numbers (repr: exact round trip), arrays, inline tables."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"')
        return f'"{escaped}"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        if not value:
            return "{}"
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} to TOML")


def _toml_key(key: str) -> str:
    return key if key.replace("_", "").replace("-", "").isalnum() else _toml_value(key)
