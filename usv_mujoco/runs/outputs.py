"""A run's files in its output folder: summary.json, sensors.csv, scenario.toml and the PNG plots.

(``log.csv`` is streamed by the run itself.) Shared by ``usv-mujoco run`` and ``usv-mujoco task``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

from usv_mujoco.errors import UsvError

__all__ = ["SHARE_ORDER", "draw_scope", "draw_sensors", "write_plots", "write_run_outputs"]


def write_run_outputs(result, out: Path) -> None:
    """Write summary.json, sensors.csv (and pinger.csv) of a run with sensors, the resolved scenario.toml and the
    lidar's scans (``lidar/``) and the cameras' images (``camera/``) of a run with them (each atomically; log.csv
    was streamed by the run)."""
    from usv_mujoco.runs.summary import write_json, write_text

    try:
        write_json(out / "summary.json", result.summary)
        if result.scenario.sensors:
            from usv_mujoco.sensors.log import write_pinger_csv, write_sensors_csv

            lines = result.outcome.sensor_lines
            write_sensors_csv(out / "sensors.csv", result.readings, None if lines is None else lines.text())
            write_pinger_csv(out / "pinger.csv", result.readings)
        write_text(out / "scenario.toml", result.scenario.to_toml())
        if result.lidar is not None:
            result.lidar.write(out)
        if result.cameras is not None:
            result.cameras.write(out)
    except OSError as exc:
        raise UsvError(f"cannot write the results in {out}: {exc.strerror or exc}") from None


#: the order the figures are shared out in (:meth:`usv_mujoco.plots.helper.PlotHelper.share`): the longest to
#: draw first, so that the two processes end close together
SHARE_ORDER = (
    "sensors.png",
    "task.png",
    "attitude.png",
    "speeds.png",
    "scope.png",
    "environment.png",
    "track.png",
    "thrust.png",
)


#: the modules a run's plot jobs (:func:`write_plots`) and its log's formatting (:class:`usv_mujoco.runs.log.
#: LogWriter`) are pickled from, none of them loading numba or MuJoCo: a plot helper forked before those imports
#: them as it warms up (:meth:`usv_mujoco.plots.helper.PlotHelper.start`); sensors.csv's lines are formatted there too
PLOT_MODULES = ("usv_mujoco.runs.log", "usv_mujoco.plots.run", "usv_mujoco.runs.outputs", "usv_mujoco.sensors.log")


def write_plots(result, out: Path, stop, helper=None, extra: Mapping[str, tuple[Callable, tuple, dict]] | None = None,
                meanwhile: Callable[[], object] = lambda: None) -> bool:  # fmt: skip
    """The run's PNG plots, and ``extra`` figures (file name → a job: a module-level function, its arguments,
    called with ``should_stop=`` too), shared with ``helper`` (a :class:`usv_mujoco.plots.helper.PlotHelper`)
    when given; a signal while they are drawn (``stop.repeated``) skips the rest (the log is already written).
    ``meanwhile()``: the command's other files, written here while the helper draws (before the plots without
    one). Returns whether every plot was drawn."""
    from usv_mujoco.plots.run import FIGURES, RunContext, plot_run

    rec = result.recorder
    names = result.simulation.thrusters.names

    def skip() -> bool:
        """A later signal came: skip the figures not started, here and in the helper."""
        return stop.repeated

    try:
        context = RunContext.of(result)
        jobs: dict[str, tuple[Callable, tuple, dict]] = {
            f: (plot_run, (rec, names, out, context), {"figures": (f,)}) for f in FIGURES
        }
        if result.report is not None:  # a closed-loop run
            jobs["scope.png"] = (draw_scope, (rec, out, context), {})
        if result.readings:
            from usv_mujoco.sensors.log import sensor_table

            jobs["sensors.png"] = (draw_sensors, (sensor_table(result.readings), out, context.title), {})
        jobs.update(extra or {})
        ordered = [jobs[f] for f in SHARE_ORDER if f in jobs] + [j for f, j in jobs.items() if f not in SHARE_ORDER]
        if helper is not None and not skip():
            from usv_mujoco.plots.helper import load_matplotlib

            helper.share(ordered, skip, ready=load_matplotlib, meanwhile=meanwhile)
        else:
            meanwhile()
            for function, args, kwargs in ordered:
                if skip():
                    break
                function(*args, **kwargs, should_stop=skip)
    except OSError as exc:
        raise UsvError(f"cannot write the plots in {out}: {exc.strerror or exc}") from None
    return not stop.repeated


def draw_scope(rec, out: Path, context, should_stop=None) -> None:  # noqa: ARG001 - one figure: nothing to skip
    """``scope.png`` (:func:`usv_mujoco.plots.run.plot_scope`), as a job of :func:`write_plots`."""
    from usv_mujoco.plots.run import plot_scope

    plot_scope(rec, out, context)


def draw_sensors(table, out: Path, title: str, should_stop=None) -> None:  # noqa: ARG001 - one figure
    """``sensors.png`` (:func:`usv_mujoco.sensors.log.plot_sensors` of a
    :func:`~usv_mujoco.sensors.log.sensor_table`), as a job of :func:`write_plots`."""
    from usv_mujoco.sensors.log import plot_sensors

    plot_sensors(table, out, title=title)
