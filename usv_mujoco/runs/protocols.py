"""What the step loop (:mod:`usv_mujoco.runs.loop`) needs: from what it steps, what drives it, what stops it.

Protocols only (structural types: anything with these attributes will do), so that a driver, a simulation
or a test's fake depends on nothing but this.
"""

from __future__ import annotations

from typing import Any, Protocol

__all__ = ["CompiledDrive", "Driver", "EndCondition", "Steppable", "StopRequest"]


class Steppable(Protocol):
    """What the loop steps (a :class:`~usv_mujoco.physics.simulation.Simulation`, an environment's fleet).

    ``step()`` advances one physics step (raising a UsvError when the state diverged); ``check_divergence()``
    raises for a diverged state; ``time`` [s] and ``dt`` [s]; ``compiled_loop``: whether the kernel's own loop
    can run it (a compiled form is used only then).
    """

    @property
    def time(self) -> float: ...

    @property
    def dt(self) -> float: ...

    compiled_loop: bool

    def step(self) -> None: ...

    def check_divergence(self) -> None: ...


class CompiledDrive(Protocol):
    """A driver's compiled form: blocks of whole control periods that the kernel's loop runs.

    ``control_every``: physics steps per control period (a block is a whole number of them);
    ``block(sim, n, log, log_every, log_phase, observers)``: run at most ``n`` steps in the kernel, the log's
    samples after the steps s = 1 … of this block with (log_phase + s) % log_every == 0 written there too, the
    step ``observers`` (:class:`~usv_mujoco.physics.simulation.StepObserver`) in the loop; returns the steps
    run (fewer when the driver's setpoints change sooner).
    """

    control_every: int

    def block(self, sim: Any, n: int, log: Any, log_every: int, log_phase: int, observers: Any = ()) -> int: ...


class Driver(Protocol):
    """What drives a simulation through :func:`drive` (module docstring).

    ``control_every``: physics steps per control period; ``start(sim)`` once before the first sample;
    ``before_period(sim)``: set the commands of the period that starts now; ``after_step(sim)``: record what
    a physics step did; ``compiled``: a :class:`CompiledDrive`, or None (step by step in Python).
    """

    control_every: int

    @property
    def compiled(self) -> CompiledDrive | None: ...

    def start(self, sim: Any) -> None: ...

    def before_period(self, sim: Any) -> None: ...

    def after_step(self, sim: Any) -> None: ...


class StopRequest(Protocol):
    """A stop request the loop polls: ``requested`` (a signal arrived...). A :class:`usv_mujoco.cli.signals.StopFlag`
    also says which signal (``signal_name``) and the exit status it asks for (``exit_status``)."""

    @property
    def requested(self) -> bool: ...


class EndCondition(Protocol):
    """What ends a run early as done, not interrupted: ``finished`` (a task finished: VRX's ``Finish()``), polled
    like a stop request; the run's outcome is then a completed one."""

    @property
    def finished(self) -> bool: ...
