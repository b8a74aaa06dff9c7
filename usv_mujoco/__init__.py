"""usv-mujoco: the WAM-V unmanned surface vessel on MuJoCo.

Light import: the names below load their modules (and MuJoCo) on first use.

    import usv_mujoco as usv
    result = usv.run(usv.Scenario(duration=20.0, drive=usv.Drive(speed=1.5)))
    result["u"][-1]                      # surge speed at the end [m/s]

    sim = usv.Simulation("wamv")         # step by step
    sim.step({"left": 0.5, "right": 0.5})
    sim.state().nu                       # [u, v, w, p, q, r], body FLU [m/s, rad/s]

Public API: :class:`Scenario` and its parts (:class:`VesselSpec`, :class:`Environment` of
:class:`Wind`, :class:`Waves` and :class:`Current`, :class:`InitialState`, :class:`Drive`,
:class:`SetpointStep`, :class:`AutopilotGains`), :func:`run` / :func:`prepare` → :class:`Result`,
:class:`SweepSpec` and :func:`run_sweep` (many runs on Dask → a table), :class:`Simulation`,
:func:`load_vessel`, :class:`Autopilot`, :class:`Fossen3DOF`. Units: SI, every angle in radians; the
scenario file and the command line take degrees (converted at that edge: :mod:`usv_mujoco.runs.scenario_file`).
The names of the flat layout (``EnvironmentSpec``, ``WindSpec`` …) still work for one release, deprecated
(:mod:`usv_mujoco._moved`).
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: public name → module that defines it
_EXPORTS = {
    "Scenario": "usv_mujoco.runs.scenario",
    "VesselSpec": "usv_mujoco.runs.scenario",
    "Drive": "usv_mujoco.runs.scenario",
    "SetpointStep": "usv_mujoco.runs.scenario",
    "builtin_scenario": "usv_mujoco.runs.scenario",
    "Environment": "usv_mujoco.physics.values",
    "Wind": "usv_mujoco.physics.values",
    "Waves": "usv_mujoco.physics.values",
    "Current": "usv_mujoco.physics.values",
    "InitialState": "usv_mujoco.physics.values",
    "AutopilotGains": "usv_mujoco.controllers.gains",
    "SweepSpec": "usv_mujoco.sweep.spec",
    "run_sweep": "usv_mujoco.sweep.runner",
    "run": "usv_mujoco.runs.prepare",
    "prepare": "usv_mujoco.runs.prepare",
    "Result": "usv_mujoco.runs.prepare",
    "Simulation": "usv_mujoco.physics.simulation",
    "load_vessel": "usv_mujoco.description.load",
    "Autopilot": "usv_mujoco.controllers.autopilot",
    "Fossen3DOF": "usv_mujoco.analysis.fossen3dof",
    "UsvError": "usv_mujoco.errors",
    "UsvWarning": "usv_mujoco.errors",
}
#: the flat layout's public names that became others (deprecated: a warning names the new one; where each
#: went is the old usv_mujoco.scenario's entry in usv_mujoco._moved.MOVED_NAMES)
_DEPRECATED = ("EnvironmentSpec", "WindSpec", "WavesSpec", "CurrentSpec", "InitialSpec", "AutopilotSpec")

__all__ = [
    "__version__",
    "Scenario",
    "VesselSpec",
    "Drive",
    "SetpointStep",
    "builtin_scenario",
    "Environment",
    "Wind",
    "Waves",
    "Current",
    "InitialState",
    "AutopilotGains",
    "SweepSpec",
    "run_sweep",
    "run",
    "prepare",
    "Result",
    "Simulation",
    "load_vessel",
    "Autopilot",
    "Fossen3DOF",
    "UsvError",
    "UsvWarning",
]


def __getattr__(name: str) -> Any:
    if name in _DEPRECATED:
        import warnings

        moved = importlib.import_module("usv_mujoco._moved")
        module, _, new = moved.new_home("usv_mujoco.scenario", name).partition(":")
        what = moved.TWINS[name]
        warnings.warn(f"usv_mujoco.{name} is now {what}; the old name goes in the next release",
                      DeprecationWarning, stacklevel=2)  # fmt: skip
        return getattr(importlib.import_module(module), new)
    home = _EXPORTS.get(name)
    if home is None:
        raise AttributeError(f"module 'usv_mujoco' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


importlib.import_module("usv_mujoco._moved").install()  # the flat layout's module names, deprecated

if "gymnasium" in __import__("sys").modules:  # already imported by the user: register the environments (cheap)
    importlib.import_module("usv_mujoco.envs")
