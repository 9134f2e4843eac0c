"""The random-path generators (testbed.path.random), the one source of the tests' and benchmarks' paths: each
goes home to home inside the joint ranges, and the two of issue 54 have the spread they are drawn for (how far
from home; how many knots and how unequal the joints' amplitudes)."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.errors import ConfigError
from testbed.path.random import FAR_SHARE, RANGE_MARGIN, STYLES, random_path

S = np.linspace(0.0, 1.0, 401)


@pytest.mark.parametrize("style", STYLES)
def test_every_generator_goes_home_to_home_inside_the_ranges(robot, style):
    for seed in range(1900, 1906):
        p = random_path(robot, seed, style=style)
        q = p.h(S)
        assert np.allclose(q[0], robot.home_q, atol=1e-12) and np.allclose(q[-1], robot.home_q, atol=1e-12)
        assert np.all(q >= robot.q_range[:, 0] - 1e-9) and np.all(q <= robot.q_range[:, 1] + 1e-9), (style, seed)
        again = random_path(robot, seed, style=style).h(S)
        assert np.array_equal(q, again)  # a function of its seed alone


def test_far_strays_to_a_share_of_the_room_on_every_joint(robot):
    """``far``: at mid-path each joint is 20 % to FAR_SHARE of the way from home to its range's end (less the
    margin), on one side, up to the wiggle on top; the paths of ten seeds together reach past half of every
    joint's room."""
    lo, hi = robot.q_range[:, 0] + RANGE_MARGIN, robot.q_range[:, 1] - RANGE_MARGIN
    reach = []
    for seed in range(1900, 1910):
        q = random_path(robot, seed, style="far").h(S)
        mid = q[len(S) // 2] - robot.home_q
        room = np.where(mid > 0, hi - robot.home_q, robot.home_q - lo)
        wiggle = 0.15  # rad: the largest wiggle on top of the excursion
        assert np.all(np.abs(mid) >= 0.2 * room - wiggle), (mid, room)
        assert np.all(np.abs(mid) <= FAR_SHARE * room + wiggle), (mid, room)
        reach.append(np.max(np.abs(q - robot.home_q), axis=0))
    assert np.all(np.max(reach, axis=0) > 0.5 * np.minimum(hi - robot.home_q, robot.home_q - lo))


def test_dense_has_many_knots_and_unequal_joint_amplitudes(robot):
    knots, spreads = [], []
    for seed in range(1900, 1920):
        p = random_path(robot, seed, style="dense")
        knots.append(len(p.spline.x))
        amp = np.max(np.abs(p.h(S) - robot.home_q), axis=0)
        spreads.append(amp.max() / max(amp.min(), 1e-12))
    assert min(knots) >= 25 and max(knots) <= 81 and len(set(knots)) > 5
    assert np.median(spreads) > 3.0  # log-uniform amplitudes over 0.02-1.0 rad: joints far apart


def test_an_unknown_style_or_an_amplitude_it_draws_itself_is_refused(robot):
    with pytest.raises(ConfigError, match="must be one of"):
        random_path(robot, 1, style="spiral")
    with pytest.raises(ConfigError, match="draws its own amplitude"):
        random_path(robot, 1, amp=0.5, style="far")
