"""A run's summary (``summary.json``): final state, extremes, thruster statistics; JSON-safe writing."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io import output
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
