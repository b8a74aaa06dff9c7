"""A recorded run, read from what a boat logs, on the uniform grid that system identification fits.

Three kinds of input (:func:`read_track` tells them apart):

- **a CSV**: time ``t`` [s]; the position as ``x``, ``y`` [m] (base_link, world
  ENU) or ``lat``, ``lon`` [deg] (WGS-84, of base_link: turned into ENU
  around the first fix); the heading as ``yaw`` [rad, ENU: from east,
  anticlockwise], ``yaw_deg`` [deg, ENU] or ``heading_deg`` [deg, compass:
  from north, clockwise]; a command ``cmd_<thruster>`` per thruster (the
  thrusters' own units) and, if steered, ``angle_<thruster>`` [rad]. Other
  column names through a mapping (``{"t": "time", "x": "east", ...}``).
  A row's command is the one that acted over the interval ending at that row
  (usv-mujoco's ``log.csv``: its own log works as it is).
- **usv-mujoco's ``sensors.csv``** (``run --sensors``): the position from the
  GPS fixes, the heading from the IMU's orientation, as a boat measures them
  (the odometry's ground truth only where a run has no GPS or IMU); the
  commands from the ``log.csv`` beside it (or ``commands_from``).
- **a ROS 1 or ROS 2 bag** (:mod:`usv_mujoco.io.rosbag`): VRX's GPS
  ``NavSatFix``, IMU ``Imu`` and thruster command topics.

Where the position comes from a GPS, the antenna's offset on the hull (the
description's GPS mount) is taken off with the measured attitude (the IMU's
orientation, roll and pitch included: 1.3 m of mast at the hull's 0.8° of
trim pitch is 2 cm), and the IMU's orientation is turned into base_link's by
its mount's rotation (:mod:`usv_mujoco.analysis.pose_sources`).

Noise, irregular sampling and gaps: every series is sorted and its duplicate
times dropped; the heading is unwrapped; the run is split where the position
or the heading has a gap longer than ``max_gap`` [s], and each piece is
resampled to a uniform ``dt`` (linear interpolation of the pose; commands
are held: a command is the last one given at or before each grid time). The
noise itself is left to the fit's filter (:mod:`usv_mujoco.analysis.identify`).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from usv_mujoco.analysis.pose_sources import (
    Recording,
    base_of_antenna,
    base_rotations,
    enu_of_fixes,
    sensor_spec,
    yaw_of,
)
from usv_mujoco.errors import UsvError
from usv_mujoco.io.limits import MAX_LOG_BYTES, read_limited
from usv_mujoco.sim_time import TIME_SLACK

__all__ = ["Recording", "Track", "parse_columns", "read_track", "track_of"]

#: a piece shorter than this many grid steps says nothing and is dropped
MIN_PIECE_STEPS = 10


@dataclass
class Track:
    """A recorded run on a uniform grid, in pieces without gaps.

    Attributes:
        pieces: list of dicts with ``t`` [s], ``x``, ``y`` [m], ``yaw`` [rad, unwrapped], ``commands`` and
            ``angles`` (n, thrusters) in the thrusters' order.
        thrusters: the thruster names (the commands' columns); dt: the grid step [s]; source: where from.
    """

    pieces: list[dict[str, np.ndarray]]
    thrusters: tuple[str, ...]
    dt: float
    source: str = ""

    @property
    def duration(self) -> float:
        return float(sum(p["t"][-1] - p["t"][0] for p in self.pieces))

    @property
    def samples(self) -> int:
        return int(sum(len(p["t"]) for p in self.pieces))


#: our names of a CSV's columns that --columns can map (besides cmd_<thruster>, angle_<thruster>)
CSV_NAMES = ("t", "x", "y", "lat", "lon", "yaw", "yaw_deg", "heading_deg")


def parse_columns(text: str | None) -> dict[str, str]:
    """``t=time,x=east,...`` → {our name: the CSV's column (or the bag's topic)}."""
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise UsvError(f"--columns: each item must be name=column, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def read_track(path: str | Path, thrusters: Sequence[str], columns: Mapping[str, str] | None = None,
               dt: float = 0.1, max_gap: float = 1.0, sensors: Sequence = (),
               commands_from: str | Path | None = None) -> Track:  # fmt: skip
    """Read a recorded run (module docstring) into a :class:`Track`; one clear error for each way it can be wrong.

    Args:
        path: a CSV, a ``sensors.csv``, a ROS 2 bag folder (or its ``.db3``/``.mcap`` file) or a ROS 1 ``.bag``.
        thrusters: the model's thruster names, in its order.
        columns: our name → the file's column (a CSV) or topic (a bag).
        dt: the grid step [s]; max_gap: a longer gap [s] in the position or heading splits the run.
        sensors: the description's sensor specs (:func:`usv_mujoco.sensors.models.specs_from_mounts`): the GPS
            antenna's and the IMU's mounts; () means the VRX 2 WAM-V's.
        commands_from: for ``sensors.csv``, the CSV with the commands (default: the ``log.csv`` beside it).
    """
    return track_of(read_recording(path, thrusters, columns, sensors, commands_from), thrusters, dt, max_gap)


def read_recording(path: str | Path, thrusters: Sequence[str], columns: Mapping[str, str] | None = None,
                   sensors: Sequence = (), commands_from: str | Path | None = None) -> Recording:  # fmt: skip
    """The :class:`Recording` in ``path``, whichever kind of input it is (arguments as :func:`read_track`)."""
    from usv_mujoco.io import rosbag as rosbag_io

    path = Path(path)
    columns = dict(columns or {})
    per_thruster = [f"{kind}_{n}" for n in thrusters for kind in ("cmd", "angle")]
    valid = (*(("gps", "imu", "odometry") if rosbag_io.is_bag(path) else CSV_NAMES), *per_thruster)
    unknown = [name for name in columns if name not in valid]
    if unknown:  # a mistyped name would otherwise be ignored and the default column read instead
        raise UsvError(f"--columns: unknown name {unknown[0]!r} for this {'bag' if rosbag_io.is_bag(path) else 'CSV'};"
                       f" names: {', '.join(valid)}")  # fmt: skip
    if rosbag_io.is_bag(path):
        return rosbag_io.read_bag(path, thrusters, columns, sensors)
    header, rows = _read_csv(path)
    if "sensor" in header and "kind" in header:
        log = Path(commands_from) if commands_from is not None else path.with_name("log.csv")
        if not log.is_file():
            raise UsvError(f"{path} is a sensors.csv: its thruster commands are read from {log}, which is not "
                           f"there; give the log with the commands (identify --commands FILE)")  # fmt: skip
        lhead, lrows = _read_csv(log)
        commands, angles = _command_series(log, lhead, lrows, thrusters, columns)
        return _sensor_recording(path, header, rows, commands, angles, sensors)
    return _csv_recording(path, header, rows, thrusters, columns)


def track_of(rec: Recording, thrusters: Sequence[str], dt: float = 0.1, max_gap: float = 1.0) -> Track:
    """Resample a :class:`Recording` onto a grid of step ``dt`` [s], split at gaps over ``max_gap`` [s]."""
    tp, x, y = _clean(*rec.position)
    th, yaw = _clean(*rec.heading)
    yaw = np.unwrap(yaw)
    commands = {n: _clean(*rec.commands[n], last=True) for n in thrusters}
    angles = {n: _clean(*rec.angles[n], last=True) for n in thrusters if n in rec.angles and len(rec.angles[n][0])}
    empty = [n for n, c in commands.items() if not len(c[0])]
    if empty:
        raise UsvError(f"{rec.source}: no finite command for thruster {', '.join(empty)}")
    start = max(c[0][0] for c in commands.values())  # no command known before every thruster's first
    spans = [(max(a, start), b) for a, b in _intersect(_covered(tp, max_gap), _covered(th, max_gap))]
    pieces = []
    for a, b in spans:
        if b - a < MIN_PIECE_STEPS * dt:
            continue  # too short to say anything
        grid = a + dt * np.arange(int(math.floor((b - a) / dt + 1e-9)) + 1)
        piece = {"t": grid, "x": np.interp(grid, tp, x), "y": np.interp(grid, tp, y), "yaw": np.interp(grid, th, yaw)}
        piece["commands"] = np.column_stack([_held(commands[n], grid) for n in thrusters])
        piece["angles"] = np.column_stack([_held(angles[n], grid) if n in angles else np.zeros(len(grid))
                                           for n in thrusters])  # fmt: skip
        pieces.append(piece)
    if not pieces:
        raise UsvError(f"{rec.source}: no stretch of at least {MIN_PIECE_STEPS * dt:g} s with position, heading "
                       f"and commands and without a gap over {max_gap:g} s")  # fmt: skip
    return Track(pieces, tuple(thrusters), dt, rec.source)


def _clean(t, *values, last: bool = False):
    """Finite samples sorted by time, the first of equal times kept (the last: for commands, the one that holds)."""
    t = np.asarray(t, float)
    arrays = [np.asarray(v, float) for v in values]
    ok = np.isfinite(t)
    for v in arrays:
        ok &= np.isfinite(v)
    order = np.argsort(t[ok], kind="stable")
    t = t[ok][order]
    if not len(t):
        keep = np.zeros(0, bool)
    else:
        keep = np.r_[np.diff(t) > 0, True] if last else np.r_[True, np.diff(t) > 0]
    return (t[keep], *(v[ok][order][keep] for v in arrays))


def _covered(t: np.ndarray, max_gap: float) -> list[tuple[float, float]]:
    """The intervals [first, last] of ``t`` without a gap over ``max_gap``."""
    if len(t) < 2:
        return []
    breaks = np.nonzero(np.diff(t) > max_gap)[0] + 1
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(np.r_[0, breaks], np.r_[breaks, len(t)]) if b - a > 1]


def _intersect(first, second) -> list[tuple[float, float]]:
    out = []
    for a0, b0 in first:
        for a1, b1 in second:
            a, b = max(a0, a1), min(b0, b1)
            if b > a:
                out.append((a, b))
    return out


def _held(series, grid: np.ndarray) -> np.ndarray:
    """The value of a step function (t, value) at each grid time: the last given at or before it."""
    t, v = series
    return v[np.clip(np.searchsorted(t, grid + TIME_SLACK, side="right") - 1, 0, len(t) - 1)]


def _read_csv(path: Path) -> tuple[list[str], list[list[str]]]:
    try:
        text = read_limited(path, MAX_LOG_BYTES, "recording").decode("utf-8-sig")  # a spreadsheet's BOM skipped
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except UnicodeDecodeError:
        raise UsvError(f"{path}: not a text CSV (nor a ROS bag: a ROS 2 bag is a folder with metadata.yaml, "
                       f"a ROS 1 bag ends in .bag)") from None  # fmt: skip
    except OSError as exc:
        raise UsvError(f"cannot read {path}: {exc.strerror or exc}") from None
    if len(rows) < 3:
        raise UsvError(f"{path}: needs a header and at least two rows")
    return [h.strip() for h in rows[0]], rows[1:]


def _numbers(path: Path, header: list[str], rows: list[list[str]], names: Mapping[str, str]) -> dict[str, np.ndarray]:
    """Columns as floats (NaN where a cell is empty or not a number): our name → values."""
    index = {name: i for i, name in enumerate(header)}
    out = {}
    for ours, theirs in names.items():
        i = index[theirs]
        col = np.full(len(rows), np.nan)
        for r, row in enumerate(rows):
            try:
                col[r] = float(row[i])
            except (ValueError, IndexError):
                pass
        out[ours] = col
    return out


def _require(path: Path, header: list[str], wanted: Mapping[str, str]) -> None:
    missing = [f"{ours} (column {theirs!r})" for ours, theirs in wanted.items() if theirs not in header]
    if missing:
        raise UsvError(f"{path}: no {', '.join(missing)}; map them with --columns name=column,... "
                       f"(the file has: {', '.join(header)})")  # fmt: skip


def _command_series(path: Path, header, rows, thrusters, columns):
    """The commands and engine angles of a log whose row holds the command over the interval ending at it."""
    wanted = {"t": columns.get("t", "t")} | {f"cmd_{n}": columns.get(f"cmd_{n}", f"cmd_{n}") for n in thrusters}
    _require(path, header, wanted)
    steered = {f"angle_{n}": columns.get(f"angle_{n}", f"angle_{n}") for n in thrusters}
    steered = {k: v for k, v in steered.items() if v in header}
    col = _numbers(path, header, rows, wanted | steered)
    ok = np.all([np.isfinite(c) for c in col.values()], axis=0)
    if ok.sum() < MIN_PIECE_STEPS:
        raise UsvError(f"{path}: fewer than {MIN_PIECE_STEPS} rows with finite {', '.join(col)}")
    col = {k: v[ok] for k, v in col.items()}
    order = np.argsort(col["t"], kind="stable")
    t = col["t"][order]
    # the command of row k acted from the previous row's time on (the first: one spacing before it)
    since = np.r_[t[0] - (t[1] - t[0]), t[:-1]]
    commands = {n: (since, col[f"cmd_{n}"][order]) for n in thrusters}
    angles = {n: (since, col[f"angle_{n}"][order]) for n in thrusters if f"angle_{n}" in col}
    return commands, angles


def _csv_recording(path: Path, header, rows, thrusters, columns) -> Recording:
    name = {k: columns.get(k, k) for k in CSV_NAMES}
    if name["lat"] not in header and "latitude" in header and "lat" not in columns:
        name["lat"] = "latitude"
    if name["lon"] not in header and "longitude" in header and "lon" not in columns:
        name["lon"] = "longitude"
    geodetic = not (name["x"] in header and name["y"] in header) and name["lat"] in header and name["lon"] in header
    pose = ("lat", "lon") if geodetic else ("x", "y")
    angle = next((k for k in ("yaw", "yaw_deg", "heading_deg") if name[k] in header), "yaw")
    wanted = {k: name[k] for k in ("t", *pose, angle)}
    try:
        _require(path, header, wanted)
    except UsvError as exc:
        raise UsvError(f"{exc}; the position may be x,y [m ENU] or lat,lon [deg], the heading yaw [rad ENU], "
                       f"yaw_deg [deg ENU] or heading_deg [deg, compass]") from None  # fmt: skip
    col = _numbers(path, header, rows, wanted)
    t = col["t"]
    if geodetic:
        x, y = enu_of_fixes(path, col["lat"], col["lon"])
    else:
        x, y = col["x"], col["y"]
    yaw = {"yaw": col[angle], "yaw_deg": np.radians(col[angle]), "heading_deg": np.radians(90.0 - col[angle])}[angle]
    commands, angles = _command_series(path, header, rows, thrusters, columns)
    if np.isfinite(t + x + y + yaw).sum() < MIN_PIECE_STEPS:
        raise UsvError(f"{path}: fewer than {MIN_PIECE_STEPS} rows with finite {', '.join(wanted.values())}")
    return Recording((t, x, y), (t, yaw), commands, angles, str(path))


def _sensor_recording(path: Path, header, rows, commands, angles, sensors) -> Recording:
    """sensors.csv: GPS fixes (lever arm off) and IMU heading; the odometry only for what is missing."""
    index = {h: i for i, h in enumerate(header)}
    by_kind: dict[str, dict[str, list[list[str]]]] = {}
    for row in rows:
        if len(row) > max(index["sensor"], index["kind"]):
            by_kind.setdefault(row[index["kind"]], {}).setdefault(row[index["sensor"]], []).append(row)

    def columns_of(kind: str, names):
        name = sorted(by_kind[kind])[0]
        return name, _numbers(path, header, by_kind[kind][name], {n: n for n in ("t", *names)})

    if "imu" in by_kind:
        name, imu = columns_of("imu", ("qw", "qx", "qy", "qz"))
        t_att = imu["t"]
        rotations = base_rotations(np.column_stack([imu[c] for c in ("qw", "qx", "qy", "qz")]),
                                   sensor_spec(sensors, "imu", name).rpy)  # fmt: skip
    elif "odometry" in by_kind:
        from usv_mujoco.physics.frames import euler_zyx_to_quat

        _, odo = columns_of("odometry", ("roll", "pitch", "yaw"))
        t_att = odo["t"]
        rotations = base_rotations(np.array([euler_zyx_to_quat(*a) for a in zip(odo["roll"], odo["pitch"],
                                                                                odo["yaw"])]))  # fmt: skip
    else:
        raise UsvError(f"{path}: no IMU and no odometry rows: nothing gives the heading")
    heading = (t_att, yaw_of(rotations))
    if "gps" in by_kind:
        name, gps = columns_of("gps", ("latitude", "longitude"))
        east, north = enu_of_fixes(path, gps["latitude"], gps["longitude"])
        x, y = base_of_antenna(gps["t"], east, north, t_att, rotations, sensor_spec(sensors, "gps", name).position)
        position = (gps["t"], x, y)
    elif "odometry" in by_kind:
        _, odo = columns_of("odometry", ("x", "y"))
        position = (odo["t"], odo["x"], odo["y"])
    else:
        raise UsvError(f"{path}: no GPS and no odometry rows: nothing gives the position")
    return Recording(position, heading, commands, angles, str(path))
