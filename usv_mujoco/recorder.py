"""Preallocated run log → ``log.csv`` (columns documented in README).

Header: ``t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r`` then ``cmd_<name>,thrust_<name>``
per thruster, then ``angle_<name>,sat_<name>`` per thruster, then any extra
columns (e.g. ``speed_setpoint``). SI units; pose of base_link in world ENU
(ZYX Euler angles [rad]); velocity of the base_link origin in body FLU.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from usv_mujoco.frames import body_velocity_rows, euler_rows
from usv_mujoco.output import atomic_write

STATE_COLUMNS = ("t", "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")


def log_columns(thruster_names: tuple[str, ...], extra: tuple[str, ...] = ()) -> tuple[str, ...]:
    cols = list(STATE_COLUMNS)
    for n in thruster_names:
        cols += [f"cmd_{n}", f"thrust_{n}"]
    for n in thruster_names:
        cols += [f"angle_{n}", f"sat_{n}"]
    return tuple(cols) + tuple(extra)


class Recorder:
    """Fixed-capacity table of float rows (no growth inside the loop)."""

    def __init__(self, columns: tuple[str, ...], capacity: int) -> None:
        self.columns = columns
        self.index = {c: i for i, c in enumerate(columns)}
        self.data = np.zeros((max(capacity, 1), len(columns)))
        self.n = 0

    def append(self, row: np.ndarray) -> None:
        if self.n == len(self.data):  # rare: grow geometrically
            self.data = np.concatenate([self.data, np.zeros_like(self.data)])
        self.data[self.n] = row
        self.n += 1

    def column(self, name: str) -> np.ndarray:
        return self.data[: self.n, self.index[name]]

    @property
    def rows(self) -> np.ndarray:
        return self.data[: self.n]

    def write_csv(self, path: Path) -> None:
        """Write through the one output writer (atomic, never through a symlink); ``%.10g`` numbers, byte-stable."""

        def write(fh) -> None:
            fh.write((",".join(self.columns) + "\n").encode())
            np.savetxt(fh, self.rows, fmt="%.10g", delimiter=",")

        atomic_write(path, write)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a log written by :meth:`Recorder.write_csv` as columns."""
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


class StateLog:
    """Raw samples of a single-hull Simulation, converted to :func:`log_columns` in bulk.

    Appending copies time, qpos, qvel, the thruster state and extras (a few
    slice copies, no trigonometry); :meth:`to_recorder` computes Euler angles
    and body-frame velocities for all rows at once.
    """

    def __init__(self, sim, extra_columns: tuple[str, ...] = (), capacity: int = 1024) -> None:
        self.names = sim.thrusters.names
        self.extra_columns = tuple(extra_columns)
        self.k = len(self.names)
        self.qa = sim.qpos_address
        self.va = sim.qvel_address
        self.width = 14 + 4 * self.k + len(self.extra_columns)
        self.raw = np.zeros((max(capacity, 1), self.width))
        self.n = 0

    def append(self, sim, extra: tuple[float, ...] = ()) -> None:
        if self.n == len(self.raw):
            self.raw = np.concatenate([self.raw, np.zeros_like(self.raw)])
        r = self.raw[self.n]
        r[0] = sim.data.time
        r[1:8] = sim.data.qpos[self.qa : self.qa + 7]
        r[8:14] = sim.data.qvel[self.va : self.va + 6]
        r[14 : 14 + 4 * self.k] = sim.thrusters.state.ravel()
        if extra:
            r[14 + 4 * self.k :] = extra
        self.n += 1

    def to_recorder(self) -> Recorder:
        """The log table (columns of :func:`log_columns`)."""
        raw = self.raw[: self.n]
        cols = log_columns(self.names, self.extra_columns)
        rec = Recorder(cols, self.n)
        out = rec.data[: self.n]
        quats = np.ascontiguousarray(raw[:, 4:8])
        out[:, 0] = raw[:, 0]
        out[:, 1:4] = raw[:, 1:4]
        euler = np.empty((self.n, 3))
        euler_rows(quats, euler)
        out[:, 4:7] = euler
        body = np.empty((self.n, 3))
        body_velocity_rows(quats, np.ascontiguousarray(raw[:, 8:11]), body)
        out[:, 7:10] = body
        out[:, 10:13] = raw[:, 11:14]
        k = self.k
        ts = raw[:, 14 : 14 + 4 * k].reshape(self.n, 4, k)  # rows: command, angle, thrust, saturated
        for i in range(k):
            out[:, 13 + 2 * i] = ts[:, 0, i]
            out[:, 14 + 2 * i] = ts[:, 2, i]
            out[:, 13 + 2 * k + 2 * i] = ts[:, 1, i]
            out[:, 14 + 2 * k + 2 * i] = ts[:, 3, i]
        out[:, 13 + 4 * k :] = raw[:, 14 + 4 * k :]
        rec.n = self.n
        return rec
