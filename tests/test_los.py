"""LOS guidance: the lookahead law, switching, and a kinematic run through every waypoint."""

from __future__ import annotations

import math

import pytest

from usv_mujoco.controllers.gains import ControllerError
from usv_mujoco.controllers.heading import wrap_angle
from usv_mujoco.controllers.los import LineOfSightGuidance


def test_lookahead_law_on_a_straight_leg() -> None:
    delta = 8.0
    los = LineOfSightGuidance([(100.0, 0.0)], lookahead=delta, acceptance_radius=2.0, start=(0.0, 0.0))
    # 10 m to the left of a leg along +x: steer right by atan(10 / Δ).
    assert los.update(20.0, 10.0) == pytest.approx(-math.atan(10.0 / delta))
    assert los.cross_track_error == pytest.approx(10.0)
    assert los.update(20.0, -3.0) == pytest.approx(math.atan(3.0 / delta))
    assert los.update(50.0, 0.0) == pytest.approx(0.0)


def test_leg_direction_in_every_quadrant() -> None:
    for angle in (0.3, 2.0, -2.5, -0.7, math.pi / 2):
        wp = (50 * math.cos(angle), 50 * math.sin(angle))
        los = LineOfSightGuidance([wp], lookahead=5.0, acceptance_radius=1.0)
        assert los.update(0.0, 0.0) == pytest.approx(wrap_angle(angle))


def test_switches_inside_acceptance_radius_and_finishes() -> None:
    los = LineOfSightGuidance([(10.0, 0.0), (10.0, 10.0)], lookahead=5.0, acceptance_radius=2.0)
    los.update(0.0, 0.0)
    assert los.active_index == 0
    los.update(8.5, 0.0)  # 1.5 m from the first waypoint
    assert los.active_index == 1 and not los.finished
    # Now on the leg (10, 0) → (10, 10): heading north.
    assert los.update(10.0, 1.0) == pytest.approx(math.pi / 2)
    heading = los.update(10.0, 9.0)
    assert los.finished and los.active_index == 2
    assert heading == pytest.approx(math.pi / 2)  # holds the last leg's direction
    assert los.update(30.0, -5.0) == pytest.approx(math.pi / 2)


def _kinematic_run(los: LineOfSightGuidance, speed: float = 1.5, t_max: float = 400.0):
    """Unicycle at constant speed; heading follows ψ_d with a rate limit."""
    x = y = psi = 0.0
    dt, k_psi, r_max = 0.05, 1.0, 0.4
    track = []
    t = 0.0
    while t < t_max and not los.finished:
        psi_d = los.update(x, y)
        r = max(-r_max, min(r_max, k_psi * wrap_angle(psi_d - psi)))
        psi = wrap_angle(psi + r * dt)
        x += speed * math.cos(psi) * dt
        y += speed * math.sin(psi) * dt
        track.append((x, y))
        t += dt
    return track


def test_kinematic_plant_reaches_every_waypoint_within_2_m() -> None:
    waypoints = [(40.0, 0.0), (40.0, 30.0), (0.0, 30.0), (-20.0, -10.0), (10.0, -25.0)]
    los = LineOfSightGuidance(waypoints, lookahead=8.0, acceptance_radius=2.0)
    track = _kinematic_run(los)
    assert los.finished
    # In order: each waypoint is approached within 2 m after the previous one.
    i0 = 0
    for wx, wy in waypoints:
        dists = [math.hypot(px - wx, py - wy) for px, py in track[i0:]]
        hits = [i for i, d in enumerate(dists) if d <= 2.0]
        assert hits, f"waypoint ({wx}, {wy}) missed: closest {min(dists):.2f} m"
        i0 += hits[0]


def test_converges_onto_the_leg() -> None:
    los = LineOfSightGuidance([(200.0, 0.0)], lookahead=8.0, acceptance_radius=2.0, start=(0.0, -15.0))
    track = _kinematic_run(los, t_max=100.0)
    assert not los.finished
    # Cross-track error to the line y = -15 + 15 x / 200 after 100 s.
    x, y = track[-1]
    e = abs(y - (-15.0 + 15.0 * x / 200.0)) / math.hypot(1.0, 15.0 / 200.0)
    assert e < 0.2


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([],), r"los\.waypoints must hold at least one"),
        (([(0.0, 0.0), (0.0, 0.0)],), r"los\.waypoints\[1\] repeats waypoints\[0\]"),
        (([(0.0, math.nan)],), r"los\.waypoints\[0\]\.y must be a finite number"),
        (([(1.0, 2.0, 3.0)],), r"los\.waypoints\[0\] must be \(x, y\)"),
    ],
)
def test_waypoint_validation(args: tuple, message: str) -> None:
    with pytest.raises(ControllerError, match=message):
        LineOfSightGuidance(*args, lookahead=5.0, acceptance_radius=1.0)


def test_distance_validation() -> None:
    with pytest.raises(ControllerError, match=r"los\.lookahead must be > 0"):
        LineOfSightGuidance([(1.0, 1.0)], lookahead=0.0, acceptance_radius=1.0)
    with pytest.raises(ControllerError, match=r"los\.acceptance_radius must be > 0"):
        LineOfSightGuidance([(1.0, 1.0)], lookahead=1.0, acceptance_radius=-1.0)


def test_distance_and_turn_at_the_active_waypoint() -> None:
    los = LineOfSightGuidance([(10.0, 0.0), (10.0, 10.0), (20.0, 20.0)], lookahead=4.0, acceptance_radius=1.0,
                              start=(0.0, 0.0))  # fmt: skip
    los.update(4.0, 3.0)
    assert los.distance_to_waypoint == pytest.approx(math.hypot(6.0, 3.0))
    assert los.turn_at_waypoint == pytest.approx(math.pi / 2)  # east, then north
    assert los.leg_start == (0.0, 0.0)
    los.update(10.0, 9.5)
    assert los.active_index == 2  # past the first along its leg, inside the second's radius: on to the third
    los = LineOfSightGuidance([(10.0, 0.0), (0.0, 0.0)], lookahead=4.0, acceptance_radius=1.0, start=(0.0, 0.0))
    los.update(5.0, 0.0)
    assert los.turn_at_waypoint == pytest.approx(math.pi)  # straight back
    los.update(9.5, 0.0)
    assert los.active_index == 1 and los.turn_at_waypoint == pytest.approx(math.pi)  # the last: a stop
    los.update(0.5, 0.0)
    assert los.finished and los.distance_to_waypoint == 0.0
