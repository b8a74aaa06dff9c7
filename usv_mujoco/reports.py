"""Run summaries (JSON) and PNG plots of a log."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco import output
from usv_mujoco.frames import wrap_angle
from usv_mujoco.recorder import STATE_COLUMNS, Recorder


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
    """Write a text file through the one output writer (:mod:`usv_mujoco.output`)."""
    output.write_text(path, text)


def run_summary(rec: Recorder, thruster_names: tuple[str, ...]) -> dict[str, Any]:
    """Final state, extremes and thruster statistics of a log."""
    rows = rec.rows
    final = {c: float(rows[-1, i]) for i, c in enumerate(STATE_COLUMNS)}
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


def _figure(nrows: int, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(nrows, 1, figsize=(9, 2.6 * nrows), sharex=nrows > 1, squeeze=False)
    fig.suptitle(title)
    return fig, axes[:, 0]


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    output.save_figure(fig, path, dpi=90)


def plot_run(
    rec: Recorder,
    thruster_names: tuple[str, ...],
    out_dir: Path,
    title: str = "",
    should_stop: Callable[[], bool] = lambda: False,
) -> list[Path]:
    """Write track.png, speeds.png, attitude.png, thrust.png; returns the paths written.

    ``should_stop`` is asked before each figure; when it says True the rest are skipped.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = rec.column("t")
    paths = []

    if should_stop():
        return paths
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(rec.column("x"), rec.column("y"), lw=1.5)
    ax.plot(rec.column("x")[:1], rec.column("y")[:1], "go", label="start")
    ax.plot(rec.column("x")[-1:], rec.column("y")[-1:], "rs", label="end")
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(f"Track {title}".strip())
    paths.append(out_dir / "track.png")
    _save(fig, paths[-1])

    if should_stop():
        return paths
    fig, axes = _figure(3, f"Body velocities {title}".strip())
    axes[0].plot(t, rec.column("u"), label="u")
    if "speed_setpoint" in rec.index:
        axes[0].plot(t, rec.column("speed_setpoint"), "k--", label="setpoint")
    axes[0].set_ylabel("surge u [m/s]")
    axes[1].plot(t, rec.column("v"))
    axes[1].set_ylabel("sway v [m/s]")
    axes[2].plot(t, rec.column("r"))
    axes[2].set_ylabel("yaw rate r [rad/s]")
    axes[2].set_xlabel("t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    axes[0].legend()
    paths.append(out_dir / "speeds.png")
    _save(fig, paths[-1])

    if should_stop():
        return paths
    fig, axes = _figure(4, f"Attitude and heave {title}".strip())
    axes[0].plot(t, np.degrees(rec.column("roll")))
    axes[0].set_ylabel("roll [deg]")
    axes[1].plot(t, np.degrees(rec.column("pitch")))
    axes[1].set_ylabel("pitch [deg]")
    axes[2].plot(t, np.degrees(rec.column("yaw")), label="yaw")
    if "heading_setpoint" in rec.index:
        axes[2].plot(t, np.degrees(rec.column("heading_setpoint")), "k--", label="setpoint")
        axes[2].legend()
    axes[2].set_ylabel("yaw [deg]")
    axes[3].plot(t, rec.column("z"))
    axes[3].set_ylabel("z [m]")
    axes[3].set_xlabel("t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    paths.append(out_dir / "attitude.png")
    _save(fig, paths[-1])

    if should_stop():
        return paths
    fig, axes = _figure(2, f"Thruster commands and thrust {title}".strip())
    for n in thruster_names:
        axes[0].plot(t, rec.column(f"cmd_{n}"), label=n)
        axes[1].plot(t, rec.column(f"thrust_{n}"), label=n)
    axes[0].set_ylabel("command [-]")
    axes[1].set_ylabel("thrust [N]")
    axes[1].set_xlabel("t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
        a.legend()
    paths.append(out_dir / "thrust.png")
    _save(fig, paths[-1])
    return paths


def plot_comparison(a: Recorder, b: Recorder, maneuver: str, out_dir: Path) -> Path:
    """``comparison.png``: the MuJoCo log ``a`` against the 3-DOF log ``b`` of one maneuver."""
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
    for i, (c, label) in enumerate((("u", "u [m/s]"), ("v", "v [m/s]"), ("r", "r [rad/s]"))):
        ax = fig.add_subplot(3, 2, 2 + i)
        ax.plot(t, a.column(c)[:n], label="MuJoCo")
        ax.plot(t, b.column(c)[:n], "--", label="3-DOF")
        ax.set_ylabel(label)
        ax.set_xlabel("t [s]")
    ax = fig.add_subplot(3, 2, 5)
    ax.plot(t, np.degrees(np.unwrap(a.column("yaw")[:n])), label="MuJoCo")
    ax.plot(t, np.degrees(np.unwrap(b.column("yaw")[:n])), "--", label="3-DOF")
    ax.set_ylabel("heading [deg]")
    ax.set_xlabel("t [s]")
    ax = fig.add_subplot(3, 2, 6)
    err = np.hypot(a.column("x")[:n] - b.column("x")[:n], a.column("y")[:n] - b.column("y")[:n])
    ax.plot(t, 100 * err, label="position error [cm]")
    ax.plot(
        t,
        np.degrees(np.abs(np.vectorize(wrap_angle)(a.column("yaw")[:n] - b.column("yaw")[:n]))) * 100,
        label="heading error [0.01 deg]",
    )
    ax.set_xlabel("t [s]")
    ax.legend()
    for axis in fig.axes:
        axis.grid(True, alpha=0.3)
    fig.tight_layout()
    return output.save_figure(fig, out_dir / "comparison.png", dpi=80)
