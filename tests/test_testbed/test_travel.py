"""Stage 1c (testbed.identify.travel): the travel times as data on stage 1b's posterior, checked against the
closed-form Gaussian posterior on times that are linear in the parameters (an analytic case)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from testbed.identify import travel
from testbed.model.robot import Robot

N_T = 12  # the twelve targets (comparison.json's travel times)


@pytest.fixture(scope="module")
def robot():
    return Robot.load()


def _synthetic(robot, seed):
    """A Gaussian on the stage-1 names well inside its bounds (correlated), and linear times of rank 2."""
    from testbed.identify.posterior import load

    post = load(Path(robot.path))
    real = travel.Gaussian.of(post["stage1"])
    rng = np.random.default_rng(seed)
    P = len(real.names)
    lo, hi = real.lo, real.hi
    z0 = lo + (0.35 + 0.3 * rng.random(P)) * (hi - lo)
    sd = (hi - lo) / 40
    C = np.corrcoef(rng.standard_normal((P, 3 * P)))
    cov = C * np.outer(sd, sd)
    g = travel.Gaussian(real.names, z0, cov, real.log, lo, hi)
    A = rng.standard_normal((N_T, 2)) @ rng.standard_normal((2, P)) / sd[None]  # log-time per coordinate
    target = z0 + sd * rng.standard_normal(P) * 1.5
    from testbed.identify.prior import DEFAULT_PRIOR

    model = travel.Model(robot.path, DEFAULT_PRIOR, np.asarray(post["values"]), g)
    return model, A, target


@pytest.mark.parametrize("seed", [3, 11])
def test_the_update_is_the_gaussian_posterior_where_the_times_are_linear(robot, monkeypatch, seed):
    """With log-times linear in the coordinates, ``r = A (z - z*)`` of rank 2 (no speed wall), stage 1c's answer
    along its two directions is the exact posterior mean ``z0 + S A^T (A S A^T + sigma^2 I)^-1 A (z* - z0)``, and
    its covariance the exact posterior covariance; the objective falls from its value at stage 1b's answer."""
    model, A, target = _synthetic(robot, seed)

    def linear(args):
        _, z, _, _ = args
        return np.concatenate([A @ (z - target), np.zeros(2 * robot.n)])

    monkeypatch.setattr(travel, "_residuals_at", linear)
    u = travel.fit_alpha(model, None)
    S, z0, s2 = model.post.cov, model.post.z, travel.TIME_SIGMA ** 2
    K = S @ A.T @ np.linalg.inv(A @ S @ A.T + s2 * np.eye(N_T))
    z_exact = z0 + K @ A @ (target - z0)
    sd = np.sqrt(np.diag(S))
    assert np.max(np.abs(u.z - z_exact) / sd) < 1e-3, np.max(np.abs(u.z - z_exact) / sd)
    cov_exact = S - K @ A @ S
    assert np.allclose(u.posterior.cov, cov_exact, atol=1e-8 * np.max(np.abs(S)))
    assert u.cost < u.cost0 and not u.at_bound
    assert np.allclose(u.directions.jacobian, A, rtol=1e-6, atol=1e-6 * np.max(np.abs(A)))
    assert u.directions.singular[2] < 1e-6 * u.directions.singular[0]  # rank 2: two directions carry it all


def test_the_directions_lengthen_the_time_optimal_plan_and_are_one_standard_deviation(robot, monkeypatch):
    """Each direction is ``L v`` (``L L^T = cov``, ``v`` a unit right singular vector of the whitened Jacobian):
    its Mahalanobis length is 1, and it is signed to lengthen the first target (the time-optimal plan)."""
    model, A, target = _synthetic(robot, 5)
    monkeypatch.setattr(travel, "_residuals_at",
                        lambda a: np.concatenate([A @ (a[1] - target), np.zeros(2 * robot.n)]))
    d = travel.directions(model, None)
    inv = np.linalg.inv(model.post.cov)
    for j in range(d.D.shape[1]):
        assert d.D[:, j] @ inv @ d.D[:, j] == pytest.approx(1.0, rel=1e-6)
        assert A[0] @ d.D[:, j] > 0


def test_a_path_that_cannot_be_planned_at_the_answer_is_refused_by_name(robot, monkeypatch):
    from testbed.errors import PlanningError

    model, A, target = _synthetic(robot, 7)
    monkeypatch.setattr(travel, "_residuals_at", lambda a: np.full(N_T + 2 * robot.n, travel.PENALTY))
    with pytest.raises(PlanningError, match="stage 1c: the folder's path cannot be planned"):
        travel.directions(model, None)


def test_the_shipped_posterior_is_stage_1b_s_updated_by_the_times(robot):
    """The shipped posterior file keeps stage 1b's fit (``stage1_gains``) beside its update by the travel times
    (``stage1``, what the ensemble draws from): the update moves the mean by less than two of stage 1b's standard
    deviations (Mahalanobis), and only shrinks the uncertainty (``cov_1b - cov`` positive semidefinite, as a
    Gaussian update must)."""
    from testbed.identify.posterior import load

    post = load(Path(robot.path))
    g, u = travel.Gaussian.of(post["stage1_gains"]), travel.Gaussian.of(post["stage1"])
    assert g.names == u.names
    dz = u.z - g.z
    m = float(np.sqrt(dz @ np.linalg.solve(g.cov, dz)))
    assert 0.0 < m < 2.0, m
    w = np.linalg.eigvalsh(0.5 * ((g.cov - u.cov) + (g.cov - u.cov).T))
    assert w.min() > -1e-9 * np.abs(g.cov).max(), w.min()
    assert np.trace(u.cov) < np.trace(g.cov)
