"""The unit of every key of ``summary.json``: the documented schema, written into the file as its ``units``.

Conventions: SI (m, s, m/s, N), angles in degrees for people (as on the
command line: ``final.yaw_deg``, ``overshoot_deg``; the log keeps radians),
percentages named ``_percent``. A key path is dotted, a list's items are
``[*]`` and a thruster's or sensor's name ``*``: ``thrusters.*.mean_thrust``,
``speed_tracking[*].settling_time``. :func:`units_of` gives the unit of each
leaf of a summary; a key the schema does not know is an error (so that a new
figure cannot be written without its unit).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

__all__ = ["SCHEMA", "unit_of", "units_of"]

_COMMAND = "the thruster's command unit ([-] normalised, N for newtons)"
_TRACKING = {  # one step's figures, in the tracked signal's unit U
    "setpoint": "U", "initial": "U", "t_step": "s", "rise_time": "s", "settling_time": "s", "settled": "bool",
    "overshoot_percent": "% of the step", "peak_time": "s", "steady_state_error": "U",
    "steady_state_error_percent": "% of the setpoint", "band_percent": "% of the step",
    "rms_error_after_settling": "U",
}  # fmt: skip

#: key path pattern → unit
SCHEMA: dict[str, str] = {
    "final.t": "s", "final.x": "m", "final.y": "m", "final.z": "m", "final.u": "m/s", "final.v": "m/s",
    "final.w": "m/s", "final.roll_deg": "deg", "final.pitch_deg": "deg", "final.yaw_deg": "deg",
    "final.p_deg_s": "deg/s", "final.q_deg_s": "deg/s", "final.r_deg_s": "deg/s",
    "samples": "log rows", "max_speed": "m/s", "max_abs_roll_deg": "deg", "max_abs_pitch_deg": "deg",
    "distance_travelled": "m",
    "thrusters.*.mean_thrust": "N", "thrusters.*.max_abs_command": _COMMAND, "thrusters.*.saturated_fraction": "-",
    "scenario": "name", "model": "path or built-in name", "dt": "s", "log_every": "physics steps per log row",
    "duration": "s", "requested_duration": "s", "control_period": "s", "steps": "physics steps", "wall_time": "s",
    "realtime_factor": "simulated s per wall s", "interrupted": "bool", "stop_reason": "text", "error": "text",
    "exit_status": "process exit status", "seed": "integer", "full_submersion": "bool",
    "equilibrium.z": "m", "equilibrium.pitch_deg": "deg",
    "environment.wind": "null: none", "environment.waves": "null: none", "environment.current": "null: none",
    "environment.wind.speed": "m/s", "environment.wind.direction_deg": "deg (towards, ENU from east)",
    "environment.wind.gust_gain": "m/s", "environment.wind.gust_tau": "s",
    "environment.waves.period": "s", "environment.waves.gain": "-",
    "environment.waves.direction_deg": "deg (towards, ENU from east)", "environment.waves.scale": "-",
    "environment.waves.angle_deg": "deg", "environment.waves.ramp_time": "s", "environment.waves.random_phases": "bool",
    "environment.current.speed": "m/s", "environment.current.direction_deg": "deg (towards, ENU from east)",
    "sensor_samples.*": "samples",
    **{f"speed_tracking[*].{k}": v.replace("U", "m/s") for k, v in _TRACKING.items()},
    **{f"heading_tracking[*].{k}": v.replace("U", "deg") for k, v in _TRACKING.items()},
    "heading_tracking[*].overshoot_deg": "deg",
    "waypoints[*].x": "m", "waypoints[*].y": "m", "waypoints[*].closest_approach_m": "m",
    "waypoints[*].time_s": "s",
    "cross_track.legs[*].from[*]": "m", "cross_track.legs[*].to[*]": "m", "cross_track.legs[*].length_m": "m",
    "cross_track.legs[*].max_m": "m", "cross_track.legs[*].rms_m": "m", "cross_track.legs[*].max_beyond_turn_m": "m",
    "cross_track.max_m": "m", "cross_track.rms_m": "m", "cross_track.max_beyond_turn_m": "m",
    "cross_track.turn_in_m": "m", "cross_track.legs": "list",
    "max_abs_command": _COMMAND,
}  # fmt: skip

_NAMED = ("thrusters", "sensor_samples")  # their keys are names: matched as *


def _pattern(path: str) -> str:
    for parent in _NAMED:
        path = re.sub(rf"^{parent}\.[^.\[]+", f"{parent}.*", path)
    return path


def unit_of(path: str) -> str | None:
    """The unit of the summary value at a dotted ``path`` as sweeps name their metrics (``final.u``,
    ``speed_tracking.1.settling_time``: a list's item by its index, ``thrusters.left.mean_thrust``), or None
    when the schema has no such key."""
    return SCHEMA.get(_pattern(re.sub(r"\.\d+(?=\.|$)", "[*]", path)))


def units_of(summary: Mapping[str, Any]) -> dict[str, str]:
    """{key path pattern: unit} for every leaf of ``summary`` (lists' items as ``[*]``, names as ``*``).

    Raises:
        KeyError: a leaf the schema does not know (its path in the message).
    """
    out: dict[str, str] = {}

    def walk(value: Any, path: str) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                walk(v, f"{path}.{k}" if path else str(k))
            return
        if isinstance(value, (list, tuple)) and value:
            for item in value:
                walk(item, f"{path}[*]")
            return
        key = _pattern(path)
        if key not in SCHEMA:
            raise KeyError(f"summary key {path!r} has no unit in usv_mujoco.runs.summary_units.SCHEMA")
        out[key] = SCHEMA[key]

    walk(summary, "")
    return out
