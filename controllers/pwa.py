"""Piecewise-affine (PWA) gain-scheduled LQR, thesis Ch. 5.

Synthesis (constructor):

1. continuous linearization ``A(t), B(t)`` of the motor-side model along the
   reference (5.5), Coulomb friction smoothed by ``satur`` (``eta``);
2. operating points where ``[A B]`` has changed by the relative spectral-norm
   criterion (5.10) since the last one;
3. ellipsoids (5.11)-(5.13): first semi-axis along ``x_c(i+1) - x_c(i)`` scaled by
   ``beta``, the others ``max_i sqrt(lambda_1^(i)) / gamma``, directions by modified
   Gram-Schmidt, stored as ``||S_i x + s_i|| <= 1`` (5.8);
4. one continuous LQR per operating point (ARE, scipy).

Control (5.26) with the switching strategy of Sec. 5.4.3: search a window of
``+/- window`` regions around the current one, take the highest index that
contains the state, fall back to PD outside every region and after t_f.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np

from controllers.base import (
    Controller,
    LinearFeedback,
    SynthesisReport,
    TrackingConfig,
    coupling_mask,
    diagonal_weights,
    robot_default,
    scheduled_feedback,
    weight,
)
from controllers.linearize import continuous_along
from testbed.config import COUNT, NON_NEGATIVE, POSITIVE, Bound
from testbed.errors import ConfigError
from testbed.model.robot import Robot
from testbed.reference import Reference
from testbed.util import check_psd

SYNTHESES = ("lqr", "hinf")


@dataclass(frozen=True)
class PWAConfig(TrackingConfig):
    """PWA options (thesis Sec. 5.2 and 5.5 defaults).

    Attributes
    ----------
    criterion : float
        Relative change of ``[A B]`` that starts a new operating point (5.10): 1 %.
    beta : float
        First semi-axis scale, in (0.5, 1] (5.11).
    gamma : float
        Ratio of the largest first semi-axis to the other semi-axes (5.12). The thesis
        uses 5..10; the default 5 gives the widest regions of that range, so a plant
        with model mismatch stays inside them (the thesis reports it never left).
    Q_vel : tuple of float
        The speed weight, ``0.008`` on every joint (Sec. 5.5.3); the other shared weights and options are
        :class:`controllers.base.TrackingConfig`'s (``gains="diagonal"`` matches PID's gains at the first
        operating point).
    window : int
        Regions searched on each side of the current one (10).
    cover : bool
        Add an operating point wherever the reference itself leaves every region (:func:`cover_reference`;
        default on). The thesis's rule (5.10)-(5.13) alone left a sixth of the PUMA 560's reference outside its
        regions, so PWA fell back to PD there on a plant that tracked well; on the M-16iB its regions already
        hold the whole reference, and the rule adds none.
    synthesis : {"lqr", "hinf"}
        The local controllers: the thesis's continuous LQR (5.25), or the central H-infinity state
        feedback against a torque disturbance of the identified model's size (:mod:`controllers.hinf`).
    hinf_ratio : float
        With ``hinf``: each region's level ``gamma`` as a fraction, in (0, 1], of its LQR loop's
        H-infinity norm from the disturbance to the LQR's weighted output (default 0.8; the optimum lies
        near 0.76 on the default study).
    hinf_gamma : float or None
        With ``hinf``: an absolute bound on ``gamma`` (dimensionless, the weighted output per unit of
        the normalized disturbance), > 0; default none.
    """

    criterion: Annotated[float, POSITIVE] = 0.01
    beta: Annotated[float, Bound(0.5, 1.0, lo_open=True)] = 1.0
    gamma: Annotated[float, POSITIVE] = 5.0
    Q_vel: Annotated[tuple[float, ...], NON_NEGATIVE] = (0.008,)
    window: Annotated[int, COUNT] = 10
    cover: bool = True
    synthesis: str = "lqr"
    hinf_ratio: Annotated[float, Bound(0.0, 1.0, lo_open=True)] = 0.8
    hinf_gamma: Annotated[float, POSITIVE] | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.synthesis not in SYNTHESES:
            raise ConfigError(f"synthesis must be one of {', '.join(SYNTHESES)}, got {self.synthesis!r}")


def select_operating_points(A: np.ndarray, B: np.ndarray, criterion: float) -> np.ndarray:
    """Indices of the operating points along the reference (Sec. 5.2 procedure).

    Parameters
    ----------
    A : (H, nx, nx), B : (H, nx, nu)
    criterion : float
        ``||Abar_cur - Abar_cand||_2 / ||Abar_cur||_2 >= criterion`` starts a new point.
    """
    AB = np.concatenate([A, B], axis=2)
    idx = [0]
    cur = AB[0]
    ncur = np.linalg.norm(cur, 2)
    for j in range(1, len(AB)):
        if np.linalg.norm(cur - AB[j], 2) / ncur >= criterion:
            idx.append(j)
            cur = AB[j]
            ncur = np.linalg.norm(cur, 2)
    return np.array(idx)


COVER_ROUNDS = 200  # at most this many rounds of added operating points (each adds one per uncovered stretch)


def covered(x: np.ndarray, S: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Which states ``x`` (H, nx) lie in at least one region ``||S_i x + s_i|| <= 1`` (``S`` (L, nx, nx),
    ``s`` (L, nx)), (H,) bool."""
    out = np.zeros(len(x), bool)
    for i in range(len(S)):  # one region at a time: (H, nx) per step, not (H, L, nx)
        r = x @ S[i].T + s[i]
        out |= np.einsum("ki,ki->k", r, r) <= 1.0
    return out


def cover_reference(x: np.ndarray, idx: np.ndarray, beta: float, gamma: float) -> np.ndarray:
    """Operating points ``idx`` plus, where the reference ``x`` (H, nx) leaves every region of (5.11)-(5.13),
    a point at the first tick of each uncovered stretch, until the regions hold the whole reference (or
    :data:`COVER_ROUNDS` rounds). A plant that tracks the reference then never falls back to PD for want of a
    region; the regions' sizes still follow the thesis's rule (the added points shorten their neighbours')."""
    idx = np.asarray(idx)
    for _ in range(COVER_ROUNDS):
        _, S, s = ellipsoids(x[idx], x[-1], beta, gamma)
        out = ~covered(x, S, s)
        if not out.any():
            break
        starts = np.flatnonzero(out & ~np.r_[False, out[:-1]])  # first tick of each uncovered stretch
        idx = np.union1d(idx, starts)
    return idx


def modified_gram_schmidt(first: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) whose first vector is along ``first``.

    Modified Gram-Schmidt on ``{first, e_1, ..., e_m}``, dropping dependent vectors.
    """
    m = len(first)
    basis: list[np.ndarray] = []
    for v in [first] + list(np.eye(m)):
        w = np.array(v, float)
        for b in basis:
            w -= (b @ w) * b
        nw = np.linalg.norm(w)
        if nw > 1e-10 * max(1.0, np.linalg.norm(v)):
            basis.append(w / nw)
        if len(basis) == m:
            break
    return np.column_stack(basis)


def ellipsoids(xc: np.ndarray, x_end: np.ndarray, beta: float, gamma: float) -> tuple[np.ndarray, ...]:
    """Ellipsoid parameters (5.11)-(5.13) around the operating points.

    Parameters
    ----------
    xc : (L, nx)
        Operating points.
    x_end : (nx,)
        End of the reference (gives the last region's first direction).

    Returns
    -------
    E : (L, nx, nx)
        Shape matrices (thesis ``R_i``): ``E_i = {x : (x - xc_i)^T E_i^{-1} (x - xc_i) <= 1}``.
    S : (L, nx, nx), s : (L, nx)
        The same set as ``||S_i x + s_i||_2 <= 1``, ``S_i = E_i^{-1/2}``.
    """
    L, nx = xc.shape
    nxt = np.vstack([xc[1:], x_end[None]])
    delta = nxt - xc
    for i in range(L - 1, -1, -1):  # a zero step (end reached) borrows its neighbour's
        if np.linalg.norm(delta[i]) == 0:
            delta[i] = delta[i - 1] if i > 0 else np.eye(nx)[0]
    r1 = beta * np.linalg.norm(delta, axis=1)
    r_other = r1.max() / gamma
    E = np.empty((L, nx, nx))
    S = np.empty((L, nx, nx))
    for i in range(L):
        U = modified_gram_schmidt(delta[i])
        lam = np.full(nx, r_other**2)
        lam[0] = r1[i] ** 2
        E[i] = (U * lam) @ U.T
        S[i] = (U / np.sqrt(lam)) @ U.T
    s = -np.einsum("lij,lj->li", S, xc)
    return E, S, s


def lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, label: str) -> np.ndarray:
    """Continuous LQR gain ``K = R^{-1} B^T P`` (ARE; thesis ``V^{-1} B^T P``, eq. 5.25); raises
    naming ``label`` if impossible."""
    n = A.shape[0]
    scale = max(np.linalg.norm(A, 2), np.linalg.norm(B, 2))
    for lam in np.linalg.eigvals(A):  # PBH test: rank [A - lam I, B] = n for every eigenvalue
        sv = np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)
        if sv[-1] <= 1e-10 * scale:
            raise ConfigError(f"linearization at {label} is not controllable (mode {lam:.4g})")
    try:
        from scipy.linalg import solve_continuous_are  # here, not at import: a cached run never synthesizes

        P = solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ConfigError(f"no LQR solution at {label}: {exc}") from None
    return np.linalg.solve(R, B.T @ P)


class PWA(Controller):
    """PWA gain-scheduled LQR; synthesis in the constructor, switching per tick."""

    Config = PWAConfig
    name = "pwa"
    tick_kernel = "pwa"

    def __init__(self, robot: Robot, reference: Reference, config: PWAConfig | None = None) -> None:
        super().__init__(robot, reference, config)
        cfg = self.config
        self.setup_tracking()
        n = self.n
        mask = coupling_mask(cfg.coupling, n, self.robot.defaults.arm_joints)
        Q = np.diag(np.r_[weight("Q_pos", cfg.Q_pos, n), weight("Q_vel", cfg.Q_vel, n)])
        R = np.diag(weight("R", robot_default(cfg.R, robot.defaults.R_pwa), n))
        check_psd("Q", Q)
        check_psd("R", R, strict=True)
        H = reference.H
        x = reference.x_d[:H]
        _, A, B = continuous_along(robot.rigid, x, reference.u_d[:H], cfg.eta)
        self.op_index = select_operating_points(A, B, cfg.criterion)
        if cfg.cover:
            self.op_index = cover_reference(x, self.op_index, cfg.beta, cfg.gamma)
        self.A, self.B = A[self.op_index], B[self.op_index]
        self.xc = x[self.op_index]
        self.E, self.S, self.s = ellipsoids(self.xc, x[-1], cfg.beta, cfg.gamma)
        L = len(self.op_index)
        self.L = L
        if cfg.gains == "diagonal":
            q1, q2 = diagonal_weights(self.A[0], self.B[0], np.diag(R), self.K_P, self.K_V)
            Q = np.diag(np.r_[q1, q2])
        self.Q, self.R = Q, R
        self.K = np.empty((L, n, 2 * n))
        for i in range(L):
            label = f"operating point {i + 1} (tick {self.op_index[i]}, t = {reference.t[self.op_index[i]]:.3f} s)"
            self.K[i] = lqr(self.A[i], self.B[i], Q, R, label)
        extra: dict[str, Any] = {}
        if cfg.synthesis == "hinf":
            from controllers.hinf import disturbance_bound, synthesize

            w = disturbance_bound(robot, reference)
            hinf = synthesize(self.A, self.B, self.K, Q, R, w, cfg.hinf_ratio, cfg.hinf_gamma, "operating point")
            self.K_lqr, self.K = self.K, hinf["K"]
            extra = {"hinf_gamma": hinf["gamma"], "hinf_gamma_lqr": hinf["gamma_lqr"],
                     "hinf_achieved": hinf["achieved"], "hinf_disturbance": w, "hinf_wall_s": hinf["wall_s"]}
        self.K_pos, self.K_vel = self.K[:, :, :n] * mask, self.K[:, :, n:] * mask
        self.report = SynthesisReport.from_gains(self.K_pos, self.K_vel, regions=L, op_index=self.op_index,
                                                 xc=self.xc, **extra)
        self.reset()

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """``K_pos``, ``K_vel`` (thesis ``K_i^pos``, ``K_i^vel``) as applied (coupling mask included),
        shape (L, n, n): one pair per region."""
        return self.K_pos, self.K_vel

    def linear_feedback(self, run: Any) -> LinearFeedback:
        """The gains of the region each tick of ``run`` stood in (its ``region`` diagnostics), the PD law on its
        fallback ticks: the schedule held as it was (a small disturbance moves no boundary)."""
        region = np.asarray(run.diagnostics["region"][: run.H], int)
        return scheduled_feedback(self.K_pos, self.K_vel, region, self.K_P, self.K_V)

    def reset(self) -> None:
        """Start in region 1 with fresh diagnostics."""
        K = len(self.ref)
        self.region = 0
        d = self.diagnostics = {"region": np.full(K, -1, dtype=int), "fallback": np.zeros(K, dtype=bool)}
        # the tick's kernel (compiled: loaded by the runs only) and its arguments, gathered once per run (sim.run
        # resets first): no attribute lookups per tick
        from testbed.aot_kernels import kernel

        self._kernel = kernel(self.tick_kernel)
        self._tick = (self.ref.theta_d, self.dtheta_ref, self.u_ff, self.S, self.s, self.K_pos, self.K_vel,
                      int(self.ref.H), self.K_P, self.K_V, int(self.config.window), d["region"], d["fallback"])

    def find_region(self, x: np.ndarray) -> int:
        """Highest region index within the search window containing ``x`` (2n,); -1 if none."""
        from testbed.aot_kernels import kernel

        return kernel("find_region")(np.ascontiguousarray(x, dtype=float), self.S, self.s, self.region,
                                   int(self.config.window))

    def __call__(self, k: int, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        u, self.region = self._kernel(k, theta, dtheta, self.region, *self._tick)
        return u


def certify(ctl: PWA | np.ndarray, pairs: np.ndarray | None = None, Ts: float | None = None) -> Any:
    """A stability certificate of the PWA switching (:mod:`controllers.certify`).

    ``certify(ctl)`` takes a :class:`PWA` controller: its regions' closed-loop error maps at the servo
    rate and the switches its scheduler allows. ``certify(A_cl, pairs)`` takes the maps (L, 2n, 2n) and
    the switches (M, 2) directly. Returns a :class:`controllers.certify.Certificate`.
    """
    from controllers import certify as cert

    if isinstance(ctl, PWA):
        K = np.concatenate([ctl.K_pos, ctl.K_vel], axis=2)
        return cert.certify(ctl.A, ctl.B, K, ctl.ref.Ts, int(ctl.config.window))
    if pairs is None:
        raise ConfigError("certify(A_cl, pairs): give the switches i -> j as pairs (M, 2)")
    return cert.certify_maps(np.asarray(ctl), pairs, Ts)
