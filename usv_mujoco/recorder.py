"""Preallocated run log → ``log.csv`` (columns documented in README).

Header: ``t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r`` then ``cmd_<name>,thrust_<name>``
per thruster, then ``angle_<name>,sat_<name>`` per thruster, then any extra
columns (e.g. ``speed_setpoint``). SI units; pose of base_link in world ENU
(ZYX Euler angles [rad]); velocity of the base_link origin in body FLU.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from usv_mujoco.frames import body_velocity_rows, euler_rows
from usv_mujoco.output import AtomicFile, atomic_write

#: printf format of a log's numbers (10 significant digits); ``%.17g`` writes every double exactly
LOG_FORMAT = "%.10g"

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
        atomic_write(path, lambda fh: fh.write(csv_header(self.columns) + csv_rows(self.rows)))


def csv_header(columns: tuple[str, ...]) -> bytes:
    """The header line of a log CSV."""
    return (",".join(columns) + "\n").encode()


def csv_rows(rows: np.ndarray, number_format: str = LOG_FORMAT) -> bytes:
    """Rows of a log CSV: numbers in ``number_format``, comma separated, one line each (the same bytes in any
    chunking)."""
    buf = io.BytesIO()
    np.savetxt(buf, rows, fmt=number_format, delimiter=",")
    return buf.getvalue()


class CsvStream:
    """A log CSV written while the run goes: rows are appended in whole lines as they are converted.

    The file is created through :class:`usv_mujoco.output.AtomicFile`: until
    :meth:`commit` it is a hidden temporary file beside ``path`` that always
    holds the header and complete rows (a parseable prefix, even if the
    process is killed); :meth:`commit` renames it to ``path``.
    """

    def __init__(self, path: Path, columns: tuple[str, ...], number_format: str = LOG_FORMAT) -> None:
        self.path = Path(path)
        self.number_format = number_format
        self.file = AtomicFile(self.path)
        self.rows_written = 0
        try:
            self.file.write(csv_header(columns))
        except BaseException:
            self.file.discard()
            raise

    def write(self, rows: np.ndarray) -> None:
        """Append ``rows`` (formatted in memory first, so the file only ever grows by whole lines)."""
        if len(rows):
            self.file.write(csv_rows(rows, self.number_format))
            self.rows_written += len(rows)

    def commit(self) -> Path:
        return self.file.commit()

    def discard(self) -> None:
        self.file.discard()


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a log written by :meth:`Recorder.write_csv` as columns."""
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


class StateLog:
    """Raw samples of a single-hull Simulation, converted to :func:`log_columns` in chunks.

    Appending copies time, qpos, qvel, the thruster state and extras (a few
    slice copies, no trigonometry); :meth:`convert` computes Euler angles and
    body-frame velocities for every row not yet converted at once, and
    :meth:`recorder` gives the table of all converted rows.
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
        self.table = Recorder(log_columns(self.names, self.extra_columns), max(capacity, 1))
        self.converted = 0

    @property
    def columns(self) -> tuple[str, ...]:
        return self.table.columns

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

    def convert(self) -> np.ndarray:
        """Convert the rows appended since the last call; returns them (a view of the table)."""
        a, b = self.converted, self.n
        if len(self.table.data) < b:
            grown = np.zeros((len(self.raw), self.width - 1))
            grown[:a] = self.table.data[:a]
            self.table.data = grown
        raw = self.raw[a:b]
        out = self.table.data[a:b]
        m = b - a
        quats = np.ascontiguousarray(raw[:, 4:8])
        out[:, 0] = raw[:, 0]
        out[:, 1:4] = raw[:, 1:4]
        euler = np.empty((m, 3))
        euler_rows(quats, euler)
        out[:, 4:7] = euler
        body = np.empty((m, 3))
        body_velocity_rows(quats, np.ascontiguousarray(raw[:, 8:11]), body)
        out[:, 7:10] = body
        out[:, 10:13] = raw[:, 11:14]
        k = self.k
        ts = raw[:, 14 : 14 + 4 * k].reshape(m, 4, k)  # rows: command, angle, thrust, saturated
        for i in range(k):
            out[:, 13 + 2 * i] = ts[:, 0, i]
            out[:, 14 + 2 * i] = ts[:, 2, i]
            out[:, 13 + 2 * k + 2 * i] = ts[:, 1, i]
            out[:, 14 + 2 * k + 2 * i] = ts[:, 3, i]
        out[:, 13 + 4 * k :] = raw[:, 14 + 4 * k :]
        self.converted = b
        self.table.n = b
        return out

    def to_recorder(self) -> Recorder:
        """The log table (columns of :func:`log_columns`), every row converted."""
        self.convert()
        return self.table
