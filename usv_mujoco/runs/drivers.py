"""The drivers of a run (:class:`usv_mujoco.runs.loop.Driver`): held commands, a command schedule, the autopilot.

- :class:`HeldCommands`: open loop, the commands and engine angles set once (compiled: the kernel's plain
  loop);
- :class:`CommandSchedule`: open loop, commands that change at given times (step by step);
- :class:`AutopilotDrive`: closed loop, the :class:`~usv_mujoco.runs.setpoints.SetpointSchedule` of an
  autopilot every control period (compiled when the autopilot offers a compiled control law: its
  ``compiled_control``);
- :class:`Observed`: any driver with per-step observers added after it (sensors, a task's scoring),
  compiled when the driver and every observer are (:class:`ObservedBlocks`).

Each starts by setting the scenario's open-loop commands and engine angles [rad] (by thruster name), the
ones the first log row shows.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from usv_mujoco.runs.protocols import CompiledDrive, Driver

__all__ = ["AutopilotDrive", "CommandSchedule", "HeldCommands", "Observed", "ObservedBlocks"]


class HeldCommands:
    """Open loop: ``commands`` and ``angles`` [rad] by thruster name, set at the start and held."""

    control_every = 1

    def __init__(self, commands: Mapping[str, float] | None = None, angles: Mapping[str, float] | None = None):
        self.commands = dict(commands or {})
        self.angles = dict(angles or {})

    @property
    def compiled(self) -> CompiledDrive | None:
        """This driver itself (:meth:`block`): the kernel's plain loop holds the commands."""
        return self

    def start(self, sim) -> None:
        sim.thrusters.set_commands(self.commands, self.angles)

    def before_period(self, sim) -> None:
        pass

    def after_step(self, sim) -> None:
        pass

    def block(self, sim, n: int, log, log_every: int, log_phase: int, observers: Sequence[Any] = ()) -> int:
        sim.advance(n, log=log, log_every=log_every, log_phase=log_phase, observers=observers)
        return n


class CommandSchedule(HeldCommands):
    """Open loop: from the held ``commands``/``angles`` on, ``at(t) -> commands or None`` before every step
    (each returned command set from then on; None: unchanged)."""

    def __init__(self, at: Callable[[float], Mapping[str, float] | None], commands=None, angles=None) -> None:
        super().__init__(commands, angles)
        self.at = at

    @property
    def compiled(self) -> CompiledDrive | None:
        """None: the schedule is looked up before every step in Python."""
        return None

    def before_period(self, sim) -> None:
        due = self.at(sim.time)
        if due:
            sim.thrusters.set_commands(due, None)


class AutopilotDrive(HeldCommands):
    """Closed loop: every ``control_every`` steps the setpoint ``schedule``
    (:class:`~usv_mujoco.runs.setpoints.SetpointSchedule`) gives its autopilot the setpoints due and the
    autopilot the commands, from the planar state. Compiled (the autopilot's law inside the kernel's loop) in
    blocks that end where the setpoints change."""

    def __init__(self, schedule, control_every: int, commands=None, angles=None) -> None:
        super().__init__(commands, angles)
        self.schedule = schedule
        self.control_every = control_every

    @property
    def compiled(self) -> CompiledDrive | None:
        return self if callable(getattr(self.schedule.autopilot, "compiled_control", None)) else None

    def before_period(self, sim) -> None:
        sim.thrusters.set_commands(self.schedule.commands(*sim.planar_state()), None)

    def block(self, sim, n: int, log, log_every: int, log_phase: int, observers: Sequence[Any] = ()) -> int:
        t = sim.time
        self.schedule.apply(t)  # the setpoints due now, constant up to the next change
        period = self.control_every
        n = min(n, period * periods_before(self.schedule.next_change(t), t, period * sim.dt))
        sim.advance(n, control=self.schedule.autopilot, control_every=period, log=log, log_every=log_every,
                    log_phase=log_phase, observers=observers)  # fmt: skip
        return n


class Observed:
    """``driver`` with step ``observers`` after each of its physics steps, in order: the ``sensors`` (a
    :class:`~usv_mujoco.sensors.models.SensorSuite`, whose samples are :attr:`readings`) first, then the others
    (:class:`~usv_mujoco.physics.simulation.StepObserver`, e.g. a task's scoring, or plain ``f(sim)``), then
    the periodic ``samplers`` (a lidar: ``steps_to_next(sim)``, the steps until its next sample is due, and
    ``after_step(sim)``, which samples when one is).

    Compiled when ``driver`` is and every observer offers its compiled form (``compiled_observer``): the
    observers then run inside the kernel's loop, the driver's blocks passing them on, and the blocks end where
    a sampler is due (at the end of the control period it falls in), the sampler run between them: the same
    steps as stepped in Python whenever a sampler's period is a whole number of control periods (the lidar's
    0.1 s and the contact sensor's 0.2 s at 50 Hz control), else up to a period later.
    """

    def __init__(self, driver: Driver, observers: Sequence[Any] = (), sensors=None,
                 samplers: Sequence[Any] = ()) -> None:  # fmt: skip
        self.driver = driver
        self.sensors = sensors
        self.observers = (*(() if sensors is None else (sensors,)), *observers)
        self.samplers = tuple(samplers)
        self.control_every = driver.control_every

    @property
    def readings(self) -> list | None:
        """The sensor samples so far (with ``sensors``), else None."""
        return None if self.sensors is None else self.sensors.readings

    @property
    def compiled(self) -> CompiledDrive | None:
        inner = self.driver.compiled
        if inner is None or not all(callable(getattr(o, "compiled_observer", None)) for o in self.observers):
            return None
        return ObservedBlocks(inner, self.observers, self.samplers)

    def start(self, sim) -> None:
        self.driver.start(sim)

    def before_period(self, sim) -> None:
        self.driver.before_period(sim)

    def after_step(self, sim) -> None:
        self.driver.after_step(sim)
        for observe in self.observers:
            getattr(observe, "after_step", observe)(sim)
        for sampler in self.samplers:
            sampler.after_step(sim)


class ObservedBlocks:
    """The compiled form of an :class:`Observed` driver: the driver's own blocks, with the observers in the
    kernel's loop, ended where a sampler is due (rounded up to whole control periods)."""

    def __init__(self, inner: CompiledDrive, observers: Sequence[Any], samplers: Sequence[Any] = ()) -> None:
        self.inner = inner
        self.observers = tuple(observers)
        self.samplers = tuple(samplers)
        self.control_every = inner.control_every

    def block(self, sim, n: int, log, log_every: int, log_phase: int, observers: Sequence[Any] = ()) -> int:
        everyone = (*self.observers, *observers)
        if not self.samplers:
            return self.inner.block(sim, n, log, log_every, log_phase, everyone)
        done = 0
        while done < n:
            due = min(s.steps_to_next(sim) for s in self.samplers)
            periods = max(1, -(-due // self.control_every))
            k = self.inner.block(sim, min(n - done, periods * self.control_every), log, log_every, log_phase + done,
                                 everyone)  # fmt: skip
            done += k
            for sampler in self.samplers:
                sampler.after_step(sim)
            if k == 0:
                break
        return done


def periods_before(t_change: float, t: float, period: float) -> int:
    """Control periods from ``t`` [s] that all start before the setpoints change at ``t_change`` [s] (at least
    1: the first starts at ``t``, its setpoints applied)."""
    if not math.isfinite(t_change):
        return sys.maxsize
    return max(1, int(math.floor((t_change - t) / period)))
