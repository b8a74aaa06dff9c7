"""The viewer's waypoints and read-outs without a browser: a click's ray meets the water where geometry says,
the pilot follows clicked waypoints (and refuses with the fallback autopilot), the live plots' y ticks are
round and inside their axes, the status says when the waves are drawn exaggerated."""

from __future__ import annotations

import math

import numpy as np
import pytest

from usv_mujoco.controllers.fallback import FallbackAutopilot
from usv_mujoco.controllers.fallback import viewer_autopilot as make_autopilot
from usv_mujoco.errors import UsvError
from usv_mujoco.viewer.pilot import AUTOPILOT, WAYPOINT_SPEED, Pilot
from usv_mujoco.viewer.scene import ray_plane_hit


def test_a_ray_meets_the_water_where_geometry_says():
    # from 4.5 m up, looking down at 45° towards +x: the water 4.5 m ahead
    assert ray_plane_hit((0.0, 0.0, 4.5), (1.0, 0.0, -1.0), 0.0) == pytest.approx((4.5, 0.0))
    assert ray_plane_hit((1.0, 2.0, 3.0), (0.0, 0.6, -0.8), 1.0) == pytest.approx((1.0, 2.0 + 0.6 * 2.5))
    assert ray_plane_hit((0.0, 0.0, 4.5), (1.0, 0.0, 0.2), 0.0) is None  # looking up at the sky
    assert ray_plane_hit((0.0, 0.0, 4.5), (1.0, 0.0, 0.0), 0.0) is None  # level with the horizon


@pytest.fixture
def pilot():
    from usv_mujoco.physics.simulation import Simulation

    sim = Simulation("wamv")
    autopilot, name = make_autopilot(sim.params, sim.com)
    assert name.startswith("Built-in autopilot")
    return Pilot(sim.thrusters.names, autopilot)


def test_clicked_waypoints_are_followed_in_order(pilot):
    assert pilot.waypoints == [] and pilot.follows_waypoints
    pilot.add_waypoint(10.0, 0.0)
    pilot.add_waypoint(10.0, 10.0)
    pilot.add_waypoint(10.0, 10.0)  # a double click adds nothing
    assert pilot.mode == AUTOPILOT and pilot.speed_setpoint == WAYPOINT_SPEED
    assert pilot.waypoints == [(10.0, 0.0), (10.0, 10.0)]
    cmd = pilot.autopilot.commands(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert set(cmd) == set(pilot.names)
    assert pilot.autopilot.last.heading_setpoint == pytest.approx(0.0)  # towards the first one, east
    pilot.autopilot.commands(1.0, 9.0, 0.0, 0.0, 1.0, 0.0, 0.0)  # inside the first one's radius: the next
    assert pilot.waypoints == [(10.0, 10.0)]
    pilot.add_waypoint(0.0, 10.0)  # appended after those still ahead
    assert pilot.waypoints == [(10.0, 10.0), (0.0, 10.0)]
    pilot.clear_waypoints()
    assert pilot.waypoints == []
    with pytest.raises(UsvError, match="finite"):
        pilot.add_waypoint(math.nan, 1.0)


def test_the_fallback_autopilot_refuses_waypoints_in_words():
    fallback = FallbackAutopilot({"left": 1.0, "right": -1.0}, {"left": (-1.0, 1.0), "right": (-1.0, 1.0)})
    pilot = Pilot(("left", "right"), fallback)
    assert not pilot.follows_waypoints and pilot.waypoints == []
    with pytest.raises(UsvError, match="does not follow waypoints"):
        pilot.add_waypoint(1.0, 1.0)


def test_live_plot_y_ticks_are_two_to_five_round_steps_inside_the_axis():
    from usv_mujoco.viewer.panel import TICK_STEPS, y_ticks

    rng = np.random.default_rng(7)
    spans = [("speed", (-0.3, 0.3)), ("speed", (-0.1, 1.6)), ("command N", (-60.0, 60.0))]
    spans += [("random", tuple(sorted(rng.uniform(-500, 500, 2)))) for _ in range(200)]
    spans += [("random", (c, c + w)) for c, w in zip(rng.uniform(-3, 3, 200), 10.0 ** rng.uniform(-3, 3, 200))]
    for what, (lo, hi) in spans:
        ticks = y_ticks(lo, hi)
        assert 2 <= len(ticks) <= 5, (what, lo, hi, ticks)
        margin = 0.1 * (hi - lo) - 1e-9  # none at the very ends, where the chart would cut its label off
        assert lo + margin <= ticks[0] and ticks[-1] <= hi - margin, (lo, hi, ticks)
        steps = np.diff(ticks)
        np.testing.assert_allclose(steps, steps[0], rtol=1e-6)
        mantissa = steps[0] / 10.0 ** np.floor(np.log10(steps[0]) + 1e-9)
        assert any(abs(mantissa - m) < 1e-6 for m in TICK_STEPS), (lo, hi, ticks)
        assert all(abs(t / steps[0] - round(t / steps[0])) < 1e-6 for t in ticks)  # on multiples of the step
    assert y_ticks(-0.3, 0.3) == [-0.2, 0.0, 0.2]  # the calm start: zero in the middle
    assert y_ticks(1.2, 1.8) == [1.4, 1.6]  # under way at 1.5 m/s


def test_the_status_says_how_the_waves_are_drawn(pilot):
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.physics.values import Environment, Waves
    from usv_mujoco.viewer.panel import format_status
    from usv_mujoco.viewer.realtime import RealTimeLoop

    sim = Simulation("wamv", Environment(waves=Waves(period=5.0, gain=0.5)))
    loop = RealTimeLoop(sim, Pilot(sim.thrusters.names, pilot.autopilot))
    snap = loop.snapshot()
    assert "waves on, drawn at true scale" in format_status(snap, 1)
    assert "drawn ×3 (exaggerated)" in format_status(snap, 1, relief=3.0)
    assert "clients 1" in format_status(snap, 1)


def test_a_speed_change_keeps_the_waypoints_and_a_heading_choice_replaces_them():
    """The speed slider and the engage button apply the heading hold only when no waypoints are followed; the
    heading controls themselves replace them; a clicked waypoint leaves no old heading hold behind."""
    from usv_mujoco.physics.simulation import Simulation
    from usv_mujoco.viewer.server import ViewerServer

    with ViewerServer(Simulation("wamv"), port=0, heading=math.radians(40.0)) as viewer:
        pilot, panel = viewer.pilot, viewer.panel
        with viewer.loop.lock:
            pilot.add_waypoint(20.0, 0.0)
            assert pilot.heading_setpoint is None
            pilot.set_speed(1.0)
            panel.apply_heading_hold(explicit=False)  # what a speed change does
            assert pilot.waypoints == [(20.0, 0.0)]
            pilot.clear_waypoints()
            pilot.autopilot.commands(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            assert pilot.autopilot.last.heading_setpoint is None  # not the 40° held before the click
            pilot.add_waypoint(20.0, 0.0)
            panel.hold_box.value = True
            panel.apply_heading_hold()  # what ticking "Hold heading" does
            assert pilot.waypoints == [] and pilot.heading_setpoint is not None
