"""summary.json states its units: every key is in the documented schema (summary_units.SCHEMA, written into the
file as "units"), a key named with a unit has that unit, and angles are degrees there (the log keeps
radians)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import usv_mujoco as usv
from usv_mujoco.runs.summary_units import SCHEMA, units_of

SUFFIX_UNITS = {"_deg_s": "deg/s", "_deg": "deg", "_percent": "%", "_m": "m", "_s": "s"}


def runs():
    wind = usv.Wind(speed=5.0, direction=math.radians(90.0), gust_gain=1.0)
    env = usv.Environment(wind=wind, waves=usv.Waves(period=5.0, gain=0.3), current=usv.Current(speed=0.2))
    steps = (
        usv.SetpointStep(t=0.0, speed=1.0, heading=math.radians(0.0)),
        usv.SetpointStep(t=4.0, speed=1.5, heading=math.radians(30.0)),
    )
    yield usv.Scenario(duration=2.0, drive=usv.Drive(commands=(("left", 0.5), ("right", 0.4))))  # open loop
    yield usv.Scenario(duration=8.0, drive=usv.Drive(steps=steps), environment=env, sensors=True)
    yield usv.Scenario(duration=8.0, drive=usv.Drive(speed=1.5, waypoints=((10.0, 0.0), (10.0, 10.0))))


@pytest.mark.parametrize("scenario", list(runs()), ids=["open-loop", "steps-weather-sensors", "waypoints"])
def test_every_summary_key_has_its_unit(scenario):
    result = usv.run(scenario)
    summary = result.summary
    units = summary["units"]
    assert units == units_of({k: v for k, v in summary.items() if k != "units"})
    for path, unit in units.items():
        leaf = path.rsplit(".", 1)[-1].replace("[*]", "")
        for suffix, expected in SUFFIX_UNITS.items():
            if leaf.endswith(suffix):
                assert unit.startswith(expected), (path, unit)
                break
    # angles for people in degrees: the log's last row in radians, the summary's in degrees
    final = summary["final"]
    for angle in ("roll", "pitch", "yaw"):
        assert final[f"{angle}_deg"] == pytest.approx(math.degrees(result[angle][-1]))
        assert angle not in final
    assert final["r_deg_s"] == pytest.approx(math.degrees(result["r"][-1]))
    assert summary["equilibrium"]["pitch_deg"] == pytest.approx(math.degrees(result.simulation.equilibrium.pitch))
    for tracking in ("speed_tracking", "heading_tracking"):
        assert isinstance(summary.get(tracking, []), list)  # one shape whatever the number of steps


def test_a_key_without_a_unit_is_refused():
    with pytest.raises(KeyError, match="'final.heading' has no unit"):
        units_of({"final": {"heading": 1.0}})
    assert units_of({"thrusters": {"port": {"mean_thrust": 1.0}}}) == {"thrusters.*.mean_thrust": "N"}
    assert units_of({"speed_tracking": [{"settling_time": 1.0}, {"settling_time": None}]}) == {
        "speed_tracking[*].settling_time": "s"}  # fmt: skip


def test_the_schema_names_a_unit_for_each_pattern():
    assert all(isinstance(u, str) and u for u in SCHEMA.values())
    assert np.all([("yaw" not in k) or k.endswith("_deg") or "direction" in k for k in SCHEMA])


def test_a_dotted_path_has_its_schema_unit():
    """As sweeps name their metrics: a list's item by its index, a thruster by its name."""
    from usv_mujoco.runs.summary_units import unit_of

    assert unit_of("final.u") == "m/s" and unit_of("thrusters.left.mean_thrust") == "N"
    assert unit_of("speed_tracking.1.overshoot_percent") == "% of the step"
    assert unit_of("cross_track.legs.0.max_m") == "m" and unit_of("heading_tracking.0.overshoot_deg") == "deg"
    assert unit_of("final.heading") is None and unit_of("no.such.metric") is None
