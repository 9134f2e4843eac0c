"""Robust local controllers for PWA (thesis Ch. 6: "any linear synthesis ... for instance H-infinity").

Per region, the continuous local model with a torque disturbance ``w`` on every joint,

.. math:: \\dot{\\delta x} = A_i \\delta x + B_i u + B_i W w, \\qquad
          z = [Q^{1/2} \\delta x;\\ R^{1/2} u],

with the LQR's own weights ``Q``, ``R`` in the performance output ``z`` and ``W = diag(w)`` the
feedforward error the identified model allows (:func:`disturbance_bound`).

:func:`synthesize` gives each region the central H-infinity state feedback at level ``gamma`` (Doyle,
Glover, Khargonekar and Francis 1989): ``F = -R^{-1} B^T P`` with ``P >= 0`` the stabilizing solution of
``A^T P + P A + Q - P (B R^{-1} B^T - gamma^{-2} B W W^T B^T) P = 0``; as ``gamma -> inf`` it is the LQR.
Each answer is checked in numpy: ``A + B F`` Hurwitz and the loop's H-infinity norm (Hamiltonian
bisection, :func:`hinf_norm`) below ``gamma``. The same controller by LMIs, the mixed H2/H-infinity
synthesis (:class:`MixedSynthesis`, Scherer, Gahinet and Chilali 1997), is the cross-check in the tests:
it agrees with the Riccati answer, at 0.5 s per region with Clarabel (23 interior-point iterations of
23 ms), against 10 ms for the Riccati equation; the M-16iB's 188 regions must synthesize within 10 s.

:class:`MixedSynthesis` minimizes the H2 cost ``trace Z`` subject to

- the H2 bound: ``A X + B Y + (A X + B Y)^T + B W W^T B^T < 0`` and ``[[Z, C X + D Y], [., X]] >= 0``;
- the bounded-real lemma at ``gamma``: ``[[A X + B Y + (.)^T, B W, (C X + D Y)^T], [., -gamma I, 0],
  [., 0, -gamma I]] < 0``;

and ``F = Y X^{-1}``; without the H-infinity constraint it is the LQR (the H2-optimal state feedback).
One cvxpy problem with parameters is compiled once and solved per region by Clarabel.

``gamma`` is set per region to ``ratio`` times the LQR loop's own H-infinity norm from ``w`` to ``z``:
the synthesis buys a fixed fraction of worst-case attenuation, and the gains move from the LQR's
(comparable to PID's by eq. 5.27) only as far as that needs.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from testbed.errors import ConfigError

EPS = 1e-7  # strictness of the LMIs, relative to their scale
SOLVER_OPTIONS = {"tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9}


def disturbance_bound(robot: Any, reference: Any) -> np.ndarray:
    """Per-joint bound ``w`` (n,) of the feedforward's error, motor-side Nm: the RMS over the reference of
    the inertial and gravity torque times the largest mass factor of the model error ``Delta`` (payload or
    the joint's link, the larger end of its identified interval) plus the friction torque times the joint's
    friction factor
    (``models/m16ib/README.md``)."""
    iv = robot.delta_intervals
    H = reference.H
    G = robot.G
    dq = reference.dtheta_d[:H] / G
    fric = np.array([robot.rigid.friction(v) for v in dq]) / G
    rest = reference.u_d[:H] - fric
    rms = lambda a: np.sqrt(np.mean(a**2, axis=0))  # noqa: E731
    size = {k: np.maximum(np.abs(lo), np.abs(hi)) for k, (lo, hi) in iv.items()}  # signed intervals: the larger end
    mass = np.maximum(size["payload_rel"], size["links_rel"])  # per joint
    return mass * rms(rest) + size["friction_rel"] * rms(fric)


def hinf_norm(A: np.ndarray, Bw: np.ndarray, C: np.ndarray, D: np.ndarray | None = None,
              tol: float = 1e-6) -> float:
    """H-infinity norm of ``(A, Bw, C, D)`` (A Hurwitz) by bisection on the Hamiltonian's imaginary-axis
    eigenvalues (Boyd, Balakrishnan and Kabamba 1989), relative tolerance ``tol``."""
    D = np.zeros((C.shape[0], Bw.shape[1])) if D is None else D
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    w = np.r_[0.0, np.logspace(-2, 5, 40)]  # a lower bound to start the bisection
    lo = max(float(np.linalg.svd(C @ np.linalg.solve(1j * x * np.eye(len(A)) - A, Bw) + D, compute_uv=False)[0])
             for x in w)
    hi = 2.0 * lo + 1e-12

    def above(g: float) -> bool:  # no imaginary-axis eigenvalue: the norm is below g
        R = g**2 * np.eye(D.shape[1]) - D.T @ D
        Ri = np.linalg.inv(R)
        Hm = np.block([[A + Bw @ Ri @ D.T @ C, Bw @ Ri @ Bw.T],
                       [-C.T @ (np.eye(C.shape[0]) + D @ Ri @ D.T) @ C, -(A + Bw @ Ri @ D.T @ C).T]])
        ev = np.linalg.eigvals(Hm)
        return not np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.abs(ev).max()))

    while not above(hi):
        hi *= 2.0
    while hi - lo > tol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if above(mid) else (mid, hi)
    return hi


class MixedSynthesis:
    """The mixed H2/H-infinity LMI problem for one model size, compiled once (cvxpy parameters)."""

    def __init__(self, N: int, m: int, Q: np.ndarray, R: np.ndarray) -> None:
        import cvxpy as cp

        self.N, self.m = N, m
        self.C = np.vstack([np.sqrt(Q), np.zeros((m, N))])
        self.D = np.vstack([np.zeros((N, m)), np.sqrt(R)])
        p = self.C.shape[0]
        self.A = cp.Parameter((N, N))
        self.B = cp.Parameter((N, m))
        self.Bw = cp.Parameter((N, m))
        self.BwBwT = cp.Parameter((N, N), PSD=True)
        self.gamma = cp.Parameter(nonneg=True)
        self.X = cp.Variable((N, N), symmetric=True)
        self.Y = cp.Variable((m, N))
        self.Z = cp.Variable((p, p), symmetric=True)
        AXBY = self.A @ self.X + self.B @ self.Y
        CXDY = self.C @ self.X + self.D @ self.Y
        sym = AXBY + AXBY.T
        brl = cp.bmat([[sym, self.Bw, CXDY.T],
                       [self.Bw.T, -self.gamma * np.eye(m), np.zeros((m, p))],
                       [CXDY, np.zeros((p, m)), -self.gamma * np.eye(p)]])
        h2 = cp.bmat([[self.Z, CXDY], [CXDY.T, self.X]])
        cons = [self.X >> EPS * np.eye(N), sym + self.BwBwT << -EPS * np.eye(N), 0.5 * (h2 + h2.T) >> 0,
                0.5 * (brl + brl.T) << -EPS * np.eye(N + m + p)]
        self.problem = cp.Problem(cp.Minimize(cp.trace(self.Z)), cons)

    def solve(self, A: np.ndarray, B: np.ndarray, Bw: np.ndarray, gamma: float) -> tuple[np.ndarray | None, str]:
        """``F`` (m, N) with ``u = F dx``, and the solver status.

        The disturbance input is scaled to unit norm, and ``gamma`` with it: the same constraint on ``F``
        (the loop norm is linear in ``Bw``) and the same minimizer (the H2 cost scales by a constant), with
        the solver's numbers near one (a large ``Bw`` left it at infeasible_inaccurate)."""
        import cvxpy as cp

        s = max(float(np.linalg.norm(Bw, 2)), 1e-300)
        Bw, gamma = Bw / s, gamma / s
        self.A.value, self.B.value, self.Bw.value = A, B, Bw
        self.BwBwT.value = Bw @ Bw.T
        self.gamma.value = gamma
        try:
            self.problem.solve(solver="CLARABEL", **SOLVER_OPTIONS)
        except cp.error.SolverError as exc:
            return None, f"solver error: {str(exc).splitlines()[0]}"
        if self.problem.status not in ("optimal", "optimal_inaccurate") or self.X.value is None:
            return None, str(self.problem.status)
        return np.linalg.solve(self.X.value.T, self.Y.value.T).T, str(self.problem.status)


def central(A: np.ndarray, B: np.ndarray, Bw: np.ndarray, Q: np.ndarray, R: np.ndarray,
            gamma: float) -> np.ndarray | None:
    """The central H-infinity state feedback ``F`` (m, N), ``u = F dx``, at level ``gamma``; None when the
    Riccati equation has no stabilizing solution ``P >= 0`` there (``gamma`` below the optimum)."""
    from scipy.linalg import solve_continuous_are

    m, mw = B.shape[1], Bw.shape[1]
    Raug = np.block([[R, np.zeros((m, mw))], [np.zeros((mw, m)), -gamma**2 * np.eye(mw)]])
    try:
        P = solve_continuous_are(A, np.hstack([B, Bw]), Q, Raug)
    except (np.linalg.LinAlgError, ValueError):
        return None
    P = 0.5 * (P + P.T)
    if np.linalg.eigvalsh(P)[0] < -1e-9 * max(1.0, np.abs(P).max()):
        return None
    F = -np.linalg.solve(R, B.T @ P)
    if np.max(np.linalg.eigvals(A + B @ F).real) >= 0:
        return None
    return F


def synthesize(A: np.ndarray, B: np.ndarray, K_lqr: np.ndarray, Q: np.ndarray, R: np.ndarray, w: np.ndarray,
               ratio: float, gamma_max: float | None = None, label: str = "region") -> dict[str, Any]:
    """Central H-infinity gains for every region (see the module doc).

    Parameters
    ----------
    A, B : (L, 2n, 2n), (L, 2n, n)
        The regions' continuous models (motor side).
    K_lqr : (L, n, 2n)
        The LQR gains (``u = -K dx``), whose closed-loop H-infinity norm sets each region's ``gamma``.
    Q, R : the LQR weights (the performance output); w : (n,) disturbance bound, Nm.
    ratio : float
        ``gamma_i = ratio * ||T_zw||_inf`` of the LQR loop, in (0, 1].
    gamma_max : float, optional
        An absolute bound: ``gamma_i = min(gamma_i, gamma_max)``.

    Returns
    -------
    dict
        ``K`` (L, n, 2n) with ``u = -K dx`` (the PWA convention), ``gamma`` (L,), ``gamma_lqr`` (L,)
        the LQR loops' norms, ``achieved`` (L,) the new loops' norms (numpy check), ``wall_s``.

    Raises
    ------
    ConfigError
        Naming the region and the levels when no controller reaches its ``gamma``.
    """
    t0 = time.perf_counter()
    L, N, m = B.shape
    C = np.vstack([np.sqrt(Q), np.zeros((m, N))])
    D = np.vstack([np.zeros((N, m)), np.sqrt(R)])
    W = np.diag(w)
    K = np.empty((L, m, N))
    gam, gam_lqr, achieved = np.empty(L), np.empty(L), np.empty(L)
    for i in range(L):
        Bw = B[i] @ W
        gam_lqr[i] = hinf_norm(A[i] - B[i] @ K_lqr[i], Bw, C - D @ K_lqr[i])
        gam[i] = ratio * gam_lqr[i] if gamma_max is None else min(ratio * gam_lqr[i], gamma_max)
        F = central(A[i], B[i], Bw, Q, R, gam[i])
        achieved[i] = np.inf if F is None else hinf_norm(A[i] + B[i] @ F, Bw, C + D @ F)
        if F is None or not achieved[i] <= gam[i] * (1 + 1e-6):
            raise ConfigError(f"hinf synthesis at {label} {i + 1}: no controller reaches gamma = {gam[i]:.4g} "
                              f"(the LQR loop's norm is {gam_lqr[i]:.4g}); raise hinf_ratio or hinf_gamma")
        K[i] = -F
    return {"K": K, "gamma": gam, "gamma_lqr": gam_lqr, "achieved": achieved, "wall_s": time.perf_counter() - t0}
