"""Issue: ATV LQ tracking controller (thesis Ch. 4)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import controllers
from conftest import THESIS
from controllers.atv import affine_lq
from controllers.linearize import continuous_along, finite_difference
from testbed.errors import ConfigError, TrajectoryError


def direct_qp(Ad, Bd, vw, Q, R, Qf, x0):
    """Problem (4.18) as one equality-constrained QP, solved through its KKT system."""
    H, nx, nu = Bd.shape
    nz = H * nu + H * nx  # u_0..u_{H-1}, x_1..x_H
    P = np.zeros((nz, nz))
    q = np.zeros(nz)
    for k in range(H):
        P[k * nu:(k + 1) * nu, k * nu:(k + 1) * nu] = 2 * R
        W = Qf if k == H - 1 else Q
        i = H * nu + k * nx
        P[i:i + nx, i:i + nx] = 2 * W
    A = np.zeros((H * nx, nz))
    b = np.zeros(H * nx)
    for k in range(H):
        r = slice(k * nx, (k + 1) * nx)
        A[r, H * nu + k * nx: H * nu + (k + 1) * nx] = np.eye(nx)
        A[r, k * nu:(k + 1) * nu] = -Bd[k]
        if k == 0:
            b[r] = Ad[0] @ x0 + vw[0]
        else:
            A[r, H * nu + (k - 1) * nx: H * nu + k * nx] = -Ad[k]
            b[r] = vw[k]
    KKT = np.block([[P, A.T], [A, np.zeros((H * nx, H * nx))]])
    sol = np.linalg.solve(KKT, np.r_[-q, b])
    z = sol[:nz]
    cost = 0.5 * z @ P @ z + x0 @ Q @ x0
    return cost, z[:H * nu].reshape(H, nu)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recursion_equals_direct_qp(seed):
    rng = np.random.default_rng(seed)
    H, nx, nu = 8, 4, 2
    Ad = np.eye(nx) + 0.1 * rng.standard_normal((H, nx, nx))
    Bd = 0.1 * rng.standard_normal((H, nx, nu))
    vw = 0.05 * rng.standard_normal((H, nx))
    L = rng.standard_normal((nx, nx))
    Q = L @ L.T + 0.1 * np.eye(nx)
    R = np.diag(rng.uniform(0.5, 2, nu))
    Qf = 10 * Q
    x0 = rng.standard_normal(nx)
    Kbar, P0 = affine_lq(Ad, Bd, vw, Q, R, Qf)
    xb = np.r_[x0, 1.0]
    cost_dp = xb @ P0 @ xb
    cost_qp, u_qp = direct_qp(Ad, Bd, vw, Q, R, Qf, x0)
    assert cost_dp == pytest.approx(cost_qp, rel=1e-8)
    x = x0.copy()
    for k in range(H):  # roll the feedback law out and compare with the QP's open-loop optimum
        u = -Kbar[k] @ np.r_[x, 1.0]
        assert np.allclose(u, u_qp[k], rtol=1e-8, atol=1e-10 * np.abs(u_qp).max())
        x = Ad[k] @ x + Bd[k] @ u + vw[k]


def test_analytic_jacobians_match_finite_differences(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    ks = np.linspace(0, ref.H - 2, 12).astype(int)
    F, A, B = continuous_along(robot.rigid, ref.x_d[ks], ref.u_hold[ks], 5.0)
    for i, k in enumerate(ks):
        Ad_fd, Bd_fd = finite_difference(robot.rigid, ref.x_d[k], ref.u_hold[k], 5.0, ref.Ts)
        Ad = np.eye(12) + ref.Ts * A[i]
        assert np.allclose(Ad, Ad_fd, rtol=1e-6, atol=1e-7 * np.abs(Ad_fd).max())
        assert np.allclose(ref.Ts * B[i], Bd_fd, rtol=1e-6, atol=1e-7 * np.abs(Bd_fd).max())


def discrete_feasible_reference(robot, ref, n_ticks):
    """A reference that the Euler model (4.5) follows exactly: x*_{k+1} = x*_k + Ts f(x*_k, u*_k).

    u*_k is chosen so that the speed follows the plan; the angle then follows Euler's update.
    """
    rm, G, Ts = robot.rigid, robot.G, ref.Ts
    x = np.empty((n_ticks, 12))
    u = np.empty((n_ticks, 6))
    x[0] = ref.x_d[0]
    for k in range(n_ticks - 1):
        q, dq = x[k, :6] / G, x[k, 6:] / G
        ddq = (ref.dtheta_d[k + 1] - x[k, 6:]) / Ts / G
        tau = rm.rnea(q, dq, ddq, friction=False) + rm.friction(dq, eta=5.0)
        u[k] = tau / G
        x[k + 1] = x[k] + Ts * rm.f(x[k], u[k], 5.0)
    u[-1] = u[-2]
    return replace(ref, t=ref.t[:n_ticks], theta_d=x[:, :6], dtheta_d=x[:, 6:], ddtheta_d=ref.ddtheta_d[:n_ticks],
                   u_d=u, u_hold=u, q_d=x[:, :6] / G, H=n_ticks)


def test_v_k_and_w_k_measure_the_reference_infeasibility(robot, plan_of):
    """Perturb one speed sample of a discrete-feasible reference by delta: eq. (4.12) must give
    w_k = -delta at that tick (v_k = 0: positions untouched), and nothing at the ticks before."""
    ref = discrete_feasible_reference(robot, plan_of("jerk").sample(robot), 600)
    k0, delta = 300, np.array([0.02, -0.01, 0.03, 0.0, 0.05, -0.04])  # rad/s, motor side
    dtheta = ref.dtheta_d.copy()
    dtheta[k0 + 1] += delta
    bad = replace(ref, dtheta_d=dtheta)
    ctl = controllers.make("atv", robot, bad, drop_alpha=(), velocity="exact", discretization="euler",
                           coupling="full")
    v, w = ctl.vw[:, :6], ctl.vw[:, 6:]
    assert np.allclose(w[k0], -delta, atol=1e-9)
    assert np.max(np.abs(v[k0])) < 1e-9
    assert np.max(np.abs(ctl.vw[:k0])) < 1e-9  # the ticks before are still feasible
    assert np.max(np.abs(w[k0 + 1])) > 0.5 * np.abs(delta).max()  # and the next tick pays the way back
    # the exact (ZOH) discretization sees the same defect at the same tick, to first order in Ts
    zoh = [controllers.make("atv", robot, r, drop_alpha=(), velocity="exact", discretization="zoh",
                            coupling="full").vw for r in (ref, bad)]
    assert np.allclose(zoh[1][k0, 6:] - zoh[0][k0, 6:], -delta, atol=0.05 * np.abs(delta).max())


def test_closed_loop_on_the_discrete_model(robot, plan_of):
    """Plant = the discrete model (4.5), reference feasible for it: the ATV law tracks to numerical
    noise from an exact start, and regulates an initial offset away."""
    ref = discrete_feasible_reference(robot, plan_of("jerk").sample(robot), 1500)
    ctl = controllers.make("atv", robot, ref, drop_alpha=(), velocity="exact", discretization="euler",
                           coupling="full")  # the thesis's forward-Euler model (4.5) is the plant here
    assert np.max(np.abs(ctl.vw)) < 1e-9 * np.abs(ref.x_d).max()  # v_k, w_k vanish for this reference
    scale = np.abs(ref.x_d).max(0)
    for offset in (0.0, 0.02):
        x = ref.x_d[0].copy()
        x[:6] += offset
        errs = []
        for k in range(ctl.H):
            x = x + ref.Ts * robot.rigid.f(x, ctl(k, x[:6], x[6:]), 5.0)
            errs.append(np.max(np.abs(x - ref.x_d[k + 1]) / scale))
        if offset == 0.0:
            assert max(errs) < 1e-10, max(errs)
        else:
            assert errs[-1] < 0.05 * errs[0]


def test_gains_and_diagnostics(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    ctl = controllers.make("atv", robot, ref)
    syn = ctl.report
    # gains for every moving tick, as PWA and TV-LQR have (the last one ends at the first hold sample)
    assert ctl.K_pos.shape == (ref.H, 6, 6) and syn.gain_matrices == 2 * ref.H
    assert np.all(np.isfinite(ctl.alpha))
    # K1(0), K2(0) diagonals near K_P, K_V (the thesis's Bryson tuning aims for that)
    print("K1(0) diag", np.diag(ctl.K_pos[0]).round(4), "K2(0) diag", np.diag(ctl.K_vel[0]).round(4))
    assert np.all(np.abs(np.diag(ctl.K_pos[0])[:2] / np.array(THESIS.K_P)[:2] - 1) < 0.3)
    assert 0.5 < np.median(syn.sigma_max_pos) / max(THESIS.K_P) < 2
    # the singular values are those of the stored gains (an independent SVD per tick)
    k = ref.H // 2
    assert syn.sigma_max_pos[k] == pytest.approx(np.linalg.norm(ctl.K_pos[k], 2), rel=1e-12)


def test_sharper_satur_makes_the_gains_spikier(robot, plan_of):
    """Thesis Figs. 4.4/4.5: a sharper satur gives gain spikes where a speed crosses zero.

    The spikes scale with the Coulomb friction that satur linearizes. The thesis compares eta = 25 with 5 and
    says the sharper one spikes (qualitatively): on the identified model both peaks grow, K1's by more than
    1.25x (round 4's model: K1 1.43x, K2 1.57x; this round's re-identified model, with its rotor floor and
    friction: K2 1.21x, printed)."""
    ref = plan_of("jerk").sample(robot)
    syn = {eta: controllers.make("atv-thesis", robot, ref, eta=eta).report for eta in (5.0, 25.0, 100.0)}
    k1 = {eta: s.sigma_max_pos.max() for eta, s in syn.items()}
    k2 = {eta: s.sigma_max_vel.max() for eta, s in syn.items()}
    print("max sigma_max(K1)", k1, "max sigma_max(K2)", k2)
    assert k1[5.0] < k1[25.0] < k1[100.0]
    assert k1[25.0] > 1.25 * k1[5.0] and k1[100.0] > 1.25 * k1[5.0]
    assert k2[25.0] > k2[5.0] and k2[100.0] > k2[5.0]  # the thesis's comparison: the sharper satur spikes
    for eta in (25.0, 100.0):  # away from the spikes the gains agree
        assert np.median(syn[eta].sigma_max_pos) == pytest.approx(np.median(syn[5.0].sigma_max_pos), rel=0.05)


def test_bad_input(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    with pytest.raises(ConfigError, match="R must be finite non-negative values"):
        controllers.make("atv", robot, ref, R=(1.0, 1.0, -1.0, 1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="positive definite"):
        controllers.make("atv", robot, ref, R=(1.0, 1.0, 0.0, 1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="Q_pos must be finite non-negative values"):
        controllers.make("atv", robot, ref, Q_pos=(1.0, -1.0, 1.0, 1.0, 1.0, 1.0))
    with pytest.raises(TrajectoryError, match="at least 2 ticks"):
        replace(ref, t=ref.t[:1], theta_d=ref.theta_d[:1], dtheta_d=ref.dtheta_d[:1], ddtheta_d=ref.ddtheta_d[:1],
                u_d=ref.u_d[:1], u_hold=ref.u_hold[:1], q_d=ref.q_d[:1], H=1)
    bad = ref.u_d.copy()
    bad[3, 1] = np.nan
    with pytest.raises(TrajectoryError, match=r"reference u_d \(ticks x joints\) must be finite values; "
                                              r"entry \[3, 1\] is nan"):
        replace(ref, u_d=bad)
    with pytest.raises(ConfigError, match="drop_alpha"):
        controllers.make("atv", robot, ref, drop_alpha=(7,))
