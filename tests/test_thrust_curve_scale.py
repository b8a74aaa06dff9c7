"""A thrust curve scaled per direction (ThrustMapping.scaled, vessel.scale's thrust_forward/thrust_reverse):
every forward thrust times one factor, every reverse one times the other, limits included; its inverse."""

from __future__ import annotations

import json

import numpy as np
import pytest

from usv_mujoco.controllers.inverse_thrust import thrust_to_command
from usv_mujoco.description.params import ThrustMapping, VesselParams
from usv_mujoco.physics.forces.thrusters import thrust_of_command
from usv_mujoco.runs.scenario import VesselSpec

GLF = ThrustMapping()
LINEAR = ThrustMapping(kind="linear", max_forward=250.0, max_reverse=-100.0)
NEWTONS = ThrustMapping(kind="newtons", max_forward=2353.5, max_reverse=-1000.0)


@pytest.mark.parametrize("mapping", [GLF, LINEAR])
@pytest.mark.parametrize(("forward", "reverse"), [(0.8, 1.3), (1.2, 0.7)])
def test_every_thrust_is_the_original_times_its_directions_factor(mapping, forward, reverse):
    scaled = mapping.scaled(forward, reverse)
    for c in np.linspace(-1.0, 1.0, 801):
        original = thrust_of_command(mapping, float(c))
        factor = forward if original >= 0 else reverse
        assert thrust_of_command(scaled, float(c)) == pytest.approx(factor * original, rel=1e-12, abs=1e-12)
    assert scaled.max_forward == pytest.approx(forward * mapping.max_forward)
    assert scaled.max_reverse == pytest.approx(reverse * mapping.max_reverse)


def test_newtons_only_have_their_limits_scaled():
    scaled = NEWTONS.scaled(0.9, 1.2)
    assert (scaled.curve_forward, scaled.curve_reverse) == (1.0, 1.0)
    assert thrust_of_command(scaled, 1500.0) == 1500.0 and thrust_of_command(scaled, 2353.0) == pytest.approx(2118.15)
    assert thrust_of_command(scaled, -1500.0) == pytest.approx(-1200.0)


@pytest.mark.parametrize(("forward", "reverse"), [(0.8, 1.3), (1.25, 0.6)])
def test_the_inverse_curve_inverts_the_scaled_curve(forward, reverse):
    scaled = GLF.scaled(forward, reverse)
    for c in np.r_[np.linspace(-0.98, -0.05, 200), np.linspace(0.05, 0.98, 200)]:
        thrust = thrust_of_command(scaled, float(c))
        assert thrust_of_command(scaled, thrust_to_command(scaled, thrust)) == pytest.approx(thrust, rel=1e-9)


def test_vessel_scale_scales_the_whole_curve_and_the_sidecar_keeps_the_factors(wamv_dir):
    vessel_params = VesselParams.from_dict(json.loads((wamv_dir / "wamv.params.json").read_text()))
    spec = VesselSpec(scale=(("thrust_forward", 0.9), ("thrust_reverse", 1.1)))
    params = spec.scaled(vessel_params)
    mapping, original = params.thrusters[0].mapping, vessel_params.thrusters[0].mapping
    assert thrust_of_command(mapping, 0.5) == pytest.approx(0.9 * thrust_of_command(original, 0.5))
    assert thrust_of_command(mapping, -0.5) == pytest.approx(1.1 * thrust_of_command(original, -0.5))
    assert "curve_forward" not in vessel_params.to_dict()["thrusters"][0]["mapping"]  # as described: as before
    back = VesselParams.from_dict(params.to_dict())
    assert back.thrusters[0].mapping == mapping


def test_curve_factors_must_be_positive():
    from usv_mujoco.errors import UsvError

    with pytest.raises(UsvError, match="curve_forward"):
        ThrustMapping(curve_forward=0.0)
