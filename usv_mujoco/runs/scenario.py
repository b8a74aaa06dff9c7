"""A run written down: the :class:`Scenario` value.

A scenario is a frozen, validated tree: the vessel (:class:`VesselSpec`), the environment
(:class:`~usv_mujoco.physics.values.Environment`), the initial state
(:class:`~usv_mujoco.physics.values.InitialState`), what drives the boat (:class:`Drive`: fixed commands
and engine angles, a time schedule of commands, or the autopilot with speed/heading setpoints, setpoint steps
and waypoints), the autopilot's gains (:class:`~usv_mujoco.controllers.gains.AutopilotGains`), the duration,
time step, control period and logging rate.

Units: SI, every angle in radians, positions of base_link in world ENU [m]; the TOML file (and the command
line) take degrees, converted once at that edge: :mod:`usv_mujoco.runs.scenario_file` holds the file format,
every key and its unit. ``Scenario.load(path)`` reads a file, ``scenario.to_toml()`` writes one that reads
back to an equal Scenario.

``vessel.scale`` multiplies hydrodynamic coefficients of the description (``x_u`` … ``n_rr`` damping,
``x_dot_u`` … ``n_dot_r`` added mass, by their names in the sidecar) and the thrust curve of every thruster
(``thrust_forward``: every forward thrust, ``thrust_reverse``: every reverse one, the limits included:
:meth:`usv_mujoco.description.params.ThrustMapping.scaled`). It changes the simulated boat only: the
autopilot keeps the description's values for its feed-forward and allocation (a controller knows the
nominal model).

A run with any of ``speed``, ``heading``, ``waypoints`` or setpoint ``steps`` is closed loop (the autopilot
sets the commands); steps with ``commands`` are an open-loop schedule (each step changes the thrusters it
names).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from usv_mujoco.controllers.gains import AutopilotGains
from usv_mujoco.errors import UsvError
from usv_mujoco.io.toml_file import read_toml
from usv_mujoco.physics.values import Environment, InitialState
from usv_mujoco.runs import scenario_file
from usv_mujoco.runs.scenario_parts import (
    MAX_DURATION,
    Drive,
    SetpointStep,
    VesselSpec,
    optional,
)
from usv_mujoco.world.objects import WorldObject

__all__ = ["BUILTIN_SCENARIOS", "Drive", "Scenario", "SetpointStep", "VesselSpec", "builtin_scenario"]

#: shipped scenario files (``usv-mujoco run --scenario NAME``), in ``usv_mujoco/runs/scenario_files``
SCENARIO_DIR = Path(__file__).resolve().parent / "scenario_files"
BUILTIN_SCENARIOS = ("speed-steps", "heading-step", "sysid")


@dataclass(frozen=True)
class Scenario:
    """Everything a run needs (module docstring). Build it in Python, or :meth:`load` a TOML file.

    Attributes:
        duration [s] (> 0, at most 48 h); dt: time step [s] (None: the model's); control_period: the
        autopilot's period [s] (None: 0.02 s, or dt if larger); log_every: physics steps between log rows (None:
        a row per control period); sensors: sample the description's sensors (sensors.csv); objects: the
        objects in the water (:class:`~usv_mujoco.world.objects.WorldObject`: buoys fixed where placed, animals
        afloat and swimming their waypoints); lidar: scan
        them with VRX 2's 3D lidar (``lidar/``; lidar_beams 16 or 32: VRX 2's fan of that model at the
        description's mount, 0: the description's fan); camera_rate: render the description's cameras (else VRX 2's
        three) this often [Hz] (0: off; ``camera/``); camera_trigger: render them when a controller asks (a
        task's ``capture``) instead.
    """

    name: str = ""
    vessel: VesselSpec = field(default_factory=VesselSpec)
    environment: Environment = field(default_factory=Environment)
    initial: InitialState = field(default_factory=InitialState)
    drive: Drive = field(default_factory=Drive)
    autopilot: AutopilotGains = field(default_factory=AutopilotGains)
    duration: float = 30.0
    dt: float | None = None
    control_period: float | None = None
    log_every: int | None = None
    sensors: bool = False
    objects: tuple[WorldObject, ...] = ()
    lidar: bool = False
    lidar_beams: int = 0
    camera_rate: float = 0.0
    camera_trigger: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise UsvError(f"name must be a string, got {type(self.name).__name__} {self.name!r}")
        for flag in ("sensors", "lidar", "camera_trigger"):
            if not isinstance(getattr(self, flag), bool):
                raise UsvError(f"{flag} must be true or false, got {getattr(self, flag)!r}")
        if not isinstance(self.objects, tuple) or not all(isinstance(o, WorldObject) for o in self.objects):
            raise UsvError(f"objects must be a tuple of WorldObject, got {self.objects!r}")
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise UsvError(f"objects: every object needs its own name, got {names}")
        if any(not isinstance(o.kind, str) for o in self.objects):  # what a scenario file can name
            raise UsvError("objects: a scenario's objects are of the catalogue's kinds (usv_mujoco/world/objects.py)")
        if isinstance(self.lidar_beams, bool) or self.lidar_beams not in (0, 16, 32):
            raise UsvError(f"lidar_beams must be 16 or 32 (VRX 2's lidars; 0: the description's), got "
                           f"{self.lidar_beams!r}")  # fmt: skip
        if self.lidar_beams and not self.lidar:
            raise UsvError("lidar_beams chooses the lidar's fan: it needs lidar = true")
        rate = self.camera_rate
        if (
            isinstance(rate, bool)
            or not isinstance(rate, (int, float))
            or not math.isfinite(rate)
            or not 0 <= rate <= 60
        ):
            raise UsvError(f"camera_rate must be in [0, 60] Hz (0: no cameras), got {rate!r}")
        if rate and self.camera_trigger:
            raise UsvError("camera_rate and camera_trigger: the cameras render at a rate or when asked, not both")
        if not isinstance(self.duration, (int, float)) or not math.isfinite(self.duration) or self.duration <= 0:
            raise UsvError(f"duration must be > 0 s, got {self.duration!r}")
        if self.duration > MAX_DURATION:
            raise UsvError(f"duration must be at most 48 h (172800 s), got {self.duration} s")
        optional("dt", self.dt, 1e-5, 0.05, "s")
        optional("control_period", self.control_period, 1e-5, 1.0, "s")
        if self.log_every is not None and (
            isinstance(self.log_every, bool) or not isinstance(self.log_every, int) or not 1 <= self.log_every <= 2**31
        ):
            raise UsvError(f"log_every must be an integer in [1, 2^31], got {self.log_every!r}")
        for name, kind in (("vessel", VesselSpec), ("environment", Environment), ("initial", InitialState),
                           ("drive", Drive), ("autopilot", AutopilotGains)):  # fmt: skip
            if not isinstance(getattr(self, name), kind):
                raise UsvError(f"scenario.{name} must be a {kind.__name__}, got {type(getattr(self, name)).__name__}")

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
    def from_dict(cls, data) -> Scenario:
        """The scenario of a nested dict of the file's layout (degrees; unknown keys are refused with the valid
        ones: :mod:`usv_mujoco.runs.scenario_file`)."""
        return cls(**scenario_file.scenario_fields(data))

    def to_dict(self) -> dict[str, Any]:
        """The nested dict of the file's layout (degrees; None values left out)."""
        return scenario_file.scenario_dict(self)

    def to_toml(self) -> str:
        """The scenario as a TOML file (every value written; reads back to an equal Scenario)."""
        return scenario_file.scenario_toml(self)


def builtin_scenario(name: str) -> Scenario:
    """A shipped scenario by name (see :data:`BUILTIN_SCENARIOS`)."""
    if name not in BUILTIN_SCENARIOS:
        raise UsvError(f"unknown scenario {name!r}; built-in: {', '.join(BUILTIN_SCENARIOS)}")
    return Scenario.load(SCENARIO_DIR / f"{name}.toml")
