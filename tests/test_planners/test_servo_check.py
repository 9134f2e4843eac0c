"""The servo-rate torque check without RNEA per sample (planners/samples.py) against RNEA at every sample.

Independent reference: the reference's own inverse dynamics (pinocchio RNEA with the plan's friction) at every
tick and mid-tick, on 50 random paths the test draws, the plans solved without a servo check so that their
samples do break the limits between the grid points."""

from __future__ import annotations

import numpy as np
import pytest

import planners
from planners import samples
from planners.grid import make_grid
from planners.options import SERVO_TOL
from planners.servo import sample
from testbed.errors import PathError
from testbed.path.random import random_path

PATHS = 50
pytestmark = pytest.mark.filterwarnings("ignore:grid N = 300 is coarse")
TS = 1e-3


def _check_inputs(robot, path, variant="time-optimal", n=300):
    """A plan without the servo check, its grid and its samples at the servo period."""
    pl = planners.make(variant, N=n, servo_period=None)
    plan = pl.plan(path, robot)
    g = make_grid(path, robot, plan.s, pl.constraints_for(robot), pl.config.viscous, pl.config.coulomb)
    smp = sample(path, robot, plan.s, plan.a, plan.b, TS, linear=plan.reading == "linear")
    tc = next(c for c in g.constraints if c.kind == "torque")
    return g, smp, tc


def _paths(robot):
    out = []
    for seed in range(1000, 1000 + 3 * PATHS):
        try:
            p = random_path(robot, seed)
            planners.make("time-optimal", N=300, servo_period=None).plan(p, robot)
        except PathError:  # this draw leaves a joint range
            continue
        out.append(p)
        if len(out) == PATHS:
            return out
    raise AssertionError(f"only {len(out)} of the random paths are reachable")


@pytest.fixture(scope="module")
def random_paths(robot):
    return _paths(robot)


def test_the_verdict_is_rnea_s_on_every_sample_of_50_random_paths(robot, random_paths):
    over = 0
    for path in random_paths:
        g, smp, tc = _check_inputs(robot, path)
        r_fast, stats = samples.torque_ratio(g, smp, tc.viscous, tc.coulomb, g.of(tc))
        r_rnea, _ = samples.torque_ratio(g, smp, tc.viscous, tc.coulomb, None)  # RNEA at every sample
        broken = r_rnea > 1 + SERVO_TOL
        assert np.array_equal(r_fast > 1 + SERVO_TOL, broken)
        assert np.array_equal(r_fast[broken], r_rnea[broken])  # the repairs read the same ratios, bit for bit
        # where the interpolation stands, it is within its reported bound of RNEA
        assert np.max(np.abs(r_fast - r_rnea)) <= stats["bound"]
        assert not stats["fallback"] and stats["exact"] < 0.5 * stats["samples"]
        over += int(broken.any())
    assert over >= PATHS // 2, f"only {over} of {PATHS} plans break a limit between points: the verdict was not tried"


def test_a_wrong_bound_is_caught_by_the_stride_and_falls_back_to_rnea(robot, random_paths, monkeypatch):
    g, smp, tc = _check_inputs(robot, random_paths[0])
    monkeypatch.setattr(samples, "CHECK_SAFETY", 1e-6)  # an interpolation bound far too small
    r, stats = samples.torque_ratio(g, smp, tc.viscous, tc.coulomb, g.of(tc))
    assert stats["fallback"] and stats["exact"] == stats["samples"]
    assert np.array_equal(r, samples.torque_ratio(g, smp, tc.viscous, tc.coulomb, None)[0])


@pytest.mark.parametrize("variant", ["time-optimal", "jerk"])
def test_plans_are_bit_for_bit_those_of_the_rnea_check(robot, random_paths, variant, monkeypatch):
    """The planner with the interpolated check gives the plan of the RNEA check, array for array, and reports
    what its checks did."""
    path = random_paths[1]
    fast = planners.make(variant, N=600).plan(path, robot)
    rnea = samples.torque_ratio
    monkeypatch.setattr("planners.constraints.torque_ratio",
                        lambda g, smp, v, c, data=None: rnea(g, smp, v, c, None))
    slow = planners.make(variant, N=600).plan(path, robot)
    for name in ("s", "a", "b", "c", "d", "tau", "t"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    sc = fast.servo_check
    assert sc["checks"] >= fast.repairs + 1 and sc["fallbacks"] == 0 and sc["exact"] < sc["samples"]
    assert 0 <= sc["residual"] <= sc["bound"] < 1e-2
    assert slow.servo_check["exact"] == slow.servo_check["samples"]
