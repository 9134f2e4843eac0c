"""A feasible motion where the reachability passes cannot represent the sets: a search over a ladder of ``b``.

The passes (:mod:`planners.reach`) hold each controllable set as ``[0, V_k]``. That is exact where every point's
rows admit rest (``|g| <= 1``: the torque that holds the path against gravity and Coulomb friction within its
limit); where it exceeds the limit, only motion holds the path there (the centrifugal term ``c b`` takes part of
the load), the point's set excludes small ``b``, and the passes' "no motion" proves nothing (measured: a random
robot whose joint 5 needs 1.02 of its limit to hold the path on a tenth of it, called infeasible where this
search finds a motion; issue 37's kind).

This search keeps the passes' rows exactly (both ends of every segment with the segment's constant ``a``,
viscous friction exact in ``sqrt(b)``) and puts ``b`` on a ladder: 0 and :data:`LEVELS` - 1 geometric rungs up
to the largest value the maximum velocity curve allows. Segment by segment, the rungs reachable from rest; a
pair of rungs is checked in closed form (each end's rows are linear in the other end's ``b``). The motion it
returns keeps every row; it is the SOCP's anchor (:mod:`planners.fallback`), not an answer: it is slow where the
rungs are coarse. Not a proof of infeasibility either: a band of feasible ``b`` narrower than a rung can be
missed (rungs :data:`LEVELS` apart over :data:`DECADES` decades: about 4.7 %).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from planners.fallback import diagnose_infeasible
from planners.reach import ReachFailure, SegmentRows, caps
from testbed.errors import PlanningError

if TYPE_CHECKING:
    from planners.grid import Grid

# the ladder spans the top rung down to 10**-DECADES of it, LEVELS rungs (0 included) about 4.7 % apart; measured:
# a random robot's path (tests/test_planners, case 40, on the model identified with the travel times) whose only
# motion found by a brute force creeps through b below 1e-8 of the top, missed at 8 decades even with 3200 rungs
DECADES = 11.0
LEVELS = 550


def ladder(r: SegmentRows) -> np.ndarray:
    """The rungs (LEVELS,), ascending from 0, up to the largest finite cap of :func:`planners.reach.caps`."""
    cap = caps(r)
    finite = cap[np.isfinite(cap) & (cap > 0)]
    top = float(finite.max()) if finite.size else 1e3
    return np.concatenate([[0.0], np.geomspace(top * 10.0 ** -DECADES, top, LEVELS - 1)])


def _pairs(r: SegmentRows, j: int, B: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Which pairs (from rung ``i`` at point ``j``, to every rung at point ``j + 1``) keep segment ``j``'s rows
    and the speed cap, (len(i), LEVELS) bool."""
    h = r.h[j]
    rb = np.sqrt(B)
    with np.errstate(divide="ignore", invalid="ignore"):
        # end 0: -1 <= m0 h (B_l - B_i) + c0 B_i + k0 sqrt(B_i) + g0 <= 1, linear in B_l for each i
        M0 = r.m0[j] * h  # (R,)
        base0 = r.c0[j] * B[i, None] + r.k0[j] * rb[i, None] + r.g0[j]  # (F, R)
        e1, e2 = (-1.0 - base0) / M0, (1.0 - base0) / M0
        flat0 = M0 == 0.0
        lo0 = np.where(flat0, np.where(np.abs(base0) <= 1.0, -np.inf, np.inf), np.minimum(e1, e2))
        hi0 = np.where(flat0, np.where(np.abs(base0) <= 1.0, np.inf, -np.inf), np.maximum(e1, e2))
        lo_l = B[i] + lo0.max(axis=1)  # (F,): the rungs B_l end 0 admits
        hi_l = B[i] + hi0.min(axis=1)
        # end 1: -1 <= m1 h (B_l - B_i) + c1 B_l + k1 sqrt(B_l) + g1 <= 1, linear in B_i for each l
        M1 = r.m1[j] * h
        base1 = r.c1[j] * B[:, None] + r.k1[j] * rb[:, None] + r.g1[j]  # (L, R)
        f1, f2 = (base1 + 1.0) / M1, (base1 - 1.0) / M1
        flat1 = M1 == 0.0
        lo1 = np.where(flat1, np.where(np.abs(base1) <= 1.0, -np.inf, np.inf), np.minimum(f1, f2))
        hi1 = np.where(flat1, np.where(np.abs(base1) <= 1.0, np.inf, -np.inf), np.maximum(f1, f2))
        lo_i = B + lo1.max(axis=1)  # (L,): the rungs B_i end 1 admits
        hi_i = B + hi1.min(axis=1)
    ok = (B[None, :] >= lo_l[:, None]) & (B[None, :] <= hi_l[:, None])
    ok &= (B[i, None] >= lo_i[None, :]) & (B[i, None] <= hi_i[None, :])
    ok &= (B <= r.bmax[j + 1])[None, :]
    return ok


def ladder_motion(r: SegmentRows) -> np.ndarray | None:
    """A motion from rest to rest that keeps every row of ``r``, ``b`` (N,) on the :func:`ladder`'s rungs
    (the largest rung reachable each step where several are), or None where the ladder holds none."""
    B = ladder(r)
    N = len(r.bmax)
    reach = np.zeros(LEVELS, bool)
    reach[0] = True
    prev = np.zeros((N, LEVELS), np.int32)
    for j in range(N - 1):
        i = np.nonzero(reach)[0]
        ok = _pairs(r, j, B, i)
        last = j == N - 2
        if last:
            ok[:, 1:] = False  # rest at the end
        else:
            ok[:, 0] = False  # b = 0 only at the ends
        reach = ok.any(axis=0)
        if not reach.any():
            return None
        prev[j + 1] = i[len(i) - 1 - np.argmax(ok[::-1], axis=0)]  # the largest rung it is reached from
    b = np.zeros(N)
    k = 0
    for j in range(N - 1, 0, -1):
        b[j] = B[k]
        k = int(prev[j, k])
    b[0] = 0.0
    return b


def anchor_or_verdict(variant: str, exc: ReachFailure, g: Grid, rows: SegmentRows,
                      socp_rows: Callable[[], tuple[np.ndarray, SegmentRows]]) -> tuple[np.ndarray, np.ndarray]:
    """After the reachability passes failed (``exc``) on grid ``g`` with ``rows``: a motion on the SOCP's own grid,
    ``(s, b)`` (``socp_rows()`` gives that grid's points and rows, built only where the ladder runs; measured, a
    random robot's accel plan: a motion on the uniform grid, none on the passes' graded one), or the verdict.

    The passes' sets ``[0, V]`` are exact where every point admits rest (``|g| <= 1``: the path held at rest within
    the limits): their "no motion" there is an infeasibility. Elsewhere, and where they cannot decide, the ladder.

    Raises
    ------
    PlanningError
        "infeasible" (the passes, exact, find no motion: naming the segment and the joint that cannot hold the
        path), or "not found" (the ladder, no proof, finds none either).
    """
    at_rest = bool(np.all(np.abs(rows.g0) <= 1.0) and np.all(np.abs(rows.g1) <= 1.0))
    if not (exc.empty and at_rest):
        s, socp = socp_rows()
        b = ladder_motion(socp)
        if b is not None:
            return s, b
    why = diagnose_infeasible(g.s, g.A[0], g.A[3], g.tm, g.prof is not None)
    if exc.empty and at_rest:
        k = exc.j
        raise PlanningError(
            f"{variant} plan infeasible: no motion from rest keeps the limits with the viscous friction (the "
            f"reachability passes, exact in it, find none past segment {k}, s in [{g.s[k]:.4f}, {g.s[k + 1]:.4f}]); "
            f"{why}") from None
    what = ("the path cannot be held at rest everywhere, so the reachability passes' sets do not represent it"
            if exc.empty else f"the reachability passes cannot decide ({exc})")
    raise PlanningError(f"{variant} plan not found (N={len(g.s)}): the SOCP's restorations admit no motion, {what}, "
                        f"and a search over a ladder of b (planners.ladder) finds none: {why}") from None
