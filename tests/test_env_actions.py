"""An environment's actions → thruster commands (the one compiled definition): each thruster's range scaled
by the action, clipped to [-1, 1], 0 for a vessel whose episode is over; a non-finite action moves nothing."""

from __future__ import annotations

import math

import numpy as np

from usv_mujoco.envs.episode_kernel import commands_into

LOW, HIGH = np.array([-500.0, -2.0]), np.array([2353.5, 3.0])  # a thruster in newtons, one in [-2, 3]


def commands(actions, active=None) -> tuple[bool, np.ndarray]:
    a = np.atleast_2d(np.asarray(actions, float))
    out = np.full(a.shape, -99.0)
    ok = commands_into(a, np.ones(len(a), bool) if active is None else np.asarray(active), LOW, HIGH, out)
    return ok, out


def test_each_side_of_zero_scales_its_own_end_of_the_range_and_beyond_one_is_clipped():
    ok, out = commands([[0.5, -0.25], [7.0, -7.0], [0.0, -1.0]])
    assert ok
    np.testing.assert_array_equal(out, [[0.5 * 2353.5, 0.25 * -2.0], [2353.5, -2.0], [0.0, -2.0]])
    _, out = commands([[1.0, 1.0]])
    assert out[0, 1] == 3.0


def test_a_vessel_whose_episode_is_over_gets_zero_and_a_non_finite_action_anywhere_moves_nothing():
    ok, out = commands([[0.5, 0.5], [0.5, 0.5]], active=[True, False])
    assert ok and out[1].tolist() == [0.0, 0.0] and out[0, 0] > 0
    for bad in (math.nan, math.inf, -math.inf):
        ok, out = commands([[0.5, 0.5], [0.2, bad]], active=[True, False])  # even an inactive vessel's
        assert not ok and np.all(out == -99.0)  # nothing written
