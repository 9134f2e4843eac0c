"""Issue 13: exact reachability (planners.reach) for the pure and accel variants.

Checked against independent references: the SOCP on the same paths (a second method), RNEA on
the planned motion (the torque on both sides of every grid point), brute-force scans of the
rows (maximality of the controllable sets), brute-force sampling of quadratics, and a full
re-plan (the local re-plan of a repair).
"""

from __future__ import annotations

import numpy as np
import pytest
from test_planner_suite import SEEDS, suite_path

import planners
from planners import reach
from planners.convex import ConvexTopp, make_config
from testbed.model.robot import Robot

rng = np.random.default_rng(7)


@pytest.fixture(scope="module")
def robot():
    return Robot.load()


@pytest.mark.parametrize("seed", SEEDS[:4])
def test_reach_agrees_with_the_socp(robot, seed):
    """Both servo-feasible, both with viscous friction, rated speeds off (the two bound the speed
    differently between points): t_f within 0.1 % at N = 2400 and 0.05 % at 4800, and closer at 4800
    than at 1200.

    The two discretize differently (constant pseudo-acceleration per segment with the limits at both
    ends, against the SOCP's linear ``a``), so they differ by O(ds) and converge together; measured
    on the identified model, seeds 100-103: 5e-4..2.7e-3 at 1200, 3e-4..5e-4 at 2400, 9e-6..2.4e-4
    at 4800 (seed 102 is the 2.7e-3 at 1200).
    """
    p = suite_path(robot, seed)
    gaps = {}
    for n in (1200, 2400, 4800):
        r = planners.make("time-optimal", N=n, speed_limits=False).plan(p, robot)
        s = planners.make("time-optimal", N=n, method="socp", speed_limits=False).plan(p, robot)
        assert r.status == "reach" and r.reading == "linear"
        gaps[n] = abs(r.t_f - s.t_f) / s.t_f
    print(seed, gaps)
    assert gaps[2400] < 1e-3 and gaps[4800] < 5e-4 and gaps[4800] < gaps[1200], gaps


@pytest.mark.parametrize("variant", ["time-optimal", "accel"])
def test_torque_on_both_sides_of_every_grid_point(robot, variant):
    """RNEA with full friction on the motion, with the segment's own pseudo-acceleration on each side."""
    p = suite_path(robot, SEEDS[5])
    plan = planners.make(variant, N=600, servo_period=None).plan(p, robot)
    assert plan.status == "reach"
    rm = robot.rigid
    s, b = plan.s, plan.b
    abar = np.diff(b) / (2 * np.diff(s))
    worst = 0.0
    for k in range(1, plan.N - 1):
        q, dh, ddh = p.h(s[k]), p.dh(s[k]), p.ddh(s[k])
        dq = dh * np.sqrt(b[k])
        for a in (abar[k - 1], abar[k]):  # arriving, leaving
            tau = rm.rnea(q, dq, ddh * b[k] + dh * a, friction=False) + rm.D_v * dq + rm.F_C * np.sign(dh)
            worst = max(worst, float(np.max(np.abs(tau) / robot.tau_max)))
    assert worst <= 1 + 1e-6
    assert worst > 1 - 1e-6  # and the limit is reached: the plan is time-optimal, not merely safe


def _rows_of(robot, path, n):
    cfg = make_config("time-optimal", N=n, servo_period=None, speed_limits=False)  # the torque rows alone
    ct = ConvexTopp("time-optimal", cfg)
    g = ct._grid(path, robot, n)
    N, nj = g.A[0].shape
    return ct, g, ct._reach_rows(g, ct._scales(g))


def _step_violation(r: reach.SegmentRows, j: int, X: float, w_max: float) -> float:
    """min over b_{j+1} in [0, w_max] of the worst row of segment j from b_j = X (<= 0: feasible).

    Rows evaluated directly, minimized over the pseudo-acceleration by a dense scan refined with
    a bounded scalar search (scipy), independent of the planner's closed forms.
    """
    from scipy.optimize import minimize_scalar

    def worst(a: float) -> float:
        W = X + a / r.h[j]
        if W < 0 or W > w_max:
            return 1e9
        v0 = r.m0[j] * a + r.c0[j] * X + r.k0[j] * np.sqrt(X) + r.g0[j]
        v1 = r.m1[j] * a + r.c1[j] * W + r.k1[j] * np.sqrt(W) + r.g1[j]
        return float(max(np.abs(v0).max(), np.abs(v1).max()) - 1.0)

    a_lo, a_hi = -X * r.h[j], (w_max - X) * r.h[j]
    grid = np.linspace(a_lo, a_hi, 4001)
    vals = [worst(a) for a in grid]
    k = int(np.argmin(vals))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    res = minimize_scalar(worst, bounds=(lo, hi), method="bounded", options={"xatol": 1e-13 * max(1.0, abs(hi))})
    return min(float(res.fun), vals[k])


def test_controllable_sets_are_maximal_by_brute_force(robot):
    p = suite_path(robot, SEEDS[6])
    _, g, r = _rows_of(robot, p, 300)
    V = np.array(reach.Solver(r).V)
    checked = 0
    for j in range(5, len(V) - 2, 23):
        if V[j] <= 0 or V[j + 1] <= 0:
            continue
        assert _step_violation(r, j, V[j], V[j + 1]) <= 1e-7, j  # V_j is controllable ...
        assert _step_violation(r, j, V[j] * (1 + 1e-4), V[j + 1]) > 0, j  # ... and nothing above it
        checked += 1
    assert checked >= 8


def test_the_first_crossing_against_sampling():
    z = np.linspace(0.0, 20.0, 200001)
    for _ in range(300):
        A, B, C = rng.normal(size=3) * rng.choice([1e-3, 1.0, 30.0], size=3)
        ok = A * z**2 + B * z + C <= 0
        # first crossing: largest z0 with the condition on all of [0, z0]
        z0 = float(reach._first_crossing(np.array([A]), np.array([B]), np.array([C]))[0])
        brute = 0.0 if not ok[0] else (z[np.argmin(ok)] if not ok.all() else np.inf)
        if np.isfinite(brute) and brute < z[-1]:
            assert z0 == pytest.approx(brute, abs=2e-4), (A, B, C)
        else:
            assert z0 >= z[-1] or not ok[0]


def test_a_local_replan_equals_a_full_one(robot):
    """The repair path (Solver.update) against a fresh solve with the same tightened limits."""
    p = suite_path(robot, SEEDS[3])
    ct, g, r = _rows_of(robot, p, 600)
    N, nj = g.A[0].shape
    solver = reach.Solver(r)
    scale = np.ones((N, nj))
    for _ in range(3):
        pts = np.unique(rng.integers(1, N - 1, size=6))
        scale[pts, rng.integers(0, nj, size=len(pts))] *= 0.97
        r2 = ct._reach_rows(g, {**ct._scales(g), "torque": scale})
        b_local = solver.update(r2, pts)
        b_full = reach.Solver(r2).b
        assert np.allclose(b_local, b_full, rtol=1e-10, atol=1e-13)


def test_a_failed_reachability_falls_back_to_the_socp(robot, monkeypatch):
    p = suite_path(robot, SEEDS[4])
    socp = planners.make("time-optimal", N=300, method="socp").plan(p, robot)

    def fail(self, r):
        raise reach.ReachFailure(17, "an empty step (test)")

    monkeypatch.setattr(reach.Solver, "__init__", fail)
    plan = planners.make("time-optimal", N=300).plan(p, robot)
    assert "SOCP after reachability: an empty step (test) at segment 17" in plan.status
    assert plan.t_f == pytest.approx(socp.t_f, rel=1e-9) and plan.reading == "quadratic"


def test_method_validation():
    with pytest.raises(Exception, match="method must be one of reach, socp"):
        planners.make("time-optimal", method="qp")
    with pytest.raises(Exception, match="jerk variant is an SOCP"):
        planners.make("jerk", method="reach")
