"""usv-mujoco: the WAM-V unmanned surface vessel on MuJoCo.

Light import: the names below load their modules (and MuJoCo) on first use.

    import usv_mujoco as usv
    result = usv.run(usv.Scenario(duration=20.0, drive=usv.Drive(speed=1.5)))
    result["u"][-1]                      # surge speed at the end [m/s]

    sim = usv.Simulation("wamv")         # step by step
    sim.step({"left": 0.5, "right": 0.5})
    sim.state().nu                       # [u, v, w, p, q, r], body FLU [m/s, rad/s]

Public API: :class:`Scenario` and its parts (:class:`VesselSpec`,
:class:`EnvironmentSpec`, :class:`WindSpec`, :class:`WavesSpec`,
:class:`CurrentSpec`, :class:`InitialSpec`, :class:`Drive`,
:class:`SetpointStep`, :class:`AutopilotSpec`), :func:`run` / :func:`prepare` → :class:`Result`,
:class:`SweepSpec` and :func:`run_sweep` (many runs on Dask → a table),
:class:`Simulation` with :class:`Environment` and :class:`InitialState`
(radians), :func:`load_vessel`, :class:`Autopilot`, :class:`Fossen3DOF`.
Units: SI; angles in degrees in scenarios and on the command line, radians in
:class:`Simulation` and the controllers (each name or docstring says which).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: public name → module that defines it
_EXPORTS = {
    "Scenario": "usv_mujoco.runs.scenario",
    "VesselSpec": "usv_mujoco.runs.scenario",
    "EnvironmentSpec": "usv_mujoco.runs.scenario",
    "WindSpec": "usv_mujoco.runs.scenario",
    "WavesSpec": "usv_mujoco.runs.scenario",
    "CurrentSpec": "usv_mujoco.runs.scenario",
    "InitialSpec": "usv_mujoco.runs.scenario",
    "Drive": "usv_mujoco.runs.scenario",
    "SetpointStep": "usv_mujoco.runs.scenario",
    "AutopilotSpec": "usv_mujoco.runs.scenario",
    "SweepSpec": "usv_mujoco.sweep.spec",
    "run_sweep": "usv_mujoco.sweep.runner",
    "builtin_scenario": "usv_mujoco.runs.scenario",
    "run": "usv_mujoco.runs.prepare",
    "prepare": "usv_mujoco.runs.prepare",
    "Result": "usv_mujoco.runs.prepare",
    "Simulation": "usv_mujoco.physics.simulation",
    "Environment": "usv_mujoco.physics.simulation",
    "InitialState": "usv_mujoco.physics.simulation",
    "load_vessel": "usv_mujoco.description.model",
    "Autopilot": "usv_mujoco.controllers.autopilot",
    "Fossen3DOF": "usv_mujoco.analysis.fossen3dof",
    "UsvError": "usv_mujoco.errors",
    "UsvWarning": "usv_mujoco.errors",
}

__all__ = [
    "__version__",
    "Scenario",
    "VesselSpec",
    "EnvironmentSpec",
    "WindSpec",
    "WavesSpec",
    "CurrentSpec",
    "InitialSpec",
    "Drive",
    "SetpointStep",
    "AutopilotSpec",
    "SweepSpec",
    "run_sweep",
    "builtin_scenario",
    "run",
    "prepare",
    "Result",
    "Simulation",
    "Environment",
    "InitialState",
    "load_vessel",
    "Autopilot",
    "Fossen3DOF",
    "UsvError",
    "UsvWarning",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'usv_mujoco' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


importlib.import_module("usv_mujoco._moved").install()  # the flat layout's module names, deprecated

if "gymnasium" in __import__("sys").modules:  # already imported by the user: register the environments (cheap)
    importlib.import_module("usv_mujoco.envs")
