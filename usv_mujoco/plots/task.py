"""task.png: what a VRX task run did, at a glance.

Left, the track in world ENU [m] with each goal pose (a marker and a heading
arrow, numbered in wayfinding order), the start and the end. Right, over
time [s]: the pose error to each goal [m + rad-weighted, VRX's
d + 0.75^d e_ψ or d alone] with each goal's minimum marked, and the running
score below it; the initial and ready states are shaded, the running one
white. The title names the task, the run, the score and the controller.

Acoustic perception: the track with the pinger (revealed after the run) and the circle at the surface within
which the vessel is within the 3-D tolerance of it; the distance to the pinger over time with the tolerance,
and the score (the running time) up to the finish. Scan-dock-deliver: the dock, its bays in their placards'
colours, the light buoy and the shots; the score and the bay docked in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from usv_mujoco.io import output

__all__ = ["TaskFigure", "draw_task", "plot_task"]

#: smallest span of the error axes [m]: a pose held to a centimetre is not drawn as a violent oscillation
MIN_ERROR_SPAN = 0.05


@dataclass(frozen=True)
class TaskFigure:
    """What ``task.png`` draws, as plain data (a plot helper draws it in another process: it is pickled).

    Attributes:
        recorder: the run's log (``t``, ``x``, ``y`` [s, m], ``pose_error[_i]``, ``score``).
        info: the :class:`usv_mujoco.tasks.runner.TaskInfo` (goals in ENU, clock, scoring variant).
        score, score_2019: the VRX score and the 2019 metric; controller: which controller drove.
        run_line: the line naming the model and the environment (:func:`usv_mujoco.plots.run.describe_run`).
    """

    recorder: Any
    info: Any
    score: float
    score_2019: float
    controller: str
    run_line: str
    pinger: tuple[float, float, float] | None = None
    finish_time: float | None = None
    course: Any = None
    animals: Any = None
    track: Any = None
    perception: Any = None
    scan_dock: Any = None

    @classmethod
    def of(cls, outcome) -> TaskFigure:
        """The figure of a :class:`usv_mujoco.tasks.runner.TaskOutcome`."""
        from usv_mujoco.plots.run import describe_run

        result = outcome.result  # the second line names the model (VRX 1, VRX 2, identified) and the environment
        return cls(result.recorder, outcome.info, outcome.score, outcome.score_2019, outcome.controller,
                   describe_run(result.scenario, result.simulation.params), outcome.pinger, outcome.finish_time,
                   outcome.course, outcome.animals, outcome.track, outcome.perception,
                   outcome.scan_dock)  # fmt: skip


def plot_task(outcome, out_dir: str | Path) -> Path:
    """Write ``out_dir/task.png`` for a :class:`usv_mujoco.tasks.runner.TaskOutcome`; its path."""
    return draw_task(TaskFigure.of(outcome), out_dir)


def draw_task(figure: TaskFigure, out_dir: str | Path, should_stop=None) -> Path:  # noqa: ARG001 - one figure
    """Write ``out_dir/task.png`` for ``figure``; its path (a job of :func:`usv_mujoco.runs.outputs.write_plots`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from usv_mujoco.plots.run import wrap_title

    if figure.pinger is not None:
        return _draw_acoustic(figure, Path(out_dir), plt, wrap_title)
    if figure.course is not None:
        return _draw_path(figure, Path(out_dir), plt, wrap_title)
    if figure.animals is not None:
        return _draw_wildlife(figure, Path(out_dir), plt, wrap_title)
    if figure.track is not None:
        return _draw_tracking(figure, Path(out_dir), plt, wrap_title)
    if figure.perception is not None:
        return _draw_perception(figure, Path(out_dir), plt, wrap_title)
    if figure.scan_dock is not None:
        return _draw_scan_dock(figure, Path(out_dir), plt, wrap_title)
    rec, info = figure.recorder, figure.info
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    goals = info.goals_enu
    names = rec.columns
    errors = ([rec.column("pose_error")] if "pose_error" in names
              else [rec.column(f"pose_error_{i + 1}") for i in range(len(goals))])  # fmt: skip
    terms = "d + 0.75^d e_ψ" if info.head_error else "d (head error off)"
    fig, track, error_ax, score_ax = _track_and_two_panels(plt, wrap_title(
        f"{info.kind} run {info.run}: score {figure.score:.4g} ({terms}; 2019 metric {figure.score_2019:.4g}) — "
        f"{figure.controller}", figure.run_line, width=130))  # fmt: skip
    _draw_track(track, x, y)
    span = max(np.ptp(np.r_[x, [g[0] for g in goals]]), np.ptp(np.r_[y, [g[1] for g in goals]]), 4.0)
    arrow = 0.08 * span
    for i, (gx, gy, gyaw) in enumerate(goals):
        track.plot(gx, gy, "*", color="black", ms=12, label="goal pose" if i == 0 else None)
        track.annotate("", (gx + arrow * math.cos(gyaw), gy + arrow * math.sin(gyaw)), (gx, gy),
                       arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5})  # fmt: skip
        if len(goals) > 1:
            track.annotate(f" {i + 1}", (gx, gy), fontsize=11, fontweight="bold")
    _finish_track(track, "track and goal poses (arrow: goal heading)")

    clock = info.clock
    for ax in (error_ax, score_ax):
        _shade_states(ax, t, clock)
    error_ax.text(0.005, 0.97, "initial | ready | running", transform=error_ax.transAxes, va="top", fontsize=8)
    running = (t > clock.start) & (t <= clock.end)
    top = 0.0
    for i, e in enumerate(errors):
        label = "pose error" if len(errors) == 1 else f"goal {i + 1}"
        (line,) = error_ax.plot(t, e, lw=1.0, label=label)
        shown = e[running & np.isfinite(e)]
        if shown.size:
            k = int(np.argmin(np.where(running & np.isfinite(e), e, np.inf)))
            error_ax.plot(t[k], e[k], "v", color=line.get_color(), label=f"min {e[k]:.3g}")
            top = max(top, float(np.max(shown)))
    error_ax.set_ylim(0.0, max(MIN_ERROR_SPAN, 1.05 * top))
    error_ax.set_ylabel("pose error [m]" if not info.head_error else "pose error d + 0.75^d e_ψ [m, rad]")
    error_ax.set_title("pose error while running (axis: running range)")
    error_ax.legend(loc="upper right", fontsize=8, ncol=2)
    score = rec.column("score")
    score_ax.plot(t, score, color="tab:purple", lw=1.2)
    finite = score[np.isfinite(score)]
    if finite.size:
        score_ax.set_ylim(0.0, max(MIN_ERROR_SPAN, 1.05 * float(np.max(finite))))
    score_ax.set_ylabel("score so far")
    score_ax.set_xlabel("t [s]")
    return _saved(fig, Path(out_dir))


def _track_and_two_panels(plt, title: str):
    """(figure, track axes on the left, upper and lower right axes) of a task.png, titled ``title``."""
    fig = plt.figure(figsize=(13, 6.2))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.25), height_ratios=(1.6, 1.0))
    track, upper, lower = fig.add_subplot(grid[:, 0]), fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    fig.suptitle(title)
    return fig, track, upper, lower


def _track_and_panel(plt, title: str):
    """(figure, track axes on the left, one axes on the right) of a task.png, titled ``title``."""
    fig = plt.figure(figsize=(13, 6.2))
    grid = fig.add_gridspec(1, 2, width_ratios=(1.0, 1.25))
    track, panel = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    fig.suptitle(title)
    return fig, track, panel


def _draw_track(track, x, y, end: bool = True) -> None:
    """The track [m] world ENU, its start and (``end``) its end."""
    track.plot(x, y, color="tab:blue", lw=1.2, label="track")
    track.plot(x[0], y[0], "o", color="tab:green", label="start")
    if end:
        track.plot(x[-1], y[-1], "s", color="tab:red", label="end")


def _finish_track(track, title: str) -> None:
    """Equal axes in world ENU [m], ``title``, grid and legend of the track panel."""
    track.set_aspect("equal", adjustable="datalim")
    track.set_xlabel("x (east) [m]")
    track.set_ylabel("y (north) [m]")
    track.set_title(title)
    track.grid(alpha=0.3)
    track.legend(loc="best", fontsize=8)


def _shade_states(ax, t, clock) -> None:
    """The initial and ready states shaded over time ``t`` [s] (running white), and a grid."""
    ax.axvspan(t[0], min(clock.initial, t[-1]), color="0.85", lw=0)
    ax.axvspan(min(clock.initial, t[-1]), min(clock.start, t[-1]), color="0.93", lw=0)
    ax.grid(alpha=0.3)


def _draw_acoustic(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of acoustic perception (module docstring)."""
    assert figure.pinger is not None
    rec, info = figure.recorder, figure.info
    t, x, y, z = rec.column("t"), rec.column("x"), rec.column("y"), rec.column("z")
    px, py, pz = figure.pinger
    tolerance = float(info.goal_tolerance)
    done = (f"within {tolerance:g} m at t = {figure.finish_time:.2f} s" if figure.finish_time is not None
            else f"never within {tolerance:g} m")  # fmt: skip
    fig, track, dist_ax, score_ax = _track_and_two_panels(plt, wrap_title(
        f"{info.kind} run {info.run}: score {figure.score:.4g} s ({done}) — {figure.controller}", figure.run_line,
        width=130))  # fmt: skip
    _draw_track(track, x, y)
    track.plot(px, py, "X", color="black", ms=11, label=f"pinger ({-pz:g} m under the surface)")
    reach = math.sqrt(max(tolerance**2 - (float(np.median(z)) - pz) ** 2, 0.0))
    ring = np.linspace(0.0, 2 * math.pi, 181)
    track.plot(px + reach * np.cos(ring), py + reach * np.sin(ring), "k--", lw=1,
               label=f"within {tolerance:g} m (3-D) at the hull's height")  # fmt: skip
    _finish_track(track, "track and the pinger (not told to the controller)")
    for ax in (dist_ax, score_ax):
        _shade_states(ax, t, info.clock)
    dist_ax.plot(t, rec.column("pinger_distance"), lw=1.2, color="tab:blue", label="distance to the pinger (3-D)")
    dist_ax.axhline(tolerance, color="tab:red", lw=1, ls="--", label=f"goal tolerance {tolerance:g} m")
    dist_ax.set_ylim(0.0, None)
    dist_ax.set_ylabel("distance [m]")
    dist_ax.set_title("distance from base_link to the pinger")
    dist_ax.text(0.005, 0.97, "initial | ready | running", transform=dist_ax.transAxes, va="top", fontsize=8)
    dist_ax.legend(loc="upper right", fontsize=8)
    score_ax.plot(t, rec.column("score"), color="tab:purple", lw=1.2)
    score_ax.set_ylim(0.0, None)
    score_ax.set_ylabel("score so far [s]")
    score_ax.set_xlabel("t [s]")
    return _saved(fig, out_dir)


#: an animal's colour by its goal
_GOAL_COLOURS = {"avoid": "tab:red", "circumnavigate_clockwise": "tab:orange",
                 "circumnavigate_counterclockwise": "tab:green"}  # fmt: skip


def _draw_wildlife(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of wildlife encounter: the track among the animals' own tracks (the 10 m engagement circle
    at each one's last position), and the distance to each animal over time with the score."""
    rec, info = figure.recorder, figure.info
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    done = sum(a["done"] for a in figure.animals)
    title = wrap_title(f"{info.kind} run {info.run}: score {figure.score:.4g} s ({done} of "
                       f"{len(figure.animals)} animals avoided or circled) — {figure.controller}",
                       figure.run_line, width=130)  # fmt: skip
    fig, track, dist_ax = _track_and_panel(plt, title)
    _draw_track(track, x, y, end=False)
    running = t > info.clock.initial
    _shade_states(dist_ax, t, info.clock)
    for a in figure.animals:
        name, colour = a["name"], _GOAL_COLOURS[a["goal"]]
        ax_, ay_ = rec.column(f"{name}_x")[running], rec.column(f"{name}_y")[running]
        goal = a["goal"].replace("circumnavigate_", "circle ")
        label = f"{name} ({goal}: {a['state']})"
        track.plot(ax_, ay_, "-", color=colour, lw=2)
        track.plot(ax_[-1], ay_[-1], "o", color=colour, mec="k", ms=7, label=label)
        track.add_patch(plt.Circle((ax_[-1], ay_[-1]), 10.0, fill=False, ls="--", color=colour, lw=0.8))
        distance = np.hypot(x - rec.column(f"{name}_x"), y - rec.column(f"{name}_y"))
        dist_ax.plot(t[running], distance[running], color=colour, lw=1.1, label=f"to {name}")
    _finish_track(track, "track and the animals (10 m engagement circles)")
    dist_ax.axhline(10.0, color="0.3", ls=":", lw=1, label="engagement distance")
    score_ax = dist_ax.twinx()
    score_ax.plot(t, rec.column("score"), color="tab:purple", lw=1.4, label="score [s]")
    score_ax.set_ylabel("score [s] (lower is better)")
    dist_ax.set_ylim(0.0, 60.0)
    dist_ax.set_xlabel("t [s]")
    dist_ax.set_ylabel("distance from base_link [m]")
    lines, labels = dist_ax.get_legend_handles_labels()
    more, more_labels = score_ax.get_legend_handles_labels()
    dist_ax.legend(lines + more, labels + more_labels, loc="upper right", fontsize=8)
    return _saved(fig, out_dir)


def _saved(fig, out_dir: Path) -> Path:
    """``fig`` laid out and written as ``out_dir/task.png``; its path."""
    fig.tight_layout()
    return output.save_figure(fig, out_dir / "task.png", dpi=90)


def _time_panel_saved(fig, ax, t: np.ndarray, ylabel: str, out_dir: Path) -> Path:
    """The time panel ``ax`` finished (t from 0 to the run's end [s], ``ylabel``, its legend), then :func:`_saved`."""
    ax.set_xlim(0.0, float(t[-1]))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="upper left", fontsize=8)
    return _saved(fig, out_dir)


def _draw_perception(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of perception: where each object was shown (its type's colour, its error) around the vessel and
    the reports; the score and the attempt balance over time."""
    from usv_mujoco.sensors.geodesy import to_enu
    from usv_mujoco.world.objects import CATALOGUE

    rec, info, p = figure.recorder, figure.info, figure.perception
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    title = wrap_title(f"{info.kind} run {info.run}: score {figure.score:.4g} m (mean error) — "
                       f"{figure.controller}", figure.run_line, width=130)  # fmt: skip
    fig, ax, score_ax = _track_and_panel(plt, title)
    _draw_track(ax, x, y, end=False)
    for o in p["objects"]:
        if o["x"] is None:
            continue
        colour = CATALOGUE[o["type"]].rgba[:3]
        marker = "s" if "marker" in o["type"] else "o"
        ax.plot(o["x"], o["y"], marker, color=colour, mec="k", ms=9)
        ax.annotate(f" {o['error']:.2g}", (o["x"], o["y"]), fontsize=8)
    for k, r in enumerate(p["reports"]):
        rx, ry, _ = to_enu(r["latitude"], r["longitude"], 0.0, info.origin)
        ax.plot(rx, ry, "x" if r["accepted"] else "+", color="black", ms=7,
                label=("report" if k == 0 else None))  # fmt: skip
    _finish_track(ax, "objects shown (square: marker; their error [m]) and reports")
    _shade_states(score_ax, t, info.clock)
    score_ax.plot(t, rec.column("score"), color="tab:purple", lw=1.4, label="score: errors summed, then their mean")
    score_ax.plot(t, rec.column("balance"), color="tab:blue", lw=1.0, ls="--", label="attempt balance")
    return _time_panel_saved(fig, score_ax, t, "[m], attempts", out_dir)


def _draw_scan_dock(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of scan-dock-deliver: the track, the dock's blocks and bays (numbered, the correct one starred,
    each in its placard's colour), the light buoy and where the shots left; the score and the bay docked in over
    time."""
    from matplotlib.patches import Polygon

    from usv_mujoco.world.objects import BAY_Y, DOCK_BLOCKS, SIGNAL_COLOURS

    rec, info, d = figure.recorder, figure.info, figure.scan_dock
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    colours = "/".join(d["colours"])
    title = wrap_title(f"{info.kind} run {info.run}: score {figure.score:.4g} (light {colours}, docked in bay "
                       f"{d['docked_bay'] or '-'}, {len(d['shots'])} shots)\n{figure.controller}", figure.run_line,
                       width=130)  # fmt: skip
    fig, ax, score_ax = _track_and_panel(plt, title)
    _draw_track(ax, x, y)
    dx, dy, yaw = d["dock"]["x"], d["dock"]["y"], d["dock"]["yaw"]
    c, s = math.cos(yaw), math.sin(yaw)

    def world(px: float, py: float) -> tuple[float, float]:
        return dx + c * px - s * py, dy + s * px + c * py

    for bx, by in DOCK_BLOCKS:
        corners = [world(bx + ex, by + ey) for ex, ey in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        ax.add_patch(Polygon(corners, closed=True, color="0.55", lw=0))
    for bay, yc in zip(d["bays"], BAY_Y):
        px, py = world(4.5, yc)
        colour = SIGNAL_COLOURS[bay["symbol"].split("_")[0]]
        ax.plot(px, py, "*" if bay["correct"] else "o", color=colour, mec="k", ms=13 if bay["correct"] else 9)
        ax.annotate(f" {bay['bay']}", world(0.0, yc), fontsize=10, fontweight="bold")
    lx, ly = d["light"][0], d["light"][1]
    ax.plot(lx, ly, "^", color="0.3", ms=10, label=f"light buoy ({colours})")
    if d["shots"]:
        ax.plot([q["x"] for q in d["shots"]], [q["y"] for q in d["shots"]], "x", color="tab:blue", ms=8,
                label="shots")  # fmt: skip
    _finish_track(ax, "track, dock (bays numbered; star: the correct bay, in its placard's colour)")
    _shade_states(score_ax, t, info.clock)
    score_ax.plot(t, rec.column("score"), color="tab:purple", lw=1.4, label="score")
    score_ax.plot(t, 10.0 * rec.column("docked"), color="tab:green", lw=1.0, ls="--", label="bay docked in (x 10)")
    return _time_panel_saved(fig, score_ax, t, "score, bay", out_dir)


def _draw_tracking(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of acoustic tracking: the vessel's and the pinger's tracks while running, the obstacles; the 2-D
    distance between them over time and the score (its running mean)."""
    rec, info, track = figure.recorder, figure.info, figure.track
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    title = wrap_title(f"{info.kind} run {info.run}: score {figure.score:.4g} m — {figure.controller}",
                       figure.run_line, width=130)  # fmt: skip
    fig, ax, dist_ax = _track_and_panel(plt, title)
    running = t > info.clock.initial + info.clock.ready
    _draw_track(ax, x, y, end=False)
    ax.plot(rec.column("pinger_x")[running], rec.column("pinger_y")[running], color="tab:orange", lw=1.0,
            label="pinger (running)")  # fmt: skip
    for k, (ox, oy) in enumerate(track.obstacles):
        ax.plot(ox, oy, "o", color="black", ms=6, label="obstacle" if k == 0 else None)
    _finish_track(ax, "tracks of the vessel and the pinger (not told to the controller)")
    _shade_states(dist_ax, t, info.clock)
    dist_ax.plot(t[running], rec.column("pinger_distance")[running], color="tab:blue", lw=1.0,
                 label="2-D distance to the pinger")  # fmt: skip
    dist_ax.plot(
        t, rec.column("score"), color="tab:purple", lw=1.6, label="score: its mean (+1 m a collision at the end)"
    )
    dist_ax.set_ylim(0.0, None)
    dist_ax.set_xlabel("t [s]")
    dist_ax.set_ylabel("[m]")
    dist_ax.legend(loc="upper right", fontsize=8)
    return _saved(fig, out_dir)


def _draw_path(figure: TaskFigure, out_dir: Path, plt, wrap_title) -> Path:
    """task.png of follow the path: the track through the course (gates as lines from red to the other
    marker, numbered; obstacles), and the score with the gates and collisions over time."""
    rec, info, course = figure.recorder, figure.info, figure.course
    t, x, y = rec.column("t"), rec.column("x"), rec.column("y")
    title = wrap_title(f"{info.kind} run {info.run}: score {figure.score:.4g} — {figure.controller}",
                       figure.run_line, width=130)  # fmt: skip
    fig, track, score_ax = _track_and_panel(plt, title)
    _draw_track(track, x, y, end=False)
    for k, (left, right) in enumerate(course.markers()):
        track.plot([left[0], right[0]], [left[1], right[1]], ":", color="0.4", lw=1)
        track.plot(left[0], left[1], "o", color="red", ms=7, label="red marker" if k == 0 else None)
        track.plot(right[0], right[1], "o", color="tab:green", mec="k", ms=7, label="other marker" if k == 0 else None)
        track.annotate(f" {k + 1}", ((left[0] + right[0]) / 2, (left[1] + right[1]) / 2), fontsize=10)
    for k, (ox, oy) in enumerate(course.obstacles):
        wx, wy = course.world(ox, oy)
        track.plot(wx, wy, "o", color="black", ms=6, label="obstacle" if k == 0 else None)
    _finish_track(track, "track through the course (gates numbered)")
    _shade_states(score_ax, t, info.clock)
    score_ax.plot(t, rec.column("score"), color="tab:purple", lw=1.4, label="score")
    score_ax.plot(t, rec.column("gate") + 1, color="tab:blue", lw=1.0, ls="--", label="gates dealt with")
    score_ax.plot(t, rec.column("collisions"), color="tab:red", lw=1.0, label="collisions")
    score_ax.set_ylim(0.0, None)
    score_ax.set_xlabel("t [s]")
    score_ax.set_ylabel("score, gates, collisions")
    score_ax.legend(loc="upper left", fontsize=8)
    return _saved(fig, out_dir)
