"""Closed-loop runs: the setpoint schedule fed to the autopilot and the tracking report.

A scenario's autopilot drive (:class:`usv_mujoco.runs.scenario.Drive`: constant
speed/heading setpoints, a schedule of setpoint steps, waypoints) becomes a
:class:`SetpointSchedule` around the Autopilot (:func:`usv_mujoco.runs.prepare.closed_loop`).

The summary gains ``speed_tracking``, a list with one entry per speed step
(``setpoint`` [m/s], ``rise_time`` [s], ``settling_time`` [s] (±2 %),
``overshoot_percent``, ``steady_state_error`` [m/s], and the RMS speed error
after settling [m/s]) computed from the log, and ``heading_tracking`` for
heading steps (the same in degrees, and ``overshoot_deg``); with waypoints
``waypoints`` (closest approach to each) and ``cross_track``. Units of every
key: :mod:`usv_mujoco.runs.summary_units`. The plot ``scope.png`` of speed and
setpoint, commands and thrust versus time is :func:`usv_mujoco.plots.run.plot_scope`'s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from usv_mujoco.analysis.metrics import cross_track, rms_error_after, step_metrics
from usv_mujoco.errors import UsvError
from usv_mujoco.io.numbers import parse_decimal
from usv_mujoco.physics.frames import wrap_angle
from usv_mujoco.runs.log import Recorder
from usv_mujoco.runs.scenario_parts import MAX_WAYPOINT_COORDINATE


def parse_waypoints(text: str) -> list[tuple[float, float]]:
    """``"x1,y1;x2,y2;..."`` (world ENU metres) → [(x1, y1), ...]; empty parts are skipped.

    Raises:
        UsvError: a part that is not two numbers, a non-finite or huge coordinate, or no pair at all.
    """
    points = []
    for part in text.split(";"):
        part = part.strip()
        if not part:
            continue
        xy = part.split(",")
        if len(xy) != 2:
            raise UsvError(f"--waypoints expects x1,y1;x2,y2;... got {text!r}")
        try:
            x, y = parse_decimal(xy[0]), parse_decimal(xy[1])
        except ValueError:
            raise UsvError(f"--waypoints: {part!r} is not a pair of numbers") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise UsvError(f"--waypoints: coordinates must be finite, got {part!r}")
        if max(abs(x), abs(y)) > MAX_WAYPOINT_COORDINATE:
            raise UsvError(f"--waypoints: coordinates must be within ±{MAX_WAYPOINT_COORDINATE:g} m, got {part!r}")
        points.append((x, y))
    if not points:
        raise UsvError("--waypoints needs at least one x,y pair")
    return points


class SetpointSchedule:
    """Time-varying setpoints fed to the Autopilot before each control step.

    A step at t0 [s] is due from ``t0 - DUE_EARLY`` on (a control period starting a rounding error before
    t0 takes it).
    """

    DUE_EARLY = 1e-6  # [s]

    def __init__(self, autopilot, speed_steps=(), heading_steps=()) -> None:
        """``autopilot``: what takes the setpoints (``set_speed``, ``set_heading``, ``commands``: the
        :class:`~usv_mujoco.controllers.autopilot.Autopilot`); steps: (t [s], speed [m/s]) and (t [s], heading
        [rad]) pairs in time order."""
        self.autopilot = autopilot
        self.speed_steps = tuple(speed_steps)
        self.heading_steps = tuple(heading_steps)

    def speed_at(self, t: float) -> float | None:
        value = None
        for t0, u in self.speed_steps:
            if t >= t0 - self.DUE_EARLY:
                value = u
        return value

    def heading_at(self, t: float) -> float | None:
        value = None
        for t0, psi in self.heading_steps:
            if t >= t0 - self.DUE_EARLY:
                value = psi
        return value

    def next_change(self, t: float) -> float:
        """The first time after ``t`` [s] from which another step is due (inf: none); the setpoints that
        :meth:`apply` gives are the same at every time in between."""
        due = [t0 - self.DUE_EARLY for t0, _ in (*self.speed_steps, *self.heading_steps)]
        return min((d for d in due if d > t), default=math.inf)

    def apply(self, t: float) -> None:
        """Give the autopilot the setpoints due at ``t`` [s]."""
        if self.speed_steps:
            self.autopilot.set_speed(self.speed_at(t))
        if self.heading_steps:
            self.autopilot.set_heading(self.heading_at(t))

    def commands(self, t: float, x: float, y: float, yaw: float, u: float, v: float, r: float) -> dict[str, float]:
        self.apply(t)
        return self.autopilot.commands(t, x, y, yaw, u, v, r)


class ScenarioReport:
    """Computes the tracking figures from a finished log."""

    def __init__(self, speed_steps, heading_steps, waypoints=None) -> None:
        self.speed_steps = tuple(speed_steps)
        self.heading_steps = tuple(heading_steps)
        self.waypoints = waypoints

    def __call__(self, rec: Recorder) -> dict[str, Any]:
        t, u, yaw = rec.column("t"), rec.column("u"), rec.column("yaw")
        out: dict[str, Any] = {}
        steps = []
        ends = [s[0] for s in self.speed_steps[1:]] + [float(t[-1]) + 1.0]
        prev = float(u[0])
        for (t0, sp), t1 in zip(self.speed_steps, ends):
            window = (t >= t0 - 1e-6) & (t < t1 - 1e-6)
            if np.count_nonzero(window) < 3 or abs(sp - prev) < 1e-9:
                continue
            m = step_metrics(t[window], u[window], sp, float(t[window][0]), y0=prev)
            settle = m.get("settling_time")
            if settle is not None:
                m["rms_error_after_settling"] = rms_error_after(t[window], u[window], sp, t0 + float(settle))
            m["t_step"] = t0
            steps.append(m)
            prev = sp
        if steps:
            out["speed_tracking"] = steps
        hsteps = []
        ends = [s[0] for s in self.heading_steps[1:]] + [float(t[-1]) + 1.0]
        unwrapped = np.unwrap(yaw)
        for (t0, psi), t1 in zip(self.heading_steps, ends):
            window = (t >= t0 - 1e-6) & (t < t1 - 1e-6)
            if np.count_nonzero(window) < 3:
                continue
            y = unwrapped[window]
            # bring the setpoint to the branch of the unwrapped heading at the step
            target = y[0] + wrap_angle(psi - y[0])
            if abs(target - y[0]) < math.radians(1.0):
                continue  # holding a heading, not a step
            m = step_metrics(t[window], np.degrees(y), math.degrees(target), float(t[window][0]), y0=math.degrees(y[0]))
            peak = np.max(np.degrees(y)) if target >= y[0] else -np.min(np.degrees(y))
            m["overshoot_deg"] = max(
                0.0, float(peak - (math.degrees(target) if target >= y[0] else -math.degrees(target)))
            )
            m["t_step"] = t0
            hsteps.append(m)
        if hsteps:
            out["heading_tracking"] = hsteps
        if self.waypoints:
            # visited in order: each closest approach is searched after the previous one
            x, yy = rec.column("x"), rec.column("y")
            start = 0
            visits = []
            for wx, wy in self.waypoints:
                d = np.hypot(x[start:] - wx, yy[start:] - wy)
                k = int(np.argmin(d))
                visits.append({"x": wx, "y": wy, "closest_approach_m": float(d[k]), "time_s": float(t[start + k])})
                start += k
            out["waypoints"] = visits
            if "waypoint" in rec.index:
                out["cross_track"] = cross_track(x, yy, rec.column("waypoint"), self.waypoints)
        cmd_cols = [c for c in rec.columns if c.startswith("cmd_")]
        out["max_abs_command"] = float(max(np.max(np.abs(rec.column(c))) for c in cmd_cols)) if cmd_cols else 0.0
        return out
