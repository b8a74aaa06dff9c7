"""Inverse thrust curve: identity with the forward curve, dead band, saturation, no NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.controllers.inverse_thrust import achievable_thrust_range, thrust_to_command
from usv_mujoco.description.params import ThrustMapping
from usv_mujoco.physics.forces.thrusters import GLF_FORWARD, GLF_REVERSE, GLF_SWITCH, thrust_of_command

GLF = ThrustMapping()  # VRX 1 defaults: glf, max_cmd 1, limits -100 … 250 N
GLF_SCALED = ThrustMapping(kind="glf", max_cmd=2.5, max_forward=200.0, max_reverse=-80.0)
LINEAR = ThrustMapping(kind="linear", max_cmd=1.0, max_forward=250.0, max_reverse=-100.0)
NEWTONS = ThrustMapping(kind="newtons", max_forward=2353.5, max_reverse=-1000.0)

# Dead band of the GLF, from the branch formulas themselves.
GAP_LO = GLF_REVERSE.thrust(GLF_SWITCH)
GAP_HI = GLF_FORWARD.thrust(math.nextafter(GLF_SWITCH, 1.0))


def _curve_range(mapping: ThrustMapping) -> tuple[float, float]:
    lo, hi = mapping.command_range
    return thrust_of_command(mapping, lo), thrust_of_command(mapping, hi)


def test_dead_band_values() -> None:
    assert 0.0 < GAP_LO < 0.1  # ≈ 0.062 N
    assert 1.0 < GAP_HI < 1.5  # ≈ 1.209 N


def test_achievable_range_is_the_clamped_curve() -> None:
    lo, hi = achievable_thrust_range(GLF)
    assert lo == -100.0  # T(-1) ≈ -101.9 N is clamped by max_reverse
    assert hi == pytest.approx(GLF_FORWARD.thrust(1.0)) and hi == pytest.approx(242.67, abs=0.01)


@pytest.mark.parametrize("mapping", [GLF, GLF_SCALED])
def test_curve_of_inverse_is_identity_on_the_curve_range(mapping: ThrustMapping) -> None:
    lo, hi = _curve_range(mapping)
    thrusts = np.concatenate((np.linspace(lo, GAP_LO, 2001), np.linspace(GAP_HI, hi, 2001), [0.0, 1e-3, -1e-3]))
    for thrust in thrusts:
        cmd = thrust_to_command(mapping, float(thrust))
        assert thrust_of_command(mapping, cmd) == pytest.approx(thrust, rel=1e-6, abs=1e-9)


def test_inverse_of_curve_is_identity_outside_the_dead_band() -> None:
    # Commands whose thrust is not clamped by max_reverse (T_rev(x) > -100 N).
    x_min = next(x for x in np.linspace(-1, 0, 100001) if GLF_REVERSE.thrust(x) > -100.0)
    cmds = np.concatenate((np.linspace(x_min + 1e-6, GLF_SWITCH, 3001), np.linspace(GLF_SWITCH + 1e-6, 1.0, 3001)))
    for x in cmds:
        back = thrust_to_command(GLF, thrust_of_command(GLF, float(x)))
        assert back == pytest.approx(x, abs=1e-6)


def test_zero_thrust_has_an_exact_pre_image() -> None:
    cmd = thrust_to_command(GLF, 0.0)
    assert -0.05 < cmd < 0.0  # the reverse branch crosses 0 N just below 0
    assert thrust_of_command(GLF, cmd) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("thrust", [0.07, 0.3, 0.6, 0.7, 1.0, 1.2])
def test_dead_band_gives_nearest_achievable_thrust(thrust: float) -> None:
    cmd = thrust_to_command(GLF, thrust)
    assert -1.0 <= cmd <= 1.0
    got = thrust_of_command(GLF, cmd)
    nearest = GAP_LO if thrust - GAP_LO <= GAP_HI - thrust else GAP_HI
    assert got == pytest.approx(nearest, rel=1e-9)


@pytest.mark.parametrize(
    ("thrust", "expected"),
    [(1e6, 1.0), (math.inf, 1.0), (250.0, 1.0), (-100.0, -1.0), (-1e6, -1.0), (-math.inf, -1.0)],
)
def test_beyond_limits_saturates(thrust: float, expected: float) -> None:
    assert thrust_to_command(GLF, thrust) == expected


def test_linear_and_newtons_round_trip_and_clamp() -> None:
    for thrust in np.linspace(-100.0, 250.0, 351):
        cmd = thrust_to_command(LINEAR, float(thrust))
        assert thrust_of_command(LINEAR, cmd) == pytest.approx(thrust, abs=1e-9)
    assert thrust_to_command(LINEAR, 125.0) == pytest.approx(0.5)
    assert thrust_to_command(LINEAR, -50.0) == pytest.approx(-0.5)
    assert thrust_to_command(LINEAR, 1e9) == 1.0
    assert thrust_to_command(NEWTONS, 123.4) == 123.4
    assert thrust_to_command(NEWTONS, 1e9) == 2353.5
    assert thrust_to_command(NEWTONS, -1e9) == -1000.0


@pytest.mark.parametrize(
    "mapping",
    [GLF, GLF_SCALED, LINEAR, NEWTONS, ThrustMapping(max_forward=1.0, max_reverse=-0.5)],
)
def test_never_nan_never_outside_range_and_monotone(mapping: ThrustMapping) -> None:
    lo, hi = mapping.command_range
    prev = -math.inf
    for thrust in np.linspace(-3000.0, 3000.0, 20001):
        cmd = thrust_to_command(mapping, float(thrust))
        assert math.isfinite(cmd) and lo <= cmd <= hi
        assert cmd >= prev
        prev = cmd


def test_nan_thrust_is_rejected() -> None:
    with pytest.raises(ControllerError, match="thrust must be a number"):
        thrust_to_command(GLF, math.nan)
