"""What the printed gains determine: the robot's home quantities, estimated with intervals (stage 1a).

At rest at home, the thesis's gains see a linear motor-side model: the motor-side inertia
``M_m = G^-1 M(q_home) G^-1 + J_m`` (6x6), the gravity stiffness ``K_g = G^-1 dg/dq G^-1`` (row and
column 1 zero: joint 1 is vertical) and the damping that ``satur`` linearizes,
``D(t) = D_v / G^2 + F_C / G * dsatur(dtheta_d(t), eta)``: viscous and Coulomb friction at once,
told apart by the two printed ``eta``. ATV's ``K1(0), K2(0)`` integrate that damping over the first
few hundred ticks as the reference leaves rest (the thesis's forward-Euler synthesis, Ch. 4 weights);
the PWA region-1 gains are a continuous LQR at rest (Ch. 5 weights) and do not depend on the path.

This *effective home model* (48 numbers) reproduces the real syntheses on the full rigid model to
1-2 % (measured, ``tests/test_testbed/test_identify.py``), so its quantities are what the gains can fix. They are
fitted to the six printed matrices, each weighted by its path uncertainty (:func:`target_weights`),
at every start of a family of ways to leave rest (:data:`FAMILY`); the interval of each quantity
combines the fit's covariance with its spread over the family.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field, replace

import numpy as np
import pinocchio as pin
from scipy.linalg import solve_continuous_are
from scipy.optimize import least_squares

from controllers.atv import ATVConfig, affine_lq
from controllers.base import weight
from controllers.pwa import PWAConfig
from testbed.model.robot import Robot
from testbed.util import dsatur

HORIZON = 300  # ticks of K(0)'s backward recursion (converged to 1e-3 of 600 ticks, test)
ETAS = (25.0, 5.0)
PWA_ETA = PWAConfig().eta  # the PWA synthesis's satur parameter (its config's default)
KG_SCALE = 100.0  # Nm/rad: the link-side gravity stiffness in optimizer units
Z_SIGMA = 1.645  # the intervals are 90 % (two-sided): 1.645 sigma, plus the spread over the family
REG = 0.02  # weight of one optimizer unit of departure from the prior's home quantities
ROW_WEIGHT = 0.1  # weight of the row-scaled residuals (the small entries and their signs)
WEIGHT_FLOOR = 0.01  # the smallest path uncertainty a target is credited with (1 % of its norm)
TARGETS = ("atv_k1_eta25", "atv_k2_eta25", "atv_k1_eta5", "atv_k2_eta5", "pwa_kpos_1", "pwa_kvel_1")


@dataclass(frozen=True)
class Targets:
    """What stage 1a fits, for one robot: the printed matrices, the syntheses' torque weights and each
    target's weight.

    Attributes
    ----------
    printed : dict of str to ndarray
        Per target name (:data:`TARGETS`), the printed (n, n) matrix, motor side (Nm/rad, Nm s/rad).
    R_atv, R_pwa : ndarray, shape (n,)
        The ATV and PWA syntheses' torque weights, 1/Nm^2 (the robot's defaults: what the printed gains were
        synthesized with).
    Ts : float
        The syntheses' servo period, s (the robot's ``servo_period``: the thesis's 1 kHz on the M-16iB).
    weights : dict of str to float
        Per target, one over its path uncertainty (:func:`target_weights`; empty before it).
    """

    printed: dict[str, np.ndarray]
    R_atv: np.ndarray
    R_pwa: np.ndarray
    Ts: float
    weights: dict[str, float] = field(default_factory=dict)

    def weighted(self, weights: dict[str, float]) -> Targets:
        """These targets with ``weights``."""
        return replace(self, weights=dict(weights))

    def only(self, prefix: str) -> Targets:
        """These targets with the weights of the names starting with ``prefix`` alone."""
        return replace(self, weights={t: w for t, w in self.weights.items() if t.startswith(prefix)})


def targets_of(robot: Robot) -> Targets:
    """The stage-1a targets of ``robot``: its folder's printed gains (``printed_gains.json``; one line where it
    has none, or lacks an ``eta`` of :data:`ETAS`) and its LQ torque weights."""
    from testbed.errors import ModelError
    from testbed.model.published import printed_gains_of

    pg = printed_gains_of(robot)
    missing = [eta for eta in ETAS if eta not in pg.atv_k0]
    if missing or pg.pwa_eta != PWA_ETA:
        raise ModelError(f"{pg.file}: identify fits the ATV gains at eta {ETAS} and the PWA gains at eta {PWA_ETA}; "
                         f"the file has ATV at {tuple(pg.atv_k0)} and PWA at {pg.pwa_eta}")
    printed = {f"atv_k{i + 1}_eta{eta:g}": pg.atv_k0[eta][i] for eta in ETAS for i in (0, 1)}
    printed["pwa_kpos_1"], printed["pwa_kvel_1"] = pg.pwa_k1
    return Targets(printed, robot.defaults.R_atv, robot.defaults.R_pwa, float(robot.defaults.servo_period))


@dataclass(frozen=True)
class Start:
    """A way to leave rest: ``prefix`` s of rest first, then the plan with its time scaled by ``scale``."""

    prefix: float = 0.0
    scale: float = 1.0

    @property
    def label(self) -> str:
        """How this start leaves rest, in words (rest prefix in ms, time scale)."""
        return f"rest {1e3 * self.prefix:g} ms, time x{self.scale:g}"


FAMILY = (Start(), Start(0.010), Start(0.030), Start(0.0, 0.8), Start(0.0, 1.25))  # the family


def start_motion(plan: object, start: Start):  # noqa: ANN201 - a motion callable
    """The motion ``t -> (q, dq, ddq, sgn)`` of ``plan`` delayed by the start's prefix and time-scaled."""
    t_f = plan.t_f  # type: ignore[attr-defined]

    def motion(t: np.ndarray) -> tuple[np.ndarray, ...]:
        tt = np.clip((np.asarray(t, float) - start.prefix) / start.scale, 0.0, t_f)
        q, dq, ddq, sgn = plan.motion(tt)  # type: ignore[attr-defined]
        moving = (np.asarray(t) >= start.prefix)[:, None]
        return q, np.where(moving, dq / start.scale, 0.0), np.where(moving, ddq / start.scale**2, 0.0), sgn

    return motion, start.prefix + start.scale * t_f


def speed_profile(plan: object, robot: Robot, start: Start, horizon: int = HORIZON) -> np.ndarray:
    """Motor speeds ``dtheta_d`` of the first ``horizon + 1`` ticks (the robot's servo period) of a start,
    (horizon + 1, n), rad/s."""
    motion, _ = start_motion(plan, start)
    return motion(robot.defaults.servo_period * np.arange(horizon + 1))[1] * robot.G


@dataclass(frozen=True)
class Home:
    """The home quantities, motor side: ``M_m`` (n, n) kg m^2, ``K_g`` (n, n) Nm/rad, and the link-side
    friction ``D_v`` (n,) Nm s/rad, ``F_C`` (n,) Nm with the gear ratios ``G`` (n,)."""

    M_m: np.ndarray
    K_g: np.ndarray
    D_v: np.ndarray
    F_C: np.ndarray
    G: np.ndarray

    def damping(self, dtheta: np.ndarray, eta: float) -> np.ndarray:
        """Motor-side damping of the satur linearization at speeds ``dtheta`` (..., n), Nm s/rad."""
        return self.D_v / self.G**2 + self.F_C / self.G * dsatur(dtheta, eta)


def home_of(robot: Robot) -> Home:
    """The home quantities of a (physical) robot model."""
    rm, G = robot.rigid, robot.G
    q = robot.home_q
    dg = pin.computeGeneralizedGravityDerivatives(rm.model, rm.new_data(), q)
    return Home(rm.M(q) / np.outer(G, G), 0.5 * (dg + dg.T) / np.outer(G, G), rm.D_v.copy(), rm.F_C.copy(), G.copy())


class Coordinates:
    """Optimizer coordinates ``z`` (48,) of home quantities, scaled on the prior's.

    ``M_m = S L L^T S`` (``S`` the prior's square-root diagonal, ``L`` lower triangular with a log
    diagonal: positive definite), ``K_g`` link side over :data:`KG_SCALE` (the upper triangle of rows
    and columns 2..n), ``log D_v``, ``log F_C``.
    """

    def __init__(self, prior: Home) -> None:
        self.prior, self.G = prior, prior.G
        self.n = n = len(prior.G)
        self.S = np.sqrt(np.diag(prior.M_m))
        self.tril = np.tril_indices(n)
        self.iu = np.triu_indices(n - 1)
        self.size = n * (n + 1) // 2 + (n - 1) * n // 2 + 2 * n
        self.z0 = self.pack(prior)

    def pack(self, h: Home) -> np.ndarray:
        """The unconstrained coordinates ``z`` of home quantities ``h`` (log-Cholesky of the scaled inertia, ...)."""
        L = np.linalg.cholesky(h.M_m / np.outer(self.S, self.S))
        L[np.diag_indices(self.n)] = np.log(np.diag(L))
        Kl = h.K_g * np.outer(self.G, self.G) / KG_SCALE
        return np.r_[L[self.tril], Kl[1:, 1:][self.iu], np.log(h.D_v), np.log(h.F_C)]

    def unpack(self, z: np.ndarray) -> Home:
        """The home quantities of coordinates ``z`` (the inverse of :meth:`pack`)."""
        n = self.n
        a, b = n * (n + 1) // 2, n * (n + 1) // 2 + (n - 1) * n // 2
        L = np.zeros((n, n))
        L[self.tril] = z[:a]
        L[np.diag_indices(n)] = np.exp(np.diag(L))
        S5 = np.zeros((n - 1, n - 1))
        S5[self.iu] = z[a:b]
        S5 = S5 + np.triu(S5, 1).T
        Kl = np.zeros((n, n))
        Kl[1:, 1:] = S5 * KG_SCALE
        return Home((L @ L.T) * np.outer(self.S, self.S), Kl / np.outer(self.G, self.G), np.exp(z[b:b + n]),
                    np.exp(z[b + n:b + 2 * n]), self.G)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Box around the prior: 3 e-folds on the inertia scale, 2 on its shape, +-2000 Nm/rad on the
        gravity stiffness, 5 e-folds on the friction (a search box, not a physical bound: stage 1b
        holds the physics)."""
        n = self.n
        diag = np.zeros(n * (n + 1) // 2, bool)
        diag[[i * (i + 1) // 2 + i for i in range(n)]] = True
        w = np.r_[np.where(diag, 3.0, 2.0), np.full((n - 1) * n // 2, 20.0), np.full(2 * n, 5.0)]
        return self.z0 - w, self.z0 + w

    def quantities(self, z: np.ndarray) -> np.ndarray:
        """The home quantities as one vector: ``M_m`` upper triangle (kg m^2), ``K_g`` link side rows and
        columns 2..n upper triangle (Nm/rad), ``D_v`` (Nm s/rad), ``F_C`` (Nm); (48,)."""
        h = self.unpack(z)
        iu6 = np.triu_indices(self.n)
        Kl = h.K_g * np.outer(self.G, self.G)
        return np.r_[h.M_m[iu6], Kl[1:, 1:][self.iu], h.D_v, h.F_C]

    def quantity_names(self) -> list[str]:
        """Names of the home quantities in report order: ``M_m[i,j]``, ``K_g[i,j]``, ``D_v[i]``, ``F_C[i]``."""
        iu6 = np.triu_indices(self.n)
        return ([f"M_m[{i + 1},{j + 1}]" for i, j in zip(*iu6)] + [f"K_g[{i + 2},{j + 2}]" for i, j in zip(*self.iu)]
                + [f"D_v[{i + 1}]" for i in range(self.n)] + [f"F_C[{i + 1}]" for i in range(self.n)])


def _state_matrices(h: list[Home], damping: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Continuous ``A`` (b, m, 2n, 2n) and ``B`` (b, 2n, n) of homes ``h`` with damping (b, m, n)."""
    b, m, n = damping.shape
    Minv = np.array([np.linalg.inv(x.M_m) for x in h])
    A = np.zeros((b, m, 2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -(Minv @ np.array([x.K_g for x in h]))[:, None]
    A[..., n:, n:] = -Minv[:, None] * damping[:, :, None, :]
    B = np.zeros((b, 2 * n, n))
    B[:, n:] = Minv
    return A, B


def atv_k0(homes: list[Home], dtheta: np.ndarray, eta: float, R: np.ndarray, Ts: float
           ) -> tuple[np.ndarray, np.ndarray]:
    """``K1(0), K2(0)`` of the thesis's ATV synthesis (forward Euler at period ``Ts`` s, Ch. 4 weights) on
    effective home models, one per home (a batch), along the speeds ``dtheta`` (H + 1, n), torque weights ``R``
    (n,); each (b, n, n)."""
    n = len(homes[0].G)
    H = len(dtheta) - 1
    damping = np.array([h.damping(dtheta[:H], eta) for h in homes])
    A, B = _state_matrices(homes, damping)
    Ad = np.eye(2 * n) + Ts * A
    Bd = np.broadcast_to(Ts * B[:, None], (len(homes), H, 2 * n, n))
    cfg = ATVConfig()  # the ATV synthesis's own weights (thesis Sec. 4.3)
    q1, q2 = weight("Q_pos", cfg.Q_pos, n), weight("Q_vel", cfg.Q_vel, n)
    Q = np.diag(np.r_[q1, q2])
    Qf = np.diag(np.r_[cfg.Qf_pos_scale * q1, cfg.Qf_vel_scale * q2])
    Kbar, _ = affine_lq(Ad, Bd, np.zeros((len(homes), H, 2 * n)), Q, np.diag(R), Qf)
    return Kbar[:, 0, :, :n], Kbar[:, 0, :, n:2 * n]


def pwa_region1(h: Home, R_pwa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PWA region-1 gains ``K_1^pos, K_1^vel`` (continuous LQR at rest, Ch. 5 weights, torque weights
    ``R_pwa`` (n,)) of a home model."""
    n = len(h.G)
    A, B = _state_matrices([h], h.damping(np.zeros(n), PWA_ETA)[None, None])
    cfg = PWAConfig()  # the PWA synthesis's own weights (thesis Sec. 5.5.3)
    Q = np.diag(np.r_[weight("Q_pos", cfg.Q_pos, n), weight("Q_vel", cfg.Q_vel, n)])
    R = np.diag(R_pwa)
    P = solve_continuous_are(A[0, 0], B[0], Q, R)
    K = np.linalg.solve(R, B[0].T @ P)
    return K[:, :n], K[:, n:]


def pwa_predict(homes: list[Home], tg: Targets) -> dict[str, np.ndarray]:
    """The PWA targets' predictions for a batch of homes, ``{name: (b, n, n)}``."""
    pw = [pwa_region1(h, tg.R_pwa) for h in homes]
    return {"pwa_kpos_1": np.array([p[0] for p in pw]), "pwa_kvel_1": np.array([p[1] for p in pw])}


def predict(homes: list[Home], dtheta: np.ndarray, tg: Targets) -> dict[str, np.ndarray]:
    """Every target's prediction for a batch of homes with ``tg``'s torque weights, ``{name: (b, n, n)}``."""
    out: dict[str, np.ndarray] = {}
    for eta in ETAS:
        K1, K2 = atv_k0(homes, dtheta, eta, tg.R_atv, tg.Ts)
        out[f"atv_k1_eta{eta:g}"], out[f"atv_k2_eta{eta:g}"] = K1, K2
    return out | pwa_predict(homes, tg)


def rel_fro(K: np.ndarray, K_ref: np.ndarray) -> float:
    """Relative Frobenius error ``||K - K_ref||_F / ||K_ref||_F``."""
    return float(np.linalg.norm(K - K_ref) / np.linalg.norm(K_ref))


def target_weights(prior: Home, profiles: list[np.ndarray], tg: Targets) -> Targets:
    """Each target's weight: one over its path uncertainty, the largest relative change of the prior's
    prediction over the family of starts (``profiles``, the family's speed profiles; the first is the
    nominal start), floored at :data:`WEIGHT_FLOOR`. The PWA gains do not depend on the path: they get
    the floor's weight."""
    preds = [predict([prior], d, tg) for d in profiles]
    out = {}
    for t in TARGETS:
        band = max(rel_fro(p[t][0], preds[0][t][0]) for p in preds[1:]) if len(preds) > 1 else 0.0
        out[t] = 1.0 / max(band, WEIGHT_FLOOR)
    return tg.weighted(out)


def residuals(pred: dict[str, np.ndarray], tg: Targets) -> np.ndarray:
    """Weighted residuals (b, m) of predictions against the printed matrices: entries over the matrix's
    Frobenius norm, and at :data:`ROW_WEIGHT` over the row's diagonal (the small entries' signs)."""
    out = []
    for t in (t for t in TARGETS if t in pred):
        T = tg.printed[t]
        D = pred[t] - T
        b = len(D)
        out.append(tg.weights[t] * D.reshape(b, -1) / np.linalg.norm(T))
        out.append(tg.weights[t] * ROW_WEIGHT * (D / np.abs(np.diag(T))[:, None]).reshape(b, -1))
    return np.concatenate(out, axis=1)


@dataclass
class HomeFit:
    """The effective home model fitted at one start.

    Attributes
    ----------
    z : (48,) optimizer coordinates; home : the fitted :class:`Home`
    cost, cost0 : final and initial cost (half the squared residual norm)
    status, nfev : least_squares' status code and evaluations; message : its message
    cov : (48, 48) covariance of ``z`` (Gauss-Newton, residual variance from the fit)
    singular : singular values of the data Jacobian (weighted); fixed : how many exceed the prior's weight
    """

    z: np.ndarray
    home: Home
    cost: float
    cost0: float
    status: int
    message: str
    nfev: int
    cov: np.ndarray
    singular: np.ndarray
    fixed: int


def fit_home(coords: Coordinates, dtheta: np.ndarray, tg: Targets, z_start: np.ndarray | None = None,
             max_nfev: int = 100) -> HomeFit:
    """Fit the effective home model to the printed gains along one start's speeds ``dtheta``.

    Bounded Gauss-Newton (scipy's TRF) with a finite-difference Jacobian computed in one batch
    (:func:`atv_k0` on 49 homes at once), regularized towards the prior's home quantities at
    :data:`REG` per optimizer unit.
    """
    z0 = coords.z0
    lo, hi = coords.bounds()
    step = 1e-6

    def fun(z: np.ndarray) -> np.ndarray:
        r = residuals(predict([coords.unpack(z)], dtheta, tg), tg)[0]
        return np.r_[r, REG * (z - z0)]

    def jac(z: np.ndarray) -> np.ndarray:
        Z = z[None] + step * np.vstack([np.zeros(len(z)), np.eye(len(z))])
        R = residuals(predict([coords.unpack(x) for x in Z], dtheta, tg), tg)
        Jd = (R[1:] - R[0]).T / step
        return np.vstack([Jd, REG * np.eye(len(z))])

    x0 = z0 if z_start is None else np.clip(z_start, lo, hi)
    r0 = fun(x0)
    if z_start is None:  # first the path-independent PWA gains alone (a fast continuous ARE): a near start
        pw = tg.only("pwa")

        def fun_pwa(z: np.ndarray) -> np.ndarray:
            return np.r_[residuals(pwa_predict([coords.unpack(z)], pw), pw)[0], REG * (z - z0)]

        def jac_pwa(z: np.ndarray) -> np.ndarray:
            Z = z[None] + step * np.vstack([np.zeros(len(z)), np.eye(len(z))])
            R = residuals(pwa_predict([coords.unpack(x) for x in Z], pw), pw)
            return np.vstack([(R[1:] - R[0]).T / step, REG * np.eye(len(z))])

        x0 = least_squares(fun_pwa, x0, jac=jac_pwa, bounds=(lo, hi), method="trf", x_scale="jac",
                           max_nfev=max_nfev, xtol=1e-8, ftol=1e-8).x
    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac", max_nfev=max_nfev,
                        xtol=1e-6, ftol=1e-6)
    J = jac(sol.x)
    m_data = J.shape[0] - len(z0)
    dof = max(m_data - len(z0), 1)
    s2 = 2.0 * sol.cost / dof
    JtJ = J.T @ J
    cov = s2 * np.linalg.pinv(JtJ)
    sv = np.linalg.svd(J[:m_data], compute_uv=False)
    return HomeFit(sol.x, coords.unpack(sol.x), float(sol.cost), 0.5 * float(r0 @ r0), int(sol.status),
                   str(sol.message), int(sol.nfev), cov, sv, int(np.sum(sv > REG)))


@dataclass
class HomeEstimate:
    """Stage 1a: the home quantities with their intervals.

    Attributes
    ----------
    names : list of str; value : (48,) at the nominal start; half : (48,) interval half-widths
    sigma, spread : (48,) the fit's standard deviation and half the range over the starts
    cov : (48, 48) the quantities' covariance: the fit's plus the starts' second moment about the nominal
        (the correlations matter: the gains fix the rest damping ``D_v + F_C G dsatur`` far better than
        either term)
    fits : the fit at each start of the family (the first is the nominal)
    targets : the printed matrices with their weights; starts : the family
    """

    names: list[str]
    value: np.ndarray
    half: np.ndarray
    sigma: np.ndarray
    spread: np.ndarray
    cov: np.ndarray
    fits: list[HomeFit]
    targets: Targets
    starts: tuple[Start, ...]
    coords: Coordinates

    @property
    def home(self) -> Home:
        """The home quantities of the first (nominal) start's fit."""
        return self.fits[0].home


def _fit_from(args: tuple[Coordinates, np.ndarray, Targets, np.ndarray]) -> HomeFit:
    coords, dtheta, tg, z_start = args
    return fit_home(coords, dtheta, tg, z_start=z_start)


def estimate_home(plan: object, robot_prior: Robot, tg: Targets, starts: tuple[Start, ...] = FAMILY,
                  executor: Executor | None = None) -> HomeEstimate:
    """Fit the effective home model at every start; value and covariance at the first (nominal),
    interval ``1.645 sigma + half the spread over the starts`` per quantity. The other starts' fits begin at
    the nominal fit and are independent of each other: with ``executor`` they run on its workers (the same
    numbers: each fit is deterministic wherever it runs)."""
    prior = home_of(robot_prior)
    coords = Coordinates(prior)
    profiles = [speed_profile(plan, robot_prior, s) for s in starts]
    tg = target_weights(prior, profiles, tg)
    fits = [fit_home(coords, profiles[0], tg)]
    jobs = [(coords, d, tg, fits[0].z) for d in profiles[1:]]
    fits += list(executor.map(_fit_from, jobs)) if executor is not None else [_fit_from(j) for j in jobs]
    q = np.array([coords.quantities(f.z) for f in fits])
    # the quantities' covariance: the map's Jacobian at the nominal fit
    z = fits[0].z
    eps = 1e-6
    Jq = np.array([(coords.quantities(z + eps * e) - q[0]) / eps for e in np.eye(len(z))]).T
    cov_fit = Jq @ fits[0].cov @ Jq.T
    sigma = np.sqrt(np.maximum(np.diag(cov_fit), 0.0))
    spread = 0.5 * (q.max(0) - q.min(0))
    dev = q[1:] - q[0]
    cov = cov_fit + (dev.T @ dev) / max(len(dev), 1)
    return HomeEstimate(coords.quantity_names(), q[0], Z_SIGMA * sigma + spread, sigma, spread, cov, fits, tg,
                        starts, coords)
