"""What a sweep leaves for people: results.csv (and results.parquet with pyarrow) and a summary table (its
plots: :mod:`usv_mujoco.plots.sweep`)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io.output import write_text
from usv_mujoco.sweep.spec import SweepSpec

__all__ = ["best_rows", "export_table", "finite", "summary_lines"]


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
    ok = [r for r in rows if r.get("status") == "ok" and finite(r.get(spec.best))]
    return sorted(ok, key=lambda r: r[spec.best], reverse=spec.goal == "max")[:n]


def summary_lines(rows: list[dict[str, Any]], spec: SweepSpec, total: int) -> list[str]:
    """A few lines for the terminal: counts, the best metric's spread, the best runs."""
    status = {s: sum(r.get("status") == s for r in rows) for s in ("ok", "error", "failed")}
    lines = [f"{len(rows)}/{total} runs: {status['ok']} ok, {status['error']} error, {status['failed']} failed"]
    values = np.array([r[spec.best] for r in rows if r.get("status") == "ok" and finite(r.get(spec.best))])
    if values.size:
        lines.append(f"{spec.best}: min {values.min():.4g}, median {np.median(values):.4g}, max {values.max():.4g}")
        lines.append(f"best by {spec.best} ({spec.goal}):")
        for r in best_rows(rows, spec):
            varied = ", ".join(f"{f} = {r[f]:.4g}" for f in spec.fields)
            lines.append(f"  {r['id']}  {spec.best} = {r[spec.best]:.4g}" + (f"  ({varied})" if varied else ""))
    return lines


def finite(v: Any) -> bool:
    """A finite number (a metric a run has)."""
    return isinstance(v, (int, float)) and math.isfinite(v)
