"""Issue 13: the planner on paths it has never seen, sampled at the servo rate.

The random paths here (seeds 100-109) were never used to develop the planner (that was
done on seeds 0-5 of ``testbed.path.random.random_path``). Half of them start and stop
with zero slope in s (``h'(0) = h'(1) = 0`` up to the spline), where the
pseudo-acceleration is unbounded; half leave with a finite slope.
"""

from __future__ import annotations

from functools import cache

import cvxpy as cp
import numpy as np
import pytest

import planners
import planners.socp as socp
from conftest import THESIS
from planners.convex import accel_profile, path_coefficients
from testbed.errors import PlanningError
from testbed.model.robot import Robot
from testbed.path import JointPath
from testbed.path.random import random_path
from testbed.reference import grid_times

SEEDS = tuple(range(100, 110))
VARIANTS = ("time-optimal", "accel", "jerk")
TOL = 1e-6  # the servo-rate tolerance on u / u_max


def suite_path(robot: Robot, seed: int) -> JointPath:
    """The suite's random path: style ``"ends"`` (even seeds stop with zero slope, odd ones do not)."""
    return random_path(robot, seed, style="ends")


@cache
def _plan(seed: int, variant: str, n: int):
    r = Robot.load()
    return planners.make(variant, N=n).plan(suite_path(r, seed), r)


def servo_ratios(plan, robot) -> tuple[float, float, float]:
    """Max ``|u_d| / u_max``, ``|u_hold| / u_max`` over the moving ticks of the sampled reference,
    and for the acceleration variants the max ``|ddq|`` over its bound (0 otherwise)."""
    ref = plan.sample(robot)
    H = ref.H
    r_d = float(np.max(np.abs(ref.u_d[:H]) / robot.u_max))
    r_h = float(np.max(np.abs(ref.u_hold[:H]) / robot.u_max))
    r_a = 0.0
    cfg = plan.config
    if hasattr(cfg, "qdd_max"):
        s_t = plan.s_of_t(ref.t[:H])[0]
        seg = np.clip(np.searchsorted(plan.s, s_t, side="right") - 1, 0, plan.N - 2)
        prof = accel_profile(plan.s, cfg)
        bound = np.maximum(prof[seg], prof[seg + 1])[:, None] * np.asarray(cfg.qdd_max)
        ddq = np.abs(robot.to_link(ref.ddtheta_d[:H]))
        r_a = float(np.max(np.where(ddq <= 1e-6 * np.asarray(cfg.qdd_max), 0.0, ddq / np.maximum(bound, 1e-300))))
    return r_d, r_h, r_a


@pytest.mark.parametrize("n", [300, 1200])
@pytest.mark.parametrize("variant", VARIANTS)
def test_random_paths_plan_and_keep_the_limits_at_1khz(robot, variant, n):
    worst = []
    for seed in SEEDS:
        plan = _plan(seed, variant, n)  # any PlanningError fails the test: no spurious failures
        assert plan.gap_c_sqrt_b <= 1e-6 and plan.torque_ratio <= 1 + TOL
        r_d, r_h, r_a = servo_ratios(plan, robot)
        worst.append((seed, r_d, r_h, r_a))
        assert r_d <= 1 + TOL and r_h <= 1 + TOL and r_a <= 1 + TOL, (seed, r_d, r_h, r_a)
    print(variant, n, "worst u_d, u_hold, ddq ratios:", np.max(np.array(worst)[:, 1:], axis=0))


GRID_XFAIL = pytest.mark.xfail(strict=True, reason=(
    "measured on the model identified with issue 51's path (7a343ed on): seed 109's jerk plan runs 0.547 % longer at "
    "N = 1200 than at 4800 (2400: 0.136 %, a quarter: second-order convergence, so about 0.73 % from the grid's "
    "limit at 1200 by Richardson); the other nine seeds within 0.48 %, the time-optimal and accel variants within "
    "0.5 % on every seed. A grid error of the jerk term on this path, not a tolerance to widen"))


@pytest.mark.slow
@pytest.mark.parametrize("variant", [pytest.param(v, marks=GRID_XFAIL) if v == "jerk" else v for v in VARIANTS])
def test_random_paths_at_4800_and_grid_independence(robot, variant):
    rel = []
    for seed in SEEDS:
        fine = _plan(seed, variant, 4800)
        r_d, r_h, r_a = servo_ratios(fine, robot)
        assert r_d <= 1 + TOL and r_h <= 1 + TOL and r_a <= 1 + TOL, (seed, r_d, r_h, r_a)
        coarse = _plan(seed, variant, 1200)
        rel.append(abs(coarse.t_f - fine.t_f) / fine.t_f)
    print(variant, "t_f(1200) vs t_f(4800), worst relative difference", max(rel))
    assert max(rel) < 0.005, rel


def test_servo_feasibility_costs_little_time(robot):
    """The repairs tighten limits only locally: t_f grows by well under 1 % over the grid-only plan."""
    for seed in SEEDS[:4]:
        p = suite_path(robot, seed)
        grid_only = planners.make("time-optimal", N=1200, servo_period=None).plan(p, robot)
        assert servo_ratios(grid_only, robot)[0] > 1 + TOL  # between grid points the thesis's plan breaks the limit
        servo = _plan(seed, "time-optimal", 1200)
        assert grid_only.t_f <= servo.t_f < grid_only.t_f * 1.01, (seed, grid_only.t_f, servo.t_f)


def test_truly_infeasible_limits_still_raise(robot):
    """A path that needs more torque than the robot has: the gravity load of joint 2 along it."""
    p = suite_path(robot, SEEDS[0])
    need = np.abs(path_coefficients(p, robot, np.linspace(0, 1, 200))[3]).max(0)
    tm = robot.tau_max.copy()
    tm[1] = 0.9 * need[1]
    with pytest.raises(PlanningError, match=r"infeasible: joint 2 needs"):
        planners.make("accel", N=300, tau_max=tuple(tm)).plan(p, robot)


def _cvxpy_thesis_socp(path, robot, n: int, lam: float | None):
    """Eq. (2.23) / (3.13) written independently in cvxpy (grid-only: the thesis's problem)."""
    s = np.linspace(0, 1, n)
    ds = np.diff(s)
    A1, A2, A3, A4 = path_coefficients(path, robot, s)
    tm = robot.tau_max
    a, b, c, d = (cp.Variable(n) for _ in range(4))
    tau = (cp.multiply(A1 / tm, a[:, None] @ np.ones((1, 6))) + cp.multiply(A2 / tm, b[:, None] @ np.ones((1, 6)))
           + cp.multiply(A3 / tm, c[:, None] @ np.ones((1, 6))) + A4 / tm)
    al = 0.5
    cons = [cp.abs(tau) <= 1, b[0] == 0, b[-1] == 0, c[0] == 0, c[-1] == 0,
            b[1:] - b[:-1] == cp.multiply(ds, a[1:] + a[:-1])]
    cons += [cp.square(c[k]) <= b[k] for k in range(n)]
    # 1/c at the interior points, and at 0+ / 1- (eq. 2.22, alpha = 0.5)
    c0p, c1m = (1 - al) * c[0] + al * c[1], al * c[-2] + (1 - al) * c[-1]
    pts = cp.hstack([c0p, c[1:-1], c1m])
    dd = cp.Variable(n)
    cons += [cp.inv_pos(pts) <= dd]
    T = 0.5 * cp.sum(cp.multiply(ds[1:-1], dd[1:-2] + dd[2:-1]))
    T += 0.5 * (1 - al) * ds[0] * (dd[0] + dd[1]) + 0.5 * (1 - al) * ds[-1] * (dd[-2] + dd[-1])
    obj = T
    if lam is not None:
        qm = np.asarray(THESIS.QDD_MAX)
        qdd = cp.multiply(path.dh(s) / qm, a[:, None] @ np.ones((1, 6))) + cp.multiply(
            path.ddh(s) / qm, b[:, None] @ np.ones((1, 6)))
        prof = np.minimum(np.minimum(s / 0.02, (1 - s) / 0.02), 1.0) ** (1 / 3)
        cons += [cp.abs(qdd) <= prof[:, None] @ np.ones((1, 6))]
        obj = obj + lam * cp.sum(cp.abs(qdd[1:] - qdd[:-1]))
    cp.Problem(cp.Minimize(obj), cons).solve(solver=cp.CLARABEL)
    return s, np.asarray(a.value), np.maximum(np.asarray(b.value), 0.0)


@pytest.mark.parametrize("variant, lam", [("time-optimal", None), ("jerk", 0.02)])
def test_native_clarabel_assembly_matches_a_cvxpy_formulation(robot, variant, lam):
    p = suite_path(robot, SEEDS[1])
    n = 200
    # the cvxpy problem is the thesis's (no speed bound)
    ours = planners.make(variant, N=n, servo_period=None, method="socp", speed_limits=False).plan(p, robot)
    s, a, b = _cvxpy_thesis_socp(p, robot, n, lam)
    b[[0, -1]] = 0.0
    t_ref = grid_times(s, a, b)[-1]
    print(variant, ours.t_f, t_ref)
    assert ours.t_f == pytest.approx(t_ref, rel=2e-5)
    assert np.max(np.abs(ours.b - b)) < 1e-3 * b.max()


def _refine(args, kw) -> bool:
    return bool(kw.get("refine", args[1] if len(args) > 1 else True))


def test_an_inaccurate_solve_is_polished_or_refused(robot, monkeypatch):
    p = suite_path(robot, SEEDS[2])
    N = 300
    real = socp.solve
    calls = []

    # an "AlmostSolved" answer that breaks eq. (2.21) at one point, every time (a c below sqrt(b) is no longer a
    # refusal once the point is restored: its rows read the tangent, planners.measures.exactness)
    def corrupt(*args, **kw):
        sol = real(*args, **kw)
        calls.append(_refine(args, kw))
        x = sol.x.copy()
        x[N + 10] += 1e-3
        return socp.Solution(x, "AlmostSolved", sol.iterations, sol.solve_s)

    monkeypatch.setattr(socp, "solve", corrupt)
    with pytest.raises(PlanningError, match=r"not exactly feasible \(Clarabel status AlmostSolved"):
        planners.make("time-optimal", N=N, servo_period=None, method="socp").plan(p, robot)
    assert calls[0] is False and calls[-1] is True  # the polish (iterative refinement) was tried before refusing

    def inaccurate_once(*args, **kw):  # an inaccurate fast answer; the polished one is exact
        sol = real(*args, **kw)
        if _refine(args, kw):
            return sol
        x = sol.x.copy()
        x[N + 10] += 1e-3  # breaks eq. (2.21) at one point
        return socp.Solution(x, "AlmostSolved", sol.iterations, sol.solve_s)

    monkeypatch.setattr(socp, "solve", inaccurate_once)
    plan = planners.make("time-optimal", N=N, servo_period=None, method="socp").plan(p, robot)
    monkeypatch.setattr(socp, "solve", real)
    exact = planners.make("time-optimal", N=N, servo_period=None, method="socp").plan(p, robot)
    assert plan.status == "Solved (polished)"
    assert plan.t_f == pytest.approx(exact.t_f, rel=1e-7)


def _coarse_path(robot, seed: int):
    """Another family (not the suite's): style ``"knots"``, 4-8 knots of random amplitude, ends at home."""
    return random_path(robot, seed, style="knots")


@pytest.mark.parametrize("variant", ["time-optimal", "accel"])
def test_the_coarsest_grid_plans_feasibly_at_1khz(robot, variant):
    """The smallest grid accepted (MIN_N): the sampled reference overruns the grid-point limits by
    tens of percent, and repairs that tightened the limits below the rest torque left no motion
    (PlanningError on 6 of 60 such plans at N = 10 before the floor of _tighten). Every plan succeeds."""
    from planners.convex import MIN_N

    for seed in (505, 508, 511, 513):
        plan = planners.make(variant, N=MIN_N, grid_check=False).plan(_coarse_path(robot, seed), robot)
        r_d, r_h, r_a = servo_ratios(plan, robot)
        assert r_d <= 1 + TOL and r_h <= 1 + TOL and r_a <= 1 + TOL, (seed, plan.status, r_d, r_h, r_a)
