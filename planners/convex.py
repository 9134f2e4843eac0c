"""Convex near time-optimal path parameterization (thesis Ch. 2-3), cvxpy + Clarabel.

Variants (``variant``):

- ``time-optimal``: SOCP (2.23).
- ``accel``: (3.5), joint accelerations bounded by the profile of Fig. 3.1.
- ``jerk``: (3.13), (3.5) plus the total-jerk penalty ``lam * sum(e)``.

Decision variables on the grid ``s_1 = 0 < ... < s_N = 1``: ``a`` (pseudo-acceleration),
``b`` (squared pseudo-speed), ``c`` (pseudo-speed), ``d >= 1/c`` and, for jerk, ``e``.
The torque ``tau = a1 a + a2 b + a3 c + a4`` (eq. 2.10) is an affine expression.
Torque rows are scaled by ``tau_max`` (ANCHORS.md, fact 1).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from testbed.errors import ConfigError, PathError, PlanningError
from testbed.trajectory import Plan

if TYPE_CHECKING:
    from testbed.path import JointPath
    from testbed.robot import Robot

QDD_MAX = (60.0, 60.0, 60.0, 30.0, 30.0, 30.0)  # rad/s^2, thesis Sec. 3.1.2
GAP_TOL = 1e-6  # max |c - sqrt(b)| accepted (issue: exactness)
SLACK_REL = 1e-4  # a grid point with sqrt(b) - c above this fraction of sqrt(b) is restored
TORQUE_TOL = 1e-6  # relative torque overrun accepted (solver feasibility tolerance)
MAX_RESTORATIONS = 5
# Feasibility tighter than the gap: near rest c ~ sqrt(b) is small, and an error e in c^2 <= b
# shows up as e / (2c) in c.
CLARABEL_OPTS = {"tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-10, "max_iter": 300}


@dataclass(frozen=True)
class TimeOptimalConfig:
    """Config of the pure time-optimal variant, eq. (2.23).

    Attributes
    ----------
    n : int
        Grid size N (>= 10).
    viscous, coulomb : bool
        Model viscous / Coulomb friction in the plan.
    tau_max : tuple of float or None
        Link-side torque limits, Nm (default: the robot's).
    alpha : float
        Position of ``0+`` / ``1-`` inside the end segments, eq. (2.22). The thesis
        leaves it open ("small"); 0.5 places them mid-segment.
    speed_limits : bool
        Enforce the rated link speeds ``robot.drive.max_speed``: ``b <= (max_speed / |h'|)^2``,
        with ``|h'|`` the largest over the point's two adjacent segments (so the bound holds
        between grid points too).
    """

    n: int = 1200
    viscous: bool = True
    coulomb: bool = True
    tau_max: tuple[float, ...] | None = None
    alpha: float = 0.5
    speed_limits: bool = False


@dataclass(frozen=True)
class AccelConfig(TimeOptimalConfig):
    """Adds the acceleration-limit profile of Fig. 3.1, eq. (3.5).

    Attributes
    ----------
    qdd_max : tuple of float
        Mid-path acceleration limit per joint, rad/s^2.
    s_lo, s_hi : float
        Ends of the ramps.
    ramp : {"cbrt", "linear"}
        ``cbrt``: the bound grows like ``(s / s_lo)^(1/3)`` from exactly zero at
        ``s = 0`` (and mirrored at ``s = 1``): zero acceleration at the ends, a
        finite-time start (``s ~ t^3``) and a t_f that converges with N.
        ``linear``: the literal ramp of Fig. 3.1, kept for comparison; near rest it
        forces ``s_dot ~ s``, so t_f grows with N (ANCHORS.md, fact 5).
    """

    qdd_max: tuple[float, ...] = QDD_MAX
    s_lo: float = 0.02
    s_hi: float = 0.98
    ramp: str = "cbrt"


@dataclass(frozen=True)
class JerkConfig(AccelConfig):
    """Adds the total-jerk penalty with weight ``lam``, eq. (3.13)."""

    lam: float = 0.02


CONFIGS: dict[str, type[TimeOptimalConfig]] = {
    "time-optimal": TimeOptimalConfig,
    "accel": AccelConfig,
    "jerk": JerkConfig,
}


def accel_profile(s: np.ndarray, cfg: AccelConfig) -> np.ndarray:
    """Acceleration-bound profile in [0, 1] over ``s`` (Fig. 3.1), shape (N,)."""
    up = np.clip(s / cfg.s_lo, 0.0, 1.0)
    down = np.clip((1.0 - s) / (1.0 - cfg.s_hi), 0.0, 1.0)
    r = np.minimum(up, down)
    return np.cbrt(r) if cfg.ramp == "cbrt" else r


BYTES_PER_POINT = 60_000  # measured peak memory of a jerk solve per grid point (cvxpy + Clarabel), bytes


def memory_estimate(n: int) -> float:
    """Rough peak memory of a solve on ``n`` grid points, bytes."""
    return float(n) * BYTES_PER_POINT


def _available_memory() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return float("inf")


def _positive_values(name: str, v: object, n_joints: int | None) -> None:
    a = np.asarray(v, float)
    if a.ndim != 1 or (n_joints is not None and a.shape != (n_joints,)) or not np.all(np.isfinite(a)) or np.any(
            a <= 0):
        count = f"{n_joints} " if n_joints is not None else ""
        raise ConfigError(f"{name} must be {count}positive finite values, got {v!r}")


def _validate_fields(cfg: TimeOptimalConfig, n_joints: int | None = None) -> None:
    """Check a planner config; ``n_joints`` also checks the per-joint lengths (at plan time)."""
    if not isinstance(cfg.n, (int, np.integer)) or isinstance(cfg.n, bool) or cfg.n < 10:
        raise ConfigError(f"grid size n must be an integer >= 10, got {cfg.n!r}")
    need, have = memory_estimate(cfg.n), _available_memory()
    if need > 0.5 * have:
        raise ConfigError(f"grid size n = {cfg.n} would need about {need / 2**30:.1f} GiB, more than half of the "
                          f"machine's {have / 2**30:.1f} GiB; use n <= {int(0.5 * have / BYTES_PER_POINT)}")
    if not (0.0 < cfg.alpha < 1.0):
        raise ConfigError(f"alpha must lie in (0, 1), got {cfg.alpha!r}")
    if cfg.tau_max is not None:
        _positive_values("tau_max", cfg.tau_max, n_joints)
    if isinstance(cfg, AccelConfig):
        _positive_values("qdd_max", cfg.qdd_max, n_joints)
        if not (0.0 < cfg.s_lo < cfg.s_hi < 1.0):
            raise ConfigError(f"need 0 < s_lo < s_hi < 1, got s_lo={cfg.s_lo!r}, s_hi={cfg.s_hi!r}")
        if cfg.ramp not in ("cbrt", "linear"):
            raise ConfigError(f"ramp must be 'cbrt' or 'linear', got {cfg.ramp!r}")
    if isinstance(cfg, JerkConfig):
        if not np.isfinite(cfg.lam) or cfg.lam < 0:
            raise ConfigError(f"lam must be a finite non-negative weight, got {cfg.lam!r}")


def _validate(cfg: TimeOptimalConfig, n_joints: int) -> None:
    _validate_fields(cfg, n_joints)


def path_coefficients(
    path: JointPath, robot: Robot, s: np.ndarray, viscous: bool = True, coulomb: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients ``a1..a4`` of eq. (2.9) at ``s``, each shape (N, 6), Nm.

    ``a1 = M h'``, ``a2 = M h'' + C(h, h') h'``, ``a3 = D_v h'``,
    ``a4 = F_C sign(h') + g`` (rotor inertia and friction reflected, see Robot).
    """
    rm = robot.rigid
    h, dh, ddh = path.h(s), path.dh(s), path.ddh(s)
    N, n = h.shape
    if n != len(robot.G):
        raise PathError(f"path has {n} joints, the robot {len(robot.G)}")
    A1, A2, g = np.empty((N, n)), np.empty((N, n)), np.empty((N, n))
    zero = np.zeros(n)
    for k in range(N):
        g[k] = rm.g(h[k])
        A1[k] = rm.rnea(h[k], zero, dh[k], friction=False) - g[k]
        A2[k] = rm.rnea(h[k], dh[k], ddh[k], friction=False) - g[k]
    A3 = rm.D_v * dh if viscous else np.zeros_like(dh)
    A4 = g + (rm.F_C * np.sign(dh) if coulomb else 0.0)
    return A1, A2, A3, A4


def _rows(coef: np.ndarray) -> sp.csr_matrix:
    """Sparse (N*n, N) matrix mapping a per-grid scalar to per-joint rows: row k*n+i = coef[k, i]."""
    N, n = coef.shape
    return sp.csr_matrix(
        (coef.ravel(), (np.arange(N * n), np.repeat(np.arange(N), n))), shape=(N * n, N)
    )


def _objective_weights(s: np.ndarray, alpha: float) -> tuple[np.ndarray, sp.csr_matrix]:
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


def _diagnose_infeasible(s: np.ndarray, A1: np.ndarray, A4: np.ndarray, tm: np.ndarray, at_rest_a_zero: bool) -> str:
    """Name the joint and s where even the slowest motion breaks a torque limit."""
    ratio = np.abs(A4) / tm  # gravity and Coulomb friction: what creeping along the path needs
    bad = np.argwhere(ratio > 1)
    if bad.size:
        k = int(bad[0][0])
        i = int(np.argmax(ratio[k]))
        return (f"joint {i + 1} needs |tau| = {abs(A4[k, i]):.1f} Nm at s = {s[k]:.4f} to hold against gravity "
                f"and friction, above tau_max = {tm[i]:.1f} Nm")
    for k in (0, len(s) - 1):
        lo, hi = -np.inf, np.inf
        for i in range(A1.shape[1]):
            if at_rest_a_zero or abs(A1[k, i]) < 1e-12:
                continue
            r = sorted(((-tm[i] - A4[k, i]) / A1[k, i], (tm[i] - A4[k, i]) / A1[k, i]))
            lo, hi = max(lo, r[0]), min(hi, r[1])
        if lo > hi:
            return f"no pseudo-acceleration leaves rest within the torque limits at s = {s[k]:.4f}"
    return "the torque (and acceleration) limits admit no motion along this path"


@dataclass
class ConvexTopp:
    """Planner strategy: ``ConvexTopp(variant, config).plan(path, robot) -> Plan``."""

    variant: str
    config: TimeOptimalConfig = field(default_factory=TimeOptimalConfig)

    def plan(self, path: JointPath, robot: Robot) -> Plan:
        """Solve the SOCP on a uniform grid of ``config.n`` points and verify exactness.

        Raises
        ------
        PlanningError
            Infeasible limits (naming joint and s), solver failure, or a plan that
            is not exactly feasible after restoration.
        """
        cfg = self.config
        n_j = len(robot.G)
        _validate(cfg, n_j)
        N = int(cfg.n)
        s = np.linspace(0.0, 1.0, N)
        tm = robot.tau_max if cfg.tau_max is None else np.asarray(cfg.tau_max, float)
        check_path(path, robot, s)
        A1, A2, A3, A4 = path_coefficients(path, robot, s, cfg.viscous, cfg.coulomb)
        dh, ddh = path.dh(s), path.ddh(s)
        b_max = speed_bound(path, robot, s) if cfg.speed_limits else None
        accel = isinstance(cfg, AccelConfig)
        slack: np.ndarray = np.zeros(N, bool)
        b0 = np.zeros(N)
        total_compile = total_solve = 0.0
        iters = 0
        restorations = 0
        while True:
            prob, var = self._build(s, A1, A2, A3, A4, dh, ddh, tm, slack, b0, b_max)
            try:
                with warnings.catch_warnings():  # "inaccurate" is checked below, not trusted
                    warnings.simplefilter("ignore", UserWarning)
                    prob.solve(solver=cp.CLARABEL, accept_unknown=True, **CLARABEL_OPTS)
            except cp.error.SolverError as exc:
                raise PlanningError(f"Clarabel failed on the {self.variant} problem (N={N}): {exc}") from None
            total_compile += float(prob.compilation_time or 0.0)
            total_solve += float(prob.solver_stats.solve_time or 0.0)
            iters += int(prob.solver_stats.num_iters or 0)
            sm = prob.size_metrics
            sizes = {"variables": int(sm.num_scalar_variables), "equalities": int(sm.num_scalar_eq_constr),
                     "inequalities": int(sm.num_scalar_leq_constr), "cones": 2 * N}
            if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
                why = _diagnose_infeasible(s, A1, A4, tm, accel)
                raise PlanningError(f"{self.variant} plan infeasible: {why}")
            if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE, cp.USER_LIMIT) or var["a"].value is None:
                raise PlanningError(f"{self.variant} plan failed: solver status {prob.status!r} (N={N})")
            a, b, c, d = (np.asarray(var[k].value, float) for k in "abcd")
            b = np.maximum(b, 0.0)
            b[[0, -1]] = 0.0  # fixed by equality constraints; drop the solver's 1e-12 residue
            c[[0, -1]] = 0.0
            rb = np.sqrt(b)
            tau = A1 * a[:, None] + A2 * b[:, None] + A3 * rb[:, None] + A4
            gap = np.abs(c - rb)
            ratio = float(np.max(np.abs(tau) / tm))
            over = np.max(np.abs(tau) / tm, axis=1) > 1 + TORQUE_TOL
            new = ((rb - c > SLACK_REL * rb) | over) & (rb - c > 0) & ~slack
            new[[0, -1]] = False
            if not new.any() or restorations >= MAX_RESTORATIONS:
                break
            # Relaxation slack (ANCHORS fact 3): bound sqrt(b) by its tangent at b0 there.
            slack |= new
            b0 = np.where(slack, np.maximum(b, 1e-12), 0.0)
            restorations += 1
        gap_max = float(gap.max())
        if gap_max > GAP_TOL or ratio > 1 + TORQUE_TOL:
            k = int(np.argmax(gap))
            raise PlanningError(
                f"{self.variant} plan not exactly feasible after {restorations} restorations: "
                f"max |c - sqrt(b)| = {gap_max:.3g} at s = {s[k]:.4f}, max |tau/tau_max| = {ratio:.6f}"
            )
        plan = Plan(path=path, variant=self.variant, config=cfg, s=s, a=a, b=b, c=c, d=d, tau=tau,
                    t=np.zeros(N), t_f=0.0, status=str(prob.status), solve_s=total_solve,
                    compile_s=total_compile, iterations=iters, restorations=restorations,
                    gap_c_sqrt_b=gap_max, feas_residual=0.0, torque_ratio=ratio, sizes=sizes)
        plan.t = plan.segment_times()
        plan.t_f = float(plan.t[-1])
        plan.feas_residual = feasibility_residual(plan, robot)
        return plan

    def _build(self, s, A1, A2, A3, A4, dh, ddh, tm, slack, b0, b_max=None):
        cfg = self.config
        N, n = A1.shape
        a, b, c, d = cp.Variable(N), cp.Variable(N), cp.Variable(N), cp.Variable(N)
        var = {"a": a, "b": b, "c": c, "d": d}
        Sa, Sb = _rows(A1 / tm), _rows(A2 / tm)
        a3 = A3 / tm
        a3p, a3m = np.maximum(a3, 0), np.maximum(-a3, 0)
        m = slack[:, None]
        rb0 = np.sqrt(b0)[:, None]
        inv = np.where(m, 1.0 / (2 * np.maximum(rb0, 1e-12)), 0.0)
        Sc_up = _rows(np.where(m, -a3m, a3))
        Sc_lo = _rows(np.where(m, a3p, a3))
        Sbt_up = _rows(a3p * inv)
        Sbt_lo = _rows(-a3m * inv)
        k_up = ((A4 / tm) + np.where(m, a3p * rb0 / 2, 0.0)).ravel()
        k_lo = ((A4 / tm) - np.where(m, a3m * rb0 / 2, 0.0)).ravel()
        base = Sa @ a + Sb @ b
        cons = [
            base + Sc_up @ c + Sbt_up @ b + k_up <= 1.0,
            base + Sc_lo @ c + Sbt_lo @ b + k_lo >= -1.0,
            b[0] == 0, b[N - 1] == 0, c[0] == 0, c[N - 1] == 0,
            b[1:] - b[:-1] == cp.multiply(np.diff(s), a[1:] + a[:-1]),
            cp.SOC(b + 1, cp.vstack([2 * c, b - 1])),
        ]
        if b_max is not None:  # at the points, and at the segment midpoints of the quadratic b(s)
            ds = np.diff(s)
            b_mid = (b[1:] + b[:-1]) / 2 + cp.multiply(ds / 4, a[:-1] - a[1:])
            cons += [b <= b_max, b_mid <= np.minimum(b_max[1:], b_max[:-1])]
        w, P = _objective_weights(s, cfg.alpha)
        cP, dP = P @ c, P @ d
        cons.append(cp.SOC(cP + dP, cp.vstack([2 * np.ones(N), cP - dP])))
        obj = w @ d
        if isinstance(cfg, AccelConfig):
            qm = np.asarray(cfg.qdd_max, float)
            H1, H2 = _rows(dh / qm), _rows(ddh / qm)
            qdd = H1 @ a + H2 @ b
            bound = np.repeat(accel_profile(s, cfg), n)
            cons += [qdd <= bound, qdd >= -bound]
            if isinstance(cfg, JerkConfig) and cfg.lam > 0:
                e = cp.Variable((N - 1) * n)
                var["e"] = e
                jerk = qdd[n:] - qdd[:-n]
                cons += [jerk <= e, -jerk <= e]
                obj = obj + cfg.lam * cp.sum(e)
        return cp.Problem(cp.Minimize(obj), cons), var


def check_path(path: JointPath, robot: Robot, s: np.ndarray) -> None:
    """Raise :class:`PathError` for a path that does not move or leaves the model's joint ranges."""
    dense = np.linspace(0.0, 1.0, max(4 * len(s), 2000))
    q = path.h(dense)
    if np.max(np.abs(q - q[0])) < 1e-9:
        raise PathError("the path does not move (every joint stays within 1e-9 rad of its start)")
    lo, hi = robot.q_range[:, 0], robot.q_range[:, 1]
    out = (q < lo - 1e-12) | (q > hi + 1e-12)
    if out.any():
        k, j = (int(v) for v in np.argwhere(out)[0])
        lim = lo[j] if q[k, j] < lo[j] else hi[j]
        raise PathError(f"the path leaves joint {j + 1}'s range at s = {dense[k]:.4f}: q{j + 1} = {q[k, j]:.4f} rad, "
                        f"limit {lim:.4f} rad")


def speed_bound(path: JointPath, robot: Robot, s: np.ndarray) -> np.ndarray:
    """Upper bound of ``b`` at each grid point from the rated speeds, shape (N,), (1/s)^2.

    ``|h'|`` is taken as its maximum over the two segments adjacent to the point (sampled at
    8 points each), so that ``|dq| = |h'| sqrt(b) <= max_speed`` holds between the points too.
    """
    vmax = np.asarray(robot.drive.max_speed, float)
    N = len(s)
    fine = np.linspace(0.0, 1.0, 8 * (N - 1) + 1)
    dh = np.abs(path.dh(fine)).reshape(-1, robot.n)
    seg = np.array([dh[8 * j : 8 * j + 9].max(0) for j in range(N - 1)])  # (N-1, n) per segment
    around = np.vstack([seg[:1], np.maximum(seg[:-1], seg[1:]), seg[-1:]])  # (N, n) per point
    with np.errstate(divide="ignore"):
        bound = np.min((vmax / np.maximum(around, 1e-300)) ** 2, axis=1)
    return np.minimum(bound, 1e12)


def speed_ratio(plan: Plan, robot: Robot, Ts: float = 1e-3) -> np.ndarray:
    """Peak ``|dq| / max_speed`` per joint of the plan sampled at ``Ts``, shape (n,)."""
    t = np.arange(0.0, plan.t_f, Ts)
    return np.max(np.abs(plan.motion(t)[1]), axis=0) / np.asarray(robot.drive.max_speed, float)


def feasibility_residual(plan: Plan, robot: Robot) -> float:
    """``max |tau - RNEA(q, dq, ddq)|`` over the moving grid points, Nm.

    RNEA uses the plan's model (its friction switches); the ends, at rest, are left
    out because Coulomb friction at rest is set-valued.
    """
    cfg = plan.config
    rm = robot.rigid
    q, dq, ddq = plan.q, plan.dq, plan.ddq
    res = 0.0
    for k in range(1, plan.n - 1):
        tau = rm.rnea(q[k], dq[k], ddq[k], friction=False)
        if cfg.viscous:
            tau = tau + rm.D_v * dq[k]
        if cfg.coulomb:
            tau = tau + rm.F_C * np.sign(dq[k])
        res = max(res, float(np.max(np.abs(plan.tau[k] - tau))))
    return res


def full_model_torque(plan: Plan, robot: Robot) -> np.ndarray:
    """Torque the full rigid model (all friction) needs for the plan's motion, (N, 6), Nm."""
    A1, A2, A3, A4 = path_coefficients(plan.path, robot, plan.s, True, True)
    return A1 * plan.a[:, None] + A2 * plan.b[:, None] + A3 * np.sqrt(plan.b)[:, None] + A4


def make_config(variant: str, **kwargs: object) -> TimeOptimalConfig:
    """Build the config of ``variant`` from keyword fields, with clear errors."""
    if variant not in CONFIGS:
        raise ConfigError(f"unknown planner variant {variant!r}; choose from {', '.join(CONFIGS)}")
    cls = CONFIGS[variant]
    fields = set(cls.__dataclass_fields__)
    bad = sorted(set(kwargs) - fields)
    if bad:
        raise ConfigError(f"planner variant {variant!r} has no option(s) {', '.join(bad)}")
    if "tau_max" in kwargs and kwargs["tau_max"] is not None:
        kwargs["tau_max"] = tuple(float(v) for v in kwargs["tau_max"])  # type: ignore[union-attr]
    return replace(cls(), **kwargs)
