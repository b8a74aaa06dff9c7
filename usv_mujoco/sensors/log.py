"""``sensors.csv`` and ``sensors.png``: the readings of a run's sensors (:mod:`usv_mujoco.sensors.models`).

``sensors.csv`` has one row per sample: ``t`` [s], ``sensor`` (its name), ``kind``, then the channels
of :data:`SENSOR_COLUMNS` (empty where the sensor has no such channel):

- IMU: ``gyro_x, gyro_y, gyro_z`` [rad/s] and ``accel_x, accel_y, accel_z`` [m/s², specific force]
  as measured (noise included), in the sensor frame; ``qw, qx, qy, qz`` the sensor frame's orientation
  in world ENU; ``true_gyro_*``, ``true_accel_*`` the same without noise.
- GPS: ``latitude, longitude`` [deg] and ``altitude`` [m] (WGS-84) of the antenna; ``true_x, true_y,
  true_z`` [m] its true ENU position.
- odometry: ``x, y, z`` [m], ``roll, pitch, yaw`` [rad] (ZYX) of base_link in world ENU and
  ``u, v, w`` [m/s], ``p, q, r`` [rad/s] in body FLU: the true state.

A pinger receiver's samples are not in ``sensors.csv`` but in ``pinger.csv`` (:func:`write_pinger_csv`): ``t``,
``sensor``, then ``range`` [m], ``bearing``, ``elevation`` [rad] as measured (receiver frame: bearing
counter-clockwise from the bow, elevation up), ``true_range``, ``true_bearing``, ``true_elevation`` without
noise, and ``pinger_x, pinger_y, pinger_z`` [m] where the pinger was (world ENU).

Numbers are written with 12 significant digits (a latitude to 1e-10 deg, about 0.01 mm).
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable
from operator import itemgetter
from pathlib import Path

import numpy as np

from usv_mujoco.io.output import save_figure, write_text

__all__ = [
    "SENSOR_COLUMNS",
    "SENSOR_HEADER",
    "SensorLines",
    "plot_sensors",
    "sensor_csv_lines",
    "sensor_series",
    "sensor_table",
    "write_pinger_csv",
    "write_sensors_csv",
]

SENSOR_COLUMNS = (
    "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z", "qw", "qx", "qy", "qz",
    "true_gyro_x", "true_gyro_y", "true_gyro_z", "true_accel_x", "true_accel_y", "true_accel_z",
    "latitude", "longitude", "altitude", "true_x", "true_y", "true_z",
    "x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r",
)  # fmt: skip


#: the kinds of sensor whose samples ``sensors.csv`` holds (a pinger's are in ``pinger.csv``)
CSV_KINDS = ("imu", "gps", "odometry")
#: ``pinger.csv``'s channels after ``t`` and ``sensor`` (:data:`usv_mujoco.sensors.kernel.PINGER_VALUES`)
PINGER_COLUMNS = ("range", "bearing", "elevation", "true_range", "true_bearing", "true_elevation", "pinger_x",
                  "pinger_y", "pinger_z")  # fmt: skip


def sensor_series(readings, name: str) -> dict[str, np.ndarray]:
    """The readings of sensor ``name`` as columns: ``t`` and each of its channels (NumPy arrays)."""
    return _columns([r for r in readings if r.name == name])


def sensor_table(readings) -> dict[str, tuple[str, dict[str, np.ndarray]]]:
    """Every sensor's readings as columns (:func:`sensor_series`), by name: (its kind, its columns), in one pass.
    What ``sensors.png`` is drawn from: a few arrays, cheap to hand to another process, where the readings
    themselves (a tuple and a dict each) cost more to pickle and unpickle than to draw."""
    rows: dict[str, list] = {}
    for r in readings:
        rows.setdefault(r.name, []).append(r)
    return {name: (taken[0].kind, _columns(taken)) for name, taken in rows.items()}


def _columns(rows) -> dict[str, np.ndarray]:
    """Readings of one sensor as columns (``t`` and each channel)."""
    if not rows:
        return {}
    channels = list(rows[0].values)
    if not channels:
        return {"t": np.array([r.t for r in rows])}
    pick = itemgetter(*channels)  # one C call per reading for all its channels
    table = np.array([pick(r.values) for r in rows], dtype=float).reshape(len(rows), len(channels))
    return {"t": np.array([r.t for r in rows]), **{c: table[:, i].copy() for i, c in enumerate(channels)}}


#: the header line of ``sensors.csv``
SENSOR_HEADER = ",".join(("t", "sensor", "kind", *SENSOR_COLUMNS)) + "\n"


def write_sensors_csv(path: Path, readings, lines: str | None = None) -> Path:
    """Write ``sensors.csv`` (module docstring) through the one output writer: the header, then ``lines`` (the
    :func:`sensor_csv_lines` of ``readings`` formatted already, e.g. by :class:`SensorLines` while the run
    went) or those lines formatted here."""
    return write_text(path, SENSOR_HEADER + (sensor_csv_lines(readings) if lines is None else lines))


def sensor_csv_lines(readings) -> str:
    """The ``sensors.csv`` lines of ``readings`` (Readings, or plain ``(t, name, kind, values)`` tuples),
    one per reading, each ending in a newline."""
    buf = io.StringIO()
    lines: dict[tuple, tuple[str, tuple[str, ...]]] = {}  # per sensor and channel set: its line's %-format
    for t, name, kind, values in readings:
        if kind not in CSV_KINDS:
            continue
        key = (name, kind, tuple(values))
        if (form := lines.get(key)) is None:
            channels = tuple(c for c in SENSOR_COLUMNS if c in values)
            slots = ",".join("%.12g" if c in values else "" for c in SENSOR_COLUMNS)
            form = lines[key] = (f"%.12g,{name.replace('%', '%%')},{kind},{slots}\n", channels)
        numbers = (t, *(values[c] for c in form[1]))
        if math.isfinite(sum(numbers)):  # every number finite (an overflow only takes the slow way): one %-operation
            buf.write(form[0] % numbers)
        else:  # a non-finite number is an empty cell
            cells = [f"{t:.12g}", name, kind]
            cells += ["" if (v := values.get(c)) is None or not math.isfinite(v) else f"{v:.12g}"
                      for c in SENSOR_COLUMNS]  # fmt: skip
            buf.write(",".join(cells) + "\n")
    return buf.getvalue()


def write_pinger_csv(path: Path, readings) -> Path | None:
    """Write ``pinger.csv`` (module docstring) of the pinger receivers' samples among ``readings``; None (and
    nothing written, an earlier run's ``pinger.csv`` there removed) when there are none."""
    rows = [r for r in readings if r.kind == "pinger"]
    if not rows:
        if Path(path).is_file() and not Path(path).is_symlink():  # an earlier run's, in a folder written again
            Path(path).unlink()
        return None
    line = "%.12g,%s," + ",".join(["%.12g"] * len(PINGER_COLUMNS)) + "\n"
    body = "".join(line % (r.t, r.name, *(r.values[c] for c in PINGER_COLUMNS)) for r in rows)
    return write_text(path, ",".join(("t", "sensor", *PINGER_COLUMNS)) + "\n" + body)


class SensorLines:
    """``sensors.csv``'s lines formatted while the run goes, on the plot helper's core (idle then): the
    readings taken since the last :meth:`part` go to the helper as plain tuples with each chunk of the
    streamed log (:class:`usv_mujoco.runs.log.LogWriter`'s ``alongside``), and :meth:`text` joins the
    chunks' lines at the end, formatting here the readings of the last chunk and of any chunk the helper
    could not format (it failed, died or hung). The same text as :func:`sensor_csv_lines` of all the
    readings, line for line.

    Args:
        readings: the run's list of readings (it grows as the run goes: a
            :class:`~usv_mujoco.sensors.models.SensorSuite`'s ``readings``).
    """

    def __init__(self, readings: list) -> None:
        self.readings = readings
        self.texts: list[str | tuple[int, int]] = []  # each chunk's lines, or its readings' (start, stop)
        self.sent = 0  # readings handed over so far
        self._in_flight: tuple[int, int] | None = None

    def part(self) -> tuple[Callable, tuple] | None:
        """The readings taken since the last part, as the helper's work (None: no new reading)."""
        stop = len(self.readings)
        if stop <= self.sent:
            return None
        self._in_flight = (self.sent, stop)
        chunk = [tuple(r) for r in self.readings[self.sent : stop]]
        self.sent = stop
        return sensor_csv_lines, (chunk,)

    def done(self, ok: bool, value) -> None:
        """The lines of the last part (``ok`` False: formatted at the end, here)."""
        if self._in_flight is None:
            return
        self.texts.append(value if ok and isinstance(value, str) else self._in_flight)
        self._in_flight = None

    def text(self) -> str:
        """Every reading's line: those of the chunks, then those of the readings after them."""
        if self._in_flight is not None:  # never answered (the run ended another way)
            self.done(False, None)
        parts = [t if isinstance(t, str) else sensor_csv_lines(self.readings[t[0] : t[1]]) for t in self.texts]
        parts.append(sensor_csv_lines(self.readings[self.sent :]))
        return "".join(parts)


def plot_sensors(table, out_dir: Path, title: str = "") -> Path | None:
    """``sensors.png``: each IMU channel measured against true, and the GPS track against the antenna's, from a
    run's :func:`sensor_table`; ``title``: the run's line naming model, scenario and environment (a run's plots'
    :attr:`usv_mujoco.plots.run.RunContext.title`), under the figure's own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usv_mujoco.sensors.geodesy import to_enu

    imus = sorted(name for name, (kind, _) in table.items() if kind == "imu")
    gpss = sorted(name for name, (kind, _) in table.items() if kind == "gps")
    if not imus and not gpss:
        return None
    fig, axes = plt.subplots(4, 1, figsize=(9, 11), squeeze=False)
    ax_gyro, ax_ax, ax_az, ax_gps = axes[:, 0]
    for name in imus:
        s = table[name][1]
        for ax, channel in ((ax_gyro, "gyro_z"), (ax_ax, "accel_x"), (ax_az, "accel_z")):
            ax.plot(s["t"], s[channel], ".", ms=2, alpha=0.5, label=f"{name} {channel} measured")
            ax.plot(s["t"], s[f"true_{channel}"], "k-", lw=1, label=f"{name} {channel} true")
    ax_gyro.set_ylabel("yaw rate [rad/s]")
    ax_ax.set_ylabel("specific force x [m/s²]")
    ax_az.set_ylabel("specific force z [m/s²]")
    ax_az.set_xlabel("t [s]")
    for name in gpss:
        s = table[name][1]
        x, y, _ = to_enu(s["latitude"], s["longitude"], s["altitude"])
        ax_gps.plot(x, y, ".", ms=3, label=f"{name} fixes (lat/lon → ENU)")
        ax_gps.plot(s["true_x"], s["true_y"], "k-", lw=1, label="antenna, true")
        ax_gps.set_aspect("equal", adjustable="datalim")
    ax_gps.set_xlabel("x (east) [m]")
    ax_gps.set_ylabel("y (north) [m]")
    for ax in axes[:, 0]:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
    from usv_mujoco.plots.run import wrap_title

    fig.suptitle(wrap_title("Sensors: measured against true", title))
    fig.tight_layout()
    return save_figure(fig, out_dir / "sensors.png")
