"""``comparison.png``: the MuJoCo run of a maneuver against the 3-DOF model's (``usv-mujoco compare``)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from usv_mujoco.io import output
from usv_mujoco.physics.frames import wrap_angle
from usv_mujoco.plots.layout import LEFT, place_grid
from usv_mujoco.plots.run import DIRECTIONS, MIN_SPANS, draw_series, hold_span, overlay_style

__all__ = ["plot_comparison"]


def plot_comparison(a, b, maneuver: str, out_dir: Path, should_stop: Callable[[], bool] | None = None,
                    model: str = "") -> Path | None:  # fmt: skip
    """``comparison.png``: the MuJoCo log ``a`` against the 3-DOF log ``b`` of one maneuver (None, nothing
    drawn, when ``should_stop()`` is true: a later signal); ``model``: the vessel as the title names it
    (:func:`usv_mujoco.plots.run.model_label`). The 3-DOF line is dashed, narrower and above the MuJoCo one
    (:func:`~usv_mujoco.plots.run.overlay_style`): where the two agree both stay visible."""
    if should_stop is not None and should_stop():
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(a.n, b.n)
    t = a.column("t")[:n]
    fig = plt.figure(figsize=(12, 10))
    fig.suptitle(f"MuJoCo 6-DOF vs 3-DOF Fossen model: {maneuver}" + (f"\n{model}" if model else ""))
    mujoco, fossen = overlay_style(0), overlay_style(1)
    ax = fig.add_subplot(3, 2, 1)
    ax.plot(a.column("x")[:n], a.column("y")[:n], label="MuJoCo", **mujoco)
    ax.plot(b.column("x")[:n], b.column("y")[:n], label="3-DOF", **fossen)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend()
    ax.set_title("track")
    for i, (c, label, scale) in enumerate((("u", "surge u [m/s]", 1.0), ("v", "sway v [m/s]", 1.0),
                                           ("r", "yaw rate r [deg/s]", math.degrees(1.0)))):  # fmt: skip
        ax = fig.add_subplot(3, 2, 2 + i)
        draw_series(ax, t, scale * a.column(c)[:n], label="MuJoCo", **mujoco)
        draw_series(ax, t, scale * b.column(c)[:n], label="3-DOF", **fossen)
        hold_span(ax, scale * a.column(c)[:n], scale * b.column(c)[:n], span=MIN_SPANS[c])
        ax.set_ylabel(label)
        ax.set_xlabel("t [s]")
    ax = fig.add_subplot(3, 2, 5)
    draw_series(ax, t, np.degrees(np.unwrap(a.column("yaw")[:n])), label="MuJoCo", **mujoco)
    draw_series(ax, t, np.degrees(np.unwrap(b.column("yaw")[:n])), label="3-DOF", **fossen)
    ax.set_title(f"heading: where the bow points {DIRECTIONS}", fontsize=9)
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
