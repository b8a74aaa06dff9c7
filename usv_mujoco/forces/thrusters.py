"""Thruster forces (PHYSICS.md §3).

Per thruster: the command is clamped to the mapping's range, mapped to thrust
(:mod:`usv_mujoco.thrust_curve`) and clamped to [max_reverse, max_forward];
an optional first-order lag with the thruster's time constant follows
(exact discretisation T ← T + (1 - e^(-Δt/τ))(T_cmd - T)). The engine angle δ
is clamped to ±max_angle; the propeller point swings about the steering pivot,
p(δ) = pivot + Rz(δ)(position - pivot), and the force T Rz(δ)·direction acts
there. The wrench is in body axes about the CoM: moment (p(δ) - r_g) × F.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.params import Thruster
from usv_mujoco.thrust_curve import clamp_command, unclamped_thrust


class ThrusterBank:
    """State (lagged thrust) and force of all thrusters of a vessel."""

    def __init__(self, thrusters: tuple[Thruster, ...], com_body: np.ndarray, state: np.ndarray | None = None) -> None:
        """Args: thrusters; com_body: CoM in body axes [m]; state: optional (4, n) array to keep
        commands, angles, thrust and saturation (0/1) in (the compiled kernel shares it)."""
        self.thrusters = thrusters
        self.names = tuple(t.name for t in thrusters)
        self.index = {n: i for i, n in enumerate(self.names)}
        n = len(thrusters)
        self.com = np.asarray(com_body, dtype=float)
        self.state = np.zeros((4, n)) if state is None else state
        self.commands = self.state[0]  # clamped commands
        self.angles = self.state[1]  # clamped angles [rad]
        self.thrust = self.state[2]  # actual thrust [N]
        self.saturated = self.state[3]  # 1.0 when the command or the thrust was clamped
        self._pos = [np.asarray(t.position, dtype=float) for t in thrusters]
        self._pivot = [np.asarray(t.pivot, dtype=float) for t in thrusters]
        self._dir = [np.asarray(t.direction, dtype=float) for t in thrusters]

    def reset(self) -> None:
        self.commands[:] = 0.0
        self.angles[:] = 0.0
        self.thrust[:] = 0.0
        self.saturated[:] = 0.0

    def set_commands(self, commands: Mapping[str, float] | None, angles: Mapping[str, float] | None) -> None:
        """Store commands/angles by thruster name (unknown names → UsvError)."""
        if commands:
            for name, value in commands.items():
                i = self._lookup(name)
                if not math.isfinite(value):
                    raise UsvError(f"command for thruster {name!r} must be finite, got {value!r}")
                c = clamp_command(self.thrusters[i].mapping, float(value))
                self.commands[i] = c
                self.saturated[i] = 1.0 if c != value else 0.0
        if angles:
            for name, value in angles.items():
                i = self._lookup(name)
                if not math.isfinite(value):
                    raise UsvError(f"angle for thruster {name!r} must be finite, got {value!r}")
                lim = self.thrusters[i].max_angle
                self.angles[i] = min(max(float(value), -lim), lim)

    def _lookup(self, name: str) -> int:
        try:
            return self.index[name]
        except KeyError:
            raise UsvError(f"unknown thruster {name!r}; this vessel has: {', '.join(self.names)}") from None

    def update(self, dt: float) -> None:
        """Advance thrust toward the commanded thrust over ``dt`` [s]."""
        for i, t in enumerate(self.thrusters):
            m = t.mapping
            target = unclamped_thrust(m, self.commands[i])
            if target > m.max_forward:
                target = m.max_forward
                self.saturated[i] = 1.0
            elif target < m.max_reverse:
                target = m.max_reverse
                self.saturated[i] = 1.0
            if t.time_constant > 0:
                self.thrust[i] += (1.0 - math.exp(-dt / t.time_constant)) * (target - self.thrust[i])
            else:
                self.thrust[i] = target

    def point_and_direction(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Application point and unit direction of thruster i at its angle (body axes)."""
        a = self.angles[i]
        if a == 0.0:
            return self._pos[i], self._dir[i]
        c, s = math.cos(a), math.sin(a)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return self._pivot[i] + rz @ (self._pos[i] - self._pivot[i]), rz @ self._dir[i]

    def wrench(self, out: np.ndarray | None = None) -> np.ndarray:
        """Total thrust wrench [N, N m], body axes about the CoM."""
        w = np.zeros(6) if out is None else out
        w[:] = 0.0
        for i in range(len(self.thrusters)):
            p, d = self.point_and_direction(i)
            f = self.thrust[i] * d
            w[0:3] += f
            w[3:6] += np.cross(p - self.com, f)
        return w
