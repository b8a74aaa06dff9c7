"""A slew-rate limit on thruster commands: what a real motor controller (ESC) lets a thruster follow.

Each control period a command moves from the last one it was given towards the new one by at most
``rate`` × span × Δt, with span = max(|min|, |max|) of the thruster's command range (1 for VRX 1's
[-1, 1] commands, 2353.5 N for VRX 2's newtons) and Δt [s] the time since the last period. The default
:data:`COMMAND_RATE` = 5 spans per second takes a thruster from stop to full in 0.2 s and from full
reverse to full forward in 0.4 s: the spin-up time of a small electric propeller, which an ESC's
acceleration ramp keeps it to. A 20 ms period then moves a command by at most 0.1 of its span, where the
built-in loops asked for jumps of up to 1.6 (the inverse thrust curve is steep around zero thrust, so a
thrust request that hovers there swings the command across it). The loops' own time scales (heading
1/ω_n = 1.4 s, speed λ = 1 s) are longer than the ramp's 0.4 s full swing.

Commands start from 0 (the thrusters at rest): the first period's may move one period's step from there.
"""

from __future__ import annotations

from collections.abc import Mapping

from usv_mujoco.controllers.gains import ControllerError, check_positive

__all__ = ["COMMAND_RATE", "CommandRateLimit"]

#: default slew rate [command spans per second] (module docstring)
COMMAND_RATE = 5.0


class CommandRateLimit:
    """Slew-rate limit per thruster (module docstring).

    Args:
        ranges: (min, max) command range per thruster name (the mapping's ``command_range``).
        rate: spans per second, > 0.
        period: the control period [s]: how far the first commands may move from rest.
    """

    def __init__(self, ranges: Mapping[str, tuple[float, float]], rate: float = COMMAND_RATE,
                 period: float = 0.02) -> None:  # fmt: skip
        self.rate = check_positive("command rate limit", "rate", rate)
        self.period = check_positive("command rate limit", "period", period)
        self.steps = {}
        for name, (lo, hi) in ranges.items():
            span = max(abs(float(lo)), abs(float(hi)))
            if not span > 0:
                raise ControllerError(f"command rate limit: thruster {name!r} has an empty command range")
            self.steps[name] = self.rate * span  # [command units per second]
        self.last = dict.fromkeys(self.steps, 0.0)
        self._t_prev: float | None = None

    def __call__(self, t: float, commands: Mapping[str, float]) -> dict[str, float]:
        """The commands at time ``t`` [s] after the limit (a repeated or earlier t: no movement)."""
        dt = self.period if self._t_prev is None else max(0.0, t - self._t_prev)
        self._t_prev = t if self._t_prev is None else max(self._t_prev, t)
        out = {}
        for name, wanted in commands.items():
            step = self.steps[name] * dt
            last = self.last[name]
            out[name] = min(last + step, max(last - step, float(wanted)))
        self.last.update(out)
        return out
