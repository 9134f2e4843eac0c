"""Issue 24: the PWA switching certificate and the H-infinity local controllers, each against an
independent check: numpy eigenvalues of every LMI, random switching simulations, a grid over the 1-DOF
toy's 2x2 Lyapunov matrices, a textbook switched system that diverges, a frequency sweep for the
H-infinity norm, and the mixed H2/H-infinity LMI for the Riccati controller."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.linalg import expm

import controllers
from conftest import cli
from controllers import certify as cert
from controllers.hinf import MixedSynthesis, central, disturbance_bound, hinf_norm
from controllers.pwa import certify


@pytest.fixture(scope="module")
def st():
    from testbed.defaults import setup

    return setup()


@pytest.fixture(scope="module")
def pwa(st):
    return controllers.make("pwa", st.robot, st.reference)


@pytest.fixture(scope="module")
def pwa_cert(pwa):
    return certify(pwa)


def test_default_pwa_is_certified_and_the_numpy_check_confirms_the_margin(pwa, pwa_cert):
    c = pwa_cert
    print(c.status, c.kind, "decay", c.decay_rate, "margin", c.min_margin, c.check)
    assert c.certified and c.kind in ("common", "piecewise")
    # the LMIs' smallest eigenvalue recomputed in numpy from P equals the solver's mu Ts (active constraint)
    assert abs(c.lmi_min_eig - c.solver_lmi_min_eig) <= 1e-6 * abs(c.solver_lmi_min_eig)
    # DESIGN's margin from first principles
    K = np.concatenate([pwa.K_pos, pwa.K_vel], axis=2)
    A_cl = cert.closed_loop_maps(pwa.A, pwa.B, K, pwa.ref.Ts)
    P = c.P if len(c.P) == pwa.L else np.repeat(c.P, pwa.L, axis=0)
    m = min(np.linalg.eigvalsh(P[i] - A_cl[i].T @ P[j] @ A_cl[i])[0] / np.linalg.eigvalsh(P[i])[-1]
            for i, j in c.pairs)
    assert np.isclose(m, c.min_margin, rtol=1e-9) and m > 0
    # V decreases along random switching sequences within the window
    assert c.check["max_V_ratio"] < 1.0
    assert c.decay_rate > 0


def test_closed_loop_maps_are_the_controller_as_it_runs(pwa):
    """``A_cl`` against a direct integration: the continuous model with the torque held over one tick
    (scipy's matrix exponential of the augmented system, then the held-input step by quadrature)."""
    from scipy.integrate import solve_ivp

    K = np.concatenate([pwa.K_pos, pwa.K_vel], axis=2)
    Ts = pwa.ref.Ts
    A_cl = cert.closed_loop_maps(pwa.A, pwa.B, K, Ts)
    rng = np.random.default_rng(1)
    for i in (0, pwa.L // 2, pwa.L - 1):
        e0 = rng.standard_normal(pwa.A.shape[1]) * 1e-3
        u = K[i] @ e0  # u = K e, e = x_d - x: the state deviation dx = -e
        sol = solve_ivp(lambda _t, x, i=i, u=u: pwa.A[i] @ x + pwa.B[i] @ u, (0, Ts), -e0, rtol=1e-12, atol=1e-15)
        assert np.allclose(-sol.y[:, -1], A_cl[i] @ e0, rtol=1e-7, atol=1e-12)


def _liberzon(h: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Two stable modes whose switching can diverge (Liberzon, Switching in Systems and Control, 2003,
    Sec. 1.1; the case the thesis's ref. [46] discusses): each x' = A_i x is a stable focus."""
    A1 = np.array([[-0.1, 1.0], [-2.0, -0.1]])
    A2 = np.array([[-0.1, 2.0], [-1.0, -0.1]])
    return np.array([expm(A1 * h), expm(A2 * h)]), np.array([A1, A2])


def test_unstable_switching_counter_example_is_refused_and_diverges():
    F, A = _liberzon()
    assert np.all(np.linalg.eigvals(A).real < 0)  # both modes stable
    c = cert.certify_maps(F, [(0, 0), (0, 1), (1, 0), (1, 1)], Ts=0.01)
    print(c.status, c.kind, c.reason)
    assert not c.certified and c.status == "not certified" and "no common" in c.reason
    # the state-dependent law that switches to mode 1 in quadrants 2 and 4 and to mode 2 in 1 and 3
    x = np.array([1.0, 0.0])
    for _ in range(5000):
        x = F[0 if x[0] * x[1] < 0 else 1] @ x
    assert np.linalg.norm(x) > 1e3
    # and the dwell time the bound gives is stable for that law held that long: a slower switching decays
    ticks = c.dwell_ticks
    assert ticks is not None and ticks > 1
    x, mode = np.array([1.0, 0.0]), 0
    for k in range(20 * ticks):
        if k % ticks == 0:
            mode = 0 if x[0] * x[1] < 0 else 1
        x = F[mode] @ x
    assert np.linalg.norm(x) < 1.0


def test_an_unstable_region_is_named():
    F = np.array([np.eye(2) * 0.5, np.array([[1.01, 0.0], [0.0, 0.2]])])
    c = cert.certify_maps(F, [(0, 0), (0, 1), (1, 0), (1, 1)])
    assert not c.certified and "region 2" in c.reason and "unstable on its own" in c.reason


def _toy_pwa():
    from scenarios.toys import T_END, TOYS
    from testbed.model import robots
    from testbed.reference import reference_from_trajectory
    from testbed.reference.primitives import primitive

    toy = TOYS["1dof"]
    robot = robots.load(toy["robot"])
    ref = reference_from_trajectory(robot, primitive(toy["b"], toy["c"], toy["omega"]), T_END, hold=0.0)
    return controllers.make("pwa", robot, ref, gamma=8.0, Q_pos=(500.0,), Q_vel=(500.0,), R=(1.0,),
                            K_P=(50.0,), K_V=(5.0,), velocity="exact")


def _grid_feasible(A_cl: np.ndarray, n_b: int = 81, n_c: int = 121) -> list[tuple[float, float]]:
    """Every ``P = [[1, b], [b, c]]`` on a grid (b in [-3, 3] sqrt(c), log c in [-6, 6]) with
    ``P - A_i^T P A_i`` positive definite for all regions (a common Lyapunov function, by hand)."""
    ok = []
    for c in np.logspace(-6, 6, n_c):
        for r in np.linspace(-0.99, 0.99, n_b):
            b = r * np.sqrt(c)
            P = np.array([[1.0, b], [b, c]])
            S = P[None] - np.einsum("kji,jl,klm->kim", A_cl, P, A_cl)
            det = S[:, 0, 0] * S[:, 1, 1] - S[:, 0, 1] * S[:, 1, 0]
            if np.all(S[:, 0, 0] > 0) and np.all(det > 0):
                ok.append((b, c))
    return ok


def test_one_dof_toy_lmi_agrees_with_a_grid_over_its_2x2_lyapunov_matrices():
    ctl = _toy_pwa()
    c = certify(ctl)
    K = np.concatenate([ctl.K_pos, ctl.K_vel], axis=2)
    A_cl = cert.closed_loop_maps(ctl.A, ctl.B, K, ctl.ref.Ts)
    grid = _grid_feasible(A_cl)
    print(c.status, c.kind, "grid points feasible:", len(grid), "of", 81 * 121)
    assert c.certified == (len(grid) > 0)
    if c.kind == "common":
        P = c.P[0] / c.P[0][0, 0]  # the LMI's answer, normalized as on the grid, passes the hand check
        S = P[None] - np.einsum("kji,jl,klm->kim", A_cl, P, A_cl)
        assert np.all(np.linalg.eigvalsh(S)[:, 0] > 0)


def test_counter_example_has_no_common_lyapunov_matrix_on_the_grid():
    F, _ = _liberzon()
    assert _grid_feasible(F) == []


def test_hinf_norm_against_a_dense_frequency_sweep():
    rng = np.random.default_rng(5)
    for _ in range(3):
        A = rng.standard_normal((5, 5))
        A -= (np.max(np.linalg.eigvals(A).real) + 0.3) * np.eye(5)
        B, C = rng.standard_normal((5, 2)), rng.standard_normal((3, 5))
        w = np.logspace(-3, 3, 20000)
        sweep = max(np.linalg.svd(C @ np.linalg.solve(1j * x * np.eye(5) - A, B), compute_uv=False)[0] for x in w)
        g = hinf_norm(A, B, C)
        assert sweep <= g * (1 + 1e-6) and g <= sweep * (1 + 2e-3), (g, sweep)


def test_riccati_hinf_controller_agrees_with_the_mixed_lmi(st, pwa):
    """The central H-infinity controller (Riccati) against the mixed H2/H-infinity LMI solved by Clarabel
    at the same level, on three regions: the same loop norm (1e-3) and gains (1 %)."""
    w = disturbance_bound(st.robot, st.reference)
    lmi = MixedSynthesis(2 * pwa.n, pwa.n, pwa.Q, pwa.R)
    C, D = lmi.C, lmi.D
    for i in (0, pwa.L // 2, pwa.L - 1):
        A, B = pwa.A[i], pwa.B[i]
        Bw = B @ np.diag(w)
        g_lqr = hinf_norm(A - B @ pwa.K[i], Bw, C - D @ pwa.K[i])
        g = 0.85 * g_lqr
        F_r = central(A, B, Bw, pwa.Q, pwa.R, g)
        F_l, status = lmi.solve(A, B, Bw, g)
        assert F_r is not None and F_l is not None, status
        n_r, n_l = hinf_norm(A + B @ F_r, Bw, C + D @ F_r), hinf_norm(A + B @ F_l, Bw, C + D @ F_l)
        print(i, g_lqr, g, n_r, n_l)
        assert n_r <= g * (1 + 1e-6) and n_l <= g * (1 + 1e-6)
        assert abs(n_r - n_l) <= 1e-3 * g
        assert np.linalg.norm(F_r - F_l) <= 0.01 * np.linalg.norm(F_r)


def test_hinf_pwa_meets_its_levels_and_stays_comparable(st, pwa):
    h = controllers.make("pwa", st.robot, st.reference, synthesis="hinf")
    ex = h.report.extra
    assert np.all(ex["hinf_achieved"] <= ex["hinf_gamma"] * (1 + 1e-6))
    assert np.allclose(ex["hinf_gamma"], 0.8 * ex["hinf_gamma_lqr"])
    # eq. (5.27): the largest singular values stay near the LQR-PWA's (themselves near PID's), within 25 %
    rep = h.report, pwa.report
    for a, b in ((rep[0].sigma_max_pos, rep[1].sigma_max_pos), (rep[0].sigma_max_vel, rep[1].sigma_max_vel)):
        assert np.all(np.abs(a / b - 1) <= 0.25), (a / b).max()
    # every region's loop is Hurwitz, and the certificate holds for the H-infinity PWA too
    assert certify(h).certified


def test_central_controller_tends_to_the_lqr_as_gamma_grows(st, pwa):
    """gamma -> inf removes the disturbance term from the Riccati equation: at 1000x the LQR loop's norm
    the gains equal the LQR's to 1e-5; at 0.9x they differ, and the loop norm drops below the level."""
    w = disturbance_bound(st.robot, st.reference)
    lmi = MixedSynthesis(2 * pwa.n, pwa.n, pwa.Q, pwa.R)
    A, B = pwa.A[0], pwa.B[0]
    Bw = B @ np.diag(w)
    g_lqr = hinf_norm(A - B @ pwa.K[0], Bw, lmi.C - lmi.D @ pwa.K[0])
    F = central(A, B, Bw, pwa.Q, pwa.R, 1e3 * g_lqr)
    assert np.linalg.norm(-F - pwa.K[0]) <= 1e-5 * np.linalg.norm(pwa.K[0])
    F9 = central(A, B, Bw, pwa.Q, pwa.R, 0.9 * g_lqr)
    assert np.linalg.norm(-F9 - pwa.K[0]) > 1e-4 * np.linalg.norm(pwa.K[0])
    assert hinf_norm(A + B @ F9, Bw, lmi.C + lmi.D @ F9) <= 0.9 * g_lqr * (1 + 1e-6)


def test_certify_cli_json_and_npz(tmp_path):
    out = tmp_path / "c.npz"
    r = cli("certify", "--json", "--out", str(out))
    assert r.returncode == 0, r.stderr[-800:]
    d = json.loads(r.stdout)
    for k in ("controller", "status", "kind", "decay_rate", "min_margin", "regions", "solver", "file"):
        assert k in d, k
    assert d["status"] == "certified" and d["controller"] == "pwa"
    with np.load(out, allow_pickle=False) as z:
        A_cl, P, pairs = z["A_cl"], z["P"], z["pairs"]
    assert A_cl.shape == (d["regions"], 12, 12) and pairs.shape[1] == 2 and P.shape[1:] == (12, 12)
    Pi = P if len(P) == len(A_cl) else np.repeat(P, len(A_cl), axis=0)
    m = min(np.linalg.eigvalsh(Pi[i] - A_cl[i].T @ Pi[j] @ A_cl[i])[0] / np.linalg.eigvalsh(Pi[i])[-1]
            for i, j in pairs)
    assert np.isclose(m, d["min_margin"], rtol=1e-6)


@pytest.mark.parametrize("args, needle", [
    (["certify", "--controller", "pid"], "needs a PWA controller"),
    (["certify", "-o", "pwa.synthesis=foo"], "synthesis must be one of lqr, hinf"),
    (["certify", "-o", "pwa.hinf_gamma=-1"], "hinf_gamma must be a finite positive number, got -1.0"),
    (["certify", "-o", "pwa.hinf_ratio=0"], "hinf_ratio must lie in (0, 1]"),
    (["certify", "--out", "c.txt"], "ending in .npz"),
    (["compare", "-o", "pwa.synthesis=foo"], "synthesis must be one of"),
])
def test_certify_and_hinf_bad_input_exit_2(tmp_path, args, needle):
    r = cli(*args, cwd=tmp_path)
    assert r.returncode == 2 and needle in r.stderr and r.stderr.strip().count("\n") == 0, r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_hinf_runs_end_to_end_in_compare_budget_and_campaign(tmp_path):
    r = cli("compare", "--controllers", "pid,pwa", "-o", "pwa.synthesis=hinf", "--rrd", str(tmp_path / "c.rrd"),
            "--json")
    assert r.returncode == 0, r.stderr[-800:]
    d = json.loads(r.stdout)
    assert d["options"]["pwa"]["synthesis"] == "hinf"
    r = cli("budget", "--controllers", "pwa", "-o", "pwa.synthesis=hinf", "--out", str(tmp_path / "b"), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    r = cli("campaign", "--controllers", "pwa", "--seeds", "0", "-o", "pwa.synthesis=hinf", "--out",
            str(tmp_path / "k"), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    from testbed import campaign

    rows = campaign.read_rows(tmp_path / "k")
    assert len(rows) == 1 and not rows[0]["error"] and "hinf" in rows[0]["options"]
