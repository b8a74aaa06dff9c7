"""Preallocated run log → ``log.csv`` (columns documented in README).

Header: ``t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r`` then ``cmd_<name>,thrust_<name>``
per thruster, then ``angle_<name>,sat_<name>`` per thruster, then any extra
columns (e.g. ``speed_setpoint``). SI units; pose of base_link in world ENU
(ZYX Euler angles [rad]); velocity of the base_link origin in body FLU.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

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
        """Write atomically (temporary file + rename); ``%.10g`` numbers, byte-stable."""
        path = Path(path)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w") as fh:
                fh.write(",".join(self.columns) + "\n")
                np.savetxt(fh, self.rows, fmt="%.10g", delimiter=",")
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a log written by :meth:`Recorder.write_csv` as columns."""
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}
