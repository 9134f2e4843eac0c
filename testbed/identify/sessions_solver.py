"""The sessions fits' solver (issue 52): a hypothesis's unknowns (:class:`Space`), the runs' entries and their
finite-difference Jacobian, and one start's Gauss-Newton (:func:`solve`) on the log entries over
:data:`testbed.identify.stage2.SIGMA_ROW` and the priors, inside a trust region. :mod:`testbed.identify.sessions`
states the hypotheses and runs the study; :mod:`testbed.identify.profiles` profiles and polishes its answers."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from testbed.identify.stage2 import SIGMA_ROW

ITERATIONS = 40  # Gauss-Newton steps per start at most
MIN_RADIUS = 1 / 16  # the trust region's least radius (of TRUST): a start that cannot lower the objective there ends
FTOL = 1e-2  # a step that lowers the objective by less than this share of it ends a start (converged)


@dataclass
class Space:
    """A hypothesis's unknowns: stage 2's ``3n + 2``, then its own; their names, the prior's centre and scale, the
    bounds (in the fit's coordinates) and which controllers' runs each moves."""

    names: list[str]
    mu: np.ndarray
    sigma: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    moves: list[set[str]]
    steps: np.ndarray
    trust: np.ndarray

    @property
    def k(self) -> int:
        """The unknowns' count."""
        return len(self.names)



def entries_at(runs: Callable, x: np.ndarray, sp: Space, controllers: Sequence[str]) -> dict[str, np.ndarray]:
    """Log entries per controller at ``x``."""
    y = runs([(x, sp, c) for c in controllers])
    return dict(zip(controllers, y))


def jacobian(runs: Callable, x: np.ndarray, sp: Space, controllers: Sequence[str],
             y0: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per controller, ``d log entries / d x`` (n + 3, k) by forward differences of :attr:`Space.steps` (a step
    that would leave the bounds goes the other way); a coordinate that does not move a controller's runs has a
    zero column without a run."""
    batch, where = [], []
    for i in range(sp.k):
        h = sp.steps[i] if x[i] + sp.steps[i] <= sp.hi[i] else -sp.steps[i]
        xi = x.copy()
        xi[i] += h
        for c in controllers:
            if c in sp.moves[i]:
                batch.append((xi, sp, c))
                where.append((c, i, h))
    y = runs(batch) if batch else np.zeros((0, 0))
    J = {c: np.zeros((len(y0[c]), sp.k)) for c in controllers}
    for (c, i, h), yi in zip(where, y):
        J[c][:, i] = (yi - y0[c]) / h
    return J


def objective_parts(y: dict[str, np.ndarray], target: dict[str, np.ndarray], x: np.ndarray,
                    sp: Space) -> tuple[np.ndarray, np.ndarray]:
    """The normalized residuals: the entries' (``log ours - log thesis`` over :data:`SIGMA_ROW`, in ``target``'s
    rows' order) and the priors' (``(x - mu) / sigma``)."""
    data = np.concatenate([(y[c] - target[c]) / SIGMA_ROW for c in target])
    return data, (x - sp.mu) / sp.sigma


def objective(y: dict[str, np.ndarray], target: dict[str, np.ndarray], x: np.ndarray, sp: Space) -> tuple[float, float]:
    """The whole objective (half the squared normalized residuals, data and priors) and the data's chi-square."""
    d, p = objective_parts(y, target, x, sp)
    return 0.5 * float(d @ d + p @ p), float(d @ d)


def at_bound(sp: Space, x: np.ndarray) -> list[str]:
    """The unknowns of ``sp`` that ``x`` leaves at one of their bounds."""
    return [nm for nm, v, lo, hi in zip(sp.names, x, sp.lo, sp.hi) if v <= lo + 1e-6 or v >= hi - 1e-6]


def solve(runs: Callable, x0: np.ndarray, sp: Space, target: dict[str, np.ndarray], predict: Sequence[str] = (),
          y0: dict[str, np.ndarray] | None = None, J0: dict[str, np.ndarray] | None = None,
          progress: Callable[[str], None] = print, label: str = "") -> dict[str, Any]:
    """One start: Gauss-Newton from ``x0`` on the entries of ``target``'s rows and the priors, at most
    :data:`ITERATIONS` steps. Each step is the bounded linear least squares of the Jacobian inside the trust region
    (the space's ``trust``, :data:`testbed.identify.sessions.TRUST`, times a radius that doubles after a step the
    linear model predicted well and halves after one it did not); the Jacobian is a fresh finite-difference one at
    the start, updated by Broyden's rank-one rule after each step, and made afresh where a step fails. The start has
    converged when a step from a fresh Jacobian lowers the objective by less than :data:`FTOL` of it, or cannot
    lower it. ``predict``: controllers whose entries are computed at the answer without being fitted. ``y0``,
    ``J0``: the entries and Jacobian at ``x0``, if known."""
    from scipy.optimize import lsq_linear

    fitted = list(target)
    ctl = list(dict.fromkeys([*fitted, *predict]))
    x = np.clip(x0, sp.lo, sp.hi)
    y = y0 if y0 is not None else entries_at(runs, x, sp, ctl)
    if any(c not in y for c in ctl):
        y = {**y, **entries_at(runs, x, sp, [c for c in ctl if c not in y])}
    d, p = objective_parts(y, target, x, sp)
    obj = 0.5 * float(d @ d + p @ p)
    J = J0 if J0 is not None else jacobian(runs, x, sp, fitted, y)
    fresh, radius, converged, steps, jacobians = True, 1.0, False, 0, 0 if J0 is not None else 1
    while steps < ITERATIONS:
        A = np.vstack([np.vstack([J[c] for c in fitted]) / SIGMA_ROW, np.diag(1 / sp.sigma)])
        b = -np.r_[d, p]
        dx = lsq_linear(A, b, bounds=(np.maximum(sp.lo - x, -radius * sp.trust),
                                      np.minimum(sp.hi - x, radius * sp.trust))).x
        predicted = obj - 0.5 * float(np.sum((A @ dx - b) ** 2))
        xn = x + dx
        yn = entries_at(runs, xn, sp, ctl)
        dn, pn = objective_parts(yn, target, xn, sp)
        on = 0.5 * float(dn @ dn + pn @ pn)
        if on >= obj:  # the step failed: a smaller one on a fresh Jacobian, or the end
            if fresh and radius <= MIN_RADIUS:
                converged = True
                break
            radius = max(radius / 4, MIN_RADIUS)
            if not fresh:
                J, fresh = jacobian(runs, x, sp, fitted, y), True
                jacobians += 1
            continue
        quality = (obj - on) / max(predicted, 1e-300)
        radius = min(radius * 2, 4.0) if quality > 0.75 else radius / 2 if quality < 0.25 else radius
        for c in fitted:  # Broyden: the Jacobian that maps this step onto the change it made
            J[c] = J[c] + np.outer(yn[c] - y[c] - J[c] @ dx, dx) / float(dx @ dx)
        gain = (obj - on) / obj
        small = gain < FTOL
        x, y, d, p, obj, steps = xn, yn, dn, pn, on, steps + 1
        progress(f"  sessions {label}: step {steps}, objective {obj:.3f}")
        if small:
            if fresh:
                converged = True
                break
            J, fresh = jacobian(runs, x, sp, fitted, y), True
            jacobians += 1
        else:
            fresh = False
    return {"x": x, "y": y, "objective": obj, "chi2": float(d @ d), "converged": converged, "steps": steps,
            "jacobians": jacobians}
