"""Issue: PWA gain-scheduled LQR and the 1-DOF / 2-DOF case studies (thesis Ch. 5)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import controllers
from conftest import ROOT, THESIS
from controllers.pwa import ellipsoids, lqr, modified_gram_schmidt
from scenarios.toys import study
from testbed.errors import ConfigError


@pytest.fixture(scope="module")
def pwa(robot, plan_of):
    return controllers.make("pwa", robot, plan_of("jerk").sample(robot))


def test_operating_points(pwa):
    AB = np.concatenate([pwa.A, pwa.B], axis=2)
    # every local closed loop is Hurwitz
    for A, B, K in zip(pwa.A, pwa.B, pwa.K):
        assert np.max(np.linalg.eigvals(A - B @ K).real) < 0
    # consecutive points satisfy the 1 % criterion (5.10)
    for i in range(len(AB) - 1):
        assert np.linalg.norm(AB[i] - AB[i + 1], 2) / np.linalg.norm(AB[i], 2) >= 0.01
    assert pwa.L > 10 and pwa.op_index[0] == 0 and np.all(np.diff(pwa.op_index) > 0)


def test_point_selection_is_the_first_crossing(robot, plan_of, pwa):
    """Between two operating points no tick would already have met the criterion."""
    from controllers.linearize import continuous_along

    ref = plan_of("jerk").sample(robot)
    i0, i1 = pwa.op_index[5], pwa.op_index[6]
    _, A, B = continuous_along(robot.rigid, ref.x_d[i0:i1 + 1], ref.u_d[i0:i1 + 1], 5.0)
    AB = np.concatenate([A, B], axis=2)
    rel = [np.linalg.norm(AB[0] - AB[j], 2) / np.linalg.norm(AB[0], 2) for j in range(1, len(AB))]
    assert all(r < 0.01 for r in rel[:-1]) and rel[-1] >= 0.01


def test_membership_S_form_equals_E_form(pwa):
    """Points on rays through the centre at known ellipsoidal radii: inside below 1, outside above."""
    rng = np.random.default_rng(0)
    counts = {True: 0, False: 0}
    for i in rng.choice(pwa.L, 10, replace=False):
        w, V = np.linalg.eigh(pwa.E[i])
        half = (V * np.sqrt(w)) @ V.T  # R^(1/2): maps the unit ball onto E_i - xc_i
        Rinv = np.linalg.inv(pwa.E[i])
        for radius in (0.0, 0.3, 0.9, 0.999, 1.001, 1.5, 4.0):
            z = rng.standard_normal(12)
            x = pwa.xc[i] + radius * half @ (z / np.linalg.norm(z))
            d_R = (x - pwa.xc[i]) @ Rinv @ (x - pwa.xc[i])
            d_S = np.linalg.norm(pwa.S[i] @ x + pwa.s[i])
            assert d_R == pytest.approx(radius**2, rel=1e-6, abs=1e-12)  # the construction's radius
            assert d_S == pytest.approx(radius, rel=1e-6, abs=1e-12)
            assert (d_R <= 1) == (d_S <= 1) == (radius < 1)
            counts[radius < 1] += 1
    assert counts[True] == 40 and counts[False] == 30  # both sides sampled


def test_ellipsoid_axes():
    xc = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 6.0]])
    R, S, s = ellipsoids(xc, np.array([3.0, 7.0]), beta=1.0, gamma=5.0)
    w, V = np.linalg.eigh(R[0])
    assert np.allclose(np.sqrt(w.max()), 5.0) and np.allclose(np.abs(V[:, -1]), [0.6, 0.8])
    assert np.allclose(np.sqrt(w.min()), 1.0)  # max first semi-axis (5) / gamma
    U = modified_gram_schmidt(np.array([1.0, 1.0, 0.0]))
    assert np.allclose(U.T @ U, np.eye(3)) and np.allclose(U[:, 0], [2**-0.5, 2**-0.5, 0])


def test_gains_comparable_to_pd(pwa):
    syn = pwa.report
    kp, kv = max(THESIS.K_P), max(THESIS.K_V)
    print("sigma_max Kpos", syn.sigma_max_pos.min(), syn.sigma_max_pos.max(), "K_P", kp)
    assert np.all((syn.sigma_max_pos > 0.8 * kp) & (syn.sigma_max_pos < 1.25 * kp))
    # speed gains: lower where a joint speed crosses zero, since satur (eta = 5) turns Coulomb
    # friction into a large linearized damping there; never above K_V, never below K_V / 4
    print("sigma_max Kvel", syn.sigma_max_vel.min(), np.median(syn.sigma_max_vel), syn.sigma_max_vel.max())
    assert np.all((syn.sigma_max_vel > 0.25 * kv) & (syn.sigma_max_vel < 1.25 * kv))


def test_toy_1dof_study():
    res = study("1dof")
    print({k: res[k] for k in ("L", "rms", "left_regions", "nondecreasing", "max_du")})
    assert res["hurwitz"]
    assert not res["left_regions"]
    assert res["nondecreasing"]
    # switching adds no jump: the largest step between ticks stays well below the torque's own rate
    u_d = res["reference"].u_d[: res["reference"].H, 0]
    assert res["max_du"] < 2 * np.max(np.abs(np.diff(u_d)))
    # every parameter 5 % above the model (the thesis's "5 % uncertainty in all parameters" at its corner; round 3
    # drew per-body factors within +-5 % and measured < 0.01 rad): measured 0.0131 rad, a regression guard at 1.5x
    assert res["rms"][0] < 0.02


def test_toy_scenario_json(tmp_path):
    r = subprocess.run([sys.executable, "-m", "scenarios.toy_2dof", "--json", "--out", str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("L", "rms", "left_regions", "nondecreasing"):
        assert k in d
    assert d["L"] > 10 and len(d["rms"]) == 2
    assert (tmp_path / "toy_2dof.png").stat().st_size > 0


def test_bad_config(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    for kw, needle in [({"beta": 0.4}, "beta"), ({"beta": 1.2}, "beta"), ({"gamma": 0.0}, "gamma"),
                       ({"criterion": -0.01}, "criterion"), ({"criterion": 0.0}, "criterion")]:
        with pytest.raises(ConfigError, match=needle):
            controllers.make("pwa", robot, ref, **kw)


def test_uncontrollable_linearization_names_the_point():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.zeros((2, 1))
    with pytest.raises(ConfigError, match="operating point 7"):
        lqr(A, B, np.eye(2), np.eye(1), "operating point 7 (tick 123)")
