"""Issue 42: properties of the planner's answers on random paths with random friction and limit scalings.

Each case draws its own robot (viscous friction 0.3-12x and Coulomb friction 0.3-30x the shipped per joint,
torque limits 0.35-1.2x) on a random path of the ``wrist`` or ``knots`` style, and checks:

- removing a constraint never turns a plan into a failure (rated speeds off, acceleration limits off);
- lowering lambda never lengthens t_f by more than the plans' error: on the grid alone (the thesis's problem)
  to the solver's accuracy; at the servo rate by more than each plan's grid error (its half-grid estimate) plus
  what its repairs cost (its t_f over the grid-only plan's: how far a repaired plan may sit from the optimum;
  measured at N = 150 on seeds 0-59, the lambda = 0 plan up to 2.1 % longer than lambda = 0.02 at the servo
  rate, where every grid-only pair is ordered);
- jerk at lambda = 0 is accel: the same constraint set, so with the same method (the SOCP) the same plan to
  solver rounding (issue 42 saw 2.940 s against 2.951 s: accel's default method, reachability on a graded
  grid, is another discretization of the problem, measured 2 % apart at N = 150 grid-only on seed 9 and
  0.3 % at N = 600, more than either's half-grid estimate: the two converge from opposite sides);
- every answer is certified independently: a plan by its torque from pinocchio's RNEA at the grid points,
  and an "infeasible" by cvxpy with Clarabel on a relaxation of the same discretized problem, with its
  coefficients from pinocchio (a relaxation that is infeasible proves the problem is), or, where the
  relaxation's dropped viscous friction is what decides, by a brute-force search over a ladder of ``b``; a
  "not found" (a path that cannot be held at rest somewhere, where the planner's reachability sets are not
  exact and its own ladder search finds no motion: no proof, so not called infeasible) by the brute force on the
  whole constraint set, acceleration limits included, finding no motion either.

The seeds (10 000 + seed for the scalings) are this file's own. Four cases run in the fast suite, 200 slow.
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import pytest

import planners
from planners.constraints import accel_profile
from testbed.errors import PlanningError
from testbed.model.robot import Robot
from testbed.path.random import random_path

N = 150  # grid points: the properties are about the answers, not their accuracy (each has its grid error)
FAST = (0, 1, 2, 3)
SLOW = tuple(range(4, 204))
TORQUE_TOL = 1e-6  # the planner's acceptance (planners.options.TORQUE_TOL)
SOLVER_TOL = 1e-6  # relative: two solves of one SOCP (the same rows in another order may round differently)
GRID_SLACK = 1e-3  # relative, beside the grid error: the repairs' own margins (REPAIR_MARGIN, 1e-4 a repair)


def case_robot(robot: Robot, seed: int) -> tuple[object, tuple[float, ...]]:
    """Set ``robot``'s friction to the case's scaling (in place) and return its path and torque limits."""
    rng = np.random.default_rng(10_000 + seed)
    path = random_path(robot, seed, style=("wrist", "knots")[seed % 2])
    robot.rigid.D_v = robot.drive.D_v * np.exp(rng.uniform(np.log(0.3), np.log(12.0), robot.n))
    robot.rigid.F_C = robot.drive.F_C * np.exp(rng.uniform(np.log(0.3), np.log(30.0), robot.n))
    return path, tuple(float(v) for v in robot.tau_max * rng.uniform(0.35, 1.2, robot.n))


def coefficients(path, robot: Robot, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """Eq. (2.9) from pinocchio's own calls, point by point: ``a1 = M h'``, ``a2 = M h'' + C(h, h') h'``,
    ``a3 = D_v h'``, ``a4 = g + F_C sign(h')``, each (N, n)."""
    rm = robot.rigid
    q, dh, ddh = path.h(s), path.dh(s), path.ddh(s)
    A1 = np.array([rm.M(q[k]) @ dh[k] for k in range(len(s))])
    A2 = np.array([rm.M(q[k]) @ ddh[k] + rm.Cdq(q[k], dh[k]) for k in range(len(s))])
    A4 = np.array([rm.g(q[k]) for k in range(len(s))]) + rm.F_C * np.sign(dh)
    return A1, A2, rm.D_v * dh, A4


def relaxation_feasible(path, robot: Robot, tm: np.ndarray, qdd_max: np.ndarray | None) -> bool:
    """cvxpy + Clarabel: is the relaxed discretized problem feasible (``c <= sqrt(b)`` for the viscous term,
    ``b >= 0``; the acceleration rows with the accel profile where ``qdd_max`` is given)?"""
    s = np.linspace(0.0, 1.0, N)
    A1, A2, A3, A4 = coefficients(path, robot, s)
    a, b, c = cp.Variable(N), cp.Variable(N), cp.Variable(N)
    ds = np.diff(s)
    one = np.ones((1, robot.n))
    tau = (cp.multiply(A1 / tm, a[:, None] @ one) + cp.multiply(A2 / tm, b[:, None] @ one)
           + cp.multiply(A3 / tm, c[:, None] @ one) + A4 / tm)
    cons = [cp.abs(tau) <= 1, b >= 0, c >= 0, cp.square(c) <= b, b[0] == 0, b[-1] == 0,
            b[1:] - b[:-1] == cp.multiply(ds, a[1:] + a[:-1])]
    if qdd_max is not None:
        prof = accel_profile(s, planners.make("accel").config)
        qdd = cp.multiply(path.dh(s), a[:, None] @ one) + cp.multiply(path.ddh(s), b[:, None] @ one)
        cons.append(cp.abs(qdd) <= (prof[:, None] * qdd_max[None]))
    prob = cp.Problem(cp.Minimize(0), cons)
    prob.solve(solver=cp.CLARABEL)
    assert prob.status in ("optimal", "infeasible", "optimal_inaccurate", "infeasible_inaccurate"), prob.status
    return prob.status.startswith("optimal")


def motion_exists(path, robot: Robot, tm: np.ndarray, levels: int = 800, qdd_max: np.ndarray | None = None) -> bool:
    """Brute force, viscous friction exact: is there a motion from rest to rest on the uniform grid of ``N``
    points with ``b`` on ``levels`` values (0 and a geometric ladder up to the relaxation's largest ``b``),
    constant ``a`` per segment and the torque limits at both ends of every segment (and, with ``qdd_max``, the
    joint accelerations ``h' a + h'' b`` within ``qdd_max`` times the accel profile at the segment's middle)?

    A search over a ladder of ``b``, not a proof of infeasibility: it can miss a band of feasible ``b``
    narrower than a rung (1.3 % apart at 800 levels over eight decades). It uses no code of the planner.
    """
    s = np.linspace(0.0, 1.0, N)
    A1, A2, A3, A4 = coefficients(path, robot, s)
    B = np.concatenate([[0.0], np.geomspace(1e-8, 1e3, levels - 1)])
    rb = np.sqrt(B)
    lim = tm * (1 + TORQUE_TOL)
    reach = np.zeros(levels, bool)
    reach[0] = True
    dh, ddh = path.dh(s), path.ddh(s)
    if qdd_max is not None:
        prof = accel_profile(0.5 * (s[1:] + s[:-1]), planners.make("accel").config)
    for k in range(N - 1):
        ds = s[k + 1] - s[k]
        i = np.nonzero(reach)[0]
        a = (B[None, :] - B[i, None]) / (2 * ds)  # (from, to)
        ok = np.ones(a.shape, bool)
        for j in range(robot.n):
            left = A1[k, j] * a + (A2[k, j] * B[i] + A3[k, j] * rb[i] + A4[k, j])[:, None]
            right = A1[k + 1, j] * a + (A2[k + 1, j] * B + A3[k + 1, j] * rb + A4[k + 1, j])[None, :]
            ok &= (np.abs(left) <= lim[j]) & (np.abs(right) <= lim[j])
            if qdd_max is not None:
                q_lim = qdd_max[j] * prof[k] * (1 + TORQUE_TOL)
                ok &= np.abs(dh[k, j] * a + (ddh[k, j] * B[i])[:, None]) <= q_lim
                ok &= np.abs(dh[k + 1, j] * a + (ddh[k + 1, j] * B)[None, :]) <= q_lim
        reach = ok.any(axis=0)
        if k == N - 2:
            return bool(reach[0])
        reach[0] = False  # b = 0 only at the ends
        if not reach.any():
            return False
    return False


def certify(plan, path, robot: Robot, tm: np.ndarray) -> float:
    """Max ``|tau| / tau_max`` of the plan at its grid points, by pinocchio's RNEA with the plan's friction."""
    s, b = plan.s, np.maximum(plan.b, 0.0)
    a = plan.a
    q, dh, ddh = path.h(s), path.dh(s), path.ddh(s)
    sd = np.sqrt(b)
    dq, ddq = dh * sd[:, None], ddh * b[:, None] + dh * a[:, None]
    rm = robot.rigid
    tau = np.array([rm.rnea(q[k], dq[k], ddq[k], friction=False) for k in range(len(s))])
    tau += rm.D_v * dq + rm.F_C * np.sign(dh)
    return float(np.max(np.abs(tau) / tm))


def _plan(variant: str, path, robot: Robot, tm: tuple[float, ...], **kw):
    """The plan, or the PlanningError it raised."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return planners.make(variant, N=N, tau_max=tm, **kw).plan(path, robot)
        except PlanningError as exc:
            return exc


def _t(p) -> float:
    return p.t_f


def _check_case(seed: int) -> None:
    robot = Robot.load()
    path, tm = case_robot(robot, seed)
    tmv = np.asarray(tm)
    qdd = np.asarray(robot.defaults.qdd_max, float)
    plans = {
        "T": _plan("time-optimal", path, robot, tm, speed_limits=False),
        "A": _plan("accel", path, robot, tm, speed_limits=False),
        "As": _plan("accel", path, robot, tm, speed_limits=False, method="socp"),
        "J0": _plan("jerk", path, robot, tm, lam=0.0, speed_limits=False),
        "J2": _plan("jerk", path, robot, tm, lam=0.02, speed_limits=False),
        "J2s": _plan("jerk", path, robot, tm, lam=0.02, speed_limits=True),
        "J20": _plan("jerk", path, robot, tm, lam=0.2, speed_limits=False),
    }
    grid_only = {k: _plan("jerk", path, robot, tm, lam=lam, speed_limits=False, servo_period=None, grid_check=False)
                 for k, lam in (("J0", 0.0), ("J2", 0.02), ("J20", 0.2))}
    failed = {k: p for k, p in plans.items() if isinstance(p, Exception)}
    assert ("J0" in failed) == ("As" in failed), (seed, failed)
    # every failure is an infeasibility, shown independently: said so, and the relaxation of the constraint set
    # has no solution or (the relaxation drops viscous friction) the brute-force search finds no motion; or,
    # where the path cannot be held at rest and the planner's own ladder search finds no motion (no proof, and
    # the planner says "not found"), the brute force on the whole constraint set finds none either
    for k, exc in failed.items():
        if k == "J0":  # one check per constraint set: accel's, said the same way
            assert ("infeasible" in str(exc)) == ("infeasible" in str(failed["As"])), (seed, str(exc))
            continue
        q = None if k == "T" else qdd
        if "infeasible" in str(exc):
            assert not relaxation_feasible(path, robot, tmv, q) or not motion_exists(path, robot, tmv), (
                seed, k, str(exc))
        else:
            assert "not found" in str(exc) and "ladder" in str(exc), (seed, k, str(exc))
            assert not motion_exists(path, robot, tmv, qdd_max=q), (seed, k, str(exc))
    # every plan keeps its limits at its grid points, by RNEA
    for k, p in plans.items():
        if k not in failed:
            assert certify(p, path, robot, tmv) <= 1 + 10 * TORQUE_TOL, (seed, k)
    # removing a constraint never turns a plan into a failure
    for more, fewer in (("J2s", "J2"), ("A", "T"), ("As", "T"), ("J0", "T")):
        assert not (more not in failed and fewer in failed), (seed, more, fewer, str(failed.get(fewer)))
    if failed:
        return
    assert not any(isinstance(p, Exception) for p in grid_only.values()), (seed, grid_only)
    # lowering lambda never lengthens t_f: on the grid alone, an optimization fact; at the servo rate, by no more
    # than the plans' error (grid error and repair cost, module doc)
    # a grid error the half grid could not estimate (its plan failed: nan) counts as none, the strictest reading
    err = {k: np.nan_to_num(plans[k].grid_error) + max(_t(plans[k]) / _t(grid_only[k]) - 1, 0.0) for k in grid_only}
    for lo, hi in (("J0", "J2"), ("J2", "J20")):
        assert _t(grid_only[lo]) <= _t(grid_only[hi]) * (1 + SOLVER_TOL), (seed, lo, hi, _t(grid_only[lo]),
                                                                            _t(grid_only[hi]))
        tol = max(err[lo], err[hi]) + GRID_SLACK
        assert _t(plans[lo]) <= _t(plans[hi]) * (1 + tol), (seed, lo, hi, _t(plans[lo]), _t(plans[hi]), tol)
    # jerk at lambda = 0 is accel: one constraint set, one method, one plan (Clarabel's rounding apart)
    assert abs(_t(plans["J0"]) - _t(plans["As"])) <= SOLVER_TOL * _t(plans["As"]), (seed, _t(plans["J0"]),
                                                                                  _t(plans["As"]))


@pytest.mark.parametrize("seed", FAST)
def test_planner_properties_on_random_robots(seed):
    _check_case(seed)


# Cases the planner does not solve, each with its measurement (a one-line solver failure, never "infeasible"):
# none on the model shipped now. (Seed 40, listed until the model was identified with the travel times for its
# accel plan's NumericalError, passes every check now, its time-optimal plan about the ladder's motion over eleven
# decades; seed 100, listed before for a NumericalError of the jerk plan, planned on the model of its time.)
KNOWN_NUMERICAL: set[int] = set()


@pytest.mark.slow
@pytest.mark.parametrize("seed", [pytest.param(s, marks=pytest.mark.xfail(strict=True, reason="KNOWN_NUMERICAL"))
                                  if s in KNOWN_NUMERICAL else s for s in SLOW])
def test_planner_properties_on_random_robots_slow(seed):
    _check_case(seed)


def test_a_path_held_only_in_motion_is_planned_not_called_infeasible():
    """Issue 37's kind, on slow case 40: the random robot's joint 5 needs more than its limit to hold the path at
    rest on a stretch (the centrifugal term carries the rest in motion), where the reachability passes' sets
    ``[0, V]`` are not exact. The time-optimal plan was refused as "infeasible" there while this file's brute
    force found a motion; the planner's ladder search (planners.ladder) now anchors the SOCP, and the plan keeps
    its limits at its grid points by RNEA."""
    robot = Robot.load()
    path, tm = case_robot(robot, 40)
    s = np.linspace(0.0, 1.0, N)
    A4 = coefficients(path, robot, s)[3]
    assert np.max(np.abs(A4) / np.asarray(tm)) > 1.0  # the case: rest cannot be held on a stretch
    p = _plan("time-optimal", path, robot, tm, speed_limits=False, servo_period=None, grid_check=False)
    assert not isinstance(p, Exception), str(p)
    assert "ladder" in p.status, p.status
    assert certify(p, path, robot, np.asarray(tm)) <= 1 + 10 * TORQUE_TOL


def test_the_issue_s_case_plans_every_variant():
    """Issue 42's table: joint 1's viscous friction at 10x on the default path, every variant plans (it raised
    'the tightened limits admit no motion' for jerk at lambda = 0 and 0.02 without rated speeds)."""
    from testbed.path import thesis_path

    robot = Robot.load()
    path = thesis_path(robot)
    robot.rigid.D_v = robot.drive.D_v * np.array([10.0, 1, 1, 1, 1, 1])
    for variant, kw in (("accel", {}), ("jerk", {"lam": 0.0}), ("jerk", {"lam": 0.02}), ("jerk", {"lam": 0.2})):
        for speed in (False, True):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                p = planners.make(variant, speed_limits=speed, **kw).plan(path, robot)
            assert 2.5 < p.t_f < 6.0, (variant, kw, speed, p.t_f)
            assert certify(p, path, robot, robot.tau_max) <= 1 + 10 * TORQUE_TOL


def test_a_truly_infeasible_model_gives_one_line_naming_joint_and_interval_with_exit_2(tmp_path):
    """Bad input through the CLI: a model whose joint 2 motor cannot hold the default path against gravity
    (``--model``, its torque limit a quarter of the shipped one) is refused in one line that names the joint and the
    grid interval, with exit 2, and nothing is written."""
    from conftest import cli, m16ib_defaults, m16ib_text

    folder = m16ib_defaults(tmp_path)
    text = m16ib_text()
    old = 'joint="theta2" gear="1" ctrlrange="-10.21 10.21"'
    assert old in text
    (folder / "m16ib.xml").write_text(text.replace(old, 'joint="theta2" gear="1" ctrlrange="-2.5 2.5"'))
    before = set(tmp_path.rglob("*"))
    r = cli("plan", "--model", str(folder / "m16ib.xml"), "--out", str(tmp_path / "plan.npz"), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    errors = [x for x in r.stderr.splitlines() if "error" in x]
    assert len(errors) == 1, r.stderr
    assert "infeasible" in errors[0] and "joint 2" in errors[0] and "grid points" in errors[0] and "s in [" in errors[0]
    assert set(tmp_path.rglob("*")) == before
