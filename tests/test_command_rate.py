"""The slew-rate limit on thruster commands (controllers/command_rate.py): a command moves towards the asked
one by at most rate × span × Δt, from rest at the first period."""

from __future__ import annotations

import pytest

from usv_mujoco.controllers.command_rate import COMMAND_RATE, CommandRateLimit
from usv_mujoco.controllers.gains import ControllerError

RANGES = {"left": (-1.0, 1.0), "right": (-1000.0, 2353.5)}  # VRX 1's [-1, 1]; VRX 2's newtons


def test_a_step_is_followed_at_the_rate_times_the_span_and_reached():
    limit = CommandRateLimit(RANGES, rate=2.0, period=0.02)
    first = limit(5.0, {"left": 1.0, "right": -1000.0})  # from rest: one period's step
    assert first == pytest.approx({"left": 0.04, "right": -2.0 * 2353.5 * 0.02})
    out = limit(5.1, {"left": -1.0, "right": -1000.0})  # reversal: 0.1 s at 2 spans/s
    assert out["left"] == pytest.approx(0.04 - 0.2) and out["right"] == pytest.approx(-94.14 - 470.7)
    assert limit(10.0, {"left": 0.3, "right": 5.0}) == {"left": 0.3, "right": 5.0}  # within reach: exact


def test_a_repeated_time_does_not_move_and_unnamed_thrusters_keep_their_command():
    limit = CommandRateLimit(RANGES, period=0.02)
    limit(0.0, {"left": 1.0, "right": 0.0})
    assert limit(0.0, {"left": 1.0})["left"] == pytest.approx(COMMAND_RATE * 0.02)
    assert limit.last["right"] == 0.0


@pytest.mark.parametrize(("kwargs", "message"), [({"rate": 0.0}, "rate"), ({"rate": float("nan")}, "rate"),
                                                 ({"period": -1.0}, "period")])  # fmt: skip
def test_bad_settings_are_refused(kwargs: dict, message: str):
    with pytest.raises(ControllerError, match=message):
        CommandRateLimit(RANGES, **kwargs)
    with pytest.raises(ControllerError, match="empty command range"):
        CommandRateLimit({"x": (0.0, 0.0)})
