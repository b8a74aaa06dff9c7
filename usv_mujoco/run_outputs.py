"""A run's files in its output folder: summary.json, sensors.csv, scenario.toml and the PNG plots.

(``log.csv`` is streamed by the run itself.) Shared by ``usv-mujoco run`` and ``usv-mujoco task``.
"""

from __future__ import annotations

from pathlib import Path

from usv_mujoco.errors import UsvError
from usv_mujoco.options import info

__all__ = ["write_plots", "write_run_outputs"]


def write_run_outputs(result, out: Path) -> None:
    """Write summary.json and the resolved scenario.toml (each atomically; log.csv was streamed by the run)."""
    from usv_mujoco.reports import write_json, write_text

    try:
        write_json(out / "summary.json", result.summary)
        if result.scenario.sensors:
            from usv_mujoco.sensor_log import write_sensors_csv

            write_sensors_csv(out / "sensors.csv", result.readings)
        write_text(out / "scenario.toml", result.scenario.to_toml())
    except OSError as exc:
        raise UsvError(f"cannot write the results in {out}: {exc.strerror or exc}") from None


def write_plots(result, out: Path, stop) -> None:
    """The run's PNG plots; a signal while they are drawn skips the rest (the log is already written)."""
    from usv_mujoco.run_plots import RunContext, plot_run

    rec = result.recorder
    try:
        context = RunContext.of(result)
        plot_run(rec, result.simulation.thrusters.names, out, context, should_stop=lambda: stop.repeated)
        if result.report is not None and not stop.repeated:
            result.report.plot(rec, out, context)
        if result.readings and not stop.repeated:
            from usv_mujoco.sensor_log import plot_sensors

            plot_sensors(result.readings, out)
    except OSError as exc:
        raise UsvError(f"cannot write the plots in {out}: {exc.strerror or exc}") from None
    if stop.repeated:
        info(f"plots skipped (interrupted again); log.csv and summary.json are complete in {out}")
