"""What a simulation starts from: the environment (wind, waves, current, seed) and the initial state.

One frozen dataclass per concept, validated on construction (errors name the field and the valid range), in
SI units with every angle in radians: the library, the scenario (:class:`usv_mujoco.runs.scenario.Scenario`)
and the public API use these; only the scenario file and the command line speak degrees, converted once at
that edge (:mod:`usv_mujoco.runs.scenario_file`). Directions are the way the air, the waves or the water
travel towards, in world ENU counter-clockwise from +x (east). Plain values: no NumPy, no MuJoCo; each force
law makes its own compiled record from them (:mod:`usv_mujoco.physics.forces`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from usv_mujoco.errors import UsvError

__all__ = ["Current", "Environment", "InitialState", "Waves", "Wind"]

#: the seed of a scenario that names none
DEFAULT_SEED = 0


def _finite(owner: str, value: object) -> None:
    """Every field of the dataclass ``value`` a finite number (None allowed where the field's default is None)."""
    for f in fields(value):  # type: ignore[arg-type]
        v = getattr(value, f.name)
        if v is None and f.default is None or isinstance(v, bool) and isinstance(f.default, bool):
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise UsvError(f"{owner}.{f.name} must be a finite number, got {v!r}")


#: largest |x|, |y| of a position [m] (1000 km: beyond it the log's precision is lost)
MAX_POSITION = 1e6
#: range of the gusts' correlation time [s] (beyond it the Ornstein–Uhlenbeck update under- or overflows)
MIN_GUST_TAU, MAX_GUST_TAU = 1e-3, 1e5
#: largest seed: TOML's largest integer (every scenario.toml must hold its seed)
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Wind:
    """Mean wind and its gusts (PHYSICS.md §4).

    Attributes:
        speed: mean speed V̄ [m/s] (0 to 60).
        direction: direction the wind blows towards [rad], ENU from +x.
        gust_gain: Ornstein–Uhlenbeck standard deviation K [m/s] (0 to 30; 0: no gusts).
        gust_tau: Ornstein–Uhlenbeck correlation time τ [s] (1e-3 to 1e5).
    """

    speed: float = 0.0
    direction: float = 0.0
    gust_gain: float = 0.0
    gust_tau: float = 2.0

    def __post_init__(self) -> None:
        _finite("wind", self)
        if not 0 <= self.speed <= 60:
            raise UsvError(f"wind speed must be in [0, 60] m/s, got {self.speed}")
        if not 0 <= self.gust_gain <= 30:
            raise UsvError(f"wind gust gain must be in [0, 30] m/s, got {self.gust_gain}")
        if not MIN_GUST_TAU <= self.gust_tau <= MAX_GUST_TAU:
            raise UsvError(f"wind gust time constant must be in [{MIN_GUST_TAU:g}, {MAX_GUST_TAU:g}] s, got "
                           f"{self.gust_tau}")  # fmt: skip


@dataclass(frozen=True)
class Waves:
    """The VRX Pierson–Moskowitz three-component wave field (PHYSICS.md §7).

    Attributes:
        period: peak period T_p [s] (0.1 to 60).
        gain: amplitude gain γ [-] (0 to 20; 1: the spectrum's amplitudes; 0: calm water).
        direction: mean direction the waves travel towards [rad], ENU from +x.
        scale: frequency spread s between components [-] (over 1, at most 10).
        angle: direction spread between components [rad].
        ramp_time: start-up ramp time constant τ [s] (0 to 86400, 0 = no ramp).
        random_phases: phases drawn from the run's seed (False: VRX's zero phases).
    """

    period: float = 5.0
    gain: float = 0.0
    direction: float = 0.0
    scale: float = 2.5
    angle: float = 0.4
    ramp_time: float = 2.0
    random_phases: bool = True

    def __post_init__(self) -> None:
        _finite("waves", self)
        if not isinstance(self.random_phases, bool):
            raise UsvError(f"waves.random_phases must be true or false, got {self.random_phases!r}")
        if not 0.1 <= self.period <= 60:
            raise UsvError(f"waves.period must be in [0.1, 60] s, got {self.period}")
        if not 0 <= self.gain <= 20:
            raise UsvError(f"waves.gain must be in [0, 20], got {self.gain}")
        if not 1 < self.scale <= 10:
            raise UsvError(f"waves.scale must be in (1, 10], got {self.scale}")
        if not 0 <= self.ramp_time <= 86400:
            raise UsvError(f"waves.ramp_time must be in [0, 86400] s, got {self.ramp_time}")


@dataclass(frozen=True)
class Current:
    """Uniform current: ``speed`` [m/s] (0 to 10) towards ``direction`` [rad], ENU from +x."""

    speed: float = 0.0
    direction: float = 0.0

    def __post_init__(self) -> None:
        _finite("current", self)
        if not 0 <= self.speed <= 10:
            raise UsvError(f"current speed must be in [0, 10] m/s, got {self.speed}")

    def velocity_world(self) -> tuple[float, float, float]:
        """Water velocity in world ENU [m/s] (horizontal)."""
        return (self.speed * math.cos(self.direction), self.speed * math.sin(self.direction), 0.0)


@dataclass(frozen=True)
class Environment:
    """Wind, waves and current (each optional: None is none) and the ``seed`` of gusts and wave phases."""

    wind: Wind | None = None
    waves: Waves | None = None
    current: Current | None = None
    seed: int = DEFAULT_SEED

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed <= MAX_SEED:
            raise UsvError(f"environment.seed must be an integer in [0, 2^63 - 1], got {self.seed!r}")
        for name, kind in (("wind", Wind), ("waves", Waves), ("current", Current)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise UsvError(f"environment.{name} must be a {kind.__name__} or None, got {type(value).__name__}")


@dataclass(frozen=True)
class InitialState:
    """Initial pose and surge speed; ``z`` and ``pitch`` None: the hydrostatic equilibrium's.

    Units: x, y [m] (within ±1e6), z [m] (base_link origin, world ENU; z in [-5, 50]), roll, pitch, yaw [rad]
    (ZYX, each within ±2π), speed [m/s]
    (surge, within ±20).
    """

    x: float = 0.0
    y: float = 0.0
    z: float | None = None
    roll: float = 0.0
    pitch: float | None = None
    yaw: float = 0.0
    speed: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                raise UsvError(f"initial {f.name} must be a finite number, got {v!r}")
        for name in ("x", "y"):
            if abs(getattr(self, name)) > MAX_POSITION:
                raise UsvError(f"initial {name} must be within ±{MAX_POSITION:g} m, got {getattr(self, name)}")
        for name in ("roll", "pitch", "yaw"):
            value = getattr(self, name)
            if value is not None and abs(value) > 2 * math.pi:
                raise UsvError(f"initial {name} must be within ±360 deg, got {math.degrees(value):g} deg")
        if abs(self.speed) > 20:
            raise UsvError(f"initial speed must be within ±20 m/s, got {self.speed}")
        if self.z is not None and not -5 <= self.z <= 50:
            raise UsvError(f"initial z must be in [-5, 50] m, got {self.z}")
