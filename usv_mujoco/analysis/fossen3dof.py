"""Analytic 3-DOF (surge, sway, yaw) model of the vessel (PHYSICS.md §2). No MuJoCo import.

The planar projection of the 3D force models (damping, added mass, thrusters,
wind, current), integrated with fixed-step RK4. It serves as the reference the
MuJoCo run is compared against and as the plant of controller design
(:meth:`Fossen3DOF.linearize`).

Symbols (all SI, frames as in PHYSICS.md §1):

- η = [x, y, ψ]: pose of the *reference point* in world ENU [m, m, rad]
  (ψ counter-clockwise from world x, kept unwrapped).
- ν = [u, v, r]: velocity of the reference point in body FLU axes
  [m/s, m/s, rad/s]; ν_c = [c_x, c_y, 0]: the current in body axes;
  ν_r = ν − ν_c: velocity relative to the water.
- τ = [X, Y, N]: body-axis force [N] and yaw moment about the reference point
  [N m] of thrusters and wind.
- m: rigid mass [kg]; I_z: yaw inertia about the centre of mass (CoM)
  [kg m²]; r_g = (x_g, y_g): CoM in body axes relative to the reference point [m].
- a_u, a_v, a_r: added mass ``x_dot_u``, ``y_dot_v``, ``n_dot_r`` (positive
  magnitudes, acting at the CoM), so m_u = m + a_u, m_v = m + a_v.
- Damping coefficients are VRX's positive magnitudes: x_u = −X_u,
  x_uu = −X_|u|u, ... (Fossen's derivatives are negative).

Forms:

- ``"exact"``: the reference point is ``base_link``'s origin and r_g is the
  CoM offset. This is the exact planar projection of the 3D model (added mass
  at the CoM, damping evaluated on the origin's velocity and applied at the
  CoM, thrust at the propellers), written in Fossen's form about the origin:
  the seed's "full" model with the m x_g (and m y_g) off-diagonal terms.
- ``"simplified"`` (default, the seed's model for the WAM-V): x_g = y_g = 0,
  Y_ṙ = 0; the CoM *is* the reference point (pose and ν are the CoM's, damping
  is evaluated on the CoM velocity) and thrusters act at their positions
  relative to the CoM.

Equations (references: [F11] T. I. Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, Wiley 2011; [seed] §1.1-1.4; [Do11] K. D. Do,
Robotics and Autonomous Systems 59(6), 2011)::

    (1) η̇ = J(ψ) ν,  J = [[cψ, −sψ, 0], [sψ, cψ, 0], [0, 0, 1]]
    (2) M ν̇_r + C(ν_r) ν_r + D(ν_r) ν_r = τ                  [F11 Ch. 8; seed §1.1]
    (3) M = Tᵀ diag(m_u, m_v, I_z + a_r) T,  T = [[1, 0, −y_g], [0, 1, x_g], [0, 0, 1]]
          = [[m_u, 0, −m_u y_g], [0, m_v, m_v x_g],
             [−m_u y_g, m_v x_g, I_z + a_r + m_u y_g² + m_v x_g²]]   [F11 Ch. 3, 6; Do11]
    (4) C(ν) = [[0, 0, −p_y], [0, 0, p_x], [p_y, −p_x, 0]],  [p_x, p_y, ·] = M ν
          (skew-symmetric, C = C_RB + C_A; Kirchhoff's equations)   [F11 Ch. 3, 6]
    (5) D(ν) = Tᵀ [[x_u + x_uu|u|, 0, 0],
                   [0, y_v + y_vv|v|, y_r + y_vr|v| + y_rr|r|],
                   [0, n_v + n_vv|v| + n_rv|r|, n_r + n_rr|r|]]    [seed §1.1; Do11]
    (6) ν̇ = ν̇_r + (r c_y, −r c_x, 0)                          (current transport term)
    (7) τ_thrust = Σ_i [T_i d_i; (p_i × T_i d_i)_z]                 [seed §1.4.2]
    (8) τ_wind = [X_w, Y_w, N_w + x_g Y_w − y_g X_w]                [seed §1.4.3]

T maps ν to the CoM velocity ν_g = T ν = (u − r y_g, v + r x_g, r), and Tᵀ
maps a CoM wrench to the reference point (N_o = N_g + x_g Y − y_g X); so (2)
with (3)-(5) is, row by row, the CoM form (still water)::

    m_u u̇_g − m_v r v_g = X_g,  m_v v̇_g + m_u r u_g = Y_g,
    (I_z + a_r) ṙ + (a_v − a_u) u_g v_g = N_g,

(the Munk moment (a_u − a_v) u_g v_g on the right-hand side). In the simplified
form T = I and (3)-(5) are the seed's matrices. The kinetic energy
½ νᵀ M ν equals ½ ν_gᵀ diag(m_u, m_v, I_z + a_r) ν_g.

Current: a constant, uniform world current V_c has body components
ν_c = R(ψ)ᵀ V_c, whose body-frame derivative is ν̇_c = −ω × ν_c
= (r c_y, −r c_x, 0) (d/dt Rᵀ = −S(ω) Rᵀ). Added mass and damping act on
ν_r; the rigid-body terms satisfy M_RB ν̇ + C_RB(ν) ν = M_RB ν̇_r + C_RB(ν_r) ν_r
[F11 Ch. 8, irrotational constant current], which gives (2); the state keeps the
ground velocity ν, recovered by the transport term (6).

Thrusters: T_i = thrust_of_command(mapping_i, cmd_i), optionally through a
first-order lag Ṫ_i = (T_cmd,i − T_i)/τ_i (one extra state per thruster with
``time_constant`` > 0); engine angle δ_i clamped to ±max_angle; application
point p_i = pivot + Rz(δ_i)(position − pivot) and direction d_i = Rz(δ_i)·direction
(planar parts, relative to the reference point).

Wind (coefficients c_x, c_y, c_n from :class:`~usv_mujoco.description.params.WindCoefficients`),
V_wind the world air velocity, applied at the CoM:
``"body"`` (VRX 1): V_R = R(ψ)ᵀ V_wind, X_w = c_x V_Rx|V_Rx|, Y_w = c_y V_Ry|V_Ry|,
N_w = −2 c_n V_Rx V_Ry. ``"apparent"`` (VRX 2): w = V_wind − (world velocity
of the reference point), world force (c_x w_x|w_x|, c_y w_y|w_y|) rotated into
body axes, N_w = −2 c_n w_x w_y.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Union

import numpy as np

from usv_mujoco.analysis.fossen_kernel import (
    PLANAR_LAW,
    STOP_POLL_STEPS,
    actual_thrusts_of,
    commanded_thrusts_into,
    derivatives_of,
    integrate_rows,
    planar_thrust_force,
    rk4_of,
    wind_force_of,
)
from usv_mujoco.description.params import VesselParams
from usv_mujoco.errors import UsvError
from usv_mujoco.physics.forces.damping import damping_coefficient, damping_law
from usv_mujoco.physics.forces.thrusters import thrusters_law
from usv_mujoco.physics.forces.wind import wind_law
from usv_mujoco.physics.frames import rotate_inverse, rotation_z
from usv_mujoco.physics.jit import buffer, record

__all__ = [
    "FORMS",
    "CoupledDamping",
    "Fossen3DOF",
    "Fossen3DOFRun",
    "SampledWind",
    "wind_velocity",
]

#: Valid values of ``Fossen3DOF(form=...)``.
FORMS = ("simplified", "exact")

#: A 1-D vector of floats.
Vector = Union[Sequence[float], np.ndarray]
#: Wind input: ``None`` (calm), a constant world velocity (vx, vy[, vz]) [m/s],
#: or a callable of time [s] returning one.
WindInput = Union[None, Sequence[float], np.ndarray, Callable[[float], Any]]
#: Commands: one value per thruster, in ``params.thrusters`` order, or a name → value mapping.
CommandInput = Union[Sequence[float], np.ndarray, Mapping[str, float]]


def wind_velocity(speed: float, direction: float) -> np.ndarray:
    """World wind velocity [m/s]: ``speed`` [m/s] towards ``direction`` [rad, ENU]."""
    return np.array([speed * math.cos(direction), speed * math.sin(direction)])


class SampledWind:
    """A wind input from samples: the world wind (vx, vy[, vz]) [m/s] at ``times`` [s], linear in between and
    held beyond, read ``delay`` [s] late (``wind(t)`` is the samples' value at ``t − delay``).

    Callable with one time, as every wind input, and vectorised: :meth:`at` samples a whole run at once,
    which :meth:`Fossen3DOF.simulate` uses.
    """

    def __init__(self, times: Vector, velocities: np.ndarray, delay: float = 0.0) -> None:
        self.times = np.asarray(times, dtype=float)
        v = np.asarray(velocities, dtype=float)
        if v.ndim != 2 or v.shape[0] != len(self.times) or v.shape[1] not in (2, 3) or not len(self.times):
            raise UsvError(f"wind samples need shape ({len(self.times)}, 2 or 3) [m/s], got {v.shape}")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(self.times)) and math.isfinite(delay)):
            raise UsvError("wind samples, their times and the delay must be finite")
        self.velocities = v[:, :2]
        self.delay = float(delay)

    def at(self, times: Vector) -> np.ndarray:
        """(len(times), 2): the world wind (vx, vy) [m/s] at each time [s]."""
        tc = np.asarray(times, dtype=float) - self.delay
        return np.column_stack([np.interp(tc, self.times, self.velocities[:, i]) for i in (0, 1)])

    def __call__(self, t: float) -> np.ndarray:
        return self.at([t])[0]


@dataclass(frozen=True)
class CoupledDamping:
    """Sway-yaw coupled damping of the full model [seed §1.1, Do11] (zero for the WAM-V).

    Positive magnitudes in VRX's convention (Fossen's Y_r = −y_r, ...). With ν_r
    the reference point's velocity relative to the water, the damping force and
    moment add

        Y_d = −(y_r + y_vr |v| + y_rr |r|) r,  N_d = −(n_v + n_vv |v| + n_rv |r|) v.

    Attributes:
        y_r: [N s/rad]; y_vr: [N s²/(m rad)]; y_rr: [N s²/rad²].
        n_v: [N s]; n_vv: [N s²/m]; n_rv: [N s²/rad].
    """

    y_r: float = 0.0
    y_vr: float = 0.0
    y_rr: float = 0.0
    n_v: float = 0.0
    n_vv: float = 0.0
    n_rv: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise UsvError(f"coupled damping {f.name} must be a finite number, got {value!r}")

    @property
    def is_zero(self) -> bool:
        return all(getattr(self, f.name) == 0.0 for f in fields(self))


@dataclass(frozen=True)
class Fossen3DOFRun:
    """Record of :meth:`Fossen3DOF.simulate`: one row per sample, ``n + 1`` samples.

    Attributes:
        t: time [s], shape (n + 1,).
        x, y: reference-point position in world ENU [m]; yaw: ψ [rad] (unwrapped).
        u, v: body-axis velocity of the reference point [m/s]; r: yaw rate [rad/s].
        commands: commands applied from each sample to the next, shape (n + 1, k)
            (the last row is the command function at the final time).
        angles: engine angles after clamping [rad], shape (n + 1, k).
        thrusts: thrust of each thruster at each sample [N], shape (n + 1, k).
        thruster_names: column names of ``commands``, ``angles``, ``thrusts``.
        form: the model form that produced the run.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    commands: np.ndarray
    angles: np.ndarray
    thrusts: np.ndarray
    thruster_names: tuple[str, ...]
    form: str

    @property
    def path_length(self) -> float:
        """Length of the (x, y) polyline [m]."""
        return float(np.sum(np.hypot(np.diff(self.x), np.diff(self.y))))


@dataclass(frozen=True)
class _ThrusterGeometry:
    """A thruster's planar geometry relative to the model's reference point [m] (direction: unit, body axes)."""

    name: str
    mapping: Any
    position: tuple[float, float]
    pivot: tuple[float, float]
    direction: tuple[float, float]
    max_angle: float
    time_constant: float

    @classmethod
    def of(cls, t, shift: tuple[float, float]) -> _ThrusterGeometry:
        """The planar geometry of the description's thruster ``t``, the reference point at ``shift`` [m] from
        base_link."""
        return cls(name=t.name, mapping=t.mapping, position=(t.position[0] - shift[0], t.position[1] - shift[1]),
                   pivot=(t.pivot[0] - shift[0], t.pivot[1] - shift[1]), direction=(t.direction[0], t.direction[1]),
                   max_angle=t.max_angle, time_constant=t.time_constant)  # fmt: skip


def _check_arguments(form, mass, yaw_inertia, center_of_mass, coupled, current_speed, current_direction) -> None:
    """The checks of :class:`Fossen3DOF`'s arguments (one UsvError naming the argument)."""
    if form not in FORMS:
        raise UsvError(f"form must be one of {', '.join(FORMS)}, got {form!r}")
    for name, value in (("mass", mass), ("yaw_inertia", yaw_inertia)):
        if not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise UsvError(f"{name} must be a finite number > 0, got {value!r}")
    if len(center_of_mass) not in (2, 3) or not all(math.isfinite(c) for c in center_of_mass):
        raise UsvError(f"center_of_mass needs 2 or 3 finite coordinates, got {center_of_mass!r}")
    for name, value in (("current_speed", current_speed), ("current_direction", current_direction)):
        if not math.isfinite(value):
            raise UsvError(f"{name} must be finite, got {value!r}")
    if form == "simplified" and not coupled.is_zero:
        raise UsvError("coupled damping needs form='exact' (the simplified D(ν) is diagonal)")


def _shifted(thruster, shift: tuple[float, float]):
    """``thruster`` (a :class:`~usv_mujoco.description.params.Thruster`) with its position and pivot relative to
    the reference point (``shift``: the reference point from base_link, body axes [m])."""
    return replace(thruster, position=(thruster.position[0] - shift[0], thruster.position[1] - shift[1],
                                       thruster.position[2]),
                   pivot=(thruster.pivot[0] - shift[0], thruster.pivot[1] - shift[1], thruster.pivot[2]))  # fmt: skip


class Fossen3DOF:
    """Planar surge-sway-yaw model of a vessel, Fossen form (module docstring, eqs. (1)-(8)).

    Args:
        params: vessel parameters (damping, added mass, thrusters, wind coefficients).
        mass: rigid-body mass m [kg] (read from MuJoCo by the caller).
        yaw_inertia: I_z about the CoM [kg m²].
        center_of_mass: CoM in body FLU relative to ``base_link`` [m], (x_g, y_g)
            or (x_g, y_g, z_g) (z ignored). Used by the exact form for the
            coupling and by both forms for the thrusters' moment arms.
        form: ``"simplified"`` (default) or ``"exact"``, see the module docstring.
        coupled_damping: sway-yaw coupling terms (exact form only).
        wind: ``None``, a constant world wind velocity [m/s], or ``wind(t)``
            returning one (e.g. from :func:`wind_velocity` or a gust process).
        current_speed: speed of the uniform world current [m/s].
        current_direction: direction the water moves towards [rad, ENU].
        thrust_lag: integrate each thruster's first-order lag (its
            ``time_constant`` > 0) as extra states; False makes every thrust
            instantaneous.
    """

    def __init__(
        self,
        params: VesselParams,
        mass: float,
        yaw_inertia: float,
        center_of_mass: Sequence[float] = (0.0, 0.0),
        *,
        form: str = "simplified",
        coupled_damping: CoupledDamping | None = None,
        wind: WindInput = None,
        current_speed: float = 0.0,
        current_direction: float = 0.0,
        thrust_lag: bool = True,
    ) -> None:
        coupled = coupled_damping if coupled_damping is not None else CoupledDamping()
        _check_arguments(form, mass, yaw_inertia, center_of_mass, coupled, current_speed, current_direction)

        self.params = params
        self.form = form
        self.mass = float(mass)
        self.yaw_inertia = float(yaw_inertia)
        self.center_of_mass = (float(center_of_mass[0]), float(center_of_mass[1]))
        self.coupled_damping = coupled
        self.current_velocity = (
            current_speed * math.cos(current_direction),
            current_speed * math.sin(current_direction),
        )

        # CoM relative to the model's reference point, and the offset of thruster
        # coordinates (given relative to base_link) from that point.
        x_cg, y_cg = self.center_of_mass
        if form == "exact":
            self._xg, self._yg = x_cg, y_cg
            shift = (0.0, 0.0)
        else:
            self._xg, self._yg = 0.0, 0.0
            shift = (x_cg, y_cg)
        self._thrusters = tuple(_ThrusterGeometry.of(t, shift) for t in params.thrusters)
        self._lagged = tuple(i for i, t in enumerate(self._thrusters) if thrust_lag and t.time_constant > 0)
        # the 3-D thruster and wind laws, with thruster coordinates relative to the reference point
        thruster_record = thrusters_law(tuple(_shifted(t, shift) for t in params.thrusters))
        wind_record = wind_law(params.wind)
        self._thruster_law = buffer(thruster_record)

        if wind is None:
            self._wind_fn: Callable[[float], Any] | None = None
        elif callable(wind):
            self._wind_fn = wind
        else:
            const = self._as_wind(wind)
            self._wind_fn = lambda _t: const

        h = params.hydrodynamics
        self._hydro = h
        self._m_u = self.mass + h.x_dot_u
        self._m_v = self.mass + h.y_dot_v
        self._i_r = self.yaw_inertia + h.n_dot_r
        self._M = self.M()
        self._M_inv = np.linalg.inv(self._M)
        #: the compiled model's :data:`PLANAR_LAW` record, as :func:`usv_mujoco.physics.jit.buffer`
        self._law = buffer(self._planar_law(thruster_record, wind_record))
        self._scratch = np.empty((5, self.state_size))  # RK4's work rows
        self._calm = np.zeros((3, 2))  # the winds of a step without a wind input
        self._no_angles = np.zeros(len(self._thrusters))

        self._time = 0.0
        self._state = np.zeros(self.state_size)
        self._spare = np.empty(self.state_size)  # step()'s next state, swapped with _state

    def _planar_law(self, thruster_record: np.ndarray, wind_record: np.ndarray) -> np.ndarray:
        """The (1,) :data:`PLANAR_LAW` record of this model (masses, M⁻¹, damping, current, lags, 3-D laws)."""
        law = record(PLANAR_LAW)
        raw = law.view(np.ndarray)[0]
        h, k = self._hydro, self.coupled_damping
        raw["m_u"], raw["m_v"], raw["xg"], raw["yg"] = self._m_u, self._m_v, self._xg, self._yg
        raw["m_inv"] = self._M_inv
        raw["damping"] = damping_law(h).view(np.ndarray)[0]
        for name in ("y_r", "y_vr", "y_rr", "n_v", "n_vv", "n_rv"):
            raw[name] = getattr(k, name)
        raw["current"] = self.current_velocity
        raw["windy"] = 0 if self._wind_fn is None else 1
        raw["lag_slot"] = -1
        for slot, i in enumerate(self._lagged):
            raw["lag_slot"][i] = slot
            raw["time_constant"][i] = self._thrusters[i].time_constant
        raw["thrusters"] = thruster_record.view(np.ndarray)[0]
        raw["wind"] = wind_record.view(np.ndarray)[0]
        return law

    # ------------------------------------------------------------------ layout
    @property
    def thruster_names(self) -> tuple[str, ...]:
        return tuple(t.name for t in self._thrusters)

    @property
    def lagged_thrusters(self) -> tuple[str, ...]:
        """Thrusters whose lag is a state, in the order of ``state[6:]``."""
        return tuple(self._thrusters[i].name for i in self._lagged)

    @property
    def state_size(self) -> int:
        """6 + one thrust state [N] per lagged thruster."""
        return 6 + len(self._lagged)

    @property
    def state(self) -> np.ndarray:
        """Copy of the state [x, y, ψ, u, v, r, lagged thrusts...]."""
        return self._state.copy()

    @property
    def time(self) -> float:
        """Model time [s]."""
        return self._time

    def reset(
        self,
        pose: Sequence[float] = (0.0, 0.0, 0.0),
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        thrusts: Sequence[float] | None = None,
        time: float = 0.0,
    ) -> None:
        """Set the state.

        Args:
            pose: (x [m], y [m], ψ [rad]) of the reference point in world ENU.
            velocity: (u [m/s], v [m/s], r [rad/s]) in body axes (ground-fixed, not relative).
            thrusts: initial thrust [N] of the lagged thrusters (default 0).
            time: model time [s].
        """
        state = np.zeros(self.state_size)
        state[0:3] = pose
        state[3:6] = velocity
        if thrusts is not None:
            if len(thrusts) != len(self._lagged):
                raise UsvError(
                    f"thrusts needs {len(self._lagged)} values (lagged thrusters "
                    f"{list(self.lagged_thrusters)}), got {len(thrusts)}"
                )
            state[6:] = thrusts
        self._state = state
        self._time = float(time)

    # ---------------------------------------------------------------- matrices
    def M(self) -> np.ndarray:
        """System inertia matrix M = M_RB + M_A about the reference point, eq. (3)."""
        xg, yg = self._xg, self._yg
        mu, mv = self._m_u, self._m_v
        return (
            np.array(
                [
                    [mu, 0.0, -mu * yg],
                    [0.0, mv, mv * xg],
                    [-mu * yg, mv * xg, self._i_r + mu * yg * yg + mv * xg * xg],
                ]
            )
            + 0.0
        )  # no negative zeros in exported matrices

    @property
    def M_inverse(self) -> np.ndarray:
        """M⁻¹ (the array the compiled model holds; do not modify)."""
        return self._M_inv

    def C(self, nu: Vector) -> np.ndarray:
        """Coriolis-centripetal matrix C(ν) = C_RB(ν) + C_A(ν), eq. (4); skew-symmetric.

        Args:
            nu: (u, v, r) of the reference point relative to the water.
        """
        p = self._M @ np.asarray(nu, dtype=float)
        return np.array([[0.0, 0.0, -p[1]], [0.0, 0.0, p[0]], [p[1], -p[0], 0.0]]) + 0.0

    def D(self, nu: Vector) -> np.ndarray:
        """Damping matrix D(ν), eq. (5): damping force −D(ν) ν about the reference point.

        Args:
            nu: (u, v, r) of the reference point relative to the water.
        """
        return self.transfer() @ self._damping_at_com(nu)

    def transfer(self) -> np.ndarray:
        """Tᵀ of eq. (3): a wrench at the CoM → the same wrench about the reference point."""
        return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-self._yg, self._xg, 1.0]])

    def _damping_at_com(self, nu: Vector) -> np.ndarray:
        """D(ν) at the CoM: the damping law's coefficients on the diagonal
        (:func:`~usv_mujoco.physics.forces.damping.damping_coefficient`), the sway-yaw coupling off it."""
        u, v, r = (float(c) for c in nu)
        h, k = self._hydro, self.coupled_damping
        return np.array(
            [
                [damping_coefficient(h.x_u, h.x_uu, u), 0.0, 0.0],
                [0.0, damping_coefficient(h.y_v, h.y_vv, v), k.y_r + k.y_vr * abs(v) + k.y_rr * abs(r)],
                [0.0, k.n_v + k.n_vv * abs(v) + k.n_rv * abs(r), damping_coefficient(h.n_r, h.n_rr, r)],
            ]
        )

    # ------------------------------------------------------------------ forces
    def _as_commands(self, commands: CommandInput, what: str = "command") -> list[float]:
        """One finite value per thruster, in order, of a mapping by name or a sequence (``what``: the
        values' name in the errors, as :meth:`~usv_mujoco.physics.forces.thrusters.ThrusterBank.set_commands`)."""
        if isinstance(commands, np.ndarray) and commands.shape == (len(self._thrusters),):
            values = commands.tolist()  # the fast path of a step: the right shape already
            if all(math.isfinite(c) for c in values):
                return values
        names = self.thruster_names
        if isinstance(commands, Mapping):
            unknown = sorted(set(commands) - set(names))
            if unknown:
                raise UsvError(f"unknown thrusters {unknown}; valid: {', '.join(names)}")
            values = [float(commands.get(n, 0.0)) for n in names]
        else:
            values = [float(c) for c in np.ravel(np.asarray(commands, dtype=float))]
            if len(values) != len(names):
                raise UsvError(f"expected {len(names)} values (thrusters {', '.join(names)}), got {len(values)}")
        for name, value in zip(names, values):
            if not math.isfinite(value):
                raise UsvError(f"{what} for thruster {name!r} must be finite, got {value!r}")
        return values

    def _as_angles(self, angles: CommandInput | None) -> list[float]:
        if angles is None:
            return [0.0] * len(self._thrusters)
        raw = self._as_commands(angles, "angle")
        return [
            t.max_angle if a > t.max_angle else -t.max_angle if a < -t.max_angle else a
            for t, a in zip(self._thrusters, raw)
        ]

    @staticmethod
    def _as_wind(value: Any) -> tuple[float, float]:
        w = np.ravel(np.asarray(value, dtype=float))
        if w.shape[0] not in (2, 3) or not np.all(np.isfinite(w)):
            raise UsvError(f"wind velocity needs 2 or 3 finite components [m/s], got {value!r}")
        return (float(w[0]), float(w[1]))

    def commanded_thrusts(self, commands: CommandInput) -> np.ndarray:
        """Thrust [N] each command asks for (the lag's target): the 3-D thruster law's curve."""
        out = np.empty(len(self._thrusters))
        commanded_thrusts_into(self._thruster_law, np.asarray(self._as_commands(commands), dtype=float), out)
        return out

    def thrusts(self, state: np.ndarray, commands: CommandInput) -> np.ndarray:
        """Actual thrust [N] of each thruster: the lag state if lagged, else the commanded one."""
        out = np.empty(len(self._thrusters))
        actual_thrusts_of(self._law, self._as_state(state), np.asarray(self._as_commands(commands), float), out)
        return out

    def thrust_force(self, thrusts: Vector, angles: CommandInput | None = None) -> np.ndarray:
        """τ_thrust = [X, Y, N] about the reference point, eq. (7).

        Args:
            thrusts: thrust of each thruster [N].
            angles: engine angles [rad] (clamped to ±max_angle); None = 0.
        """
        delta = np.asarray(self._as_angles(angles), dtype=float)
        return np.array(planar_thrust_force(self._thruster_law, np.asarray(thrusts, dtype=float), delta))

    def wind_force(self, t: float, state: Vector) -> np.ndarray:
        """τ_wind = [X_w, Y_w, N] about the reference point, eq. (8) [N, N, N m]."""
        wx, wy = self._wind_at(t)
        return np.array(wind_force_of(self._law, wx, wy, float(state[2]), float(state[3]), float(state[4])))

    def _wind_at(self, t: float) -> tuple[float, float]:
        """World wind (wx, wy) [m/s] at ``t`` [s]; (0, 0) without a wind input."""
        return (0.0, 0.0) if self._wind_fn is None else self._as_wind(self._wind_fn(t))

    def _winds(self, t0: float, dt: float, n: int) -> np.ndarray:
        """(2n + 1, 2): the world wind [m/s] every half step from ``t0`` over n steps of ``dt`` (RK4's stages)."""
        times = t0 + 0.5 * dt * np.arange(2 * n + 1)
        if self._wind_fn is None:
            return np.zeros((len(times), 2))
        sampled = getattr(self._wind_fn, "at", None)
        if sampled is not None:  # a SampledWind: one vectorised interpolation
            out = np.asarray(sampled(times), dtype=float)
            if out.shape != (len(times), 2) or not np.all(np.isfinite(out)):
                raise UsvError(f"wind samples need shape ({len(times)}, 2) and finite values [m/s]")
            return out
        return np.array([self._wind_at(float(t)) for t in times]).reshape(len(times), 2)

    def generalized_force(
        self,
        t: float,
        state: np.ndarray,
        commands: CommandInput,
        angles: CommandInput | None = None,
    ) -> np.ndarray:
        """τ = τ_thrust + τ_wind about the reference point, body axes [N, N, N m]."""
        return self.thrust_force(self.thrusts(state, commands), angles) + self.wind_force(t, state)

    def current_in_body(self, yaw: float) -> tuple[float, float]:
        """(c_x, c_y): the world current in body axes at heading ``yaw`` [m/s]."""
        vx, vy = self.current_velocity
        cx, cy, _ = rotate_inverse(rotation_z(float(yaw)), vx, vy, 0.0)
        return (cx, cy)

    # -------------------------------------------------------------- dynamics
    def _as_state(self, state: Vector) -> np.ndarray:
        values = np.asarray(state, dtype=float)
        if values.shape != (self.state_size,):
            raise UsvError(f"state needs {self.state_size} entries, got {len(values)}")
        return values

    def derivatives(
        self,
        t: float,
        state: np.ndarray,
        commands: CommandInput,
        angles: CommandInput | None = None,
    ) -> np.ndarray:
        """Time derivative of the state, eqs. (1)-(8) (the compiled :func:`derivatives_into`).

        Args:
            t: time [s] (wind callables are evaluated at it).
            state: [x, y, ψ, u, v, r, lagged thrusts...], see :attr:`state_size`.
            commands: one command per thruster (``params.thrusters`` order) or by name.
            angles: engine angles [rad], same layout; None = 0.

        Returns:
            [ẋ, ẏ, ψ̇, u̇, v̇, ṙ, Ṫ...].
        """
        values = self._as_state(state)
        wx, wy = self._wind_at(t)
        out = np.empty(self.state_size)
        derivatives_of(self._law, wx, wy, values, np.asarray(self._as_commands(commands), float),
                       np.asarray(self._as_angles(angles), float), out)  # fmt: skip
        return out

    def step(self, dt: float, commands: CommandInput, angles: CommandInput | None = None) -> np.ndarray:
        """Advance by one fixed RK4 step of ``dt`` [s], inputs held; returns the new state."""
        if not dt > 0 or not math.isfinite(dt):
            raise UsvError(f"dt must be a finite number > 0, got {dt!r}")
        t = self._time
        winds = self._calm if self._wind_fn is None else self._winds(t, dt, 1)
        cmd = commands
        # (math.isfinite over the listed values: a tenth of np.isfinite(...).all()'s time on a few thrusters)
        if not (isinstance(cmd, np.ndarray) and cmd.dtype == np.float64 and cmd.shape == self._no_angles.shape
                and all(map(math.isfinite, cmd.tolist()))):  # fmt: skip
            cmd = np.asarray(self._as_commands(commands), float)  # the checks and their messages
        ang = self._no_angles if angles is None else np.asarray(self._as_angles(angles), float)
        new = self._spare
        if not rk4_of(self._law, self._state, dt, cmd, ang, winds, self._scratch, new):
            raise UsvError(f"3-DOF state became non-finite at t = {t + dt:.6g} s (time step {dt} s too large?)")
        self._spare, self._state = self._state, new
        self._time += dt
        return new.copy()

    def _rows(self, value: Any, n: int, angles: bool) -> np.ndarray | None:
        """(n + 1, k) inputs of a run from a per-sample array ((n + 1, k) or (n, k): the last row held) or a
        constant; None for a callable. Angles are clamped to each thruster's ±max_angle."""
        k = len(self._thrusters)
        if callable(value):
            return None
        if isinstance(value, np.ndarray) and value.ndim == 2:
            what = "angles" if angles else "commands"
            if value.shape[1] != k or value.shape[0] not in (n, n + 1):
                raise UsvError(f"{what} per sample need shape ({n + 1}, {k}) or ({n}, {k}), got {value.shape}")
            rows = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(rows)):
                raise UsvError(f"{what} per sample must be finite")
            rows = np.vstack([rows, rows[-1:]]) if rows.shape[0] == n else rows.copy()
            if angles:
                limit = np.array([t.max_angle for t in self._thrusters])
                rows = np.clip(rows, -limit, limit)
            return rows
        row = self._as_angles(value) if angles else self._as_commands(value)
        return np.tile(np.asarray(row, dtype=float), (n + 1, 1))

    def _integrate(self, dt, commands, angles, winds, states, thrusts, start: int, stop: int) -> None:
        """Rows ``start`` … ``stop − 1`` of a run (:func:`integrate_rows`); raises at a non-finite state."""
        bad = integrate_rows(self._law, dt, commands, angles, winds, states, thrusts, start, stop, self._scratch)
        if bad >= 0:
            t = self._time + bad * dt
            raise UsvError(f"3-DOF state became non-finite at t = {t + dt:.6g} s (time step {dt} s too large?)")

    def simulate(
        self,
        duration: float,
        dt: float,
        command_fn: Callable[[float, np.ndarray], CommandInput] | CommandInput | np.ndarray,
        angle_fn: Callable[[float, np.ndarray], CommandInput] | CommandInput | np.ndarray | None = None,
        should_stop: Callable[[], bool] | None = None,
    ) -> Fossen3DOFRun:
        """Run from the current state for ``duration`` [s] with RK4 steps of ``dt`` [s].

        Args:
            duration: length of the run [s]; rounded to a whole number of steps.
            dt: time step [s].
            command_fn: ``command_fn(t, state)`` → commands, constant commands, or one row per sample
                (an (n + 1, k) or (n, k) array, thrusters in ``params.thrusters`` order; with n rows the
                last is held at the final sample).
            angle_fn: ``angle_fn(t, state)`` → engine angles [rad], a constant, rows like ``command_fn``'s,
                or None (0).
            should_stop: polled between steps (every step with a callable input, every
                :data:`STOP_POLL_STEPS` otherwise); when it returns True the run ends there (a stop request).

        Returns:
            The record, samples at ``t0 + k dt``, k = 0..n (fewer when stopped); the model is left at the end.
            Without a callable input the whole run is compiled code; a callable is called once per step.
        """
        if not dt > 0 or not math.isfinite(dt):
            raise UsvError(f"dt must be a finite number > 0, got {dt!r}")
        if not duration > 0 or not math.isfinite(duration):
            raise UsvError(f"duration must be a finite number > 0, got {duration!r}")
        n = max(1, int(round(duration / dt)))
        t0 = self._time
        times = t0 + dt * np.arange(n + 1)
        states = np.empty((n + 1, self.state_size))
        states[0] = self._state
        thr = np.empty((n + 1, len(self._thrusters)))
        winds = self._winds(t0, dt, n)
        cmds = self._rows(command_fn, n, angles=False)
        angs = self._rows(angle_fn, n, angles=True)
        feedback = cmds is None or angs is None
        if cmds is None:
            cmds = np.empty_like(thr)
        if angs is None:
            angs = np.empty_like(thr)
        last = n
        chunk = 1 if feedback else STOP_POLL_STEPS
        for start in range(0, n + 1, chunk):
            if start > 0 and should_stop is not None and should_stop():
                last = start - 1
                break
            if feedback:
                t, state = float(times[start]), states[start]
                if callable(command_fn):
                    cmds[start] = self._as_commands(command_fn(t, state))
                if callable(angle_fn):
                    angs[start] = self._as_angles(angle_fn(t, state))
            self._integrate(dt, cmds, angs, winds, states, thr, start, min(start + chunk, n + 1))
        m = last + 1  # samples recorded
        self._state = states[last].copy()
        self._time = float(times[last])
        return Fossen3DOFRun(
            t=times[:m],
            x=states[:m, 0].copy(),
            y=states[:m, 1].copy(),
            yaw=states[:m, 2].copy(),
            u=states[:m, 3].copy(),
            v=states[:m, 4].copy(),
            r=states[:m, 5].copy(),
            commands=cmds[:m],
            angles=angs[:m],
            thrusts=thr[:m],
            thruster_names=self.thruster_names,
            form=self.form,
        )

    # ------------------------------------------------------------ analysis
    def allocation_matrix(self) -> np.ndarray:
        """3 × k map from thrusts [N] at engine angle 0 to τ = [X, Y, N] about the reference."""
        k = len(self._thrusters)
        return np.column_stack([self.thrust_force(np.eye(k)[i]) for i in range(k)]) if k else np.zeros((3, 0))

    def linearize(self, surge_speed: float) -> dict[str, Any]:
        """The velocity dynamics linearised about straight motion at ``surge_speed`` U [m/s]: M, C, D, A, B ...
        as JSON-ready lists (:func:`usv_mujoco.analysis.fossen_linear.linearize`)."""
        from usv_mujoco.analysis.fossen_linear import linearize

        return linearize(self, surge_speed)

    def steady_surge_speed(self, total_thrust: float) -> float:
        """Steady straight-line surge speed [m/s] for a total surge force [N].

        Solves (x_u + x_uu |u|) u = X: u = (−x_u + √(x_u² + 4 x_uu |X|)) / (2 x_uu),
        with the sign of X (the damping is odd in u), and u = X / x_u when x_uu = 0.
        """
        h = self._hydro
        force = float(total_thrust)
        if not math.isfinite(force):
            raise UsvError(f"total_thrust must be finite, got {total_thrust!r}")
        if force == 0.0:
            return 0.0
        mag = abs(force)
        if h.x_uu > 0:
            speed = (-h.x_u + math.sqrt(h.x_u * h.x_u + 4.0 * h.x_uu * mag)) / (2.0 * h.x_uu)
        elif h.x_u > 0:
            speed = mag / h.x_u
        else:
            raise UsvError("no steady surge speed: surge damping x_u and x_uu are both 0")
        return math.copysign(speed, force)
