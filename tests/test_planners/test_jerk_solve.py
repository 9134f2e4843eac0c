"""Issue 13, jerk speed: the jerk variant's SOCP with screened rows and local re-solves.

Row screening solves with the rows a coarse plan predicts can bind and adds any the answer
breaks; an optimum of fewer rows that keeps all of them is an optimum of all, so the plan must
equal the one solved with every row. Local re-solves after a servo-rate repair fix the
variables away from the tightened points; they must stay close to a re-solve of the whole grid.
The paths here (seeds 300-303 of the suite's generator) were not used to develop either.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_planner_suite import TOL, _coarse_path, servo_ratios, suite_path

import planners
import planners.convex as convex
import planners.socp as socp
from testbed.model.robot import Robot

SEEDS = (300, 301, 302, 303)


@pytest.fixture(scope="module")
def robot() -> Robot:
    return Robot.load()


def objective(plan) -> float:
    """Eq. (3.13) on the plan: the time term (2.22) plus ``lam`` times the total normalized jerk."""
    cfg = plan.config
    s = plan.s
    ds = np.diff(s)
    d = 1.0 / np.maximum(np.sqrt(plan.b), 1e-300)
    al = cfg.alpha
    rb = np.sqrt(plan.b)
    d0 = 1.0 / ((1 - al) * rb[0] + al * rb[1])  # the points 0+ and 1- of eq. (2.22)
    d1 = 1.0 / (al * rb[-2] + (1 - al) * rb[-1])
    inner = 0.5 * np.sum(ds[1:-1] * (d[1:-2] + d[2:-1]))
    ends = 0.5 * (1 - al) * ds[0] * (d0 + d[1]) + 0.5 * (1 - al) * ds[-1] * (d[-2] + d1)
    qdd = (plan.path.dh(s) * plan.a[:, None] + plan.path.ddh(s) * plan.b[:, None]) / np.asarray(cfg.qdd_max)
    return float(inner + ends + cfg.lam * np.abs(np.diff(qdd, axis=0)).sum())


class Spy:
    """Records the rows and status of every Clarabel solve."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.calls: list[tuple[int, int, str]] = []
        real = socp.solve

        def spy(p: socp.Problem, refine: bool = True) -> socp.Solution:
            sol = real(p, refine)
            self.calls.append((len(p.q), p.M.shape[0], sol.status))
            return sol

        monkeypatch.setattr(socp, "solve", spy)


def _all_rows(monkeypatch: pytest.MonkeyPatch, whole_resolves: bool = True) -> None:
    monkeypatch.setattr(convex, "SCREEN_N", 10**9)  # no screening
    if whole_resolves:
        monkeypatch.setattr(convex, "WINDOW_S", 10.0)  # every re-solve on the whole grid


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_screened_rows_give_the_optimum_of_all_rows(robot, seed, monkeypatch):
    p = suite_path(robot, seed)
    spy = Spy(monkeypatch)
    screened = planners.make("jerk", N=1200, servo_period=None).plan(p, robot)
    main = [c for c in spy.calls if c[0] > 4 * 1200]  # the fine grid's solves (not the coarse plan's)
    with monkeypatch.context() as m:
        _all_rows(m, whole_resolves=False)  # the same (local) restorations: screening alone differs
        spy.calls.clear()
        full = planners.make("jerk", N=1200, servo_period=None).plan(p, robot)
    rows_all = spy.calls[0][1]
    assert max(r for _, r, _ in main) < 0.5 * rows_all  # screening left out most rows
    assert objective(screened) == pytest.approx(objective(full), rel=1e-6)
    assert screened.t_f == pytest.approx(full.t_f, rel=1e-5)
    assert np.max(np.abs(screened.b - full.b)) <= 1e-4 * full.b.max()


def test_rows_left_out_are_added_when_broken(robot, monkeypatch):
    """Keep only the jerk rows at first: the torque and acceleration rows come back lazily."""
    p = suite_path(robot, SEEDS[2])
    monkeypatch.setattr(convex, "SCREEN_MARGIN", -10.0)
    spy = Spy(monkeypatch)
    lazy = planners.make("jerk", N=600, servo_period=None).plan(p, robot)
    rows = [r for nv, r, _ in spy.calls if nv > 4 * 600]
    assert len(rows) >= 2 and rows == sorted(rows) and rows[-1] > rows[0]
    with monkeypatch.context() as m:
        _all_rows(m, whole_resolves=False)
        full = planners.make("jerk", N=600, servo_period=None).plan(p, robot)
    assert objective(lazy) == pytest.approx(objective(full), rel=1e-6)
    assert lazy.torque_ratio <= 1 + 1e-6


def test_restrict_keeps_the_optimum(robot):
    """Fix the variables outside a window at the optimum: the window's optimum is the same value,
    and the assembled answer keeps every row of the whole problem."""
    p = suite_path(robot, SEEDS[3])
    pl = planners.make("jerk", N=200, servo_period=None).for_robot(robot)
    g = pl._grid(p, robot, 200)
    N, n = g.A[0].shape
    prob, _ = socp.assemble(pl.config, g, pl._scales(g), np.zeros(N, bool), np.zeros(N))
    whole = socp.solve(prob)
    pts = np.zeros(N, bool)
    pts[70:131] = True
    free = np.concatenate([np.tile(pts, 4), np.repeat(pts[:-1] | pts[1:], n)])
    sub = socp.restrict(prob, free, whole.x)
    assert sub.A_eq.shape[0] < prob.A_eq.shape[0] and len(sub.q) == free.sum()
    part = socp.solve(sub)
    x = whole.x.copy()
    x[free] = part.x
    assert prob.q @ x == pytest.approx(prob.q @ whole.x, rel=1e-7)
    assert np.max(prob.M @ x - prob.r) < 1e-8
    assert np.max(np.abs(prob.A_eq @ x)) < 1e-8
    cone = (prob.rhs_soc - prob.A_soc @ x).reshape(-1, 3)
    assert np.min(cone[:, 0] - np.hypot(cone[:, 1], cone[:, 2])) > -1e-8


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_a_local_repair_is_close_to_a_whole_resolve(robot, seed, monkeypatch):
    p = suite_path(robot, seed)
    local = planners.make("jerk", N=1200).plan(p, robot)
    with monkeypatch.context() as m:
        _all_rows(m)
        full = planners.make("jerk", N=1200).plan(p, robot)
    assert local.repairs >= 1 and local.sizes["local_resolves"] >= 1
    assert full.sizes["local_resolves"] == 0
    assert objective(local) == pytest.approx(objective(full), rel=1e-4)
    assert local.t_f == pytest.approx(full.t_f, rel=5e-4)
    assert max(servo_ratios(local, robot)) <= 1 + TOL


def test_a_window_that_admits_no_motion_falls_back_to_the_whole_grid(robot, monkeypatch):
    """A window of only the changed points cannot meet its fixed neighbours: the whole grid is solved
    instead, close to the plan of re-solving the whole grid from the start (the fallback keeps the
    window's tangents and margin). Among the four paths, the first whose local attempt the solver finds
    infeasible is used (on the identified model: seed 301; the windows of 300 and 302 end in
    InsufficientProgress, 303's second succeeds)."""
    monkeypatch.setattr(convex, "WINDOW_S", 1e-9)
    spy = Spy(monkeypatch)
    whole_nv, coarse_nv = 10 * 1200 - 6, 10 * convex.SCREEN_N - 6  # a, b, c, d per point, e per segment and joint
    for seed in SEEDS:
        spy.calls.clear()
        p = suite_path(robot, seed)
        plan = planners.make("jerk", N=1200).plan(p, robot)
        calls = list(spy.calls)
        local = [k for k, (nv, _, st) in enumerate(calls) if nv not in (whole_nv, coarse_nv)]
        if any("Infeasible" in calls[k][2] for k in local):
            break
    else:
        pytest.fail("no path of SEEDS makes a window infeasible")
    assert plan.repairs >= 1
    assert plan.sizes["local_resolves"] < len(local)  # a window admitted no motion: the whole grid was solved
    for k in local:  # every failed window is followed by a whole-grid solve
        if calls[k][2] != "Solved":
            assert any(nv == whole_nv for nv, _, _ in calls[k + 1:]), calls
    monkeypatch.setattr(convex, "WINDOW_S", 10.0)
    whole = planners.make("jerk", N=1200).plan(p, robot)
    assert whole.sizes["local_resolves"] == 0
    assert objective(plan) == pytest.approx(objective(whole), rel=1e-4)
    assert max(servo_ratios(plan, robot)) <= 1 + TOL


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(524, 530))
def test_local_repairs_on_held_out_paths_at_half_torque(robot, seed, monkeypatch):
    """Paths of another generator with the torque limits halved (long torque-limited arcs, where a
    pinned window often admits no motion): the plan stays within 3e-4 of re-solving the whole grid
    (measured over seeds 500-529: median 4e-5, worst 1.9e-4 at seed 529)."""
    p = _coarse_path(robot, seed)
    kw = {"N": 1200, "tau_max": tuple(robot.tau_max * 0.5)}
    plan = planners.make("jerk", **kw).plan(p, robot)
    with monkeypatch.context() as m:
        _all_rows(m)
        whole = planners.make("jerk", **kw).plan(p, robot)
    assert objective(plan) == pytest.approx(objective(whole), rel=3e-4)
    assert plan.torque_ratio <= 1 + 1e-6 and servo_ratios(plan, robot)[2] <= 1 + TOL
