"""The scenario file: TOML ↔ :class:`~usv_mujoco.runs.scenario.Scenario`, where degrees become radians.

The file is for people: every angle is in degrees and says so in its key (``yaw_deg``, ``direction_deg``);
the values the library uses are in radians. This module converts the file's angles (with
:mod:`usv_mujoco.angles`) from the table of each value's file keys (:data:`FILE_KEYS`,
:data:`AUTOPILOT_KEYS`), and it writes each angle as the shortest decimal that reads back to the same
radians, so that a file written from a scenario read from a file says what that file said. Directions are
ENU, counter-clockwise from +x (east), the way the wind/waves/current travel towards. Positions are
base_link in world ENU [m].

File format (TOML; every key optional, defaults as in the dataclasses)::

    name = "speed-steps"
    duration = 60.0            # [s]
    dt = 0.004                 # [s]; omitted: the model's
    control_period = 0.02      # [s] autopilot period
    log_every = 5              # log every N-th step; omitted: a row per control period (0.02 s)
    sensors = false            # sample the VRX 2 IMU, GPS and odometry -> sensors.csv

    [vessel]
    model = "wamv"             # built-in name, or a description / MJCF path
    full_submersion = false    # a buoyancy slice may sink to 2R (VRX: R)
    args = { hull_mass = "180" }              # xacro arguments
    packages = { wamv_gazebo = "/path/to/pkg" }
    scale = { x_u = 1.2, n_dot_r = 0.8, thrust_forward = 0.9 }   # relative factors on the description's values

    [environment]
    seed = 0
    wind = { speed = 5.0, direction_deg = 90.0, gust_gain = 1.0, gust_tau = 2.0 }
    waves = { period = 5.0, gain = 0.3, direction_deg = 0.0 }   # also scale, angle_deg, ramp_time, random_phases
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
    heading_deg = 45.0         # autopilot heading setpoint (none given: initial.yaw_deg is held)
    waypoints = [[30.0, 0.0], [30.0, 30.0]]   # LOS guidance, world ENU [m]; sets the heading: not with heading_deg
    steps = [ { t = 0.0, speed = 0.5 }, { t = 20.0, speed = 1.0, heading_deg = 90.0 } ]
    # or an open-loop schedule: steps = [ { t = 0.0, commands = { left = 0.5, right = 0.5 } }, ... ]

    lidar = false              # scan the objects with VRX 2's 3D lidar at 10 Hz -> lidar/
    lidar_beams = 32           # VRX 2's 32-beam lidar instead (16: its 16-beam one; 0: the description's)
    camera_rate = 0.0          # [Hz] render the cameras (VRX 2's three, 1280 x 720) -> camera/; 0: off
    camera_trigger = false     # or render them when a task's controller asks (task.capture(name))
    [[objects]]                # objects in the water (usv_mujoco/world/objects.py): buoys fixed where placed,
                               # animals floating; waypoints = [[x, y], ...], force, torque, loop: VRX's
                               # trajectory follower; buoyancy = { shape = "sphere", radius, z }: not the kind's
    kind = "mb_round_buoy_orange"
    name = "buoy_1"
    x = 20.0                   # world ENU [m]; y, z (0: at the waterline), yaw_deg also
    y = 0.0

    [autopilot]                # gains of the closed loop; omitted: the built-in WAM-V design
    speed_kp = 300.0           # [N per m/s]; speed_ki [N per m], speed_kd [N s per m/s]
    speed_feed_forward = true  # the damping and inertia feed-forward
    speed_reference_time = 1.5 # [s] the setpoint's reference model (0: the PID acts on the raw setpoint)
    heading_kp = 450.0         # [N m per rad]; heading_ki [N m per rad s], heading_kd, yaw_rate_damping [N m s/rad]
    lookahead = 12.0           # LOS guidance [m]; acceptance_radius [m]
    corner_speed = 0.3         # [m/s] at a waypoint where the path turns 90° or more; slowdown_distance [m]

A written file (``scenario.toml``, :func:`scenario_toml`) has every value; of ``[autopilot]`` the keys
that differ from the built-in design, of the waves the spread and ramp keys that differ from theirs;
``objects``, ``lidar``, ``lidar_beams`` and ``camera_rate`` when there are objects, a lidar (a model of it) or
cameras.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from usv_mujoco.angles import degrees_for_file, radians_from_file
from usv_mujoco.controllers.gains import AutopilotGains
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.values import Current, Environment, InitialState, Waves, Wind
from usv_mujoco.runs.scenario_parts import Drive, SetpointStep, VesselSpec, number
from usv_mujoco.world.objects import WorldObject, buoyancy_from_table, follower_from_table, motion_table

__all__ = ["file_table", "scenario_dict", "scenario_fields", "scenario_toml"]

#: the header line of a written scenario file
HEADER = "# usv-mujoco scenario (units: SI, angles in degrees; see usv_mujoco/runs/scenario_file.py)"


@dataclass(frozen=True)
class FileKey:
    """One key of a table of the file: its ``name``, the value's ``attribute``, in degrees in the file
    (``angle``: radians in the value), written only when it differs from the default (``when_set``)."""

    name: str
    attribute: str
    angle: bool = False
    when_set: bool = False


def _keys(cls: type, angles: tuple[str, ...] = (), when_set: tuple[str, ...] = ()) -> tuple[FileKey, ...]:
    """The file keys of a dataclass: its fields, an angle ``x`` as ``x_deg``."""
    return tuple(FileKey(f"{f.name}_deg" if f.name in angles else f.name, f.name, f.name in angles,
                         f.name in when_set) for f in fields(cls))  # fmt: skip


#: the file keys of each value of a scenario (the table of every angle the edge converts)
FILE_KEYS: dict[type, tuple[FileKey, ...]] = {
    Wind: _keys(Wind, angles=("direction",)),
    Waves: _keys(Waves, angles=("direction", "angle"), when_set=("scale", "angle", "ramp_time", "random_phases")),
    Current: _keys(Current, angles=("direction",)),
    InitialState: _keys(InitialState, angles=("roll", "pitch", "yaw")),
    SetpointStep: _keys(SetpointStep, angles=("heading",)),
    Drive: _keys(Drive, angles=("angles", "heading")),
}

#: the flat [autopilot] keys of the file → their place in :class:`AutopilotGains` (the built-in design's values
#: where omitted); ``speed_reference_time`` 0 is no reference model (None)
AUTOPILOT_KEYS: dict[str, tuple[str, ...]] = {
    "speed_kp": ("speed", "pid", "kp"),
    "speed_ki": ("speed", "pid", "ki"),
    "speed_kd": ("speed", "pid", "kd"),
    "speed_feed_forward": ("speed", "feed_forward"),
    "speed_reference_time": ("speed", "reference_time_constant"),
    "heading_kp": ("heading", "pid", "kp"),
    "heading_ki": ("heading", "pid", "ki"),
    "heading_kd": ("heading", "pid", "kd"),
    "yaw_rate_damping": ("heading", "yaw_rate_damping"),
    "lookahead": ("lookahead",),
    "acceptance_radius": ("acceptance_radius",),
    "corner_speed": ("corner_speed",),
    "slowdown_distance": ("slowdown_distance",),
}
#: largest gain or distance the [autopilot] table accepts
MAX_GAIN = 1e7


_TOP = ("name", "vessel", "environment", "initial", "drive", "autopilot", "duration", "dt", "control_period",
        "log_every", "sensors", "objects", "lidar", "lidar_beams", "camera_rate", "camera_trigger")  # fmt: skip
#: the keys of an [[objects]] entry
_OBJECT_KEYS = ("kind", "name", "x", "y", "z", "yaw_deg", "waypoints", "force", "torque", "loop", "buoyancy")


def scenario_fields(data: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of a :class:`~usv_mujoco.runs.scenario.Scenario` from a nested dict of the file's layout;
    unknown keys are refused with the valid ones."""
    d = _known(data, _TOP, "scenario", nested=("vessel", "environment", "initial", "drive", "autopilot"))
    return {
        "vessel": _vessel(d.pop("vessel", {})),
        "environment": _environment(d.pop("environment", {})),
        "initial": _value(InitialState, d.pop("initial", {}), "initial"),
        "drive": _drive(d.pop("drive", {})),
        "autopilot": _autopilot(d.pop("autopilot", {})),
        **({"objects": _objects(d.pop("objects"))} if "objects" in d else {}),
        **d,
    }


def _objects(value: Any) -> tuple[WorldObject, ...]:
    if not isinstance(value, list):
        raise UsvError("objects must be a list of { kind = ..., name = ..., x = ..., y = ... } ([[objects]] tables)")
    out = []
    for entry in value:
        o = _known(entry, _OBJECT_KEYS, "objects")
        if "kind" not in o or "name" not in o:
            raise UsvError(f"objects: every object needs a kind and a name, got {dict(o)!r}")
        position = tuple(number(f"objects {o['name']}.{k}", o.get(k, 0.0), -1e7, 1e7) for k in ("x", "y", "z"))
        yaw = radians_from_file(f"objects {o['name']}.yaw_deg", o.get("yaw_deg", 0.0))
        name = str(o["name"])
        buoyancy = buoyancy_from_table(o["buoyancy"], name) if "buoyancy" in o else None
        out.append(WorldObject(str(o["kind"]), name, position, yaw, follower_from_table(o, name),  # type: ignore[arg-type]
                               buoyancy))  # fmt: skip
    return tuple(out)


def _value(cls: type, data: Any, where: str, **ready: Any):
    """``cls`` from its table: file keys → attributes, angles → radians; ``ready``: attributes made already."""
    keys = FILE_KEYS[cls]
    table = _known(data, tuple(k.name for k in keys), where)
    kwargs = dict(ready)
    for key in keys:
        if key.name in table and key.attribute not in ready:
            value = table[key.name]
            kwargs[key.attribute] = radians_from_file(f"{where}.{key.name}", value) if key.angle else value
    return cls(**kwargs)


def _vessel(data: Any) -> VesselSpec:
    v = _known(data, tuple(f.name for f in fields(VesselSpec)), "vessel")
    for key in ("args", "packages"):
        if key in v:
            v[key] = tuple((str(k), str(val)) for k, val in _table(v[key], f"vessel.{key}").items())
    if "scale" in v:
        v["scale"] = tuple((str(k), val) for k, val in _table(v["scale"], "vessel.scale").items())
    return VesselSpec(**v)


def _environment(data: Any) -> Environment:
    e = _known(data, ("wind", "waves", "current", "seed"), "environment")
    for key, cls in (("wind", Wind), ("waves", Waves), ("current", Current)):
        if key in e:
            e[key] = _value(cls, e[key], f"environment.{key}")
    return Environment(**e)


def _drive(data: Any) -> Drive:
    dr = _known(data, tuple(k.name for k in FILE_KEYS[Drive]), "drive")
    ready: dict[str, Any] = {}
    if "commands" in dr:
        ready["commands"] = tuple((str(k), val) for k, val in _table(dr["commands"], "drive.commands").items())
    if "angles_deg" in dr:
        angles = _table(dr["angles_deg"], "drive.angles_deg")
        ready["angles"] = tuple((str(k), radians_from_file(f"drive.angles_deg {k}", a)) for k, a in angles.items())
    if "waypoints" in dr:
        ready["waypoints"] = _waypoints(dr["waypoints"])
    if "steps" in dr:
        if not isinstance(dr["steps"], list):
            raise UsvError("drive.steps must be a list of { t = ..., speed = ..., heading_deg = ... }")
        steps = []
        for s in dr["steps"]:
            table = _known(s, tuple(k.name for k in FILE_KEYS[SetpointStep]), "drive.steps")
            commands = {}
            if "commands" in table:
                named = _table(table["commands"], "drive.steps commands")
                commands["commands"] = tuple((str(k), v) for k, v in named.items())
            if "t" not in table:
                raise UsvError("drive.steps: every step needs its time t [s]")
            steps.append(_value(SetpointStep, table, "drive.steps", **commands))
        ready["steps"] = tuple(steps)
    return _value(Drive, dr, "drive", **ready)


def _autopilot(data: Any) -> AutopilotGains:
    """The gains of a flat [autopilot] table: the built-in design with the keys given replaced."""
    table = _known(data, tuple(AUTOPILOT_KEYS), "autopilot")
    gains = AutopilotGains()
    for key, value in table.items():
        if key == "speed_feed_forward":
            if not isinstance(value, bool):
                raise UsvError(f"autopilot.speed_feed_forward must be true or false, got {value!r}")
        else:
            number(f"autopilot.{key}", value, 0.0, MAX_GAIN)  # checked; kept as written (an int stays one)
            if key in ("lookahead", "acceptance_radius") and value == 0:
                raise UsvError(f"autopilot.{key} must be > 0 m, got 0")
            if key == "speed_reference_time":
                value = value or None
        gains = _replaced(gains, AUTOPILOT_KEYS[key], value)
    return gains


def _replaced(value: Any, path: tuple[str, ...], new: Any) -> Any:
    """``value`` with the attribute at the dotted ``path`` replaced by ``new`` (nested frozen dataclasses)."""
    if len(path) == 1:
        return replace(value, **{path[0]: new})
    return replace(value, **{path[0]: _replaced(getattr(value, path[0]), path[1:], new)})


def _known(data: Any, valid: tuple[str, ...], where: str, nested: tuple[str, ...] = ()) -> dict[str, Any]:
    table = dict(_table(data, where))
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


# ------------------------------------------------------------------ writing
def scenario_dict(sc) -> dict[str, Any]:
    """The nested dict of the file's layout (degrees; None values left out)."""
    env = sc.environment
    out: dict[str, Any] = {"name": sc.name}
    out["vessel"] = {"model": sc.vessel.model, "args": dict(sc.vessel.args), "packages": dict(sc.vessel.packages),
                     "full_submersion": sc.vessel.full_submersion, "scale": dict(sc.vessel.scale)}  # fmt: skip
    out["environment"] = {k: file_table(getattr(env, k)) for k in ("wind", "waves", "current")}
    out["environment"]["seed"] = env.seed
    out["initial"] = file_table(sc.initial)
    out["drive"] = _drive_table(sc.drive)
    out["autopilot"] = _autopilot_table(sc.autopilot)
    for key in ("duration", "dt", "control_period", "log_every", "sensors"):
        out[key] = getattr(sc, key)
    if sc.lidar:
        out["lidar"] = True
    if sc.lidar_beams:
        out["lidar_beams"] = sc.lidar_beams
    if sc.camera_rate:
        out["camera_rate"] = sc.camera_rate
    if sc.camera_trigger:
        out["camera_trigger"] = True
    if sc.objects:
        out["objects"] = [{"kind": o.kind, "name": o.name, "x": o.position[0], "y": o.position[1],
                           "z": o.position[2], "yaw_deg": degrees_for_file(o.yaw), **motion_table(o)}
                          for o in sc.objects]  # fmt: skip
    return _drop_none(out)


def file_table(value: Any) -> dict[str, Any] | None:
    """The file table of a value (angles in degrees; ``when_set`` keys only when not at their default)."""
    if value is None:
        return None
    out = {}
    for key, f in zip(FILE_KEYS[type(value)], fields(value)):
        v = getattr(value, key.attribute)
        if key.when_set and v == f.default:
            continue
        out[key.name] = degrees_for_file(v) if key.angle and v is not None else v
    return out


def _drive_table(drive: Drive) -> dict[str, Any]:
    out: dict[str, Any] = {"commands": dict(drive.commands),
                           "angles_deg": {n: degrees_for_file(a) for n, a in drive.angles}}  # fmt: skip
    out["speed"] = drive.speed
    out["heading_deg"] = None if drive.heading is None else degrees_for_file(drive.heading)
    out["waypoints"] = [list(p) for p in drive.waypoints]
    steps = []
    for s in drive.steps:
        step = file_table(s)
        if s.commands:
            step["commands"] = dict(s.commands)  # type: ignore[index]
        else:
            step.pop("commands")  # type: ignore[union-attr]
        steps.append(step)
    out["steps"] = steps
    return out


def _autopilot_table(gains: AutopilotGains) -> dict[str, Any]:
    """The [autopilot] keys whose values differ from the built-in design's."""
    design = AutopilotGains()
    out = {}
    for key, path in AUTOPILOT_KEYS.items():
        value, default = _at(gains, path), _at(design, path)
        if value != default:
            out[key] = 0.0 if key == "speed_reference_time" and value is None else value
    return out


def _at(value: Any, path: tuple[str, ...]) -> Any:
    for name in path:
        value = getattr(value, name)
    return value


def scenario_toml(sc) -> str:
    """The scenario as a TOML file (every value written; reads back to an equal Scenario), written by a
    maintained TOML writer (``tomli-w``): any name, path or package key (newlines, control characters,
    non-ASCII) is escaped as TOML requires. What TOML cannot hold is refused before (the seed's range)."""
    import tomli_w

    d = scenario_dict(sc)
    return HEADER + "\n" + tomli_w.dumps(d)


def _drop_none(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _drop_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, (list, tuple)):
        return [_drop_none(v) for v in value]
    return value
