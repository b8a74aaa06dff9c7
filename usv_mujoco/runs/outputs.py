"""A run's files in its output folder: summary.json, sensors.csv, scenario.toml and the PNG plots.

(``log.csv`` is streamed by the run itself.) Shared by ``usv-mujoco run`` and ``usv-mujoco task``.
"""

from __future__ import annotations

from pathlib import Path

from usv_mujoco.errors import UsvError

__all__ = ["write_plots", "write_run_outputs"]


def write_run_outputs(result, out: Path) -> None:
    """Write summary.json and the resolved scenario.toml (each atomically; log.csv was streamed by the run)."""
    from usv_mujoco.runs.summary import write_json, write_text

    try:
        write_json(out / "summary.json", result.summary)
        if result.scenario.sensors:
            from usv_mujoco.sensors.log import write_sensors_csv

            write_sensors_csv(out / "sensors.csv", result.readings)
        write_text(out / "scenario.toml", result.scenario.to_toml())
    except OSError as exc:
        raise UsvError(f"cannot write the results in {out}: {exc.strerror or exc}") from None


#: the run figures a :class:`~usv_mujoco.plots.helper.PlotHelper` draws (about half of the drawing; the main
#: process draws the others, the scope and the sensors)
HELPER_FIGURES = ("track.png", "speeds.png", "attitude.png")


def write_plots(result, out: Path, stop, helper=None) -> bool:
    """The run's PNG plots, part of them by ``helper`` (a :class:`usv_mujoco.plots.helper.PlotHelper`) when
    given; a signal while they are drawn (``stop.repeated``) skips the rest (the log is already written).
    Returns whether every plot was drawn."""
    from usv_mujoco.plots.run import FIGURES, RunContext, plot_run, plot_scope

    rec = result.recorder
    names = result.simulation.thrusters.names
    try:
        context = RunContext.of(result)
        shared = helper is not None and not stop.repeated and helper.submit(plot_run, rec, names, out, context,
                                                                            figures=HELPER_FIGURES)  # fmt: skip

        def skip() -> bool:
            """A later signal came: skip the figures not started, here and in the helper."""
            if stop.repeated and shared:
                helper.cancel.set()
            return stop.repeated

        own = [f for f in FIGURES if not (shared and f in HELPER_FIGURES)]
        plot_run(rec, names, out, context, should_stop=skip, figures=own)
        if result.report is not None and not skip():  # a closed-loop run
            plot_scope(rec, out, context)
        if result.readings and not skip():
            from usv_mujoco.sensors.log import plot_sensors

            plot_sensors(result.readings, out, title=context.title)
        if shared:
            helper.finish(skip)  # what a failed helper did not draw: here
    except OSError as exc:
        raise UsvError(f"cannot write the plots in {out}: {exc.strerror or exc}") from None
    return not stop.repeated
