"""The plots a sweep leaves (PNG, in its output folder), one function each.

``metric_vs_<field>.png``: the best metric against each varied field (points; box plots when a value
repeats, as with replicates or a grid beside random axes); ``heatmap.png``: the best metric over the first
two grid axes (mean over the rest; a log colour scale for a positive metric spanning more than a decade; the
best cell framed, with a note when it lies on the grid's edge, where the optimum may lie outside);
``best.png``: the best runs by the best metric; ``distribution.png`` (random axes or replicates):
a histogram of each metric.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io.output import save_figure
from usv_mujoco.runs.summary_units import SCHEMA, unit_of
from usv_mujoco.sweep.report import best_rows, finite
from usv_mujoco.sweep.spec import SweepSpec

__all__ = ["plot_sweep"]


def plot_sweep(rows: list[dict[str, Any]], spec: SweepSpec, folder: Path) -> list[Path]:
    """The plots of the module docstring; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") == "ok" and finite(r.get(spec.best))]
    if not ok:
        return []
    paths = [_metric_against(plt, ok, spec, f, folder) for f in spec.fields]
    if len(spec.grid) >= 2:
        paths.append(_heatmap(plt, ok, spec, folder))
    paths.append(_best(plt, rows, spec, folder))
    if spec.random or spec.replicates > 1:  # a distribution to look at: one histogram per metric
        paths.append(_distribution(plt, ok, spec, folder))
    return paths


def _metric_against(plt, ok: list[dict[str, Any]], spec: SweepSpec, f: str, folder: Path) -> Path:
    """``metric_vs_<field>.png``."""
    metric = spec.best
    x = np.array([r[f] for r in ok])
    y = np.array([r[metric] for r in ok])
    fig, ax = plt.subplots(figsize=(7, 4.5))
    levels = np.unique(x)
    if len(levels) < len(x) and len(levels) <= 20:  # repeated values: one box per value
        groups = [y[x == v] for v in levels]
        ax.boxplot(groups, positions=np.arange(len(levels)), widths=0.5)
        ax.set_xticks(np.arange(len(levels)), [f"{v:.4g}" for v in levels])
    else:
        ax.plot(x, y, "o", ms=4, alpha=0.7)
    ax.set_xlabel(_label(f))
    ax.set_ylabel(_label(metric))
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{spec.name}: {metric} against {f} ({len(ok)} runs)")
    return save_figure(fig, folder / f"metric_vs_{_slug(f)}.png")


def _heatmap(plt, ok: list[dict[str, Any]], spec: SweepSpec, folder: Path) -> Path:
    """``heatmap.png``: the mean of the best metric over the first two grid axes, on a log colour scale when
    the metric is positive and spans more than a decade (:data:`LOG_SPAN`); the best cell framed, with a note
    when it lies on the grid's edge (the optimum may lie outside the grid)."""
    metric = spec.best
    fa, fb = spec.grid[0], spec.grid[1]
    grid = np.full((len(fb.values), len(fa.values)), np.nan)
    for i, vb in enumerate(fb.values):
        for j, va in enumerate(fa.values):
            cell = [r[metric] for r in ok if r[fa.field] == va and r[fb.field] == vb]
            if cell:
                grid[i, j] = float(np.mean(cell))
    fig, ax = plt.subplots(figsize=(7, 5.4))
    norm, scale = colour_norm(grid)
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", norm=norm)
    ax.set_xticks(range(len(fa.values)), [f"{v:.4g}" for v in fa.values])
    ax.set_yticks(range(len(fb.values)), [f"{v:.4g}" for v in fb.values])
    ax.set_xlabel(_label(fa.field))
    ax.set_ylabel(_label(fb.field))
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if math.isfinite(grid[i, j]):  # dark text on the bright end of viridis
                ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", fontsize=8,
                        color="k" if im.norm(grid[i, j]) > 0.6 else "w")  # fmt: skip
    fig.colorbar(im, ax=ax, label=f"{_label(metric)} (mean, {scale} colour scale)")
    best = np.unravel_index(np.nanargmax(grid) if spec.goal == "max" else np.nanargmin(grid), grid.shape)
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((best[1] - 0.5, best[0] - 0.5), 1.0, 1.0, fill=False, ec="red", lw=2.0,
                           label=f"best ({spec.goal})"))  # fmt: skip
    note = edge_note((int(best[1]), int(best[0])), (fa, fb))
    if note:
        import textwrap

        fig.text(0.5, 0.02, textwrap.fill(note, 95), ha="center", va="bottom", fontsize=8, color="tab:red")
        fig.subplots_adjust(bottom=0.22)
    ax.set_title(f"{spec.name}: {metric} (best framed in red)")
    return save_figure(fig, folder / "heatmap.png")


#: a positive metric whose largest value is more than this many times its smallest is coloured on a log scale
LOG_SPAN = 10.0


def colour_norm(values: np.ndarray):
    """(matplotlib norm, ``"log"`` or ``"linear"``) for a heatmap of ``values``: logarithmic when every finite
    value is positive and they span more than :data:`LOG_SPAN` (a decade), else linear over their range."""
    from matplotlib.colors import LogNorm, Normalize

    finite_values = values[np.isfinite(values)]
    lo, hi = float(finite_values.min()), float(finite_values.max())
    if lo > 0 and hi > LOG_SPAN * lo:
        return LogNorm(vmin=lo, vmax=hi), "log"
    return Normalize(vmin=lo, vmax=hi), "linear"


def edge_note(best: tuple[int, ...], axes: tuple) -> str:
    """The note for a best cell on the edge of the grid: ``best`` its index along each of ``axes`` (grid
    :class:`~usv_mujoco.sweep.spec.Axis`), the note names each axis at whose end it lies; "" inside the grid."""
    ends = []
    for k, axis in zip(best, axes):
        values = axis.values
        if len(values) > 1 and k in (0, len(values) - 1):
            ends.append(f"{axis.field} = {values[k]:.4g} ({'lowest' if k == 0 else 'highest'} value)")
    if not ends:
        return ""
    return f"best cell on the grid's edge at {' and '.join(ends)}: the optimum may lie outside the grid"


def _best(plt, rows: list[dict[str, Any]], spec: SweepSpec, folder: Path) -> Path:
    """``best.png``: the ten best runs by the best metric, with their varied fields."""
    metric = spec.best
    best = best_rows(rows, spec, n=10)
    fig, ax = plt.subplots(figsize=(10, 0.8 + 0.35 * len(best)))
    values = [r[metric] for r in best]
    ax.plot(values, range(len(best)), "o", color="tab:blue")
    for k, v in enumerate(values):
        ax.annotate(f"{v:.4g}", (v, k), textcoords="offset points", xytext=(6, -3), fontsize=8)
    labels = [r["id"] + "  " + ", ".join(f"{f.split('.')[-1]}={r[f]:.3g}" for f in spec.fields) for r in best]
    ax.set_yticks(range(len(best)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.grid(True, axis="x", alpha=0.3)
    ax.set_xlabel(_label(metric))
    ax.set_title(f"{spec.name}: best {len(best)} runs by {metric} ({spec.goal})", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, folder / "best.png")


def _distribution(plt, ok: list[dict[str, Any]], spec: SweepSpec, folder: Path) -> Path:
    """``distribution.png``: a histogram of each metric (at most six) over the finished runs."""
    shown = [m for m in spec.metrics if any(finite(r.get(m)) for r in ok)][:6]
    cols = min(3, len(shown))
    nrows = -(-len(shown) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3 * nrows), squeeze=False)
    for ax, m in zip(axes.ravel(), shown):
        v = np.array([r[m] for r in ok if finite(r.get(m))])
        ax.hist(v, bins=min(30, max(5, len(v) // 3)), color="tab:blue", alpha=0.8)
        ax.axvline(float(np.median(v)), color="k", ls="--", lw=1, label=f"median {np.median(v):.4g}")
        ax.set_xlabel(_label(m))
        ax.set_ylabel("runs")
        ax.legend(fontsize=8)
    for ax in axes.ravel()[len(shown) :]:
        ax.set_visible(False)
    fig.suptitle(f"{spec.name}: distribution over {len(ok)} runs")
    fig.tight_layout()
    return save_figure(fig, folder / "distribution.png")


#: units of the sweep's own metrics (:mod:`usv_mujoco.sweep.runner`) and of the scenario fields the plots label;
#: a metric that is a summary value has its unit from the summary's schema (:func:`summary_units.unit_of`)
UNITS = {"speed.itae": "m/s·s²", "speed.rms_error": "m/s", "speed.max_settling_time": "s",
         "speed.max_overshoot": SCHEMA["speed_tracking[*].overshoot_percent"], "drive.speed": "m/s",
         "environment.wind.speed": "m/s", "environment.current.speed": "m/s", "environment.waves.period": "s",
         "autopilot.speed_kp": "N per m/s", "autopilot.speed_ki": "N per m",
         "autopilot.heading_kp": "N m/rad"}  # fmt: skip


def _label(name: str) -> str:
    unit = UNITS.get(name) or unit_of(name) or ("-" if name.startswith("vessel.scale.") else None)
    return f"{name} [{unit}]" if unit else name


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
