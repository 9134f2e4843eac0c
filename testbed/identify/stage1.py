"""Stage 1b: the physically consistent parameters closest to the prior that reproduce the home quantities.

Regularized, bounded least squares over the rigid model's parameters (link inertials, the payload's
turn, rotor inertias, viscous and Coulomb friction): the data are the six printed gain matrices with
stage 1a's weights, predicted by the effective home model of the candidate's home quantities; each
parameter's departure from the prior counts one per quarter of its prior range (log scale for
positive quantities), and the moving arm's mass is held in the prior's range by a penalty that is
zero inside. Stage 1a's unconstrained home quantities, set against these, show what the physics
cannot reach. The singular vectors of the weighted data Jacobian
tell which parameter combinations the gains fix (singular value above the prior's weight, 1) and
which stay at the prior: the base parameters of the home pose in the Gautier-Khalil sense.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from testbed.errors import TestbedError
from testbed.identify.home import Z_SIGMA, HomeEstimate, home_of, predict, residuals
from testbed.identify.params import ModelParams
from testbed.identify.prior import Prior

AT_BOUND = 0.01  # a parameter within this fraction of its range (log range for positive ones) of a bound
STAGE1_NAMES_EXCLUDE = ("spring",)  # stage 2's
ARM_WEIGHT = 10.0  # residual per kg of arm mass outside the prior's range


def stage1_names(prior: Prior) -> list[str]:
    """The rigid model's parameters (everything but the springs)."""
    return [n for n in prior.names if not n.startswith(STAGE1_NAMES_EXCLUDE)]


class Scaling:
    """Optimizer coordinates of named parameters: log for positive ones, linear otherwise, with the
    prior's bounds and regularization widths (a quarter of the prior range)."""

    def __init__(self, prior: Prior, names: list[str]) -> None:
        self.names = names
        ps = [prior[n] for n in names]
        self.log = np.array([p.log for p in ps])
        f = lambda v: np.where(self.log, np.log(np.maximum(v, 1e-300)), v)  # noqa: E731
        self.f = f
        self.lo = f(np.array([p.lo for p in ps]))
        self.hi = f(np.array([p.hi for p in ps]))
        self.z0 = f(np.array([p.value for p in ps]))
        self.width = (self.hi - self.lo) / 4.0

    def to_z(self, v: np.ndarray) -> np.ndarray:
        """Fit coordinates of physical values ``v`` (log where the parameter is log-scaled)."""
        return self.f(np.asarray(v, float))

    def from_z(self, z: np.ndarray) -> np.ndarray:
        """Physical values of fit coordinates ``z`` (the inverse of :meth:`to_z`)."""
        return np.where(self.log, np.exp(z), z)

    def position(self, z: np.ndarray) -> np.ndarray:
        """Where each coordinate sits in its range: 0 at the lower bound, 1 at the upper."""
        return (z - self.lo) / (self.hi - self.lo)


@dataclass
class Stage1Result:
    """The rigid model's parameters after stage 1b.

    Attributes
    ----------
    names : the parameters; value : (P,) physical values; z : their optimizer coordinates
    status, message, nfev, wall_s : the optimizer's report
    cost, cost0 : final and initial cost; data_cost : the home-quantity part of ``cost``
    singular : (P,) singular values of the weighted data Jacobian; vectors : (P, P) right singular vectors
    fixed : how many combinations the data fixes (singular value > 1, the prior's weight)
    interval : (P, 2) the parameters' 90 % intervals (covariance of the fit), physical units
    at_bound : names within :data:`AT_BOUND` of a bound; profiles : their conditional cost profiles
    cov : (P, P) the fit's covariance in the optimizer coordinates ``z``; log : (P,) which coordinates are
    ``log`` of the value; z_lo, z_hi : (P,) the bounds in those coordinates (the ensemble draws from these)
    """

    names: list[str]
    value: np.ndarray
    z: np.ndarray
    status: int
    message: str
    nfev: int
    wall_s: float
    cost: float
    cost0: float
    data_cost: float
    singular: np.ndarray
    vectors: np.ndarray
    fixed: int
    interval: np.ndarray
    at_bound: list[str]
    profiles: dict[str, list[tuple[float, float]]]
    cov: np.ndarray
    log: np.ndarray
    z_lo: np.ndarray
    z_hi: np.ndarray


def objective_rows(mp: ModelParams, est: HomeEstimate, dtheta: np.ndarray, names: list[str],
                   sc: Scaling | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """Stage 1b's residual rows at a batch of coordinates ``Z`` (B, P) of ``names``: the home quantities' data
    rows, the prior's rows (one per quarter of its range) and the arm-mass penalty, shape (B, rows); the other
    parameters at the prior's values."""
    prior = mp.prior
    sc = sc if sc is not None else Scaling(prior, names)
    pos = mp.positions(names)
    full0 = prior.values()
    arm = prior.arm_mass
    tg = est.targets

    def values(z: np.ndarray) -> np.ndarray:
        v = full0.copy()
        v[pos] = sc.from_z(z)
        return v

    def rows(Z: np.ndarray) -> np.ndarray:
        robots = [mp.robot_of(values(z)) for z in Z]
        data = residuals(predict([home_of(rb) for rb in robots], dtheta, tg), tg)
        pen = np.array([[ARM_WEIGHT * (max(0.0, rb.arm_mass - arm.hi) + max(0.0, arm.lo - rb.arm_mass))]
                        for rb in robots])
        return np.hstack([data, (Z - sc.z0) / sc.width, pen])

    return rows


def interval(z: np.ndarray, cov: np.ndarray, lo: np.ndarray, hi: np.ndarray, values: Callable[[np.ndarray], np.ndarray],
             z_sigma: float = Z_SIGMA) -> np.ndarray:
    """(P, 2) each parameter's interval in physical units (``values`` of coordinates): the coordinates ``z`` plus
    and minus ``z_sigma`` standard deviations of ``cov``, inside the bounds ``lo``, ``hi``."""
    sz = z_sigma * np.sqrt(np.maximum(np.diag(cov), 0.0))
    return np.column_stack([values(np.maximum(z - sz, lo)), values(np.minimum(z + sz, hi))])


def data_cost(mp: ModelParams, est: HomeEstimate, dtheta: np.ndarray, names: list[str], z: np.ndarray
              ) -> tuple[float, float]:
    """Stage 1b's objective at the coordinates ``z`` of ``names``: (its data part, the whole), each ``0.5 |r|^2``
    (:class:`Stage1Result`'s ``data_cost`` and ``cost`` at its answer)."""
    r = objective_rows(mp, est, dtheta, names)(np.asarray(z, float)[None])[0]
    nq = len(r) - len(names) - 1
    return 0.5 * float(r[:nq] @ r[:nq]), 0.5 * float(r @ r)


def fit_physical(mp: ModelParams, est: HomeEstimate, dtheta: np.ndarray, max_nfev: int = 60,
                 floor: dict[str, float] | None = None) -> Stage1Result:
    """Fit the rigid model's parameters to the printed gains, through the effective home model of the
    model's home quantities (:func:`~testbed.identify.home.home_of`, :func:`~testbed.identify.home.predict`)
    along the nominal start's speeds ``dtheta``, with ``est``'s target weights (see the module doc).
    ``floor``: lower bounds that tighten the prior's (by name, physical units), such as the rotor inertias the
    thesis's PID is stable on (:func:`testbed.identify.posterior.rotor_floor`)."""
    prior = mp.prior
    names = stage1_names(prior)
    sc = Scaling(prior, names)
    for name, v in (floor or {}).items():
        k = names.index(name)
        sc.lo[k] = max(sc.lo[k], float(np.log(v) if sc.log[k] else v))
        if sc.lo[k] >= sc.hi[k]:
            raise TestbedError(f"stage 1b: the floor {v:g} of {name} is above its prior's upper bound")
    rows = objective_rows(mp, est, dtheta, names, sc)
    step = 1e-6

    def fun(z: np.ndarray) -> np.ndarray:
        return rows(z[None])[0]

    def jac(z: np.ndarray) -> np.ndarray:
        R = rows(z[None] + step * np.vstack([np.zeros(len(z)), np.eye(len(z))]))
        return (R[1:] - R[0]).T / step

    t0 = time.perf_counter()
    lo, hi = sc.lo, sc.hi
    x0 = np.clip(sc.z0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    r0 = fun(x0)
    try:
        sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale="jac", max_nfev=max_nfev,
                            xtol=1e-6, ftol=1e-6)
    except np.linalg.LinAlgError as exc:  # pragma: no cover - a model the bounds should exclude
        raise TestbedError(f"stage 1b failed: {exc}") from None
    nq = len(r0) - len(names) - 1
    J = sol.jac
    _, s, Vt = np.linalg.svd(J[:nq], full_matrices=False)
    dof = max(nq - int(np.sum(s > 1.0)), 1)
    s2 = max(2.0 * float(sol.fun[:nq] @ sol.fun[:nq]) / 2.0 / dof, 1.0)  # the data part's residual variance
    cov = s2 * np.linalg.pinv(J.T @ J)
    place = sc.position(sol.x)
    at_bound = [n for n, p in zip(names, place) if p < AT_BOUND or p > 1 - AT_BOUND]
    profiles = {}
    for n in at_bound:  # the cost along the parameter's range, the others held (a conditional profile)
        k = names.index(n)
        Z = np.repeat(sol.x[None], 7, axis=0)
        Z[:, k] = lo[k] + np.linspace(0.0, 1.0, 7) * (hi[k] - lo[k])
        R = rows(Z)
        profiles[n] = [(float(sc.from_z(z)[k]), 0.5 * float(r @ r)) for z, r in zip(Z, R)]
    rd = sol.fun[:nq]
    return Stage1Result(names, sc.from_z(sol.x), sol.x, int(sol.status), str(sol.message), int(sol.nfev),
                        time.perf_counter() - t0, float(sol.cost), 0.5 * float(r0 @ r0), 0.5 * float(rd @ rd), s,
                        Vt, int(np.sum(s > 1.0)), interval(sol.x, cov, lo, hi, sc.from_z), at_bound, profiles, cov,
                        sc.log, lo, hi)


def combinations(res: Stage1Result, top: int = 3) -> list[dict[str, object]]:
    """The parameter combinations the data fixes (singular value > 1): each as its singular value and
    the ``top`` parameters with the largest weights in it."""
    out = []
    for s, v in zip(res.singular, res.vectors):
        if s <= 1.0:
            break
        k = np.argsort(-np.abs(v))[:top]
        out.append({"singular_value": float(s), "parameters": {res.names[i]: float(v[i]) for i in k}})
    return out
