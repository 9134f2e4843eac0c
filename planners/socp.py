"""The convex TOPP problem assembled directly for Clarabel (scipy.sparse, no cvxpy).

Clarabel solves ``min q'x  s.t.  A x + s = rhs, s in K``. The variables are stacked as
``x = [a, b, c, d, e]`` (``e``: jerk bounds, jerk variant only) on the grid
``s_0 = 0 < ... < s_{N-1} = 1``; the rows are

- zero cone: ``b_0 = b_{N-1} = c_0 = c_{N-1} = 0`` and eq. (2.21),
  ``b_{k+1} - b_k = ds_k (a_k + a_{k+1})``;
- nonnegative cone, every row written ``row @ x + gamma sqrt(b_k) <= r``: the torque limits
  (eq. 2.10, scaled by ``tau_max``), the acceleration limits (3.5), the rated speeds, the
  jerk bounds (3.13);
- second-order cones: ``c_k^2 <= b_k`` as ``||(2 c_k, b_k - 1)|| <= b_k + 1`` and
  ``c_k d_k >= 1`` as ``||(2, c_k - d_k)|| <= c_k + d_k`` (on the end-segment points of
  eq. 2.22, via the map ``P``).

A term ``gamma sqrt(b_k)`` (viscous friction) enters a row through the relaxation
``c_k <= sqrt(b_k)``: as ``gamma c_k`` where that is conservative (``gamma <= 0``) or the
relaxation is tight, and as the tangent ``gamma (sqrt(b0_k) + (b_k - b0_k) / (2 sqrt(b0_k)))``
(an upper bound of the concave ``sqrt``) at the points ``restored`` after a slack solve
(measured against toppra: the peers' anchors, fact 3).

:func:`restrict` fixes some variables (a local re-solve) and leaves out inequality rows (row
screening); :func:`solve` takes either problem.

The end segments (touching rest) are read with constant pseudo-acceleration
(:func:`testbed.reference.timing.linear_segments`); their torque and acceleration are
constrained in that reading at ``END_TAU`` inside the segment, where ``sqrt(b)`` is exactly
linear in the inner point's ``c``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import clarabel
import numpy as np
import scipy.sparse as sp

if TYPE_CHECKING:
    from planners.options import TimeOptimalConfig

END_TAU = (0.0, 0.25, 0.5, 0.75, 1.0)  # collocation inside an end segment, fraction from its rest end
SETTINGS = {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-10, "max_iter": 300}
# Feasibility tighter than the gap: near rest c ~ sqrt(b) is small, and an error e in
# c^2 <= b shows up as e / (2c) in c.
ANSWERED = ("Solved", "AlmostSolved", "InsufficientProgress", "MaxIterations")  # Clarabel statuses the checks judge
LAZY_TOL = 1e-8  # a row left out and violated by more than this is added and the problem solved again
LOCAL_RISE = 1e-3  # a local re-solve that raises the objective by more (relative) gives way to the whole grid


@dataclass(frozen=True)
class Rows:
    """Inequality rows ``M x + gamma * sqrt(b[k_sqrt]) <= r``.

    Attributes
    ----------
    M : scipy.sparse.csr_matrix, shape (m, nvar)
    gamma : ndarray, shape (m,)
        Coefficient of ``sqrt(b)`` (0 where none).
    k_sqrt : ndarray of int, shape (m,)
        Grid point whose ``sqrt(b)`` the row uses.
    r : ndarray, shape (m,)
    """

    M: sp.csr_matrix
    gamma: np.ndarray
    k_sqrt: np.ndarray
    r: np.ndarray


@dataclass(frozen=True)
class Solution:
    """Clarabel's answer: primal ``x``, status name, iterations, solve time (s)."""

    x: np.ndarray
    status: str
    iterations: int
    solve_s: float


def point_rows(coef: np.ndarray, col0: int, nvar: int) -> sp.csr_matrix:
    """Rows ``k*n + i`` with ``coef[k, i]`` at column ``col0 + k``: (N*n, nvar)."""
    N, n = coef.shape
    return sp.csr_matrix((coef.ravel(), (np.arange(N * n), col0 + np.repeat(np.arange(N), n))),
                         shape=(N * n, nvar))


def stack_rows(parts: list[Rows]) -> Rows:
    """Concatenate row blocks."""
    return Rows(sp.vstack([p.M for p in parts]).tocsr(), np.concatenate([p.gamma for p in parts]),
                np.concatenate([p.k_sqrt for p in parts]), np.concatenate([p.r for p in parts]))


def apply_sqrt_terms(rows: Rows, N: int, restored: np.ndarray, b0: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """Replace ``gamma sqrt(b_k)`` by ``gamma c_k`` or its tangent (see the module doc).

    Returns the matrix and right-hand side of ``M x <= r``.
    """
    m = len(rows.r)
    k = rows.k_sqrt
    g = rows.gamma
    tangent = (g > 0) & restored[k]
    rb0 = np.sqrt(np.maximum(b0[k], 1e-12))
    use_c = (g != 0) & ~tangent
    idx = np.arange(m)
    extra_c = sp.csr_matrix((g[use_c], (idx[use_c], 2 * N + k[use_c])), shape=rows.M.shape)
    extra_b = sp.csr_matrix((g[tangent] / (2 * rb0[tangent]), (idx[tangent], N + k[tangent])), shape=rows.M.shape)
    r = rows.r - np.where(tangent, g * rb0 / 2, 0.0)
    return (rows.M + extra_c + extra_b).tocsr(), r


def objective_weights(s: np.ndarray, alpha: float) -> tuple[np.ndarray, sp.csr_matrix]:
    """Weights ``w`` with ``w @ d`` = eq. (2.22), and the map P from (c or d) to the cone points."""
    N = len(s)
    ds = np.diff(s)
    w = np.zeros(N)
    # 0.5 * sum_{k=2}^{N-2} ds_k (d_k + d_{k+1}), 1-based
    for k in range(1, N - 2):
        w[k] += 0.5 * ds[k]
        w[k + 1] += 0.5 * ds[k]
    e0, e1 = 0.5 * (1 - alpha) * ds[0], 0.5 * (1 - alpha) * ds[-1]
    w[0] += e0 * (1 - alpha)
    w[1] += e0 * alpha + e0
    w[N - 1] += e1 * (1 - alpha)
    w[N - 2] += e1 * alpha + e1
    rows, cols, vals = [0, 0], [0, 1], [1 - alpha, alpha]
    for k in range(1, N - 1):
        rows.append(k)
        cols.append(k)
        vals.append(1.0)
    rows += [N - 1, N - 1]
    cols += [N - 2, N - 1]
    vals += [alpha, 1 - alpha]
    return w, sp.csr_matrix((vals, (rows, cols)), shape=(N, N))



def equality_rows(s: np.ndarray, nvar: int) -> sp.csr_matrix:
    """Zero-cone rows: the four rest conditions and eq. (2.21)."""
    N = len(s)
    ds = np.diff(s)
    rest = sp.csr_matrix((np.ones(4), (np.arange(4), [N, 2 * N - 1, 2 * N, 3 * N - 1])), shape=(4, nvar))
    k = np.arange(N - 1)
    rows = np.repeat(k, 4)
    cols = np.column_stack([N + k + 1, N + k, k, k + 1]).ravel()
    vals = np.column_stack([np.ones(N - 1), -np.ones(N - 1), -ds, -ds]).ravel()
    dyn = sp.csr_matrix((vals, (rows, cols)), shape=(N - 1, nvar))
    return sp.vstack([rest, dyn]).tocsr()


def cone_rows(N: int, nvar: int, P: sp.csr_matrix) -> tuple[sp.csr_matrix, np.ndarray]:
    """Second-order cone rows (3 per cone, 2N cones) as ``-A x + rhs`` in the cone."""
    k = np.arange(N)
    # cone 1 at k: (b_k + 1, 2 c_k, b_k - 1)
    r1 = np.column_stack([3 * k, 3 * k + 1, 3 * k + 2]).ravel()
    c1 = np.column_stack([N + k, 2 * N + k, N + k]).ravel()
    v1 = np.tile([-1.0, -2.0, -1.0], N)
    A1 = sp.csr_matrix((v1, (r1, c1)), shape=(3 * N, nvar))
    rhs1 = np.tile([1.0, 0.0, -1.0], N)
    # cone 2 at k: ((Pc)_k + (Pd)_k, 2, (Pc)_k - (Pd)_k)
    Pc = sp.hstack([sp.csr_matrix((N, 2 * N)), P, sp.csr_matrix((N, N)), sp.csr_matrix((N, nvar - 4 * N))]).tocsr()
    Pd = sp.hstack([sp.csr_matrix((N, 3 * N)), P, sp.csr_matrix((N, nvar - 4 * N))]).tocsr()
    top, bot = -(Pc + Pd), -(Pc - Pd)
    sel = lambda j: sp.csr_matrix((np.ones(N), (3 * k + j, k)), shape=(3 * N, N))  # noqa: E731
    A2 = (sel(0) @ top + sel(2) @ bot).tocsr()
    rhs2 = np.tile([0.0, 2.0, 0.0], N)
    return sp.vstack([A1, A2]).tocsr(), np.concatenate([rhs1, rhs2])


@dataclass(frozen=True)
class Problem:
    """``min q'x`` s.t. ``A_eq x = rhs_eq``, ``M x <= r`` and ``rhs_soc - A_soc x`` in the 3-cones.

    Attributes
    ----------
    q : ndarray, shape (nvar,)
    A_eq : scipy.sparse.csr_matrix, shape (m_eq, nvar)
    rhs_eq : ndarray, shape (m_eq,)
    M : scipy.sparse.csr_matrix, shape (m, nvar)
    r : ndarray, shape (m,)
    A_soc : scipy.sparse.csr_matrix, shape (3 n_cones, nvar)
    rhs_soc : ndarray, shape (3 n_cones,)
    """

    q: np.ndarray
    A_eq: sp.csr_matrix
    rhs_eq: np.ndarray
    M: sp.csr_matrix
    r: np.ndarray
    A_soc: sp.csr_matrix
    rhs_soc: np.ndarray


def restrict(p: Problem, free: np.ndarray, x_fix: np.ndarray, keep: np.ndarray | None = None) -> Problem:
    """The problem in the ``free`` variables with the others fixed at ``x_fix``.

    Rows that touch no free variable are dropped (``x_fix`` is assumed to satisfy them);
    a second-order cone is kept whole if any of its rows touches one. ``keep``, (m,) bool:
    inequality rows to keep at all (the others are left out, lazily added by the caller).

    Parameters
    ----------
    free : ndarray of bool, shape (nvar,)
    x_fix : ndarray, shape (nvar,)
    keep : ndarray of bool, shape (M.shape[0],), optional
    """
    F = np.nonzero(free)[0]
    x_out = np.where(free, 0.0, x_fix)
    whole = len(F) == len(free)  # row selection only: no column copy, nothing moves to the right-hand side

    def part(A: sp.csr_matrix, rhs: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
        A_F = A if whole else A[:, F].tocsr()
        return A_F, rhs if whole else rhs - A @ x_out, np.diff(A_F.indptr) > 0

    A_eq, rhs_eq, t_eq = part(p.A_eq, p.rhs_eq)
    M, r, t_in = part(p.M, p.r)
    if keep is not None:
        t_in &= keep
    A_soc, rhs_soc, t_soc = part(p.A_soc, p.rhs_soc)
    t_soc = np.repeat(t_soc.reshape(-1, 3).any(axis=1), 3)
    return Problem(p.q[F], A_eq[t_eq], rhs_eq[t_eq], M[t_in], r[t_in], A_soc[t_soc], rhs_soc[t_soc])


def solve(p: Problem, refine: bool = True) -> Solution:
    """Solve ``p`` with Clarabel.

    ``refine``: Clarabel's iterative refinement of the KKT solves (half of the solve time;
    measured: the checks of the planner pass without it on all but a few problems).
    """
    nvar = len(p.q)
    A = sp.vstack([p.A_eq, p.M, p.A_soc]).tocsc()
    rhs = np.concatenate([p.rhs_eq, p.r, p.rhs_soc])
    n_soc = p.A_soc.shape[0] // 3
    cones = [clarabel.ZeroConeT(p.A_eq.shape[0])] if p.A_eq.shape[0] else []  # a restricted problem may lack one
    if p.M.shape[0]:
        cones.append(clarabel.NonnegativeConeT(p.M.shape[0]))
    cones += [clarabel.SecondOrderConeT(3)] * n_soc
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for key, val in SETTINGS.items():
        setattr(settings, key, val)
    settings.iterative_refinement_enable = refine
    solver = clarabel.DefaultSolver(sp.csc_matrix((nvar, nvar)), p.q, A, rhs, cones, settings)
    sol = solver.solve()
    return Solution(np.asarray(sol.x, float), str(sol.status), int(sol.iterations), float(sol.solve_time))


def solve_lazy(N: int, prob: Problem, keep: np.ndarray | None, refine: bool,
           window: np.ndarray | None, x_prev: np.ndarray) -> tuple[Solution, int]:
    """Solve ``prob`` (with the rows ``keep``, adding violated ones), locally where possible.

    ``window``, (N,) bool: the points solved for, the others stay at ``x_prev``; a window
    that admits no motion, or whose answer raises the objective by more than ``LOCAL_RISE``,
    gives way to the whole grid. Returns the solution on all variables (iterations and time
    summed over its solves) and whether it was local.
    """
    nvar = len(prob.q)
    tried = Solution(np.zeros(0), "", 0, 0.0)
    if window is not None:
        seg = window[:-1] | window[1:]
        free = np.concatenate([np.tile(window, 4), np.repeat(seg, (nvar - 4 * N) // (N - 1))])
        tried = lazy(prob, keep, refine, free, x_prev)
        # a repair moves the optimum a little; a large rise means the pinned window forced a poor answer
        # (measured: a spike in the weakly determined a where h' ~ 0, +2.4 % in the objective)
        rise = (prob.q @ tried.x - prob.q @ x_prev) / max(abs(prob.q @ x_prev), 1e-12)
        if tried.status in ("Solved", "AlmostSolved") and rise <= LOCAL_RISE:
            return tried, 1
    sol = lazy(prob, keep, refine, np.ones(nvar, bool), np.zeros(nvar))
    return replace(sol, iterations=sol.iterations + tried.iterations, solve_s=sol.solve_s + tried.solve_s), 0

def lazy(prob: Problem, keep: np.ndarray | None, refine: bool, free: np.ndarray, x_fix: np.ndarray) -> Solution:
    """Solve the ``free`` variables with the rows ``keep``, adding the rows left out that the answer
    breaks by more than ``LAZY_TOL`` (``keep`` is updated in place). Returns the solution on all
    variables, iterations and time summed over the rounds."""
    whole = bool(free.all())
    # rows the free variables can change (a row restrict drops can never be added)
    touch = np.diff((prob.M if whole else prob.M[:, np.nonzero(free)[0]].tocsr()).indptr) > 0
    iterations, seconds = 0, 0.0
    while True:
        sub = prob if whole and keep is None else restrict(prob, free, x_fix, keep)
        sol = solve(sub, refine)
        iterations += sol.iterations
        seconds += sol.solve_s
        if whole:
            x = sol.x
        else:
            x = x_fix.copy()
            x[free] = sol.x
        out = Solution(x, sol.status, iterations, seconds)
        if keep is None or sol.status not in ANSWERED:
            return out
        broken = ~keep & touch & (prob.M @ x - prob.r > LAZY_TOL)
        if not broken.any():
            return out
        keep |= broken


def assemble(cfg: TimeOptimalConfig, g: Any, scales: dict[str, np.ndarray], restored: np.ndarray,
         b0: np.ndarray) -> tuple[Problem, dict[str, int]]:
    """The SOCP of the grid's constraints (``g``: a :class:`planners.grid.Grid`) in Clarabel's form, and its sizes.

    Rows: the first constraint's (the torque limit), the end segments' rows of every constraint
    (first segment, then last), then the other constraints' grid rows, in the constraints' order.
    """
    s = g.s
    N, n = g.A[0].shape
    cons = g.constraints
    cols, nvar = [], 4 * N  # the extra variables of each constraint follow a, b, c, d
    for c in cons:
        cols.append(nvar)
        nvar += c.n_extra(N, n)
    grid_rows = [c.conic_rows(g, scales.get(c.kind), nvar, col) for c, col in zip(cons, cols, strict=True)]
    parts = list(grid_rows[0])
    if cfg.servo_period is not None:
        for side in (0, 1):
            for c in cons:
                parts += c.end_rows(g, scales.get(c.kind), nvar, side)
    for rows in grid_rows[1:]:
        parts += rows
    q = np.zeros(nvar)
    w, P = objective_weights(s, cfg.alpha)
    q[3 * N:4 * N] = w
    for c, col in zip(cons, cols, strict=True):
        cost = c.cost(N, n)
        if cost is not None:
            q[col:col + len(cost)] = cost
    rows = stack_rows(parts)
    M, r = apply_sqrt_terms(rows, N, restored, b0)
    A_eq = equality_rows(s, nvar)
    A_soc, rhs_soc = cone_rows(N, nvar, P)
    sizes = {"variables": nvar, "equalities": A_eq.shape[0], "inequalities": M.shape[0], "cones": 2 * N}
    return Problem(q, A_eq, np.zeros(A_eq.shape[0]), M, r, A_soc, rhs_soc), sizes
