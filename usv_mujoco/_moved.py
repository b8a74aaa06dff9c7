"""Where the modules and names of the flat layout (releases 0.1 and 0.2) went: old imports keep working.

Until the next release ``import usv_mujoco.scenario`` or ``from usv_mujoco.runner import StopFlag`` still
work: the old name resolves to its new home and a :class:`DeprecationWarning` names that home. The tables
below are the whole record; nothing else in the package refers to an old name.

- :data:`MOVED_MODULES`: a module of the flat layout → the module holding most of it now. An old module is
  an alias created on import (by :class:`MovedModuleFinder`, on ``sys.meta_path`` after the normal finders,
  so it is consulted only for names no file answers); reading a name from it finds the name's new home.
- :data:`MOVED_NAMES`: (old module, name) → where the name is defined now (``module`` or ``module:new_name``),
  where that is not the module's own new home; ``None`` for a name that was removed (:data:`REMOVED` says
  what replaces it).
- The twin types of the flat layout (a ``Spec`` in degrees beside a runtime value in radians) became one value
  each, in radians: their old names are the constructors below (degrees in, the one value out).
"""

from __future__ import annotations

import importlib
import importlib.machinery
import sys
import types
import warnings
from typing import Any

#: old module (the flat layout) → its new module
MOVED_MODULES: dict[str, str] = {
    "usv_mujoco.simulation": "usv_mujoco.physics.simulation",
    "usv_mujoco.fleet": "usv_mujoco.physics.fleet",
    "usv_mujoco.fastpath": "usv_mujoco.physics.kernel",
    "usv_mujoco.jit": "usv_mujoco.physics.jit",
    "usv_mujoco.frames": "usv_mujoco.physics.frames",
    "usv_mujoco.hydrostatics": "usv_mujoco.physics.hydrostatics",
    "usv_mujoco.forces": "usv_mujoco.physics.forces",
    "usv_mujoco.forces.added_mass": "usv_mujoco.physics.forces.added_mass",
    "usv_mujoco.forces.buoyancy": "usv_mujoco.physics.forces.buoyancy",
    "usv_mujoco.forces.current": "usv_mujoco.physics.forces.current",
    "usv_mujoco.forces.damping": "usv_mujoco.physics.forces.damping",
    "usv_mujoco.forces.thrusters": "usv_mujoco.physics.forces.thrusters",
    "usv_mujoco.forces.waves": "usv_mujoco.physics.forces.waves",
    "usv_mujoco.forces.wind": "usv_mujoco.physics.forces.wind",
    "usv_mujoco.model": "usv_mujoco.description.model",
    "usv_mujoco.convert": "usv_mujoco.description.convert",
    "usv_mujoco.xacro_expand": "usv_mujoco.description.xacro_expand",
    "usv_mujoco.mjcf": "usv_mujoco.description.mjcf",
    "usv_mujoco.description": "usv_mujoco.description.gazebo",
    "usv_mujoco.gazebo_names": "usv_mujoco.description.gazebo_names",
    "usv_mujoco.sensor_description": "usv_mujoco.description.sensor_mounts",
    "usv_mujoco.params": "usv_mujoco.description.params",
    "usv_mujoco.packages": "usv_mujoco.description.packages",
    "usv_mujoco.meshes": "usv_mujoco.description.meshes",
    "usv_mujoco.scenario": "usv_mujoco.runs.scenario",
    "usv_mujoco.scenarios": "usv_mujoco.runs.setpoints",
    "usv_mujoco.experiment": "usv_mujoco.runs.prepare",
    "usv_mujoco.runner": "usv_mujoco.runs.loop",
    "usv_mujoco.recorder": "usv_mujoco.runs.log",
    "usv_mujoco.run_outputs": "usv_mujoco.runs.outputs",
    "usv_mujoco.reports": "usv_mujoco.runs.summary",
    "usv_mujoco.summary_units": "usv_mujoco.runs.summary_units",
    "usv_mujoco.fossen3dof": "usv_mujoco.analysis.fossen3dof",
    "usv_mujoco.compare": "usv_mujoco.analysis.compare",
    "usv_mujoco.metrics": "usv_mujoco.analysis.metrics",
    "usv_mujoco.identify": "usv_mujoco.analysis.identify",
    "usv_mujoco.recording": "usv_mujoco.analysis.recording",
    "usv_mujoco.pose_sources": "usv_mujoco.analysis.pose_sources",
    "usv_mujoco.sensors": "usv_mujoco.sensors.models",
    "usv_mujoco.sensor_noise": "usv_mujoco.sensors.noise",
    "usv_mujoco.sensor_log": "usv_mujoco.sensors.log",
    "usv_mujoco.geodesy": "usv_mujoco.sensors.geodesy",
    "usv_mujoco.vrx_scoring": "usv_mujoco.tasks.scoring",
    "usv_mujoco.vrx_task": "usv_mujoco.tasks.task",
    "usv_mujoco.task_runner": "usv_mujoco.tasks.runner",
    "usv_mujoco.sweep_spec": "usv_mujoco.sweep.spec",
    "usv_mujoco.sweep": "usv_mujoco.sweep.runner",
    "usv_mujoco.sweep_store": "usv_mujoco.sweep.store",
    "usv_mujoco.sweep_report": "usv_mujoco.sweep.report",
    "usv_mujoco.run_plots": "usv_mujoco.plots.run",
    "usv_mujoco.task_plot": "usv_mujoco.plots.task",
    "usv_mujoco.plot_helper": "usv_mujoco.plots.helper",
    "usv_mujoco.plot_layout": "usv_mujoco.plots.layout",
    "usv_mujoco.video": "usv_mujoco.plots.video",
    "usv_mujoco.offscreen": "usv_mujoco.plots.offscreen",
    "usv_mujoco.output": "usv_mujoco.io.output",
    "usv_mujoco.rosbag_io": "usv_mujoco.io.rosbag",
    "usv_mujoco.status_line": "usv_mujoco.io.status_line",
    "usv_mujoco.cli": "usv_mujoco.__main__",
    "usv_mujoco.entry": "usv_mujoco.__main__",
    "usv_mujoco.options": "usv_mujoco.cli.options",
    "usv_mujoco.interrupts": "usv_mujoco.cli.signals",
    "usv_mujoco.compare_cli": "usv_mujoco.cli.compare",
    "usv_mujoco.identify_cli": "usv_mujoco.cli.identify",
    "usv_mujoco.render_cli": "usv_mujoco.cli.render",
    "usv_mujoco.sweep_cli": "usv_mujoco.cli.sweep",
    "usv_mujoco.task_cli": "usv_mujoco.cli.task",
    "usv_mujoco.bench": "usv_mujoco.bench.measure",
    "usv_mujoco.rollout_bench": "usv_mujoco.bench.measure",
}

#: (old module, name) → the module defining the name now, where it is not MOVED_MODULES[old module]
MOVED_NAMES: dict[tuple[str, str], str | None] = {
    ("usv_mujoco.recorder", "NO_PROBE"): "usv_mujoco.physics.sample",
    ("usv_mujoco.runner", "StopFlag"): "usv_mujoco.cli.signals",
    ("usv_mujoco.runner", "Progress"): "usv_mujoco.io.status_line",
    ("usv_mujoco.runner", "LogWriteError"): "usv_mujoco.runs.log",
    ("usv_mujoco.runner", "LogWriter"): "usv_mujoco.runs.log",
    ("usv_mujoco.runner", "write_error"): "usv_mujoco.runs.log",
    ("usv_mujoco.runner", "drop_non_finite_tail"): "usv_mujoco.runs.log",
    ("usv_mujoco.scenario", "DEFAULT_MODEL"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "DEFAULT_SEED"): "usv_mujoco.physics.values",
    ("usv_mujoco.scenario", "MAX_DURATION"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "MAX_WAYPOINT_COORDINATE"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "THRUST_SCALES"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "MAX_SCALE"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "scale_names"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "VesselSpec"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "SetpointStep"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "Drive"): "usv_mujoco.runs.scenario_parts",
    ("usv_mujoco.scenario", "read_toml"): "usv_mujoco.io.toml_file",
    ("usv_mujoco.bench", "register"): "usv_mujoco.cli.bench",
    ("usv_mujoco.bench", "cmd_bench"): "usv_mujoco.cli.bench",
    ("usv_mujoco.cli", "EPILOG_RUN"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "DEFAULT_OUT"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "cmd_convert"): "usv_mujoco.cli.convert",
    ("usv_mujoco.cli", "fmt3"): "usv_mujoco.cli.convert",
    ("usv_mujoco.cli", "conversion_summary"): "usv_mujoco.cli.convert",
    ("usv_mujoco.cli", "check_builtin"): "usv_mujoco.cli.convert",
    ("usv_mujoco.cli", "cmd_run"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "run_scenario"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "write_run_bag"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "report_run"): "usv_mujoco.cli.run",
    ("usv_mujoco.cli", "scenario_from_args"): "usv_mujoco.cli.run",
    ("usv_mujoco.convert", "params_path_for"): "usv_mujoco.description.params",
    ("usv_mujoco.description", "ThrusterFrames"): "usv_mujoco.description.thruster_frames",
    ("usv_mujoco.description", "FrameLookup"): "usv_mujoco.description.thruster_frames",
    ("usv_mujoco.description", "unit"): "usv_mujoco.description.thruster_frames",
    ("usv_mujoco.fastpath", "SAMPLE_STATE"): "usv_mujoco.physics.sample",
    ("usv_mujoco.fastpath", "sample_width"): "usv_mujoco.physics.sample",
    ("usv_mujoco.fastpath", "write_sample"): "usv_mujoco.physics.sample",
    ("usv_mujoco.fossen3dof", "PLANAR_LAW"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "STOP_POLL_STEPS"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "thruster_planar_wrench"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "commanded_thrusts_into"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "planar_thrust_force"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "planar_wind_wrench"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "wind_about_reference"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "actual_thrusts_into"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "derivatives_into"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "rk4_into"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "integrate_rows"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "derivatives_of"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "actual_thrusts_of"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "wind_force_of"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.fossen3dof", "rk4_of"): "usv_mujoco.analysis.fossen_kernel",
    ("usv_mujoco.mjcf", "HULL_BODY"): "usv_mujoco.description.params",
    ("usv_mujoco.model", "load_vessel"): "usv_mujoco.description.load",
    ("usv_mujoco.options", "warn"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "info"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "attach_negative_lists"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "show_usv_warning"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "route_mujoco_warnings"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "interrupted"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "run_command"): "usv_mujoco.cli.signals",
    ("usv_mujoco.options", "one_line"): "usv_mujoco.cli.signals",
    ("usv_mujoco.render_cli", "write_video"): "usv_mujoco.plots.video",
    ("usv_mujoco.reports", "plot_comparison"): "usv_mujoco.plots.compare",
    ("usv_mujoco.runner", "periods_before"): "usv_mujoco.runs.drivers",
    ("usv_mujoco.sweep_report", "plot_sweep"): "usv_mujoco.plots.sweep",
    ("usv_mujoco.sweep_report", "UNITS"): "usv_mujoco.plots.sweep",
    ("usv_mujoco.cli", "main"): "usv_mujoco.__main__:command_line",
}

#: (old module, name) → what to use instead, for the names MOVED_NAMES maps to None
REMOVED: dict[tuple[str, str], str] = {
    (
        "usv_mujoco.forces.wind",
        "GustProcess",
    ): "the gust is usv_mujoco.physics.forces.wind.gust_step, advanced by the kernel",
    ("usv_mujoco.options", "wind_spec"): "usv_mujoco.cli.options.parse_wind (a Wind in radians)",
    ("usv_mujoco.options", "waves_spec"): "usv_mujoco.cli.options.parse_waves (a Waves)",
    ("usv_mujoco.options", "current_spec"): "usv_mujoco.cli.options.parse_current (a Current in radians)",
    ("usv_mujoco.runner", "Controller"): "the step loop's Driver (usv_mujoco.runs.protocols.Driver)",
    (
        "usv_mujoco.runner",
        "run_simulation",
    ): "usv_mujoco.runs.loop.run_for(sim, duration, driver, ...) with a driver of usv_mujoco.runs.drivers",
    ("usv_mujoco.runner", "stop_reason"): "usv_mujoco.runs.loop.run_for's RunResult.stop_reason",
    ("usv_mujoco.runner", "compiled_period"): "a driver's compiled form (usv_mujoco.runs.protocols.Driver.compiled)",
    ("usv_mujoco.runner", "mujoco_resets"): "Simulation.check_divergence, which diagnoses MuJoCo's resets",
    ("usv_mujoco.runner", "raise_mujoco_reset"): "Simulation.check_divergence, which diagnoses MuJoCo's resets",
    ("usv_mujoco.task_runner", "SensorController"): "usv_mujoco.tasks.runner.SensorDrive",
    (
        "usv_mujoco.fastpath",
        "advance_closed_loop",
    ): "usv_mujoco.physics.kernel.advance_controlled with a compiled control law (an Autopilot's compiled_control)",
    ("usv_mujoco.fossen3dof", "planar_wind_force"): "usv_mujoco.analysis.fossen_kernel.planar_wind_wrench",
    ("usv_mujoco.frames", "rot_z"): "usv_mujoco.physics.frames.quat_to_mat(euler_zyx_to_quat(0, 0, angle))",
    ("usv_mujoco.packages", "find_references"): "usv_mujoco.description.packages.PackageResolver, which reads them",
}
for _key in REMOVED:
    MOVED_NAMES[_key] = None


_WARNED: set[tuple[str, str]] = set()  # each old name is warned about once per process


def new_home(old_module: str, name: str) -> str:
    """The module that defines ``name`` of the flat layout's ``old_module`` now (AttributeError: removed)."""
    key = (old_module, name)
    if key in MOVED_NAMES:
        target = MOVED_NAMES[key]
        if target is None:
            raise AttributeError(f"{old_module}.{name} was removed: {REMOVED.get(key, 'no replacement')}")
        return target
    return MOVED_MODULES[old_module]


def moved_attribute(old_module: str, name: str) -> Any:
    """``name`` read from the flat layout's ``old_module``: found in its new home, with a DeprecationWarning."""
    if name.startswith("__"):
        raise AttributeError(name)
    target = new_home(old_module, name)
    target, _, new_name = target.partition(":")
    value = getattr(importlib.import_module(target), new_name or name)
    if (old_module, name) in _WARNED:
        return value
    _WARNED.add((old_module, name))
    where = TWINS.get(name) or f"{target}.{new_name or name}"
    warnings.warn(f"{old_module}.{name} moved to {where}; the old name goes in the next release",
                  DeprecationWarning, stacklevel=3)  # fmt: skip
    return value


def package_getattr(package: str):
    """A module ``__getattr__`` for a package that replaced a flat-layout module of the same name
    (``usv_mujoco.sweep`` was a module): its old names resolve as :func:`moved_attribute` does."""

    def __getattr__(name: str) -> Any:
        import importlib.util

        if importlib.util.find_spec(f"{package}.{name}") is not None:  # a module of the package: imported as such
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        try:
            return moved_attribute(package, name)
        except AttributeError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__


class _AliasLoader:  # the loader protocol (importlib.abc.Loader's methods; that module costs ~8 ms to import)
    def create_module(self, spec):
        module = types.ModuleType(spec.name, f"Moved: see {MOVED_MODULES[spec.name]}.")
        module.__getattr__ = lambda name: moved_attribute(spec.name, name)  # type: ignore[method-assign]
        return module

    def exec_module(self, module) -> None:
        warnings.warn(f"module {module.__name__} moved to {MOVED_MODULES[module.__name__]}; the old name goes in "
                      "the next release", DeprecationWarning, stacklevel=2)  # fmt: skip


class MovedModuleFinder:  # the meta path finder protocol (find_spec)
    """Finds the flat layout's module names (after every normal finder has found no file for them)."""

    def find_spec(self, fullname, path=None, target=None):  # noqa: ARG002
        if fullname not in MOVED_MODULES:
            return None
        package = any(other.startswith(f"{fullname}.") for other in MOVED_MODULES)  # usv_mujoco.forces
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(), is_package=package)


def install() -> None:
    """Put the finder on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.append(MovedModuleFinder())


# ------------------------------------------------------------------ the twin types' old names
#: old twin name → what to use now (the warning's text)
TWINS = {
    "WindSpec": "usv_mujoco.physics.values.Wind (direction in radians)",
    "WindParams": "usv_mujoco.physics.values.Wind",
    "WavesSpec": "usv_mujoco.physics.values.Waves (direction in radians)",
    "WaveParams": "usv_mujoco.physics.values.Waves",
    "CurrentSpec": "usv_mujoco.physics.values.Current (direction in radians)",
    "CurrentParams": "usv_mujoco.physics.values.Current",
    "InitialSpec": "usv_mujoco.physics.values.InitialState (angles in radians)",
    "EnvironmentSpec": "usv_mujoco.physics.values.Environment",
    "AutopilotSpec": "usv_mujoco.controllers.gains.AutopilotGains",
}


def WindSpec(speed: float = 0.0, direction_deg: float = 0.0, gust_gain: float = 0.0, gust_tau: float = 2.0):  # noqa: N802
    """The :class:`~usv_mujoco.physics.values.Wind` of the old spec (direction in degrees)."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Wind

    return Wind(speed, radians_from_file("wind.direction_deg", direction_deg), gust_gain, gust_tau)


def WavesSpec(period: float = 5.0, gain: float = 0.0, direction_deg: float = 0.0):  # noqa: N802
    """The :class:`~usv_mujoco.physics.values.Waves` of the old spec (direction in degrees)."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Waves

    return Waves(period=period, gain=gain, direction=radians_from_file("waves.direction_deg", direction_deg))


def WaveParams(period: float = 5.0, gain: float = 0.1, *args, **kwargs):  # noqa: N802
    """The :class:`~usv_mujoco.physics.values.Waves` of the old runtime type (its default gain was 0.1)."""
    from usv_mujoco.physics.values import Waves

    return Waves(period, gain, *args, **kwargs)


def CurrentSpec(speed: float = 0.0, direction_deg: float = 0.0):  # noqa: N802
    """The :class:`~usv_mujoco.physics.values.Current` of the old spec (direction in degrees)."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import Current

    return Current(speed, radians_from_file("current.direction_deg", direction_deg))


def InitialSpec(x: float = 0.0, y: float = 0.0, z: float | None = None, roll_deg: float = 0.0,  # noqa: N802
                pitch_deg: float | None = None, yaw_deg: float = 0.0, speed: float = 0.0):  # fmt: skip
    """The :class:`~usv_mujoco.physics.values.InitialState` of the old spec (angles in degrees)."""
    from usv_mujoco.angles import radians_from_file
    from usv_mujoco.physics.values import InitialState

    pitch = None if pitch_deg is None else radians_from_file("initial.pitch_deg", pitch_deg)
    return InitialState(x, y, z, radians_from_file("initial.roll_deg", roll_deg), pitch,
                        radians_from_file("initial.yaw_deg", yaw_deg), speed)  # fmt: skip


def AutopilotSpec(**gains: Any):  # noqa: N802
    """The :class:`~usv_mujoco.controllers.gains.AutopilotGains` of the old flat spec (the scenario file's
    [autopilot] keys; None: the built-in design's value)."""
    from usv_mujoco.runs.scenario_file import scenario_fields

    return scenario_fields({"autopilot": {k: v for k, v in gains.items() if v is not None}})["autopilot"]


def _twin(name: str) -> str:
    return f"usv_mujoco._moved:{name}"


for _module, _names in (
    ("usv_mujoco.scenario", ("WindSpec", "WavesSpec", "CurrentSpec", "InitialSpec", "AutopilotSpec")),
    ("usv_mujoco.forces.waves", ("WaveParams",)),
):
    for _name in _names:
        MOVED_NAMES[(_module, _name)] = _twin(_name)
MOVED_NAMES[("usv_mujoco.scenario", "EnvironmentSpec")] = "usv_mujoco.physics.values:Environment"
MOVED_NAMES[("usv_mujoco.forces.current", "CurrentParams")] = "usv_mujoco.physics.values:Current"
MOVED_NAMES[("usv_mujoco.forces.wind", "WindParams")] = "usv_mujoco.physics.values:Wind"
MOVED_NAMES[("usv_mujoco.simulation", "Environment")] = "usv_mujoco.physics.values"
MOVED_NAMES[("usv_mujoco.simulation", "InitialState")] = "usv_mujoco.physics.values"
