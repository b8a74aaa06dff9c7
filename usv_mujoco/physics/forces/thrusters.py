"""Thruster forces (PHYSICS.md §3): command → thrust curves, saturation, lag, steering.

Per thruster: the command is clamped to the mapping's command range, mapped
to thrust and clamped to [max_reverse, max_forward] (saturation). Mappings:

* ``glf`` (VRX 1 mappingType 1): the generalised logistic function
  ``T(x) = A + (K - A) / (C + exp(-B (x - M)))^(1/ν)`` of x = command/max_cmd,
  one parameter set for the forward branch (x > 0.01, VRX 1's switch point)
  and one for the reverse branch (x ≤ 0.01);
* ``linear`` (mappingType 0): T = x·max_forward for x ≥ 0, x·|max_reverse| below;
* ``newtons`` (VRX 2): the command is the thrust [N].

An optional first-order lag with the thruster's time constant τ follows
(exact discretisation T ← T + (1 - e^(-Δt/τ))(T_cmd - T)). The engine angle δ
is clamped to ±max_angle; the propeller point swings about the steering pivot,
p(δ) = pivot + Rz(δ)(position - pivot), and the force T Rz(δ)·direction acts
there. The wrench is in body axes about the CoM: moment (p(δ) - r_g) × F.
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from usv_mujoco.description.params import Thruster, ThrustMapping
from usv_mujoco.errors import UsvError, UsvWarning
from usv_mujoco.physics.frames import cross, rotate, rotation_z
from usv_mujoco.physics.jit import buffer, compiled, record


@dataclass(frozen=True)
class GlfBranch:
    """Parameters of one branch of the generalised logistic curve (thrust in [N])."""

    a: float
    k: float
    b: float
    nu: float
    c: float
    m: float

    def thrust(self, x: float) -> float:
        """Thrust [N] of this branch at the normalised command ``x`` (:func:`glf`, unclamped)."""
        return float(glf(_branch_law(self), float(x)))


#: VRX 1 forward branch (A = +0.01 as in VRX; the seed writes -0.01).
GLF_FORWARD = GlfBranch(a=0.01, k=59.82, b=5.0, nu=0.38, c=0.56, m=0.28)
#: VRX 1 reverse branch.
GLF_REVERSE = GlfBranch(a=-199.13, k=-0.09, b=8.84, nu=5.34, c=0.99, m=-0.57)
#: Normalised command above which VRX 1 uses the forward branch.
GLF_SWITCH = 0.01

#: Mapping kinds, as the record's ``kind`` code.
MAPPING_CODES = {"glf": 0, "linear": 1, "newtons": 2}
#: Most thrusters a vessel may have (the record's fixed size).
MAX_THRUSTERS = 16
#: Rows of the per-vessel thruster state (4, n): clamped command, angle [rad], thrust [N], saturated (0/1).
S_COMMAND, S_ANGLE, S_THRUST, S_SATURATED = 0, 1, 2, 3

GLF_BRANCH_LAW = np.dtype([(n, "f8") for n in ("a", "k", "b", "nu", "c", "m")], align=True)
#: Record of one command → thrust mapping.
MAPPING_LAW = np.dtype(
    [
        ("kind", "i8"),  # MAPPING_CODES
        ("max_cmd", "f8"),
        ("max_forward", "f8"),  # [N] > 0
        ("max_reverse", "f8"),  # [N] < 0
        ("curve_forward", "f8"),  # factor on the GLF / newton forward thrust
        ("curve_reverse", "f8"),  # ... and on the reverse thrust
        ("glf_forward", GLF_BRANCH_LAW),
        ("glf_reverse", GLF_BRANCH_LAW),
        ("glf_switch", "f8"),
    ],
    align=True,
)
#: Record of one thruster (body FLU, engine angle 0).
THRUSTER_LAW = np.dtype(
    [
        ("mapping", MAPPING_LAW),
        ("position", "f8", (3,)),  # [m]
        ("pivot", "f8", (3,)),  # [m]
        ("direction", "f8", (3,)),  # unit
        ("time_constant", "f8"),  # [s], 0 = no lag
        ("max_angle", "f8"),  # [rad]
    ],
    align=True,
)
#: Record of a vessel's thrusters.
THRUSTERS_LAW = np.dtype([("n_thrusters", "i8"), ("thrusters", THRUSTER_LAW, (MAX_THRUSTERS,))], align=True)


def _fill_branch(rec, branch: GlfBranch) -> None:
    for name in GLF_BRANCH_LAW.names:  # type: ignore[union-attr]  # a structured dtype has names
        rec[name] = getattr(branch, name)


@functools.lru_cache(maxsize=16)
def _branch_law(branch: GlfBranch):
    law = record(GLF_BRANCH_LAW)
    _fill_branch(law.view(np.ndarray)[0], branch)
    return law[0]


def _fill_mapping(rec, mapping: ThrustMapping) -> None:
    rec["kind"] = MAPPING_CODES[mapping.kind]
    rec["max_cmd"] = mapping.max_cmd
    rec["max_forward"] = mapping.max_forward
    rec["max_reverse"] = mapping.max_reverse
    rec["curve_forward"] = mapping.curve_forward
    rec["curve_reverse"] = mapping.curve_reverse
    _fill_branch(rec["glf_forward"], GLF_FORWARD)
    _fill_branch(rec["glf_reverse"], GLF_REVERSE)
    rec["glf_switch"] = GLF_SWITCH


@functools.lru_cache(maxsize=256)
def mapping_law(mapping: ThrustMapping) -> np.ndarray:
    """The (1,) :data:`MAPPING_LAW` record of a mapping (cached)."""
    law = record(MAPPING_LAW)
    _fill_mapping(law.view(np.ndarray)[0], mapping)
    return law


@functools.lru_cache(maxsize=256)
def _mapping_buffer(mapping: ThrustMapping) -> np.ndarray:
    return buffer(mapping_law(mapping))


def thrusters_law(thrusters: tuple[Thruster, ...]) -> np.ndarray:
    """The (1,) :data:`THRUSTERS_LAW` record of a vessel's thrusters."""
    if len(thrusters) > MAX_THRUSTERS:
        raise UsvError(f"the vessel has {len(thrusters)} thrusters; at most {MAX_THRUSTERS} are supported")
    law = record(THRUSTERS_LAW)
    law.n_thrusters = len(thrusters)
    raw = law.view(np.ndarray)[0]
    for i, t in enumerate(thrusters):
        rec = raw["thrusters"][i]
        _fill_mapping(rec["mapping"], t.mapping)
        rec["position"] = t.position
        rec["pivot"] = t.pivot
        rec["direction"] = t.direction
        rec["time_constant"] = t.time_constant
        rec["max_angle"] = t.max_angle
    return law


# ------------------------------------------------------------------ the laws
@compiled
def glf(branch, x):
    """Generalised logistic thrust [N] of one branch at the normalised command ``x``."""
    return branch.a + (branch.k - branch.a) / (branch.c + math.exp(-branch.b * (x - branch.m))) ** (1.0 / branch.nu)


@compiled
def command_bounds(mapping):
    """(low, high) valid command interval: ±max_cmd, or the thrust limits for ``newtons``."""
    if mapping.kind == 2:
        return mapping.max_reverse, mapping.max_forward
    return -mapping.max_cmd, mapping.max_cmd


@compiled
def clamp(value, low, high):
    """``value`` limited to [low, high]."""
    return high if value > high else low if value < low else value


@compiled
def clamp_command(mapping, command):
    """The command clamped to the mapping's command range."""
    lo, hi = command_bounds(mapping)
    return clamp(command, lo, hi)


@compiled
def unclamped_thrust(mapping, command):
    """Thrust [N] of an already clamped command, before the force limits (GLF and newtons: times the curve
    factor of its direction)."""
    if mapping.kind == 1:
        x = command / mapping.max_cmd
        if x >= 0.0:
            return x * mapping.max_forward
        return x * -mapping.max_reverse
    if mapping.kind == 0:
        x = command / mapping.max_cmd
        thrust = glf(mapping.glf_forward, x) if x > mapping.glf_switch else glf(mapping.glf_reverse, x)
    else:
        thrust = command
    return thrust * (mapping.curve_forward if thrust >= 0.0 else mapping.curve_reverse)


@compiled
def saturate_thrust(mapping, thrust):
    """(thrust clamped to [max_reverse, max_forward] [N], True when it was clamped)."""
    if thrust > mapping.max_forward:
        return mapping.max_forward, True
    if thrust < mapping.max_reverse:
        return mapping.max_reverse, True
    return thrust, False


@compiled
def command_to_thrust(mapping, command):
    """Thrust [N] for a command: clamp the command, map it, clamp the thrust."""
    thrust, _ = saturate_thrust(mapping, unclamped_thrust(mapping, clamp_command(mapping, command)))
    return thrust


@compiled
def thrust_from_buffer(mapping_buffer, command):
    """:func:`command_to_thrust` of a mapping record passed as :func:`usv_mujoco.physics.jit.buffer`."""
    return command_to_thrust(mapping_buffer.view(MAPPING_LAW)[0], command)


@compiled
def lagged_thrust(thrust, target, dt, time_constant):
    """Thrust [N] after ``dt`` [s] of the first-order lag toward ``target`` (τ = 0: at once)."""
    if time_constant > 0.0:
        return thrust + (1.0 - math.exp(-dt / time_constant)) * (target - thrust)
    return target


@compiled
def steered_thruster(thruster, angle):
    """(point, direction) 3-tuples, body axes, of a thruster at engine angle ``angle`` [rad]."""
    pos = thruster.position
    direction = thruster.direction
    if angle == 0.0:
        return (pos[0], pos[1], pos[2]), (direction[0], direction[1], direction[2])
    rz = rotation_z(angle)
    piv = thruster.pivot
    arm = rotate(rz, pos[0] - piv[0], pos[1] - piv[1], pos[2] - piv[2])
    return (piv[0] + arm[0], piv[1] + arm[1], piv[2] + arm[2]), rotate(rz, direction[0], direction[1], direction[2])


@compiled
def thrust_wrench(point, direction, thrust, com):
    """Wrench [N, N m] (6-tuple) of ``thrust`` [N] along ``direction`` at ``point``, about ``com`` (body axes)."""
    f0 = thrust * direction[0]
    f1 = thrust * direction[1]
    f2 = thrust * direction[2]
    m = cross(point[0] - com[0], point[1] - com[1], point[2] - com[2], f0, f1, f2)
    return (f0, f1, f2, m[0], m[1], m[2])


@compiled
def thrusters_step(thrusters, states, k, dt, com):
    """Advance every thruster's thrust over ``dt`` [s]; their total wrench (6-tuple), body axes about ``com``.

    ``states[k]`` (4, n) holds vessel k's clamped commands, angles [rad], thrusts [N]
    and saturation flags (rows ``S_*``); thrust and saturation are updated in place.
    """
    w0 = w1 = w2 = w3 = w4 = w5 = 0.0
    for i in range(thrusters.n_thrusters):
        th = thrusters.thrusters[i]
        target, clamped = saturate_thrust(th.mapping, unclamped_thrust(th.mapping, states[k, S_COMMAND, i]))
        if clamped:
            states[k, S_SATURATED, i] = 1.0
        thrust = lagged_thrust(states[k, S_THRUST, i], target, dt, th.time_constant)
        states[k, S_THRUST, i] = thrust
        point, direction = steered_thruster(th, states[k, S_ANGLE, i])
        w = thrust_wrench(point, direction, thrust, com)
        w0 += w[0]
        w1 += w[1]
        w2 += w[2]
        w3 += w[3]
        w4 += w[4]
        w5 += w[5]
    return (w0, w1, w2, w3, w4, w5)


# --------------------------------------------------------------- Python side
def thrust_of_command(mapping: ThrustMapping, command: float) -> float:
    """Thrust [N] a command gives (clamped, mapped, saturated): :func:`command_to_thrust` for a dataclass."""
    return float(thrust_from_buffer(_mapping_buffer(mapping), float(command)))


class ThrusterBank:
    """Commands, angles and thrust state of a vessel's thrusters (the compiled step updates the state)."""

    def __init__(self, thrusters: tuple[Thruster, ...], state: np.ndarray | None = None) -> None:
        """Args: thrusters; state: optional (4, n) array to keep commands, angles, thrust and
        saturation (0/1) in (the compiled kernel shares it and advances the thrust)."""
        self.thrusters = thrusters
        self.names = tuple(t.name for t in thrusters)
        self.index = {n: i for i, n in enumerate(self.names)}
        n = len(thrusters)
        #: (1,) :data:`THRUSTERS_LAW` record of these thrusters
        self.law = thrusters_law(thrusters)
        self._records = tuple(self.law[0].thrusters[i] for i in range(n))  # each thruster's record (a view)
        self._bounds = tuple(command_bounds(r.mapping) for r in self._records)
        self._warned: set[str] = set()  # the commands/angles whose clamping was reported
        self.state = np.zeros((4, n)) if state is None else state
        self.commands = self.state[S_COMMAND]  # clamped commands
        self.angles = self.state[S_ANGLE]  # clamped angles [rad]
        self.thrust = self.state[S_THRUST]  # actual thrust [N]
        self.saturated = self.state[S_SATURATED]  # 1.0 when the command or the thrust was clamped

    def reset(self) -> None:
        self.state[:] = 0.0

    def set_commands(self, commands: Mapping[str, float] | None, angles: Mapping[str, float] | None) -> None:
        """Store commands/angles by thruster name (unknown names → UsvError)."""
        if commands:
            for name, value in commands.items():
                i = self._lookup(name)
                if not math.isfinite(value):
                    raise UsvError(f"command for thruster {name!r} must be finite, got {value!r}")
                c = clamp(float(value), *self._bounds[i])
                self.commands[i] = c
                self.saturated[i] = 1.0 if c != value else 0.0
                if c != value:
                    lo, hi = self._bounds[i]
                    self._warn_once(f"command {name}", f"command {name}={value:g} is outside [{lo:g}, {hi:g}]; "
                                    f"clamped to {c:g}")  # fmt: skip
        if angles:
            for name, value in angles.items():
                i = self._lookup(name)
                if not math.isfinite(value):
                    raise UsvError(f"angle for thruster {name!r} must be finite, got {value!r}")
                lim = self.thrusters[i].max_angle
                self.angles[i] = clamp(float(value), -lim, lim)
                if self.angles[i] != value:
                    deg, lim_deg, got = math.degrees(value), math.degrees(lim), math.degrees(self.angles[i])
                    self._warn_once(f"angle {name}", f"angle {name}={deg:g} deg is outside ±{lim_deg:g} deg; "
                                    f"clamped to {got:g}")  # fmt: skip

    def _warn_once(self, key: str, message: str) -> None:
        """A UsvWarning the first time ``key`` (a thruster's command or angle) is clamped."""
        if key not in self._warned:
            self._warned.add(key)
            warnings.warn(message, UsvWarning, stacklevel=3)

    def _lookup(self, name: str) -> int:
        try:
            return self.index[name]
        except KeyError:
            raise UsvError(f"unknown thruster {name!r}; this vessel has: {', '.join(self.names)}") from None

    def point_and_direction(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Application point and unit direction of thruster i at its angle (body axes)."""
        p, d = steered_thruster(self._records[i], float(self.angles[i]))
        return np.array(p), np.array(d)
