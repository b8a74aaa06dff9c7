"""Run summaries (JSON) and PNG plots of a log."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io import output
from usv_mujoco.physics.frames import wrap_angle
from usv_mujoco.plots.layout import LEFT, place_grid
from usv_mujoco.plots.run import MIN_SPANS, draw_series, hold_span
from usv_mujoco.runs.log import STATE_COLUMNS, Recorder


def clean_json(value: Any) -> Any:
    """Make a structure JSON-safe: numpy → Python, non-finite floats → None."""
    if isinstance(value, dict):
        return {str(k): clean_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean_json(value.tolist())
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write a summary as JSON (numpy and non-finite values cleaned) through the one output writer."""
    output.write_json(path, clean_json(data))


def write_text(path: Path, text: str) -> None:
    """Write a text file through the one output writer (:mod:`usv_mujoco.io.output`)."""
    output.write_text(path, text)


def run_summary(rec: Recorder, thruster_names: tuple[str, ...]) -> dict[str, Any]:
    """Final state, extremes and thruster statistics of a log."""
    rows = rec.rows
    final = {c: float(rows[-1, i]) for i, c in enumerate(STATE_COLUMNS)}
    for angle in ("roll", "pitch", "yaw"):  # for people: degrees, as the command line (the log keeps radians)
        final[f"{angle}_deg"] = math.degrees(final.pop(angle))
    for rate in ("p", "q", "r"):
        final[f"{rate}_deg_s"] = math.degrees(final.pop(rate))
    u = rec.column("u")
    out: dict[str, Any] = {
        "final": final,
        "samples": int(rec.n),
        "max_speed": float(np.max(np.hypot(u, rec.column("v")))) if rec.n else 0.0,
        "max_abs_roll_deg": float(np.degrees(np.max(np.abs(rec.column("roll"))))),
        "max_abs_pitch_deg": float(np.degrees(np.max(np.abs(rec.column("pitch"))))),
        "distance_travelled": float(np.sum(np.hypot(np.diff(rec.column("x")), np.diff(rec.column("y"))))),
        "thrusters": {},
    }
    for n in thruster_names:
        out["thrusters"][n] = {
            "mean_thrust": float(np.mean(rec.column(f"thrust_{n}"))),
            "max_abs_command": float(np.max(np.abs(rec.column(f"cmd_{n}")))),
            "saturated_fraction": float(np.mean(rec.column(f"sat_{n}"))),
        }
    return out


def plot_comparison(a: Recorder, b: Recorder, maneuver: str, out_dir: Path,
                    should_stop: Callable[[], bool] | None = None) -> Path | None:  # fmt: skip
    """``comparison.png``: the MuJoCo log ``a`` against the 3-DOF log ``b`` of one maneuver (None, nothing
    drawn, when ``should_stop()`` is true: a later signal)."""
    if should_stop is not None and should_stop():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(a.n, b.n)
    t = a.column("t")[:n]
    fig = plt.figure(figsize=(12, 10))
    fig.suptitle(f"MuJoCo 6-DOF vs 3-DOF Fossen model: {maneuver}")
    ax = fig.add_subplot(3, 2, 1)
    ax.plot(a.column("x")[:n], a.column("y")[:n], label="MuJoCo")
    ax.plot(b.column("x")[:n], b.column("y")[:n], "--", label="3-DOF")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend()
    ax.set_title("track")
    for i, (c, label, scale) in enumerate((("u", "surge u [m/s]", 1.0), ("v", "sway v [m/s]", 1.0),
                                           ("r", "yaw rate r [deg/s]", math.degrees(1.0)))):  # fmt: skip
        ax = fig.add_subplot(3, 2, 2 + i)
        draw_series(ax, t, scale * a.column(c)[:n], label="MuJoCo")
        draw_series(ax, t, scale * b.column(c)[:n], "--", label="3-DOF")
        hold_span(ax, scale * a.column(c)[:n], scale * b.column(c)[:n], span=MIN_SPANS[c])
        ax.set_ylabel(label)
        ax.set_xlabel("t [s]")
    ax = fig.add_subplot(3, 2, 5)
    draw_series(ax, t, np.degrees(np.unwrap(a.column("yaw")[:n])), label="MuJoCo")
    draw_series(ax, t, np.degrees(np.unwrap(b.column("yaw")[:n])), "--", label="3-DOF")
    hold_span(ax, np.degrees(np.unwrap(a.column("yaw")[:n])), span=MIN_SPANS["yaw"])
    ax.set_ylabel("heading [deg, unwrapped]")
    ax.set_xlabel("t [s]")
    ax = fig.add_subplot(3, 2, 6)
    err = np.hypot(a.column("x")[:n] - b.column("x")[:n], a.column("y")[:n] - b.column("y")[:n])
    heading_err = np.degrees(np.abs(np.vectorize(wrap_angle)(a.column("yaw")[:n] - b.column("yaw")[:n])))
    draw_series(ax, t, 100 * err, color="tab:blue")
    ax.set_ylabel("position error [cm]", color="tab:blue")
    ax.tick_params(axis="y", colors="tab:blue")
    hold_span(ax, 100 * err, span=1.0)
    twin = ax.twinx()
    draw_series(twin, t, heading_err, color="tab:red", ls="--")
    twin.set_ylabel("heading error [deg]", color="tab:red")
    twin.tick_params(axis="y", colors="tab:red")
    hold_span(twin, heading_err, span=0.1)
    ax.set_xlabel("t [s]")
    ax.set_title("MuJoCo − 3-DOF: position (left), heading (right, dashed)")
    for axis in fig.axes:
        axis.grid(True, alpha=0.3)
    place_grid(fig, 3, 2, right=LEFT)  # the twin axis' label and ticks on the right
    return output.save_figure(fig, out_dir / "comparison.png", dpi=80)
