"""The parts of a scenario besides the physics values: which vessel (:class:`VesselSpec`), what drives the boat
(:class:`Drive`, its :class:`SetpointStep`), and the checks of their numbers.

Units: SI, angles in radians (``heading`` [rad], engine ``angles`` [rad]); positions of base_link in world
ENU [m]. The scenario file's degrees are converted at its edge (:mod:`usv_mujoco.runs.scenario_file`); the
``*_deg`` keywords of :class:`Drive` and :class:`SetpointStep` still work for one release, deprecated.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from usv_mujoco.angles import degrees_for_file
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.values import MAX_POSITION

__all__ = ["Drive", "SetpointStep", "VesselSpec"]

#: the vessel of a scenario that names none (also the default of the command line's --model)
DEFAULT_MODEL = "wamv"
MAX_DURATION = 48 * 3600.0
#: largest waypoint coordinate accepted [m]: the largest position (1000 km: beyond it the log's precision is lost)
MAX_WAYPOINT_COORDINATE = MAX_POSITION
#: the factors ``vessel.scale`` accepts besides the hydrodynamic coefficients
THRUST_SCALES = ("thrust_forward", "thrust_reverse")
#: a relative factor must lie in [1/MAX_SCALE, MAX_SCALE]
MAX_SCALE = 100.0


def number(where: str, value: Any, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float:
    """``value`` as a float, or one UsvError naming ``where`` and the valid range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise UsvError(f"{where} must be a number, got {value!r}")
    if not (math.isfinite(value) and low <= value <= high):
        if math.isinf(low) and math.isinf(high):
            raise UsvError(f"{where} must be a finite number, got {value!r}")
        raise UsvError(f"{where} must be in [{low:g}, {high:g}]{' ' + unit if unit else ''}, got {value!r}")
    return float(value)


def optional(where: str, value: Any, low: float = -math.inf, high: float = math.inf, unit: str = "") -> float | None:
    """:func:`number`, or None for None."""
    return None if value is None else number(where, value, low, high, unit)


def scale_names() -> tuple[str, ...]:
    """Every name ``vessel.scale`` accepts: the hydrodynamic coefficients, then :data:`THRUST_SCALES`."""
    from usv_mujoco.description.params import Hydrodynamics

    return tuple(f.name for f in fields(Hydrodynamics)) + THRUST_SCALES


@dataclass(frozen=True)
class VesselSpec:
    """Which vessel: ``model`` a built-in name or a path; xacro ``args`` and ROS ``packages`` for descriptions;
    ``full_submersion``: the buoyancy option (a slice may sink to 2R); ``scale``: relative factors on its
    coefficients (module docstring)."""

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
            number(f"vessel.scale.{name}", factor, 1 / MAX_SCALE, MAX_SCALE)

    @property
    def package_paths(self) -> dict[str, Path] | None:
        """The ROS package folders by name (None: none), as :func:`usv_mujoco.description.load.load_vessel`
        takes them."""
        return {name: Path(folder) for name, folder in self.packages} or None

    @property
    def xacro_args(self) -> dict[str, str] | None:
        """The xacro arguments (None: none), as :func:`usv_mujoco.description.load.load_vessel` takes them."""
        return dict(self.args) or None

    def applied(self, vessel):
        """The loaded ``vessel`` as this spec simulates it: :attr:`scale` and :attr:`full_submersion` applied."""
        vessel = vessel.with_full_submersion(self.full_submersion)
        return replace(vessel, params=self.scaled(vessel.params)) if self.scale else vessel

    def scaled(self, params):
        """``params`` (VesselParams) with :attr:`scale` applied."""
        factors = dict(self.scale)
        if not factors:
            return params
        hydro = {k: getattr(params.hydrodynamics, k) * f for k, f in factors.items() if k not in THRUST_SCALES}
        forward, reverse = factors.get("thrust_forward", 1.0), factors.get("thrust_reverse", 1.0)
        thrusters = tuple(replace(t, mapping=t.mapping.scaled(forward, reverse)) for t in params.thrusters)
        return replace(params, hydrodynamics=replace(params.hydrodynamics, **hydro), thrusters=thrusters)


def accepts_degrees(*names: str):
    """Class decorator: the dataclass also takes ``<name>_deg=`` [deg] for each angle ``<name>`` [rad] and has a
    ``<name>_deg`` property, both deprecated (the scenario file keeps its ``_deg`` keys: the file edge converts
    them, :mod:`usv_mujoco.runs.scenario_file`). ``angles`` is a tuple of (thruster, angle) pairs."""

    def decorate(cls):
        init = cls.__init__

        def __init__(self, *args, **kwargs):
            for name in names:
                if f"{name}_deg" in kwargs:
                    warnings.warn(f"{cls.__name__}({name}_deg=...) is now {name}= in radians", DeprecationWarning,
                                  stacklevel=2)  # fmt: skip
                    if name in kwargs:
                        raise TypeError(f"{cls.__name__} takes {name} or {name}_deg, not both")
                    kwargs[name] = to_radians(kwargs.pop(f"{name}_deg"))
            init(self, *args, **kwargs)

        def degrees_of(name: str):
            def read(self):
                warnings.warn(f"{cls.__name__}.{name}_deg is now {name} in radians", DeprecationWarning, stacklevel=2)
                value = getattr(self, name)
                return value if value is None else to_degrees(value)

            return property(read)

        cls.__init__ = __init__
        for name in names:
            setattr(cls, f"{name}_deg", degrees_of(name))
        return cls

    return decorate


def to_radians(value):
    """An angle [deg] (or a tuple of (name, angle) pairs) in radians; None stays None."""
    if value is None or isinstance(value, bool) or isinstance(value, (int, float)):
        return value if value is None or isinstance(value, bool) else math.radians(value)
    return tuple((name, math.radians(angle)) for name, angle in value)


def to_degrees(value):
    """The inverse of :func:`to_radians`: the degrees given (the shortest decimal of those radians)."""
    if isinstance(value, (int, float)):
        return degrees_for_file(value)
    return tuple((name, degrees_for_file(angle)) for name, angle in value)


@accepts_degrees("heading")
@dataclass(frozen=True)
class SetpointStep:
    """From time ``t`` [s] on: autopilot ``speed`` [m/s] and/or ``heading`` [rad] setpoints, or open-loop
    thruster ``commands`` by name (None / empty: unchanged). A schedule is either kind, not both."""

    t: float
    speed: float | None = None
    heading: float | None = None
    commands: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        number("drive.steps t", self.t, 0.0, MAX_DURATION, "s")
        optional("drive.steps speed", self.speed, -10.0, 10.0, "m/s")
        optional("drive.steps heading", self.heading)
        for name, value in self.commands:
            number(f"drive.steps commands {name}", value)
        setpoint = self.speed is not None or self.heading is not None
        if not setpoint and not self.commands:
            raise UsvError(f"drive.steps at t = {self.t:g} s sets none of speed, heading_deg, commands")
        if setpoint and self.commands:
            raise UsvError(f"drive.steps at t = {self.t:g} s mixes autopilot setpoints and open-loop commands")


#: the refusal of a heading setpoint together with waypoints (each steers the boat; the autopilot takes one)
STEERED_TWICE = (
    "drive: a heading (drive.heading_deg, --heading) and waypoints (drive.waypoints, --waypoints) both steer the "
    "boat, and line-of-sight guidance sets the heading along the waypoints; give one (the heading the boat starts "
    "at is initial.yaw_deg, --initial-yaw)"
)


@accepts_degrees("heading", "angles")
@dataclass(frozen=True)
class Drive:
    """What drives the boat: open-loop ``commands`` and engine ``angles`` [rad] by thruster name, or the
    autopilot: ``speed`` [m/s] and ``heading`` [rad] setpoints, ``waypoints`` (x, y) [m] world ENU, setpoint
    ``steps`` (or a schedule of open-loop command steps)."""

    commands: tuple[tuple[str, float], ...] = ()
    angles: tuple[tuple[str, float], ...] = ()
    speed: float | None = None
    heading: float | None = None
    waypoints: tuple[tuple[float, float], ...] = ()
    steps: tuple[SetpointStep, ...] = ()

    def __post_init__(self) -> None:
        for what, values in (("drive.commands", self.commands), ("drive.angles", self.angles)):
            for name, value in values:
                number(f"{what} {name}", value)
        optional("drive.speed", self.speed, -10.0, 10.0, "m/s")
        optional("drive.heading", self.heading)
        for x, y in self.waypoints:
            number("drive.waypoints coordinate", x, -MAX_WAYPOINT_COORDINATE, MAX_WAYPOINT_COORDINATE, "m")
            number("drive.waypoints coordinate", y, -MAX_WAYPOINT_COORDINATE, MAX_WAYPOINT_COORDINATE, "m")
        times = [s.t for s in self.steps]
        if times != sorted(times):
            raise UsvError(f"drive.steps must be in time order, got t = {times}")
        if self.command_schedule and (self.closed_loop or any(not s.commands for s in self.steps)):
            raise UsvError("drive: open-loop command steps cannot be mixed with autopilot setpoints or waypoints")
        if self.waypoints and (self.heading is not None or any(s.heading is not None for s in self.steps)):
            raise UsvError(STEERED_TWICE)

    @property
    def command_schedule(self) -> bool:
        """The steps change open-loop commands (a time schedule of commands)."""
        return any(s.commands for s in self.steps)

    @property
    def closed_loop(self) -> bool:
        """The autopilot drives (setpoints, setpoint steps or waypoints)."""
        setpoint_steps = any(s.speed is not None or s.heading is not None for s in self.steps)
        return self.speed is not None or self.heading is not None or bool(self.waypoints) or setpoint_steps
