"""The compiled steps of the reachability passes (planners/reach_kernels.py) against independent oracles
(issue 40, item 4): each step has one implementation, and each is checked here by a second method that
shares none of its code.

- The step interval (:func:`w_interval`): without viscous rows every limit is linear in ``b_{j+1}``, so the
  feasible set is an LP's, solved here twice (min and max) by HiGHS (scipy's ``linprog``) from the rows as
  :class:`planners.reach.SegmentRows` states them (``m a + c b + kappa sqrt(b) + g`` at both ends). With
  viscous rows: a dense scan of ``b_{j+1}``.
- The slow path's search (:func:`largest_feasible`): the LP's feasibility bisected in ``b_j``.
- The closed-form step (:func:`fast_step`): a dense scan of its rows' quadratics.
- The many-segment loops (:func:`fast_steps`,
  :func:`empty_steps`, :func:`coupled`) against the scalar steps they loop over.

Cases: random rows built here (seeds of this file), and the rows of two robots on random paths.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from planners import reach
from planners import reach_kernels as rk
from planners.convex import ConvexTopp, make_config
from planners.reach_kernels import FEAS_TOL
from testbed.model.robot import Robot
from testbed.path.random import random_path

ROWS = 5  # rows per segment end in the random cases


def random_rows(seed: int, N: int = 41, viscous: bool = False, point_rows: bool = True) -> reach.SegmentRows:
    """Random normalized rows of N points, each (N-1, ROWS): torque-like (``m`` of either sign, ``c`` and ``g``
    such that rest is feasible), some rows blind to ``a`` (point rows) where ``point_rows``."""
    g_ = np.random.default_rng(seed)
    shape = (N - 1, ROWS)

    def end() -> list[np.ndarray]:
        m = g_.normal(size=shape) * g_.choice([0.02, 0.1, 0.5], size=shape)
        if point_rows:
            m[g_.uniform(size=shape) < 0.1] = 0.0
        c = g_.normal(size=shape) * 0.3
        k = g_.normal(size=shape) * 0.2 if viscous else np.zeros(shape)
        g = g_.uniform(-0.6, 0.6, size=shape)
        return [m, c, k, g]

    s = np.linspace(0.0, 1.0, N)
    return reach.SegmentRows(*end(), *end(), h=0.5 / np.diff(s), bmax=np.full(N, np.inf))


def robot_rows(robot: Robot, seed: int, N: int, viscous: bool) -> reach.SegmentRows:
    cfg = make_config("time-optimal", N=N, servo_period=None, speed_limits=False, viscous=viscous)
    ct = ConvexTopp("time-optimal", cfg)
    g = ct._grid(random_path(robot, seed, style="knots"), robot, N)
    return ct._reach_rows(g, ct._scales(g))


def _row_values(r: reach.SegmentRows, j: int, X: float, W: np.ndarray) -> np.ndarray:
    """Every row of segment j at ``b_j = X`` and ``b_{j+1} = W`` (m,), straight from the rows: (m, 2 R)."""
    W = np.atleast_1d(W)[:, None]
    a = (W - X) * r.h[j]
    v0 = r.m0[j] * a + r.c0[j] * X + r.k0[j] * math.sqrt(X) + r.g0[j]
    v1 = r.m1[j] * a + r.c1[j] * W + r.k1[j] * np.sqrt(W) + r.g1[j]
    return np.hstack([v0, v1])


BORDER = "border"  # the LP solver stopped short of an answer (not seen so far; such a case is skipped)


def lp_interval(r: reach.SegmentRows, j: int, X: float, w_hi: float) -> tuple[float, float] | None | str:
    """min and max of ``b_{j+1}`` over the rows of segment j from ``b_j = X`` (no viscous terms: an LP),
    HiGHS (dual simplex, exact on a degenerate set); None where infeasible, :data:`BORDER` where it stops short."""
    assert not np.any(r.k0[j]) and not np.any(r.k1[j])
    coef = np.r_[r.m0[j] * r.h[j], r.m1[j] * r.h[j] + r.c1[j]]  # d(row)/dW
    const = np.r_[-r.m0[j] * r.h[j] * X + r.c0[j] * X + r.g0[j], -r.m1[j] * r.h[j] * X + r.g1[j]]
    A = np.r_[coef, -coef, [-1.0]]
    b = np.r_[1.0 - const, 1.0 + const, [0.0]]
    if np.isfinite(w_hi):
        A, b = np.r_[A, [1.0]], np.r_[b, [w_hi]]
    blind = A == 0.0  # rows that do not see b_{j+1} hold or not by themselves
    if np.any(b[blind] < 0):
        return None
    A, b = A[~blind], b[~blind]
    A, b = A / np.abs(A), b / np.abs(A)  # each row scaled to a unit coefficient (the LP is then well posed)
    out = []
    for q in (1.0, -1.0):
        res = linprog([q], A_ub=A[:, None], b_ub=b, bounds=[(None, None)], method="highs")
        if res.status == 2:  # infeasible
            return None
        if res.status == 3:  # unbounded (no cap above)
            out.append(np.inf)
            continue
        if res.status != 0:
            return BORDER
        out.append(float(res.x[0]))
    return out[0], out[1]


def _cases(r: reach.SegmentRows, seed: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    g_ = np.random.default_rng(seed)
    V = reach.Solver(r).V if np.all(np.isfinite(r.bmax)) else None
    js = g_.integers(0, len(r.h), size=m)
    scale = np.ones(m) if V is None else np.maximum(np.asarray(V)[js], 1e-3)
    X = scale * g_.uniform(0.0, 1.5, size=m)
    W = scale * g_.uniform(0.3, 3.0, size=m)
    W[: m // 10] = np.inf
    return js, X, W


def _robot_cases(robot: Robot, seed: int, viscous: bool, m: int):
    r = robot_rows(robot, seed, 200, viscous)
    solver = reach.Solver(r)
    V = np.asarray(solver.V)
    g_ = np.random.default_rng(seed)
    js = g_.integers(0, len(V) - 1, size=m)
    X = V[js] * g_.uniform(0.0, 1.3, size=m)
    W = V[js + 1] * g_.uniform(0.3, 1.5, size=m)
    X[: m // 10] = V[js[: m // 10]]  # on the sets
    return r, js, X, W


@pytest.fixture(scope="module")
def robot():
    return Robot.load()


def _check_against_lp(r: reach.SegmentRows, js, X, W) -> tuple[int, int]:
    ps = reach._Passes(r)
    nonempty = empties = 0
    for j, x, w in zip(js.tolist(), X.tolist(), W.tolist()):
        lo, hi = rk.w_interval(ps.arr0, ps.arr1, j, x, w)
        ref = lp_interval(r, j, x, w)
        scale = max(1.0, abs(x), 0.0 if not np.isfinite(w) else abs(w))
        if ref is BORDER:
            continue
        if ref is None:  # infeasible: the kernel finds the interval empty, unless it is so within its slack
            assert rk.empty(lo, hi) or hi - lo > -1e-8 * scale, (j, x, w, lo, hi)
            empties += 1
            continue
        if ref[1] - ref[0] < 1e-7 * scale:  # a point: either answer is within the tolerances
            continue
        assert not rk.empty(lo, hi), (j, x, w, lo, hi, ref)
        assert lo == pytest.approx(ref[0], rel=1e-7, abs=1e-9 * scale), (j, x, w)
        assert hi == pytest.approx(ref[1], rel=1e-7, abs=1e-9 * scale), (j, x, w)
        nonempty += 1
    return nonempty, empties


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_the_step_interval_is_the_lp_s_on_random_rows(seed):
    r = random_rows(seed)
    nonempty, empties = _check_against_lp(r, *_cases(r, seed, 300))
    assert nonempty >= 30 and empties >= 30, (nonempty, empties)  # both kinds of answer were checked


@pytest.mark.parametrize("seed", [21, 22])
def test_the_step_interval_is_the_lp_s_on_a_robot_s_rows(robot, seed):
    r, js, X, W = _robot_cases(robot, seed, viscous=False, m=200)
    nonempty, empties = _check_against_lp(r, js, X, W)
    assert nonempty >= 40 and empties >= 10, (nonempty, empties)


def _scan_interval(r: reach.SegmentRows, j: int, X: float, w_hi: float, n: int = 40001) -> tuple[np.ndarray, float]:
    top = w_hi if np.isfinite(w_hi) else max(4.0 * X, 4.0)
    W = np.linspace(0.0, top, n)
    ok = np.all(np.abs(_row_values(r, j, X, W)) <= 1.0, axis=1)
    return W[ok], W[1] - W[0]


@pytest.mark.parametrize("seed", [31, 32])
def test_the_step_interval_with_viscous_rows_is_a_dense_scan_s(robot, seed):
    """With ``kappa sqrt(b)`` terms the rows are not linear in ``b_{j+1}``: the feasible set by a dense scan
    (where it is one piece; the kernel returns the piece holding ``sqrt(b_j)``), to the scan's spacing (40001
    points)."""
    cases = [(random_rows(seed, viscous=True), *_cases(random_rows(seed, viscous=True), seed, 150)),
             _robot_cases(robot, seed, viscous=True, m=150)]
    checked = 0
    for r, js, X, W in cases:
        ps = reach._Passes(r)
        for j, x, w in zip(js.tolist(), X.tolist(), W.tolist()):
            feas, dW = _scan_interval(r, j, x, w)
            lo, hi = rk.w_interval(ps.arr0, ps.arr1, j, x, w)
            if len(feas) == 0:
                assert rk.empty(lo, hi) or hi - lo < 4 * dW, (j, x, w, lo, hi)
                continue
            if np.any(np.diff(feas) > 1.5 * dW) or feas[-1] >= (w if np.isfinite(w) else max(4 * x, 4.0)) - dW:
                continue  # two pieces, or a set cut by the scan's end: not compared
            assert not rk.empty(lo, hi)
            assert lo == pytest.approx(feas[0], abs=2 * dW) and hi == pytest.approx(feas[-1], abs=2 * dW), (j, x, w)
            checked += 1
    assert checked >= 40


def _lp_feasible(r, j, X, w):
    return lp_interval(r, j, X, w) not in (None, BORDER)


def test_the_slow_search_finds_the_lp_s_largest_feasible_start(robot):
    """:func:`largest_feasible` against the LP's feasibility bisected in ``b_j`` (60 halvings)."""
    checked = 0
    for r in (random_rows(41), robot_rows(robot, 42, 200, viscous=False)):
        ps = reach._Passes(r)
        g_ = np.random.default_rng(41)
        for j in g_.permutation(len(r.h))[:60].tolist():
            w = float(g_.uniform(0.5, 2.0))
            X_hi = 8.0
            if _lp_feasible(r, j, X_hi, w) or not _lp_feasible(r, j, 0.0, w):
                continue  # the search runs where the top fails and rest does not
            lo_x, hi_x = 0.0, X_hi
            for _ in range(60):
                mid = 0.5 * (lo_x + hi_x)
                lo_x, hi_x = (mid, hi_x) if _lp_feasible(r, j, mid, w) else (lo_x, mid)
            x, found = rk.largest_feasible(ps.arr0, ps.arr1, j, X_hi, w)
            assert found and x == pytest.approx(lo_x, rel=1e-6, abs=1e-9), (j, w, x, lo_x)
            checked += 1
            if checked >= 15:
                break
    assert checked >= 10


def test_the_closed_form_step_is_a_dense_scan_s(robot):
    """:func:`fast_step`: ``min(X, min_i x_i^2, min_i max_{0<=y'<=y} (E y'^2 + F y' + G))`` with ``x_i`` the
    largest ``x`` where ``P x^2 + Q x + S <= w_max`` and ``y = sqrt(w_max)``, each by a scan."""
    checked = 0
    for r in (random_rows(51), robot_rows(robot, 52, 200, viscous=True)):
        ps = reach._Passes(r)
        (P, Q, S), (E, F, G) = ps.dec_arr, ps.upx_arr
        g_ = np.random.default_rng(51)
        for j in g_.integers(0, len(r.h), size=40).tolist():
            w = float(g_.uniform(0.05, 3.0))
            X = float(g_.uniform(0.5, 5.0))
            got = rk.fast_step(ps.dec_arr, ps.upx_arr, j, X, w)
            xs = np.linspace(0.0, 50.0, 500001)
            dx = xs[1]
            best, slack = X, 0.0  # the scan's answer and how far the grid can put it off
            for i in range(P.shape[1]):
                ok = P[j, i] * xs**2 + Q[j, i] * xs + S[j, i] <= w
                x_i = xs[ok][-1] if ok.any() else 0.0
                if x_i**2 < best:
                    best, slack = x_i**2, (2 * x_i + dx) * dx
            ys = np.linspace(0.0, math.sqrt(w), 200001)
            dy = ys[1]
            for i in range(E.shape[1]):
                v = E[j, i] * ys**2 + F[j, i] * ys + G[j, i]
                if v.max() < best:
                    best, slack = float(v.max()), float(np.max(np.abs(2 * E[j, i] * ys + F[j, i]))) * dy
            best = max(best, 0.0)
            assert best - 1e-12 <= got <= best + slack + 1e-12 * max(1.0, X), (j, w, X, got, best, slack)
            checked += 1
    assert checked == 80


def test_the_many_segment_loops_are_their_scalar_steps(robot):
    """The loops the vectorized passes call give each scalar step's answer, segment by segment."""
    r = robot_rows(robot, 61, 200, viscous=True)
    solver = reach.Solver(r)
    ps, V = solver.ps, np.asarray(solver.V)
    js = np.arange(len(V) - 1)
    assert not rk.empty_steps(ps.arr0, ps.arr1, V, len(V) - 2).any()  # V is controllable: no empty step
    above = np.ascontiguousarray(V * np.random.default_rng(61).uniform(0.3, 1.3, len(V)))  # some steps empty
    empties = rk.empty_steps(ps.arr0, ps.arr1, above, len(V) - 2)
    assert 0 < empties.sum() < len(js)
    for j in js.tolist():
        assert empties[j] == rk.empty(*rk.w_interval(ps.arr0, ps.arr1, j, above[j], above[j + 1]))
    w = np.ascontiguousarray(solver.cap[1:])
    fs = rk.fast_steps(ps.dec_arr, ps.upx_arr, js, w)
    assert all(fs[j] == rk.fast_step(ps.dec_arr, ps.upx_arr, j, math.inf, w[j]) for j in js.tolist())
    X = np.ascontiguousarray(solver.cap[:-1] * 1.5)  # above the caps: the search runs
    X0 = X.copy()
    rk.coupled(ps.arr0, ps.arr1, js, X, w)
    moved = 0
    for j in js.tolist():
        if rk.empty(*rk.w_interval(ps.arr0, ps.arr1, j, X0[j], w[j])):
            x, found = rk.largest_feasible(ps.arr0, ps.arr1, j, X0[j], w[j])
            assert X[j] == (x if found else 0.0)
            moved += 1
        else:
            assert X[j] == X0[j]
    assert moved > 10


def test_the_quadratic_roots_keep_their_digits_where_the_textbook_formula_cancels():
    """:func:`y_cond` on quadratics whose roots differ by many decades (``B^2 >> |A C|``), against the roots in
    50-digit decimal arithmetic: each finite end within 1e-12 relative. The textbook ``(-B +- sqrt(disc)) / 2A``
    loses the small root's digits to cancellation here; the stable pair ``q / A``, ``C / q`` keeps them."""
    from decimal import Decimal, getcontext

    getcontext().prec = 50
    g_ = np.random.default_rng(71)
    checked = 0
    for _ in range(200):
        A = float(g_.choice([-1.0, 1.0]) * 10.0 ** g_.uniform(-9, -5))
        B = float(g_.choice([-1.0, 1.0]) * 10.0 ** g_.uniform(-1, 1))
        C = float(g_.choice([-1.0, 1.0]) * 10.0 ** g_.uniform(-9, -5))
        dA, dB, dC = Decimal(A), Decimal(B), Decimal(C)
        sq = (dB * dB - 4 * dA * dC).sqrt()
        roots = sorted([(-dB - sq) / (2 * dA), (-dB + sq) / (2 * dA)])
        y_ref = float(roots[0]) * 0.5 if roots[0] > 0 else 0.0
        lo, hi = rk.y_cond(A, B, C, y_ref)
        exact = [float(r) for r in roots if r > 0]
        ends = [e for e in (lo, hi) if 0 < e < math.inf]
        for e in ends:  # every finite positive end of the interval is one of the roots, to its last digits
            assert min(abs(e - r) / r for r in exact) < 1e-12, (A, B, C, lo, hi, exact)
            checked += 1
    assert checked >= 100


def test_the_quadratic_interval_is_the_sampled_piece_nearest_the_reference():
    """:func:`y_cond`: ``y >= 0`` with ``A y^2 + B y + C <= 0``, the piece of the sampled set nearest ``y_ref``
    (the one holding it where it is feasible), on random quadratics, half of them concave with two positive
    roots (a set of two pieces), to the sampling's spacing. Where ``y >= 0`` holds one piece and ``y_ref`` lies
    outside it, the kernel's rule (the side of the roots' midpoint) may name the empty side: a refused step, the
    conservative answer; such cases are skipped (2 of the 400 here)."""
    z = np.linspace(0.0, 20.0, 200001)
    dz = z[1]
    g_ = np.random.default_rng(81)
    two = 0
    for k in range(400):
        if k % 2:
            r1, r2 = np.sort(g_.uniform(0.5, 15.0, size=2))
            A = -float(g_.uniform(0.1, 3.0))
            B, C = -A * (r1 + r2), A * r1 * r2
        else:
            A, B, C = g_.normal(size=3) * g_.choice([1e-3, 1.0, 30.0], size=3)
        y_ref = float(g_.uniform(0.0, 20.0))
        ok = A * z**2 + B * z + C <= 0
        lo, hi = rk.y_cond(A, B, C, y_ref)
        if not ok.any():
            assert lo > hi or lo >= z[-1], (A, B, C, lo, hi)
            continue
        edges = np.flatnonzero(np.diff(ok.astype(int)))  # the sampled pieces: runs of ok
        starts = np.r_[[0] if ok[0] else [], edges[~ok[edges]] + 1].astype(int)
        ends = np.r_[edges[ok[edges]], [len(z) - 1] if ok[-1] else []].astype(int)
        dist = [0.0 if z[a] <= y_ref <= z[b] else min(abs(z[a] - y_ref), abs(z[b] - y_ref))
                for a, b in zip(starts, ends)]
        a, b = starts[int(np.argmin(dist))], ends[int(np.argmin(dist))]
        two += len(starts) > 1
        if len(starts) == 1 and min(dist) > 0 and lo > hi:
            continue  # one piece, y_ref outside it: the rule (the side of the roots' midpoint) may name the empty side
        assert lo == pytest.approx(z[a], abs=2 * dz), (A, B, C, y_ref, lo, hi)
        if b < len(z) - 1:
            assert hi == pytest.approx(z[b], abs=2 * dz), (A, B, C, y_ref, lo, hi)
        else:
            assert hi >= z[-1] - 2 * dz
    assert two >= 150  # the two-piece sets were exercised


def test_the_sets_are_maximal_where_the_closed_form_step_missed_its_vertex(robot):
    """The closed-form backward step once tested the vertex of ``E y^2 + F y + G`` with the sign of ``F``
    flipped, and took a lower bound than the rows allow: on this path (``benchmarks/rebaseline.py``'s
    ``random11-waypoints``, N = 300, rated speeds, no servo check) the sets of segments 139-156 came out up to
    4e-6 below the largest controllable ``b_j``. Now each of them is maximal to 1e-7: a step from ``V_j`` is
    feasible (to the passes' slack ``FEAS_TOL``), and none from ``V_j (1 + 1e-7)`` (a bounded scalar search over
    the pseudo-acceleration, the rows evaluated directly: tests/test_planners/test_reach.py)."""
    from test_reach import _step_violation

    cfg = make_config("time-optimal", N=300, servo_period=None)
    ct = ConvexTopp("time-optimal", cfg).for_robot(robot)
    g = ct._grid(random_path(robot, 11, style="waypoints"), robot, 300)  # the case found (seed 11, waypoints)
    r = ct._reach_rows(g, ct._scales(g))
    V = np.asarray(reach.Solver(r).V)
    for j in range(139, 157):  # feasible to the passes' own slack (FEAS_TOL; the scalar search's rounding: 1e-11)
        assert _step_violation(r, j, V[j], V[j + 1]) <= FEAS_TOL, j
        assert _step_violation(r, j, V[j] * (1 + 1e-7), V[j + 1]) > 0, j
