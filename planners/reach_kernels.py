"""The scalar steps of the reachability passes, compiled (numba).

The passes of :mod:`planners.reach` are sequential: each step reads the one before, with about a dozen rows
a step, so they run as scalar loops. In Python they were most of a plan's time on the servo-feasible path
(``w_interval`` alone 0.05 s of a 0.16 s profiled plan, 28 us a call). These are those loops, compiled (no
fast-math). Each step has one implementation: the vectorized passes of :mod:`planners.reach` call the same
scalar steps over many segments (:func:`fast_steps`, :func:`coupled`, :func:`empty_steps`), and the tests check
each step against an independent oracle (tests/test_planners/test_reach_oracle.py: an LP per step solved by
HiGHS, dense scans of the rows, roots in 50-digit arithmetic).

The rows come as the arrays of :class:`planners.reach._Passes`, each (N-1, R): ``e0 = (p0, q0c, k0, g0)``
(end 0: value ``p0 W + q0c X + k0 x + g0``), ``e1 = (A1, k1, g1, p1)`` (end 1: ``A1 W + k1 y + g1 - p1 X``),
``dec = (P, Q, S)`` and ``upx = (E, F, G)`` (the closed-form step's rows). ``max``/``min`` are written out as
Python's (the first argument unless the second is strictly larger/smaller). An interval is empty beyond the
tolerance where :func:`empty` says so (NaN counts as empty). Failures come back as a segment index (-1: none);
the caller raises.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TINY = 1e-9  # |m / (2 ds)| below this: the row does not see a (a point row)
FEAS_TOL = 1e-10  # slack on an interval's emptiness, in b units relative to max(1, b)
BISECT = 60  # iterations of the slow paths' searches
FRACS = (1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)  # the slow path's bracket, below the failing value


@njit(cache=True)
def pmax(a: float, b: float) -> float:
    """Python's ``max(a, b)``."""
    return b if b > a else a


@njit(cache=True)
def pmin(a: float, b: float) -> float:
    """Python's ``min(a, b)``."""
    return b if b < a else a


@njit(cache=True)
def tol(v: float) -> float:
    """The emptiness slack at ``v``: ``FEAS_TOL * max(1, |v|)``, 0 at infinity."""
    return FEAS_TOL * pmax(1.0, abs(v)) if abs(v) < math.inf else 0.0


@njit(cache=True)
def empty(lo: float, hi: float) -> bool:
    """Whether the interval ``[lo, hi]`` is empty beyond the tolerance :func:`tol` (NaN: empty)."""
    return not lo <= hi + tol(hi)


LINEAR = 1e-14  # |A| below this times |B| + |C|: the quadratic is read as linear (its roots are out of reach)


@njit(cache=True)
def y_cond(A: float, B: float, C: float, y_ref: float) -> tuple[float, float]:
    """``y >= 0`` with ``A y^2 + B y + C <= 0``: an interval (the component at ``y_ref`` if two)."""
    inf = math.inf
    if abs(A) <= LINEAR * (abs(B) + abs(C) + 1e-300):
        if B > 0:
            return 0.0, -C / B
        if B < 0:
            return pmax(0.0, -C / B), inf
        return (0.0, inf) if C <= 0 else (inf, -inf)
    disc = B * B - 4.0 * A * C
    if disc < 0:
        return (inf, -inf) if A > 0 else (0.0, inf)
    sq = math.sqrt(disc)
    qq = -0.5 * (B + sq) if B >= 0 else -0.5 * (B - sq)
    if qq == 0.0:  # B = C = 0: roots at 0
        r1 = r2 = 0.0
    else:
        r1, r2 = qq / A, C / qq
    if r1 > r2:
        r1, r2 = r2, r1
    if A > 0:
        return pmax(0.0, r1), r2
    return (0.0, r1) if y_ref <= 0.5 * (r1 + r2) else (pmax(0.0, r2), inf)


@njit(cache=True)
def _y_piece(A: float, B: float, C: float, x: float, y_lo: float, y_hi: float) -> tuple[float, float]:
    """``[y_lo, y_hi]`` cut by ``A y^2 + B y + C <= 0`` (:func:`y_cond`, the piece holding ``y_ref = x``)."""
    lo_c, hi_c = y_cond(A, B, C, x)
    return pmax(y_lo, lo_c), pmin(y_hi, hi_c)


@njit(cache=True)
def w_interval(e0: tuple, e1: tuple, j: int, X: float, w_hi: float) -> tuple[float, float]:
    """Feasible ``b_{j+1}`` in ``[0, w_hi]`` for ``b_j = X``: (lo, hi), empty if lo > hi."""
    p0, q0c, k0, g0 = e0
    A1, k1, g1, p1 = e1
    x = math.sqrt(X) if X > 0 else 0.0
    lo, hi = 0.0, w_hi
    for i in range(p0.shape[1]):  # end 0: value = p0 W + (c0 - p0) X + k0 x + g0, linear in W
        p = p0[j, i]
        q = q0c[j, i] * X + k0[j, i] * x + g0[j, i]
        if p > TINY:
            lo, hi = pmax(lo, (-1.0 - q) / p), pmin(hi, (1.0 - q) / p)
        elif p < -TINY:
            lo, hi = pmax(lo, (1.0 - q) / p), pmin(hi, (-1.0 - q) / p)
        elif abs(q) > 1.0 + 1e-12:
            return 1.0, 0.0
    if empty(lo, hi):
        return lo, hi
    hi = pmax(hi, lo)  # an interval empty within the tolerance: its point, checked against end 1 too
    y_lo = math.sqrt(lo)
    y_hi = math.sqrt(hi) if hi < math.inf else math.inf
    for i in range(A1.shape[1]):  # end 1: -1 <= A y^2 + k1 y + (g1 - p1 X) <= 1 with y = sqrt(W)
        A0, B0 = A1[j, i], k1[j, i]
        C0 = g1[j, i] - p1[j, i] * X
        y_lo, y_hi = _y_piece(A0, B0, C0 - 1.0, x, y_lo, y_hi)
        y_lo, y_hi = _y_piece(-A0, -B0, -C0 - 1.0, x, y_lo, y_hi)
    w_lo = y_lo * y_lo if y_lo < math.inf else math.inf
    w_hi2 = y_hi * y_hi if y_hi >= 0 else -math.inf
    return pmax(lo, w_lo), pmin(hi, w_hi2)


@njit(cache=True)
def fast_step(dec: tuple, upx: tuple, j: int, X: float, w_max: float) -> float:
    """The largest ``b_j <= X`` allowed by end 0's deceleration rows and end 1's rows at
    ``b_{j+1} = w_max`` (closed form; unverified)."""
    P, Q, S = dec
    E, F, G = upx
    for i in range(P.shape[1]):  # P x^2 + Q x + S <= w_max, convex in x: x <= the larger root
        disc = Q[j, i] * Q[j, i] - 4.0 * P[j, i] * (S[j, i] - w_max)
        if disc < 0:
            return 0.0
        xr = (-Q[j, i] + math.sqrt(disc)) / (2.0 * P[j, i])
        if xr <= 0:
            return 0.0
        if xr * xr < X:
            X = xr * xr
    y = math.sqrt(w_max)
    for i in range(E.shape[1]):  # X <= max over 0 <= y' <= y of E y'^2 + F y' + G
        e, f, g = E[j, i], F[j, i], G[j, i]
        v = e * w_max + f * y + g
        if g > v:
            v = g
        if e < 0 and 0 < f and f < -2 * e * y:  # the vertex -f / (2 e) inside (0, y)
            v = pmax(v, g - f * f / (4 * e))
        if v < X:
            X = v
    return pmax(X, 0.0)


@njit(cache=True)
def largest_feasible(e0: tuple, e1: tuple, j: int, X_hi: float, w_max: float) -> tuple[float, bool]:
    """Largest feasible ``b_j`` in ``[0, X_hi]`` (the slow path, where ``X_hi`` fails): a bracket grown
    downwards from ``X_hi``, then Illinois regula falsi on the emptiness ``lo - hi`` of the step's interval
    (bisection where it is not finite). Returns (b_j, found); not found: no feasible motion from rest."""
    b = X_hi
    lo, hi = w_interval(e0, e1, j, b, w_max)
    fb = lo - hi
    a, fa, found = 0.0, 0.0, False
    for frac in FRACS:
        a = X_hi * (1.0 - frac)
        lo, hi = w_interval(e0, e1, j, a, w_max)
        if not empty(lo, hi):
            fa = lo - hi
            found = True
            break
        b, fb = a, lo - hi
    if not found:
        return 0.0, False
    side = 0
    for _ in range(BISECT):
        if b - a <= 1e-10 * pmax(1.0, b) or fa >= -1e-13 * pmax(1.0, b):
            break
        m = 0.5 * (a + b)
        if math.isfinite(fa) and math.isfinite(fb) and fb > fa:
            m2 = b - fb * (b - a) / (fb - fa)
            if a < m2 and m2 < b:
                m = m2
        lo, hi = w_interval(e0, e1, j, m, w_max)
        if not empty(lo, hi):
            a, fa = m, lo - hi
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            b, fb = m, lo - hi
            if side == -1:
                fa *= 0.5
            side = -1
    return a, True


@njit(cache=True)
def backward_fast(dec: tuple, upx: tuple, ccap: np.ndarray, V: np.ndarray, j_top: int) -> None:
    """Closed-form backward steps from segment ``j_top`` down, into ``V`` (N,) in place."""
    for j in range(j_top, -1, -1):
        V[j] = fast_step(dec, upx, j, ccap[j], V[j + 1])


@njit(cache=True)
def backward_verified(e0: tuple, e1: tuple, dec: tuple, upx: tuple, ccap: np.ndarray, V: np.ndarray,
                      j_top: int, j_stop: int) -> int:
    """Backward steps from ``j_top`` down, each verified (the slow path where one failed), into ``V`` in
    place, stopping below ``j_stop`` where a set comes out as before. Returns the segment with no feasible
    motion from rest, -1 if none."""
    for j in range(j_top, -1, -1):
        X = fast_step(dec, upx, j, ccap[j], V[j + 1])
        if j < j_stop and abs(X - V[j]) <= 1e-13 * pmax(1.0, V[j]):  # back on the last pass's sets
            break
        lo, hi = w_interval(e0, e1, j, X, V[j + 1])
        if empty(lo, hi):
            X, found = largest_feasible(e0, e1, j, X, V[j + 1])
            if not found:
                return j
        V[j] = X
    return -1


@njit(cache=True)
def forward(e0: tuple, e1: tuple, V: np.ndarray, b: np.ndarray) -> int:
    """Greedy forward pass from rest inside the controllable sets ``V`` (N,), into ``b`` (N,). Returns the
    segment of an empty step, -1 if none."""
    N = V.shape[0]
    b[0] = 0.0
    for j in range(N - 1):
        lo, hi = w_interval(e0, e1, j, b[j], V[j + 1])
        # accepted with 10x the backward pass's tolerance: the sets are exact to round-off only
        if not lo <= hi + 10.0 * tol(hi):
            return j
        b[j + 1] = pmax(0.0, pmin(pmax(hi, lo), V[j + 1]))
    b[N - 1] = 0.0
    return -1


@njit(cache=True)
def empty_steps(e0: tuple, e1: tuple, V: np.ndarray, j_top: int) -> np.ndarray:
    """Whether the step from ``b_j = V_j`` to ``b_{j+1} <= V_{j+1}`` is empty, for ``j = 0 .. j_top``, (j_top+1,)."""
    out = np.zeros(j_top + 1, dtype=np.bool_)
    for j in range(j_top + 1):
        lo, hi = w_interval(e0, e1, j, V[j], V[j + 1])
        out[j] = empty(lo, hi)
    return out


@njit(cache=True)
def fast_steps(dec: tuple, upx: tuple, js: np.ndarray, w_max: np.ndarray) -> np.ndarray:
    """:func:`fast_step` without the cap (``X = inf``) for segments ``js`` (m,) under ``w_max[js]``, (m,)."""
    out = np.empty(js.shape[0])
    for i in range(js.shape[0]):
        out[i] = fast_step(dec, upx, js[i], math.inf, w_max[js[i]])
    return out


@njit(cache=True)
def coupled(e0: tuple, e1: tuple, js: np.ndarray, X: np.ndarray, w_max: np.ndarray) -> None:
    """The coupled caps of segments ``js`` in place: ``X[j]`` where its step to ``b_{j+1} <= w_max[j]`` is
    feasible, else the largest feasible ``b_j`` below it (:func:`largest_feasible`; 0 where none)."""
    for i in range(js.shape[0]):
        j = js[i]
        lo, hi = w_interval(e0, e1, j, X[j], w_max[j])
        if empty(lo, hi):
            x, found = largest_feasible(e0, e1, j, X[j], w_max[j])
            X[j] = x if found else 0.0
