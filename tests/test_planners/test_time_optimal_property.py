"""Issue 51: a time-optimal plan under torque limits alone is time-optimal at every sample.

On random paths of every style of :mod:`testbed.path.random` (this file's seeds), each plan's intervals are read by
:func:`planners.optimality.activity` at ``TOL``: an interval is active when a torque is within ``TOL`` of its limit
there or ``b`` is within ``TOL`` of the maximum-velocity curve.

- The SOCP, the thesis's problem (2.23), read at its grid points: every interval active but a few switching
  points (measured at N = 300 on this file's 36 cases: at most 0.67 % of a plan's intervals inactive, in runs of
  at most 2).
- The reachability method read the same way leaves 24-50 % of the intervals with no limit active, in runs of up
  to 75 (same cases): its samples ``plan.tau`` take each point's ``a`` from the segment after it, while its
  rows hold ``a`` constant over each segment and bind at either end. Read as its own discretization
  (``"segments"``) it is time-optimal: at most 2.7 % of the intervals inactive, each alone (a switching point).
  The check has teeth: it tells the two discretizations apart, and the study's time-optimal plan is the SOCP
  (the thesis's problem; ``testbed.defaults.setup.robot_plan_options``).
- The reachability plan is never faster than the SOCP's by more than the solvers' accuracy (its rows at both
  ends of each segment are the stricter discretization): 0.31-1.34 % slower on the same cases.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import planners
from planners.grid import check_path
from planners.optimality import activity, mvc
from testbed.errors import PathError
from testbed.model.robot import Robot
from testbed.path.random import STYLES, random_path

N = 300
TOL = 1e-3  # relative: a torque within 0.1 % of its limit is at it
SWITCH_RUN = 2  # a switching point leaves at most this many consecutive intervals inactive
SOCP_INACTIVE_CAP = 0.01  # the SOCP's inactive intervals: a few switching points (measured at most 0.0067)
REACH_INACTIVE_FLOOR = 0.1  # the points reading of a reachability plan leaves more than this share inactive
SEGMENT_INACTIVE_CAP = 0.05  # ... and its own reading less than this (measured at most 0.027)
SOLVER_TOL = 1e-6  # relative t_f: two solvers' accuracy on one problem
FAST = [(style, 51_000 + k) for k, style in enumerate(STYLES)]
SLOW = [(style, 51_100 + 10 * k + j) for k, style in enumerate(STYLES) for j in range(6)]


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.load()


def _plan(robot: Robot, path: object, method: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return planners.make("time-optimal", N=N, servo_period=None, speed_limits=False, method=method).plan(
            path, robot)


def _path(robot: Robot, style: str, seed: int) -> object:
    """The style's path of ``seed``, or of the next seeds 1000 apart where a spline through the knots leaves a
    joint's range (the knots are clipped, the spline between them is not): the property is about plans."""
    for k in range(5):
        path = random_path(robot, seed + 1000 * k, style=style)
        try:
            check_path(path, robot, np.linspace(0.0, 1.0, 4 * N))
        except PathError:
            continue
        return path
    raise AssertionError(f"no path of style {style!r} within the ranges from seed {seed}")


def _check(robot: Robot, style: str, seed: int) -> None:
    path = _path(robot, style, seed)
    socp, reach = _plan(robot, path, "socp"), _plan(robot, path, "reach")
    pts = activity(socp, robot, TOL, "points")
    assert pts.longest_inactive_run() <= SWITCH_RUN, (style, seed, pts.inactive_share())
    assert pts.inactive_share() <= SOCP_INACTIVE_CAP, (style, seed, pts.inactive_share())
    seg = activity(reach, robot, TOL, "segments")
    assert seg.longest_inactive_run() <= SWITCH_RUN, (style, seed, seg.longest_inactive_run())
    assert seg.inactive_share() < SEGMENT_INACTIVE_CAP, (style, seed, seg.inactive_share())
    assert activity(reach, robot, TOL, "points").inactive_share() > REACH_INACTIVE_FLOOR, (style, seed)
    assert reach.t_f >= socp.t_f * (1 - SOLVER_TOL), (style, seed, reach.t_f, socp.t_f)


@pytest.mark.parametrize(("style", "seed"), FAST)
def test_time_optimal_is_active_at_every_interval(robot: Robot, style: str, seed: int) -> None:
    _check(robot, style, seed)


@pytest.mark.slow
@pytest.mark.parametrize(("style", "seed"), SLOW)
def test_time_optimal_is_active_at_every_interval_many(robot: Robot, style: str, seed: int) -> None:
    _check(robot, style, seed)


def test_mvc_of_one_joint_is_the_analytic_curve() -> None:
    """One joint, ``m a + c b + g`` with ``|.| <= 1``, ``m = 0`` at a point: the MVC is ``(1 - |g|) / |c|``
    exactly; with ``m != 0`` any ``b`` is reachable by some ``a`` (the bisection's bracket)."""
    A1 = np.array([[0.0], [0.0], [2.0]])
    A2 = np.array([[4.0], [-0.5], [1.0]])
    A3 = np.zeros((3, 1))
    A4 = np.array([[0.2], [-0.6], [0.0]])
    cap = mvc((A1, A2, A3, A4), np.array([1.0]))
    assert cap[0] == pytest.approx(0.8 / 4.0, rel=1e-9)
    assert cap[1] == pytest.approx(0.4 / 0.5, rel=1e-9)
    assert cap[2] == pytest.approx(1e6, rel=1e-9)
