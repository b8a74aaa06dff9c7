"""What a sweep leaves for people: results.csv (and results.parquet with pyarrow), plots, a summary table.

Plots (PNG, in the output folder): ``metric_vs_<field>.png`` for the best
metric against each varied field (points; box plots when a value repeats,
as with replicates or a grid beside random axes), ``heatmap.png`` of the best
metric over the first two grid axes (mean over the rest), ``best.png`` the
best runs by the best metric, and ``distribution.png`` (random axes or
replicates) a histogram of each metric.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io.output import save_figure, write_text
from usv_mujoco.sweep.spec import SweepSpec

__all__ = ["best_rows", "export_table", "plot_sweep", "summary_lines"]


def export_table(rows: list[dict[str, Any]], columns: tuple[str, ...], folder: Path) -> list[Path]:
    """results.csv (always) and results.parquet (when pyarrow is installed); empty cells for undefined values."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow(["" if r.get(c) is None else r.get(c) for c in columns])
    paths = [write_text(folder / "results.csv", buf.getvalue())]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    from usv_mujoco.io.output import atomic_write

    table = pa.table({c: [r.get(c) for r in rows] for c in columns})
    paths.append(atomic_write(folder / "results.parquet", lambda fh: pq.write_table(table, fh)))
    return paths


def best_rows(rows: list[dict[str, Any]], spec: SweepSpec, n: int = 5) -> list[dict[str, Any]]:
    """The ``n`` best finished runs by ``spec.best`` (``spec.goal``); runs without the metric are left out."""
    ok = [r for r in rows if r.get("status") == "ok" and _finite(r.get(spec.best))]
    return sorted(ok, key=lambda r: r[spec.best], reverse=spec.goal == "max")[:n]


def summary_lines(rows: list[dict[str, Any]], spec: SweepSpec, total: int) -> list[str]:
    """A few lines for the terminal: counts, the best metric's spread, the best runs."""
    status = {s: sum(r.get("status") == s for r in rows) for s in ("ok", "error", "failed")}
    lines = [f"{len(rows)}/{total} runs: {status['ok']} ok, {status['error']} error, {status['failed']} failed"]
    values = np.array([r[spec.best] for r in rows if r.get("status") == "ok" and _finite(r.get(spec.best))])
    if values.size:
        lines.append(f"{spec.best}: min {values.min():.4g}, median {np.median(values):.4g}, max {values.max():.4g}")
        lines.append(f"best by {spec.best} ({spec.goal}):")
        for r in best_rows(rows, spec):
            varied = ", ".join(f"{f} = {r[f]:.4g}" for f in spec.fields)
            lines.append(f"  {r['id']}  {spec.best} = {r[spec.best]:.4g}" + (f"  ({varied})" if varied else ""))
    return lines


def plot_sweep(rows: list[dict[str, Any]], spec: SweepSpec, folder: Path) -> list[Path]:
    """The plots of the module docstring; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r.get("status") == "ok" and _finite(r.get(spec.best))]
    if not ok:
        return []
    paths = []
    metric = spec.best
    for f in spec.fields:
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
        paths.append(save_figure(fig, folder / f"metric_vs_{_slug(f)}.png"))
    if len(spec.grid) >= 2:
        fa, fb = spec.grid[0], spec.grid[1]
        grid = np.full((len(fb.values), len(fa.values)), np.nan)
        for i, vb in enumerate(fb.values):
            for j, va in enumerate(fa.values):
                cell = [r[metric] for r in ok if r[fa.field] == va and r[fb.field] == vb]
                if cell:
                    grid[i, j] = float(np.mean(cell))
        fig, ax = plt.subplots(figsize=(7, 5))
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(fa.values)), [f"{v:.4g}" for v in fa.values])
        ax.set_yticks(range(len(fb.values)), [f"{v:.4g}" for v in fb.values])
        ax.set_xlabel(_label(fa.field))
        ax.set_ylabel(_label(fb.field))
        middle = np.nanmin(grid) + 0.6 * (np.nanmax(grid) - np.nanmin(grid))
        for i in range(grid.shape[0]):
            for j in range(grid.shape[1]):
                if math.isfinite(grid[i, j]):  # dark text on the bright end of viridis
                    ax.text(j, i, f"{grid[i, j]:.3g}", ha="center", va="center", fontsize=8,
                            color="k" if grid[i, j] > middle else "w")  # fmt: skip
        fig.colorbar(im, ax=ax, label=f"{_label(metric)} (mean)")
        ax.set_title(f"{spec.name}: {metric}")
        paths.append(save_figure(fig, folder / "heatmap.png"))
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
    paths.append(save_figure(fig, folder / "best.png"))
    if spec.random or spec.replicates > 1:  # a distribution to look at: one histogram per metric
        shown = [m for m in spec.metrics if any(_finite(r.get(m)) for r in ok)][:6]
        cols = min(3, len(shown))
        nrows = -(-len(shown) // cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3 * nrows), squeeze=False)
        for ax, m in zip(axes.ravel(), shown):
            v = np.array([r[m] for r in ok if _finite(r.get(m))])
            ax.hist(v, bins=min(30, max(5, len(v) // 3)), color="tab:blue", alpha=0.8)
            ax.axvline(float(np.median(v)), color="k", ls="--", lw=1, label=f"median {np.median(v):.4g}")
            ax.set_xlabel(_label(m))
            ax.set_ylabel("runs")
            ax.legend(fontsize=8)
        for ax in axes.ravel()[len(shown) :]:
            ax.set_visible(False)
        fig.suptitle(f"{spec.name}: distribution over {len(ok)} runs")
        fig.tight_layout()
        paths.append(save_figure(fig, folder / "distribution.png"))
    return paths


#: units of the metrics and fields the plots label (others are shown by name only)
UNITS = {"speed.itae": "m/s·s²", "speed.rms_error": "m/s", "speed.max_settling_time": "s",
         "speed.max_overshoot": "-", "final.u": "m/s", "final.v": "m/s", "final.x": "m", "final.y": "m",
         "final.yaw_deg": "deg", "distance_travelled": "m", "max_speed": "m/s", "drive.speed": "m/s",
         "environment.wind.speed": "m/s", "environment.current.speed": "m/s", "environment.waves.period": "s",
         "autopilot.speed_kp": "N per m/s", "autopilot.speed_ki": "N per m",
         "autopilot.heading_kp": "N m/rad"}  # fmt: skip


def _label(name: str) -> str:
    unit = UNITS.get(name) or ("-" if name.startswith("vessel.scale.") else None)
    return f"{name} [{unit}]" if unit else name


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)
