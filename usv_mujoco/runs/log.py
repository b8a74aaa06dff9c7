"""Preallocated run log → ``log.csv`` (columns documented in README).

Header: ``t,x,y,z,roll,pitch,yaw,u,v,w,p,q,r`` then ``cmd_<name>,thrust_<name>``
per thruster, then ``angle_<name>,sat_<name>`` per thruster, then any extra
columns (e.g. ``speed_setpoint``). SI units; pose of base_link in world ENU
(ZYX Euler angles [rad]); velocity of the base_link origin in body FLU.
"""

from __future__ import annotations

import io
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from usv_mujoco.errors import UsvError
from usv_mujoco.io.limits import MAX_LOG_BYTES, read_limited
from usv_mujoco.io.output import AtomicFile, atomic_write

# The physics a StateLog samples through (numba, the compiled frames) is imported by its methods: a log's table,
# its CSV and its streaming (a Recorder, csv_rows) load without it, as the plot helper reads them.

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
    """A table of float rows, preallocated for the rows a run will log (it doubles in the rare case it is
    full); ``column(name)`` and ``rows`` are views of the rows so far."""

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


#: rows formatted by one %-operation (a block's format string repeats the line's)
CSV_BLOCK = 64


def call_each(parts: Sequence[tuple[Callable, tuple]]) -> list:
    """``[function(*args) for function, args in parts]``: several pieces of work in one call of the plot
    helper (:class:`LogWriter`)."""
    return [function(*args) for function, args in parts]


def csv_rows(rows: np.ndarray, number_format: str = LOG_FORMAT) -> bytes:
    """Rows of a log CSV: numbers in ``number_format``, comma separated, one line each (the same bytes in any
    chunking, and as ``numpy.savetxt(..., fmt=number_format, delimiter=",")``: each number through the
    same %-format, :data:`CSV_BLOCK` lines per operation)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n, width = rows.shape
    if n == 0 or width == 0:
        return b"\n" * n
    line = ",".join([number_format] * width) + "\n"
    whole = n // CSV_BLOCK * CSV_BLOCK
    block, values = line * CSV_BLOCK, rows[:whole].ravel().tolist()
    step = width * CSV_BLOCK
    parts = [block % tuple(values[i : i + step]) for i in range(0, len(values), step)]
    parts += [line % tuple(r) for r in rows[whole:].tolist()]
    return "".join(parts).encode()


class CsvStream:
    """A log CSV written while the run goes: rows are appended in whole lines as they are converted.

    The file is created through :class:`usv_mujoco.io.output.AtomicFile`: until
    :meth:`commit` it is a hidden temporary file beside ``path`` that always
    holds the header and complete rows (a parseable prefix, even if the
    process is killed); :meth:`commit` renames it to ``path``.
    """

    def __init__(self, path: os.PathLike | str, columns: tuple[str, ...], number_format: str = LOG_FORMAT) -> None:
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
            self.write_formatted(csv_rows(rows, self.number_format), len(rows))

    def write_formatted(self, text: bytes, n_rows: int) -> None:
        """Append ``n_rows`` rows already formatted (:func:`csv_rows` in this stream's format), whole lines."""
        if n_rows:
            self.file.write(text)
            self.rows_written += n_rows

    def commit(self) -> Path:
        return self.file.commit()

    def discard(self) -> None:
        self.file.discard()


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a log written by :meth:`Recorder.write_csv` as columns (a header alone: columns of no rows; a
    UTF-8 byte-order mark, as spreadsheet programs write, is skipped).

    Raises:
        UsvError: the file is larger than :data:`~usv_mujoco.io.limits.MAX_LOG_BYTES`.
        ValueError: a cell is not a number, or a row has another number of cells than the header.
        OSError: it cannot be read.
    """
    text = read_limited(path, MAX_LOG_BYTES, "log").decode("utf-8-sig")
    lines = text.splitlines()
    header = [name.strip() for name in lines[0].split(",")] if lines else []
    if not header or header == [""]:
        raise ValueError("no header line")
    data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2) if len(lines) > 1 else None
    if data is None or data.size == 0:
        return {name: np.zeros(0) for name in header}
    if data.shape[1] != len(header):
        raise ValueError(f"{data.shape[1]} values per row under a header of {len(header)} columns")
    return {name: data[:, i] for i, name in enumerate(header)}


@dataclass(frozen=True)
class Samples:
    """Raw log samples (rows of :func:`usv_mujoco.physics.sample.write_sample`), as the columns computed from them read
    them.

    Attributes:
        t: (m,) time [s].
        position: (m, 3) base_link's position, world ENU [m].
        wind: (m, 3) world wind velocity of the step before the sample (the mean before the first) [m/s].
        probes: the (m, size) contents of each probe of the :class:`LogExtras` at every sample.
    """

    t: np.ndarray
    position: np.ndarray
    wind: np.ndarray
    probes: tuple[np.ndarray, ...]


@dataclass(frozen=True)
class LogExtras:
    """Columns a log adds after the thruster columns, computed from the raw samples a chunk at a time.

    The compiled loops record raw samples (the state, the thrusters, the wind, and the contents of the
    ``probes`` arrays at that moment); ``values`` turns a block of them into the columns, vectorized, so the
    same definition serves the compiled closed loop and the step-by-step loop.

    Attributes:
        columns: the column names.
        values: ``f(samples: Samples) -> sequence of (m,) arrays``, one per column (``samples.probes`` are this
            object's probes).
        probes: at most two 1-D float arrays updated in place by what they watch (an autopilot's state...).
    """

    columns: tuple[str, ...] = ()
    values: Callable[[Samples], Sequence[np.ndarray]] | None = None
    probes: tuple[np.ndarray, ...] = ()

    def __post_init__(self) -> None:
        if len(self.probes) > 2:
            raise ValueError(f"a log samples at most two probe arrays, got {len(self.probes)}")
        if self.columns and self.values is None:
            raise ValueError(f"log columns {', '.join(self.columns)} have no values function")

    @classmethod
    def of_probe(cls, columns: tuple[str, ...], probe: np.ndarray) -> LogExtras:
        """The ``columns`` sampled straight from the values of one ``probe`` array (a task's columns), in order."""
        return cls(columns, lambda samples: list(samples.probes[0].T), (probe,))

    def joined(self, other: LogExtras) -> LogExtras:
        """These columns then ``other``'s (each computed from its own probes)."""
        if not other.columns:
            return self
        if not self.columns:
            return other
        split = len(self.probes)

        def values(samples: Samples) -> list[np.ndarray]:
            mine = replace(samples, probes=samples.probes[:split])
            theirs = replace(samples, probes=samples.probes[split:])
            return [*self.values(mine), *other.values(theirs)]  # type: ignore[misc]

        return LogExtras(self.columns + other.columns, values, self.probes + other.probes)


class StateLog:
    """Raw samples of a single-hull Simulation, converted to :func:`log_columns` in chunks.

    A sample (:func:`usv_mujoco.physics.sample.write_sample`, appended by :meth:`append` or written straight into
    :meth:`reserve`'s rows by a compiled loop) copies the time, qpos, qvel, the thruster state, the wind and
    the extras' probes (slice copies, no trigonometry); :meth:`convert` computes Euler angles, body-frame
    velocities and the extra columns of every row not yet converted at once, and :meth:`to_recorder` gives
    the table of all converted rows.
    """

    def __init__(self, sim, extras: LogExtras | None = None, capacity: int = 1024) -> None:
        from usv_mujoco.physics.sample import NO_PROBE, SAMPLE_STATE, sample_width

        self.names = sim.thrusters.names
        self.extras = extras or LogExtras()
        self.extra_columns = self.extras.columns
        self.k = len(self.names)
        self.qa = sim.qpos_address
        self.va = sim.qvel_address
        sizes = [len(p) for p in self.extras.probes]
        #: the two probe arrays a sample copies (empty where there is none)
        self.probes = (*self.extras.probes, NO_PROBE, NO_PROBE)[:2]
        self.width = sample_width(self.k, sizes)
        self._probe_columns = np.cumsum([SAMPLE_STATE + 4 * self.k + 3, *sizes])
        self.raw = np.zeros((max(capacity, 1), self.width))
        self.n = 0
        self.table = Recorder(log_columns(self.names, self.extra_columns), max(capacity, 1))
        self.converted = 0

    @property
    def columns(self) -> tuple[str, ...]:
        return self.table.columns

    def reserve(self, m: int) -> np.ndarray:
        """Room for ``m`` more samples: the (m, width) rows after the last one (fill them, then :meth:`extend`)."""
        if self.n + m > len(self.raw):
            grown = np.zeros((max(2 * len(self.raw), self.n + m), self.width))
            grown[: self.n] = self.raw[: self.n]
            self.raw = grown
        return self.raw[self.n : self.n + m]

    def extend(self, m: int) -> None:
        """The first ``m`` rows of :meth:`reserve` hold samples now."""
        self.n += m

    def append(self, sim) -> None:
        """A sample of ``sim`` now."""
        from usv_mujoco.physics.sample import write_sample

        row = self.reserve(1)[0]
        write_sample(row, sim.data.time, sim.data.qpos, sim.data.qvel, self.qa, self.va, sim.thrusters.state,
                     sim.wind_world, *self.probes)  # fmt: skip
        self.n += 1

    def convert(self) -> np.ndarray:
        """Convert the rows appended since the last call; returns them (a view of the table)."""
        from usv_mujoco.physics.frames import body_velocity_rows, euler_rows
        from usv_mujoco.physics.sample import SAMPLE_STATE

        a, b = self.converted, self.n
        if len(self.table.data) < b:
            grown = np.zeros((len(self.raw), len(self.table.columns)))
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
        ts = raw[:, SAMPLE_STATE : SAMPLE_STATE + 4 * k].reshape(m, 4, k)  # rows: command, angle, thrust, saturated
        for i in range(k):
            out[:, 13 + 2 * i] = ts[:, 0, i]
            out[:, 14 + 2 * i] = ts[:, 2, i]
            out[:, 13 + 2 * k + 2 * i] = ts[:, 1, i]
            out[:, 14 + 2 * k + 2 * i] = ts[:, 3, i]
        if self.extra_columns and m:
            c = self._probe_columns
            wind = raw[:, c[0] - 3 : c[0]]
            probes = tuple(raw[:, c[i] : c[i + 1]] for i in range(len(c) - 1))
            values = self.extras.values(Samples(raw[:, 0], raw[:, 1:4], wind, probes))  # type: ignore[misc]
            for j, column in enumerate(values):
                out[:, 13 + 4 * k + j] = column
        self.converted = b
        self.table.n = b
        return out

    def to_recorder(self) -> Recorder:
        """The log table (columns of :func:`log_columns`), every row converted."""
        self.convert()
        return self.table


class LogWriteError(UsvError):
    """The streamed log could not be written (the message names the file)."""


class LogWriter:
    """Streams a :class:`StateLog` to a CSV while the run goes (:class:`usv_mujoco.runs.log.CsvStream`).

    Rows are converted and appended in chunks; a chunk stops before the first
    row whose state is not finite (recorded as a divergence begins), which
    waits for the end, when :func:`drop_non_finite_tail` has decided which
    rows the log keeps. Each chunk is formatted in memory and written with
    one call, so the file only grows by whole lines.

    With ``helper`` (a :class:`usv_mujoco.plots.helper.PlotHelper`, idle while the run goes) each chunk is
    formatted there, on the other core, while this process runs on: one chunk at a time, written when the
    next one is handed over or at :meth:`finish`; a chunk the helper could not format (it failed, died or
    hung) is formatted here. The bytes are the same either way (:func:`csv_rows` of the same numbers).

    ``alongside``: other outputs formatted in the same call as each chunk (one call in flight, so neither
    end of the pipe ever waits on the other): each has ``part()``, the work since its last one as
    ``(function, args)`` or None, and ``done(ok, value)``, told its value (``ok`` False: the helper could not,
    it formats that part itself); e.g. sensors.csv's lines (:class:`usv_mujoco.sensors.log.SensorLines`).
    """

    def __init__(self, log: StateLog, path: os.PathLike | str, number_format: str = LOG_FORMAT,
                 helper=None, alongside: tuple = ()) -> None:  # fmt: skip
        self.log = log
        self.written = 0  # rows in the file
        self.sent = 0  # rows written or being formatted by the helper
        self.helper = helper
        self.alongside = alongside
        self._with: list = []  # the outputs alongside whose parts are in the call in flight
        try:
            self.stream = CsvStream(path, log.columns, number_format)
        except OSError as exc:
            raise UsvError(write_error(path, exc)) from None

    def _write(self, text: bytes, upto: int) -> None:
        """Append the formatted rows ``written`` … ``upto - 1``."""
        try:
            self.stream.write_formatted(text, upto - self.written)
        except OSError as exc:
            raise LogWriteError(write_error(self.stream.path, exc)) from None
        self.written = self.sent = upto

    def _rows(self, upto: int) -> np.ndarray:
        return self.log.table.data[self.written : upto]

    def _collect(self) -> None:
        """Write the chunk the helper is formatting, if any (formatted here if the helper could not)."""
        if self.sent == self.written:
            return
        ok, values = self.helper.answer()
        ok = ok and isinstance(values, list) and len(values) == 1 + len(self._with)
        text = values[0] if ok else None
        for other, value in zip(self._with, values[1:] if ok else [None] * len(self._with)):
            other.done(ok, value)
        self._with = []
        if not isinstance(text, bytes):
            self.helper = None  # failed, dead or stuck: this process formats the rest
            text = csv_rows(self._rows(self.sent), self.stream.number_format)
        self._write(text, self.sent)

    def _append(self, upto: int) -> None:
        """Write the rows up to ``upto`` here, after the chunk in the helper."""
        self._collect()
        if upto > self.written:
            self._write(csv_rows(self._rows(upto), self.stream.number_format), upto)

    def flush(self) -> None:
        """Convert the pending rows and hand on the finite ones (up to the first that is not)."""
        self.log.convert()
        pending = self.log.table.data[self.sent : self.log.converted, : len(STATE_COLUMNS)]
        bad = ~np.all(np.isfinite(pending), axis=1)
        upto = self.sent + int(np.argmax(bad)) if bad.any() else self.log.converted
        if upto <= self.sent:
            return
        self._collect()
        parts = [(csv_rows, (self._rows(upto), self.stream.number_format))]
        others = []
        if self.helper is not None:
            for other in self.alongside:
                if (part := other.part()) is not None:
                    parts.append(part)
                    others.append(other)
        if self.helper is not None and self.helper.call(call_each, parts):
            self.sent = upto
            self._with = others
        else:
            for other in others:
                other.done(False, None)
            self.helper = None
            self._append(upto)

    def finish(self, n_rows: int) -> None:
        """Append the rows up to ``n_rows`` and rename the file to its name."""
        try:
            self._append(n_rows)
            self.stream.commit()
        except LogWriteError as exc:
            self.stream.discard()
            raise UsvError(str(exc)) from None
        except OSError as exc:
            raise UsvError(write_error(self.stream.path, exc)) from None

    def discard(self) -> None:
        if self.sent != self.written and self.helper is not None:
            self.helper.answer()  # its reply read: the helper is left in step for whatever comes next
            self.sent = self.written
            self._with = []
        self.stream.discard()


def write_error(path, exc: OSError) -> str:
    """One line for an I/O error on ``path``."""
    return f"cannot write {path}: {exc.strerror or exc}"


def drop_non_finite_tail(rec: Recorder) -> None:
    """Forget trailing rows whose state is not finite (recorded just before a divergence was detected)."""
    n_state = len(STATE_COLUMNS)
    while rec.n > 1 and not np.all(np.isfinite(rec.data[rec.n - 1, :n_state])):
        rec.n -= 1
