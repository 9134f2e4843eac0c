"""Exact reachability (TOPP-RA style) for the pure and accel variants, viscous friction exact.

On the grid ``s_0 = 0 < ... < s_{N-1} = 1`` each segment ``j`` moves with constant
pseudo-acceleration ``a_j = (b_{j+1} - b_j) / (2 ds_j)`` (``b`` linear in ``s``, the reading
of :func:`testbed.reference.timing.time_law` with ``linear=True``). Every limit is a row

    ``-1 <= m a + c b + kappa sqrt(b) + g <= 1``

(torque, eq. 2.10, scaled by its limit: ``m = a1``, ``c = a2``, ``kappa = a3`` the viscous
term, ``g = a4``; acceleration, eq. 3.5, scaled by ``qdd_max`` times the profile at the
segment's midpoint: ``m = h'``, ``c = h''``), imposed at **both ends** of every segment with that
segment's ``a_j``: at ``s_j`` (``b = b_j``) and at ``s_{j+1}`` (``b = b_{j+1}``). So the torque
is within the limits on both sides of every grid point, as the sampled reference sees it.

With ``x = sqrt(b_j)`` and ``y = sqrt(b_{j+1})`` a row is a quadratic in ``x`` (end 0, linear
in ``b_{j+1}``) or in ``y`` (end 1, linear in ``b_j``): every bound below is the root of a
quadratic, so ``sqrt(b)`` is handled exactly, without the relaxation ``c <= sqrt(b)``.

- :func:`caps`: the maximum velocity curve, ``b_k`` for which some ``a`` meets the rows of a
  point (all row pairs, vectorized over the grid); :func:`coupled_caps` the same for a segment's
  two ends together (the backward pass's Illinois search where it differs).
- :func:`_backward_from`: the controllable sets ``[0, V_k]``: ``V_j`` is the largest ``b_j``
  from which some ``b_{j+1} <= V_{j+1}`` meets the segment's rows (closed form from necessary
  conditions, one vectorized check of all steps, a bracketed search where a step fails).
- :func:`forward`: from rest, the largest feasible ``b_{j+1} <= V_{j+1}`` (greedy), which
  is time-optimal when the sets are intervals (Pham and Pham 2018).
- :class:`Solver`: these with their state (``cap``, ``ccap``, ``V``, ``b``), and the re-plan
  after a servo-rate repair.

The passes' steps are compiled, one implementation each, in :mod:`planners.reach_kernels`; this module holds
the vectorized set-up (the rows, the caps) and the order of the passes.

A step whose feasible set comes out empty raises :class:`ReachFailure`; the planner then
solves the SOCP instead (the sets need not be intervals in general).
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator
from dataclasses import dataclass, fields

import numpy as np

from planners import reach_kernels as rk
from planners.reach_kernels import BISECT, FEAS_TOL, TINY  # noqa: F401  the passes' tolerances, defined there


class ReachFailure(RuntimeError):
    """A step of the reachability passes found no feasible ``b``."""

    def __init__(self, j: int, what: str, empty: bool = False) -> None:
        super().__init__(f"reachability: {what} at segment {j}")
        self.j = j
        self.empty = empty  # the passes found no motion (an infeasibility), not a set they cannot represent


@dataclass(frozen=True)
class SegmentRows:
    """The normalized rows of every segment's two ends, each array shape (N-1, R).

    Attributes
    ----------
    m0, c0, k0, g0 : ndarray
        Rows at ``s_j`` (``b = b_j``).
    m1, c1, k1, g1 : ndarray
        Rows at ``s_{j+1}`` (``b = b_{j+1}``).
    h : ndarray, shape (N-1,)
        ``1 / (2 ds_j)``.
    bmax : ndarray, shape (N,)
        Speed cap of ``b`` per point (inf where none), (1/s)^2.
    """

    m0: np.ndarray
    c0: np.ndarray
    k0: np.ndarray
    g0: np.ndarray
    m1: np.ndarray
    c1: np.ndarray
    k1: np.ndarray
    g1: np.ndarray
    h: np.ndarray
    bmax: np.ndarray


def segment_rows(s: np.ndarray, point_rows: list[tuple[np.ndarray, ...]], seg_rows: list[tuple[np.ndarray, ...]],
                 bmax: np.ndarray | None) -> SegmentRows:
    """Stack the rows of both segment ends.

    Parameters
    ----------
    s : ndarray, shape (N,)
    point_rows : list of (m, c, kappa, g, limit), each (N, n)
        Rows given per grid point with a per-point limit (torque): end 0 of segment j uses
        point j, end 1 point j + 1.
    seg_rows : list of (m, c, kappa, g, limit0, limit1)
        Rows with a limit per segment end, ``m..g`` (N, n) per point and ``limit0``,
        ``limit1`` (N-1, n) for the segment's two ends (acceleration).
    bmax : ndarray, shape (N,) or None
    """
    ends: list[list[np.ndarray]] = [[], [], [], [], [], [], [], []]
    for m, c, k, g, lim in point_rows:
        for e, sl in ((0, slice(0, -1)), (1, slice(1, None))):
            L = lim[sl]
            for i, v in enumerate((m, c, k, g)):
                ends[4 * e + i].append(v[sl] / L)
    for m, c, k, g, lim0, lim1 in seg_rows:
        for e, sl, L in ((0, slice(0, -1), lim0), (1, slice(1, None), lim1)):
            for i, v in enumerate((m, c, k, g)):
                ends[4 * e + i].append(v[sl] / L)
    arr = [np.hstack(v) for v in ends]
    N = len(s)
    cap = np.full(N, np.inf) if bmax is None else np.asarray(bmax, float)
    return SegmentRows(*arr, h=0.5 / np.diff(s), bmax=cap)


def _first_crossing(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Largest ``z >= 0`` with ``A z^2 + B z + C <= 0`` on all of ``[0, z]``, elementwise.

    0 where the condition fails at ``z = 0`` already (``C > 0``), inf where it never fails.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = B * B - 4 * A * C
        sq = np.sqrt(np.maximum(disc, 0.0))
        # stable roots of A z^2 + B z + C
        qq = -0.5 * (B + np.where(B >= 0, sq, -sq))
        r1, r2 = qq / A, C / qq
        lo, hi = np.minimum(r1, r2), np.maximum(r1, r2)
        lin = np.abs(A) <= 1e-14 * (np.abs(B) + np.abs(C) + 1e-300)
        z_lin = np.where(B > 0, -C / B, np.inf)
        # convex: fails beyond the larger root; concave: fails between the roots, first at the smaller positive one
        z_cvx = np.where(disc >= 0, hi, 0.0)
        # (with C <= 0, lo <= 0 < hi only when C = 0: the condition fails right after z = 0)
        z_ccv = np.where((disc >= 0) & (hi > 0), np.where(lo > 0, lo, 0.0), np.inf)
        z = np.where(lin, z_lin, np.where(A > 0, z_cvx, z_ccv))
    z = np.where(C > 0, 0.0, z)
    return np.maximum(np.nan_to_num(z, nan=0.0, posinf=np.inf), 0.0)


def _pair_caps(lower: tuple[np.ndarray, ...], upper: tuple[np.ndarray, ...], point: tuple[np.ndarray, ...]
               ) -> np.ndarray:
    """Largest ``z`` with every lower bound under every upper bound and every point row met, (N-1,).

    ``lower``/``upper``: quadratics ``(P, Q, S)`` in z, each (N-1, R) (inf rows unused);
    ``point``: conditions ``(A, B, C)`` with ``A z^2 + B z + C <= 0``, each (N-1, R).
    """
    P, Q, S = lower
    P2, Q2, S2 = upper
    A = P[:, :, None] - P2[:, None, :]
    B = Q[:, :, None] - Q2[:, None, :]
    C = S[:, :, None] - S2[:, None, :]
    z = _first_crossing(A, B, C).reshape(len(P), -1).min(axis=1)
    zp = _first_crossing(*point).min(axis=1)
    return np.minimum(z, zp)


Bounds = tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...], tuple[np.ndarray, ...]]


def _as_bounds(p: np.ndarray, sign: float, c: np.ndarray, k: np.ndarray, g: np.ndarray) -> Bounds:
    """One end's rows as quadratic bounds on the other end's ``b``, plus the rows that do not see ``a``.

    A row's value is ``p b_other + ...`` with ``p = m / (2 ds)``; solved for ``b_other`` it is
    ``quad z^2 + lin z + const`` with ``z`` this end's ``sqrt(b)`` (``sign`` -1 for end 0, where
    ``b_other = b_{j+1}`` enters with ``+p``, and +1 for end 1, where ``b_j`` enters with ``-p``).
    Rows with ``|p| <= TINY`` (point rows) become conditions ``A z^2 + B z + C <= 0`` instead.
    Returns (lower, upper, point), each a triple of (N-1, R) arrays (point: (N-1, 2R)).
    """
    active = np.abs(p) > TINY
    ps = np.where(active, p, 1.0)
    quad, lin = 1.0 + sign * c / ps, sign * k / ps
    lo_c, hi_c = (sign * g - 1.0) / ps, (sign * g + 1.0) / ps  # the lower and upper bound where p > 0
    pos = p > 0
    big = 1e300
    lower = (np.where(active, quad, 0.0), np.where(active, lin, 0.0), np.where(active, np.where(pos, lo_c, hi_c), -big))
    upper = (np.where(active, quad, 0.0), np.where(active, lin, 0.0), np.where(active, np.where(pos, hi_c, lo_c), big))
    # point rows (a-free): -1 <= c z^2 + kappa z + g <= 1
    inact = ~active
    point_hi = (np.where(inact, c, 0.0), np.where(inact, k, 0.0), np.where(inact, g - 1.0, -1.0))
    point_lo = (np.where(inact, -c, 0.0), np.where(inact, -k, 0.0), np.where(inact, -g - 1.0, -1.0))
    point = tuple(np.hstack([u, v]) for u, v in zip(point_hi, point_lo))
    return lower, upper, point


def _bounds_end0(r: SegmentRows) -> Bounds:
    """End 0 as bounds on ``b_{j+1}``: ``W >= P x^2 + Q x + S`` (lower) and ``W <= ...`` (upper)."""
    return _as_bounds(r.m0 * r.h[:, None], -1.0, r.c0, r.k0, r.g0)


def _bounds_end1(r: SegmentRows) -> Bounds:
    """End 1 as bounds on ``b_j``: ``X >= E y^2 + F y + G`` (lower) and ``X <= ...`` (upper)."""
    return _as_bounds(r.m1 * r.h[:, None], 1.0, r.c1, r.k1, r.g1)


def caps(r: SegmentRows) -> np.ndarray:
    """Maximum velocity curve: the largest ``b_k`` each point's rows admit, shape (N,)."""
    return _caps_of(r.bmax, *end_caps(r))


def end_caps(r: SegmentRows, segs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The largest ``sqrt(b)`` at each end of every segment (``segs``: of those segments only) that its own rows
    admit: end 0 (point j) and end 1 (point j + 1), each shape (N-1,) (``(len(segs),)``). Element by element, so
    a subset's values are the whole grid's, bit for bit."""
    if segs is not None:
        r = SegmentRows(*(getattr(r, f.name)[segs] for f in fields(SegmentRows) if f.name != "bmax"), bmax=r.bmax)
    l0, u0, pt0 = _bounds_end0(r)
    l1, u1, pt1 = _bounds_end1(r)
    return _pair_caps(l0, u0, pt0), _pair_caps(l1, u1, pt1)


def _caps_of(bmax: np.ndarray, x0: np.ndarray, y1: np.ndarray) -> np.ndarray:
    """The cap per point (N,) of the speed caps ``bmax`` (N,) and the segment ends' ``x0``, ``y1`` (N-1,)."""
    cap = bmax.copy()
    cap[:-1] = np.minimum(cap[:-1], x0**2)
    cap[1:] = np.minimum(cap[1:], y1**2)
    return cap


def changed_segments(old: SegmentRows, new: SegmentRows) -> np.ndarray:
    """Segments whose rows differ between ``old`` and ``new`` (indices, sorted): where a repair's tightened limits
    reach (any constraint's rows, whatever points they read)."""
    diff = np.zeros(len(new.h), bool)
    for f in fields(SegmentRows):
        if f.name == "bmax":
            continue
        a, b = getattr(old, f.name), getattr(new, f.name)
        if a.shape != b.shape:
            return np.arange(len(new.h))
        diff |= (a != b).reshape(len(new.h), -1).any(axis=1) if a.ndim > 1 else a != b
    return np.nonzero(diff)[0]


class _Passes:
    """The rows of every segment as the compiled steps take them (planners/reach_kernels.py), each array
    (N-1, R): the passes are sequential scalar loops, about 12 rows a step."""

    def __init__(self, r: SegmentRows) -> None:
        self.N = len(r.bmax)
        h = r.h[:, None]
        p0, p1 = r.m0 * h, r.m1 * h
        c = np.ascontiguousarray
        self.arr0 = tuple(c(v) for v in (p0, r.c0 - p0, r.k0, r.g0))  # end 0: p W + qc X + k x + g
        self.arr1 = tuple(c(v) for v in (p1 + r.c1, r.k1, r.g1, p1))  # end 1: A W + k y + g - p X
        (P, Q, S), _, _ = _bounds_end0(r)
        _, (E, F, G), _ = _bounds_end1(r)
        # Only necessary conditions enter the closed-form step, so that a verified step is the largest:
        # end 0's deceleration rows (W >= P x^2 + Q x + S and W <= w_max) where convex in x, and end 1's
        # bounds X <= E W + F sqrt(W) + G at their largest over 0 <= W <= w_max.
        use0 = P > 0
        use1 = np.abs(p1) > TINY
        self.dec_arr = (np.where(use0, P, 1.0), np.where(use0, Q, 0.0), np.where(use0, S, -1e300))
        self.upx_arr = (np.where(use1, E, 0.0), np.where(use1, F, 0.0), np.where(use1, G, 1e300))


def coupled_caps(ps: _Passes, cap: np.ndarray, only: np.ndarray | None = None,
                 base: np.ndarray | None = None) -> np.ndarray:
    """Largest ``b_j <= cap_j`` from which some ``b_{j+1} <= cap_{j+1}`` meets both ends' rows of
    segment j, shape (N-1,): the maximum velocity curve of the segment.

    Computed only where it can bind: where ``cap_j`` is not above the closed-form bound of the
    backward step from ``cap_{j+1}`` (elsewhere ``V_j`` stays below it anyway). Where ``cap_j``
    fails there, the backward pass's own search below it (:func:`planners.reach_kernels.largest_feasible`).
    """
    N = ps.N
    X = cap[:-1].copy()
    js = np.arange(N - 1)
    if only is not None and base is not None:  # redo segments ``only``, keep ``base`` elsewhere
        X = base.copy()
        X[only] = cap[:-1][only]
        js = only
    w = np.ascontiguousarray(cap[1:], dtype=float)
    js = np.ascontiguousarray(js, dtype=np.int64)
    can_bind = X[js] <= rk.fast_steps(ps.dec_arr, ps.upx_arr, js, w) * (1.0 + 1e-9)
    rk.coupled(ps.arr0, ps.arr1, np.ascontiguousarray(js[can_bind]), X, w)
    return X


def forward(r: SegmentRows, V: np.ndarray, ps: _Passes | None = None) -> np.ndarray:
    """Greedy forward pass from rest inside the controllable sets, ``b`` shape (N,)."""
    ps = ps or _Passes(r)
    V = np.ascontiguousarray(V, dtype=float)
    b = np.zeros(ps.N)
    j = rk.forward(ps.arr0, ps.arr1, V, b)
    if j != -1:  # the kernel returns the failing step, or -1
        raise ReachFailure(j, f"empty step from b = {b[j]:.6g} (V_next = {V[j + 1]:.6g})", empty=True)
    return b


class Solver:
    """The passes with their state (``b``, shape (N,), after construction), so that limits
    tightened at a few points (servo-rate repairs) are re-planned cheaply: the coupled caps redone
    only for the changed segments, the backward pass only from the highest changed segment down
    (the sets above it cannot change), then the forward pass."""

    def __init__(self, r: SegmentRows) -> None:
        self.r = r
        self.ps = _Passes(r)
        self.ends = end_caps(r)
        self.cap = _caps_of(r.bmax, *self.ends)
        self.ccap = coupled_caps(self.ps, self.cap)
        self.V = _backward_from(self.ps, self.ccap, np.zeros(self.ps.N), self.ps.N - 2)
        self.b = forward(r, self.V, self.ps)

    def update(self, r: SegmentRows, points: np.ndarray) -> np.ndarray:
        """Re-plan after the rows of grid ``points`` changed; the new ``b``, shape (N,)."""
        N = self.ps.N
        segs = np.unique(np.clip(np.concatenate([points - 1, points]), 0, N - 2))
        # the ends' caps redone only on the segments whose rows changed (the rest are the same numbers)
        x0, y1 = (v.copy() for v in self.ends)
        redo = changed_segments(self.r, r)
        if redo.size:
            x0[redo], y1[redo] = end_caps(r, redo)
        self.ends = x0, y1
        self.r = r
        self.ps = _Passes(r)
        cap = _caps_of(r.bmax, x0, y1)
        moved = np.nonzero(cap != self.cap)[0]
        self.cap = cap
        segs = np.unique(np.concatenate([segs, np.clip(np.concatenate([moved - 1, moved]), 0, N - 2)]))
        self.ccap = coupled_caps(self.ps, cap, segs, self.ccap)
        # backward: closed-form steps from the highest change down, one vectorized check, fixes;
        # forward: the whole greedy pass (cheap along the sets, scalar only on acceleration arcs)
        self.V = _backward_from(self.ps, self.ccap, self.V, int(segs.max()))
        self.b = forward(r, self.V, self.ps)
        return self.b


def _backward_from(ps: _Passes, ccap: np.ndarray, V: np.ndarray, j_top: int) -> np.ndarray:
    """Backward steps from segment ``j_top`` down: the controllable sets, a new ``V`` (N,).

    Closed-form steps, then one check of the steps redone; each step that fails is redone
    verified one by one (the slow path), down to where a set comes out as before (the rest of ``V`` is
    then unchanged)."""
    V = np.array(V, dtype=float)
    ccap = np.ascontiguousarray(ccap, dtype=float)
    rk.backward_fast(ps.dec_arr, ps.upx_arr, ccap, V, j_top)
    for j0 in np.nonzero(rk.empty_steps(ps.arr0, ps.arr1, V, j_top))[0][::-1]:
        j = rk.backward_verified(ps.arr0, ps.arr1, ps.dec_arr, ps.upx_arr, ccap, V, int(j0), int(j0))
        if j != -1:  # the kernel returns the failing step, or -1
            raise ReachFailure(j, "no feasible motion from rest", empty=True)
    return V


@contextlib.contextmanager
def no_gc() -> Iterator[None]:
    """The garbage collector off: the passes make many small arrays, none cyclic, and collections would
    cost more than they free."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()
