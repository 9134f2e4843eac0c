"""A stability certificate for PWA switching (thesis Ch. 6; Johansson's warning, its ref. [46]).

Each region's closed-loop tracking-error dynamics, as the controller runs them (the torque held over
the servo period ``Ts``), is the discrete map

.. math:: e_{k+1} = \\Phi_i e_k, \\qquad \\Phi_i = A^d_i - B^d_i K_i,

with ``(A^d_i, B^d_i)`` the zero-order-hold discretization of the region's continuous ``(A_i, B_i)``
and ``K_i = [K_i^pos, K_i^vel]`` the applied gains (coupling mask included). The scheduler moves from
region ``i`` to any ``j`` with ``|i - j| <= window``. In order of strength, :func:`certify` looks for

1. a **common** quadratic Lyapunov function ``V = e^T P e``: ``P - Phi_i^T P Phi_i >= mu Ts I`` for every
   region (stability under *any* switching among the regions);
2. a **piecewise** quadratic one, ``P_i`` per region: ``P_i - Phi_i^T P_j Phi_i >= mu Ts I`` for every
   transition ``i -> j`` the window allows (stability under the scheduler's switching);
3. a **dwell time**: each region's own Lyapunov matrix, and the number of ticks the state must stay in a
   region for the switching to be stable (``tau > ln(kappa) / (-2 ln rho)``, the classic bound). The
   scheduler may switch every tick, so this is reported as "not certified", with the bound.

The LMIs are solved with cvxpy and Clarabel's PSD cones (SCS as the named fallback); ``P >= I`` fixes the
scale and ``mu`` is maximized. The answer counts only with its check (:func:`margins`,
:func:`simulate_switching`): every LMI's smallest eigenvalue recomputed in numpy from the returned ``P`` (the
margins), and random switching sequences within the window along which the Lyapunov function must decrease.

The PD fallback outside every region and the plant's flexibility are outside this certificate: it is a
statement about the PWA error system (5.21) the controller was designed for.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

SOLVERS = ("CLARABEL", "SCS")  # SCS only when Clarabel fails, and then named in the status
# tight tolerances: the numpy check must confirm the solver's margin to 1e-6 relative
SOLVER_OPTIONS = {"CLARABEL": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
                  "SCS": {"eps": 1e-9, "max_iters": 200000}}
P_CAP = 1e6  # P <= P_CAP I: keeps the problem bounded (the margin is relative to P >= I)


@dataclass
class Certificate:
    """What was proved, and how well (``Certificate(status, kind, decay_rate, min_margin, P)``).

    Attributes
    ----------
    status : {"certified", "not certified"}
        Certified: stable under every switching sequence of ``pairs`` (a common or piecewise quadratic
        Lyapunov function). A dwell-time bound alone is conditional and reported as not certified.
    kind : {"common", "piecewise", "decay"} or None
        The strongest statement found; ``decay``: only each region's own decay, with the dwell time
        ``dwell_ticks`` that would make switching stable.
    decay_rate : float
        Certified exponential decay rate of ``V`` (1/s with ``Ts``, else per tick): ``-ln(rho^2) / Ts``
        with ``rho^2`` the largest ratio ``V(e_{k+1}) / V(e_k)`` the function allows.
    min_margin : float
        ``min over pairs of lambda_min(P_i - A_i^T P_j A_i) / lambda_max(P_i)`` (numpy, from ``P``).
    P : (1 or L, 2n, 2n) array
    reason : str
        Why not certified ("" when certified), and the dwell time when one exists.
    solver, solver_status : str
        The solver that answered the last LMI and its status; every try is in ``attempts``.
    lmi_min_eig, solver_lmi_min_eig : float
        Smallest eigenvalue of any LMI by numpy, and the solver's own ``mu Ts`` (the check compares them).
    check : dict
        The independent check: numpy margins and random switching within ``pairs``.
    """

    status: str
    kind: str | None
    decay_rate: float
    min_margin: float
    P: np.ndarray
    reason: str = ""
    solver: str = "none"
    solver_status: str = "not run"
    regions: int = 0
    pairs: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))
    Ts: float | None = None
    dwell_ticks: int | None = None
    lmi_min_eig: float = float("nan")
    solver_lmi_min_eig: float = float("nan")
    wall_s: float = 0.0
    attempts: list[dict[str, Any]] = field(default_factory=list)
    check: dict[str, Any] = field(default_factory=dict)

    @property
    def certified(self) -> bool:
        """Whether every condition held (``status == 'certified'``)."""
        return self.status == "certified"

    def as_dict(self) -> dict[str, Any]:
        """The JSON fields of ``testbed certify``, plus the check and the attempts."""
        out = {"status": self.status, "kind": self.kind, "decay_rate": self.decay_rate,
               "min_margin": self.min_margin, "regions": self.regions, "solver": self.solver,
               "solver_status": self.solver_status, "dwell_ticks": self.dwell_ticks, "wall_s": self.wall_s,
               "lmi_min_eig": self.lmi_min_eig, "solver_lmi_min_eig": self.solver_lmi_min_eig,
               "attempts": self.attempts, "check": self.check}
        if not self.certified:
            out["reason"] = self.reason
        return out


def closed_loop_maps(A: np.ndarray, B: np.ndarray, K: np.ndarray, Ts: float) -> np.ndarray:
    """``Phi_i = Ad_i - Bd_i K_i`` (L, 2n, 2n) from continuous ``A`` (L, 2n, 2n), ``B`` (L, 2n, n) and the
    applied gains ``K`` (L, n, 2n) (``u = K e``: the error's feedback), ZOH at ``Ts`` s."""
    from scipy.linalg import expm  # here, not at import: a cached run never synthesizes

    L, N, m = B.shape
    Phi = np.empty((L, N, N))
    for i in range(L):
        M = np.zeros((N + m, N + m))
        M[:N, :N], M[:N, N:] = A[i], B[i]
        E = expm(M * Ts)
        Phi[i] = E[:N, :N] - E[:N, N:] @ K[i]
    return Phi


def transitions(L: int, window: int) -> np.ndarray:
    """The switches ``i -> j`` the scheduler allows, (M, 2): ``|i - j| <= window`` (staying included)."""
    return np.array([(i, j) for i in range(L) for j in range(max(0, i - window), min(L, i + window + 1))], dtype=int)


def _solve(problem: Any, attempts: list[dict[str, Any]], label: str) -> tuple[str, str]:
    """Solve with Clarabel, then SCS if Clarabel fails; returns (solver, status), recording every try."""
    import cvxpy as cp

    last = ("none", "not run")
    for solver in SOLVERS:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # "may be inaccurate": the status says so, and numpy checks P
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=solver, **SOLVER_OPTIONS[solver])
            status = str(problem.status)
        except cp.error.SolverError as exc:
            status = f"solver error: {str(exc).splitlines()[0]}"
        attempts.append({"lmi": label, "solver": solver, "status": status, "wall_s": time.perf_counter() - t0})
        last = (solver, status)
        if status in ("optimal", "optimal_inaccurate", "infeasible", "infeasible_inaccurate"):
            break
    return last


def _per_region(P: np.ndarray, L: int) -> np.ndarray:
    return P if len(P) == L else np.broadcast_to(P[0], (L, *P.shape[1:]))


def lmi_eigs(A_cl: np.ndarray, P: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Smallest eigenvalue of ``P_i - A_i^T P_j A_i`` per pair (numpy), shape (M,)."""
    Pi = _per_region(P, len(A_cl))
    out = np.empty(len(pairs))
    for k, (i, j) in enumerate(pairs):
        S = Pi[i] - A_cl[i].T @ Pi[j] @ A_cl[i]
        out[k] = np.linalg.eigvalsh(0.5 * (S + S.T))[0]
    return out


def margins(A_cl: np.ndarray, P: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """The margin per pair: ``lambda_min(P_i - A_i^T P_j A_i) / lambda_max(P_i)``, shape (M,)."""
    Pi = _per_region(P, len(A_cl))
    top = np.array([np.linalg.eigvalsh(Pi[i])[-1] for i in pairs[:, 0]])
    return lmi_eigs(A_cl, P, pairs) / top


def decay_per_tick(A_cl: np.ndarray, P: np.ndarray, pairs: np.ndarray) -> float:
    """``-ln(rho^2)``: ``rho^2`` the largest generalized eigenvalue of ``(A_i^T P_j A_i, P_i)`` over the pairs,
    the largest ratio ``V(e_{k+1}) / V(e_k)`` (0 when it is not below 1)."""
    from scipy.linalg import eigh

    Pi = _per_region(P, len(A_cl))
    rho2 = max(float(eigh(A_cl[i].T @ Pi[j] @ A_cl[i], Pi[i], eigvals_only=True)[-1]) for i, j in pairs)
    return float(-np.log(rho2)) if rho2 < 1.0 else 0.0


def _lmi(A_cl: np.ndarray, pairs: np.ndarray, h: float, common: bool,
         attempts: list[dict[str, Any]]) -> tuple[np.ndarray | None, float, str, str]:
    """``max mu`` s.t. ``I <= P_i <= P_CAP I`` and ``P_i - A_i^T P_j A_i >= mu h I`` over the pairs; one
    ``P`` for all regions when ``common``. Returns ``(P, mu h, solver, status)``."""
    import cvxpy as cp

    L, N, _ = A_cl.shape
    used = sorted({int(i) for i, _ in pairs} | {int(j) for _, j in pairs})
    one = cp.Variable((N, N), symmetric=True) if common else None
    P = {i: one if common else cp.Variable((N, N), symmetric=True) for i in used}
    mu = cp.Variable()
    I = np.eye(N)
    cons = [c for v in ([one] if common else P.values()) for c in (v >> I, v << P_CAP * I)]
    todo = sorted({(int(i), int(i)) for i, _ in pairs}) if common else [(int(i), int(j)) for i, j in pairs]
    for i, j in todo:  # divided by h: for a map near I the LMIs are O(h), below the solver's relative tolerance
        S = (P[i] - A_cl[i].T @ P[j] @ A_cl[i]) / h
        cons.append(0.5 * (S + S.T) >> mu * I)
    solver, status = _solve(cp.Problem(cp.Maximize(mu), cons), attempts, "common" if common else "piecewise")
    if mu.value is None or any(v.value is None for v in P.values()):
        return None, float("nan"), solver, status
    if common:
        return np.asarray(one.value)[None], float(mu.value) * h, solver, status
    out = np.repeat(np.eye(N)[None], L, axis=0)
    for i, v in P.items():
        out[i] = v.value
    return out, float(mu.value) * h, solver, status


def dwell_time(A_cl: np.ndarray) -> tuple[np.ndarray | None, int | None, float]:
    """Each region's Lyapunov matrix (``P_i - A_i^T P_i A_i = I``), the dwell time (ticks) that makes
    switching among them stable, ``rho^(2 tau) kappa < 1`` (``rho^2`` the largest per-region contraction
    of ``V_i``, ``kappa`` the largest ``lambda_max(P_j, P_i)``), and ``-ln(rho^2)`` per tick. None when a
    region is unstable on its own."""
    from scipy.linalg import eigh, solve_discrete_lyapunov

    if np.max(np.abs(np.linalg.eigvals(A_cl))) >= 1.0:
        return None, None, 0.0
    N = A_cl.shape[1]
    P = np.array([solve_discrete_lyapunov(F.T, np.eye(N)) for F in A_cl])
    rho2 = max(float(eigh(F.T @ Pi @ F, Pi, eigvals_only=True)[-1]) for F, Pi in zip(A_cl, P))
    kappa = max(float(eigh(P[j], P[i], eigvals_only=True)[-1]) for i in range(len(P)) for j in range(len(P)))
    ticks = int(np.floor(np.log(kappa) / -np.log(rho2))) + 1 if kappa > 1.0 else 1
    return P, ticks, float(-np.log(rho2))


def simulate_switching(A_cl: np.ndarray, P: np.ndarray, pairs: np.ndarray, sequences: int = 50,
                       length: int = 2000, seed: int = 0, dwell: int = 1) -> dict[str, Any]:
    """Random switching sequences along ``pairs`` (a new region every ``dwell`` ticks, uniform over the
    allowed successors), from random unit errors: the largest ratio ``V(e_{k+1}) / V(e_k)`` (below 1 for a
    common or piecewise certificate) and the largest final ``|e|``."""
    rng = np.random.default_rng(seed)
    L, N, _ = A_cl.shape
    Pi = _per_region(P, L)
    succ: dict[int, list[int]] = {}
    for i, j in pairs:
        succ.setdefault(int(i), []).append(int(j))
    starts = sorted(succ)
    worst, final = 0.0, 0.0
    for _ in range(sequences):
        e = rng.standard_normal(N)
        e /= np.linalg.norm(e)
        i = starts[int(rng.integers(len(starts)))]
        for k in range(length):
            nxt = succ.get(i, [i])
            j = i if (k + 1) % dwell and i in nxt else nxt[int(rng.integers(len(nxt)))]
            e1 = A_cl[i] @ e
            v0, v1 = e @ Pi[i] @ e, e1 @ Pi[j] @ e1
            if v0 > 1e-300:
                worst = max(worst, float(v1 / v0))
            e, i = e1, j
            if not np.all(np.isfinite(e)) or np.linalg.norm(e) < 1e-150 or np.linalg.norm(e) > 1e150:
                break
        final = max(final, float(np.linalg.norm(e)))
    return {"sequences": sequences, "length": length, "max_V_ratio": worst, "max_final_norm": final}


def certify_maps(A_cl: np.ndarray, pairs: np.ndarray | list[tuple[int, int]], Ts: float | None = None,
                 check_sequences: int = 50) -> Certificate:
    """Certify the switched error system ``e_{k+1} = A_cl[i] e_k`` under the switches ``pairs`` (M, 2)
    (``i -> j``; include ``(i, i)`` for staying). ``Ts`` (s) turns rates into 1/s. Never raises for an
    uncertifiable system: the status says "not certified" and ``reason`` why."""
    t0 = time.perf_counter()
    A_cl = np.asarray(A_cl, dtype=float)
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    L, N, _ = A_cl.shape
    h = Ts if Ts is not None else 1.0
    attempts: list[dict[str, Any]] = []
    radius = np.array([np.max(np.abs(np.linalg.eigvals(F))) for F in A_cl])

    def done(kind: str | None, P: np.ndarray | None, mu_h: float, solver: str, sstat: str, reason: str = "",
             dwell: int | None = None, per_tick: float | None = None) -> Certificate:
        certified = kind in ("common", "piecewise")
        P = np.zeros((0, N, N)) if P is None else P
        m = margins(A_cl, P, pairs) if P.size and certified else np.zeros(0)
        eigs = lmi_eigs(A_cl, P, pairs) if P.size and certified else np.zeros(0)
        rate = (decay_per_tick(A_cl, P, pairs) if certified else (per_tick or 0.0)) / h
        cert = Certificate("certified" if certified else "not certified", kind, rate,
                           float(m.min()) if m.size else float("nan"), P, reason, solver, sstat, L, pairs, Ts, dwell,
                           float(eigs.min()) if eigs.size else float("nan"), mu_h, 0.0, attempts)
        cert.check = {"spectral_radius": float(radius.max())}
        if P.size and kind is not None:
            cert.check.update(simulate_switching(A_cl, P, pairs, check_sequences, dwell=dwell or 1))
            if certified:
                cert.check["relative_gap"] = abs(cert.lmi_min_eig - mu_h) / max(abs(mu_h), 1e-300)
        cert.wall_s = time.perf_counter() - t0
        return cert

    if radius.max() >= 1.0:
        k = int(np.argmax(radius))
        return done(None, None, float("nan"), "none", "not run",
                    f"region {k + 1}'s closed loop is unstable on its own (spectral radius {radius[k]:.6f} >= 1)")
    # an answer counts when numpy confirms it: every LMI positive definite for the returned P (an
    # "optimal_inaccurate" status included; the status is reported)
    P, mu_h, solver, status = _lmi(A_cl, pairs, h, True, attempts)
    if P is not None and status.startswith("optimal") and mu_h > 0 and lmi_eigs(A_cl, P, pairs).min() > 0:
        return done("common", P, mu_h, solver, status)
    common_mu = mu_h
    P, mu_h, solver2, status2 = _lmi(A_cl, pairs, h, False, attempts)
    if P is not None and status2.startswith("optimal") and mu_h > 0 and lmi_eigs(A_cl, P, pairs).min() > 0:
        return done("piecewise", P, mu_h, solver2, status2)
    def found(mu: float, st: str) -> str:
        return (f"best margin mu Ts = {mu:.3g} <= 0" if np.isfinite(mu) and st.startswith("optimal")
                else f"solver status {st}")

    mu_c = mu_h
    why = (f"no common quadratic Lyapunov function ({solver}: {found(common_mu, status)}), no piecewise one "
           f"({solver2}: {found(mu_c, status2)})")
    Pd, ticks, per_tick = dwell_time(A_cl)
    if Pd is not None and ticks is not None:
        when = f" {ticks * Ts * 1e3:.3g} ms" if Ts is not None else ""
        return done("decay", Pd, float("nan"), solver2, status2,
                    f"{why}; each region decays on its own, and switching is stable if every region is held at "
                    f"least {ticks} ticks{when} (dwell time), which the scheduler does not guarantee",
                    dwell=ticks, per_tick=per_tick)
    return done(None, None, float("nan"), solver2, status2, why)


def certify(A: np.ndarray, B: np.ndarray, K: np.ndarray, Ts: float, window: int,
            check_sequences: int = 50) -> Certificate:
    """Certify a PWA controller's error system from its regions' continuous ``A`` (L, 2n, 2n), ``B``
    (L, 2n, n), applied gains ``K`` (L, n, 2n) (``u = K e``), servo period ``Ts`` s and scheduler
    ``window`` (switches ``|i - j| <= window``)."""
    return certify_maps(closed_loop_maps(A, B, K, Ts), transitions(len(A), window), Ts, check_sequences)
