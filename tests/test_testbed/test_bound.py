"""The bound study (issue 52): the linearized loop's responses against a direct simulation, the least ratios and
the joint judgment on constructed cases with known answers, the bound against disturbances injected into the
nonlinear loops, and the refusals."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

from conftest import cli
from testbed.sim.linear import ClosedLoop, responses
from testbed.studies.bound import SCHEDULE_HELD, Responses, least_common_factor, least_ratios

LINEAR_TOL = 0.05  # the linearization's error on a realized ratio: measured 1-3 % at the bound's own joints


def random_loop(rng: np.random.Generator, H: int = 300, nz: int = 7, n: int = 2) -> ClosedLoop:
    """A stable time-varying loop: each Phi[k] a contraction (spectral norm 0.97)."""
    Phi = rng.normal(size=(H, nz, nz))
    Phi *= 0.97 / np.linalg.norm(Phi, 2, axis=(1, 2))[:, None, None]
    return ClosedLoop(Phi, rng.normal(size=(H, nz, n)), rng.normal(size=(H, n + 3, nz)))


def test_responses_are_the_phase_average_of_real_sinusoids() -> None:
    """Second method: the loop driven by cos and sin inputs tick by tick; the mean of their mean squares is the
    uniform-phase average, which responses() gets from one complex run."""
    rng = np.random.default_rng(52)
    loop, Ts = random_loop(rng), 1e-3
    freqs = np.array([0.7, 13.0, 230.0])
    P = responses(loop, freqs, Ts)
    for j in range(2):
        for f, hz in enumerate(freqs):
            ms = np.zeros(5)
            for phase in (0.0, -np.pi / 2):
                z = np.zeros(7)
                for k in range(loop.H):
                    ms += (loop.C[k] @ z) ** 2 / (2 * loop.H)
                    z = loop.Phi[k] @ z + loop.Gamma[k][:, j] * np.cos(2 * np.pi * hz * k * Ts + phase)
            np.testing.assert_allclose(P[:, j, f], ms, rtol=1e-10)


def test_least_ratios_pick_the_joint_and_frequency() -> None:
    rng = np.random.default_rng(7)
    freqs = np.geomspace(0.1, 10, 5)
    A = rng.uniform(1, 2, size=(5, 2, 5))
    B = A * rng.uniform(0.5, 3, size=A.shape)
    B[0, 1, 3] = A[0, 1, 3] * 0.01  # axis 1's least ratio: joint 2 at freqs[3], 0.1
    B[1, 1, 2] = A[1, 1, 2] * 0.04  # axis 2's own joint least: 0.2 at freqs[2]
    out = least_ratios(Responses(A, freqs), Responses(B, freqs))
    assert out["any_joint"][0] == pytest.approx(0.1) and out["any_joint_at"][0] == (1, freqs[3])
    assert out["own_joint"][1] == pytest.approx(0.2) and out["own_joint_at"][1] == (1, freqs[2])
    assert np.isnan(out["own_joint"][2:]).all()  # the TCP axes have no own joint


def test_one_spectrum_for_two_rows_has_the_analytic_factor() -> None:
    """One axis, one joint, two frequencies: row 1's mean-square ratio is 0.25 at f1 and 1 at f2, row 2's the
    reverse, both targets 0.5. Alone each is met exactly (its own frequency); together the best spectrum is half
    and half, both ratios sqrt(0.625), so the least common factor is sqrt(0.625) / 0.5."""
    P0 = np.ones((1, 1, 2))
    P1, P2 = np.array([[[0.25, 1.0]]]), np.array([[[1.0, 0.25]]])
    t = [np.array([0.5]), np.array([0.5])]
    assert least_common_factor(P0, [P1], t[:1])["factor"] == 1.0
    both = least_common_factor(P0, [P1, P2], t)
    assert both["factor"] == pytest.approx(np.sqrt(0.625) / 0.5, rel=1e-3)
    np.testing.assert_allclose(both["spectrum"].ravel(), [0.5, 0.5], atol=0.02)


def bound_json(*args: str) -> dict:
    r = cli("bound", *args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_the_bound_holds_for_injected_disturbances_on_a_toy() -> None:
    """A robot and a pair the default study does not use (the two-joint toy, PID against ATV, plant seed 3):
    disturbances off the study's grid, injected into the nonlinear loops, never realize a ratio below the bound
    (beyond the linearization's error), and the linearized loops predict each realized ratio."""
    d = bound_json("--robot", "toy_2dof", "--controllers", "pid,atv", "--seed", "3", "--check", "6")
    assert set(d["controllers"]) == {"atv"} and len(d["controllers"]["atv"]["bound"]) == 5
    rows = d["check"]
    assert len(rows) == 6 and all(r["schedule_moved"] == 0.0 for r in rows)
    for r in rows:
        for over, real, pred in zip(r["over_bound"], r["realized"], r["predicted"]):
            if over is None:  # the planar toy's y: no error
                continue
            assert over >= 1 - LINEAR_TOL, r
            assert real == pytest.approx(pred, rel=0.25), r


@pytest.mark.slow
def test_the_bound_holds_on_the_m16ib() -> None:
    """The default plant, PID against PWA, disturbances off the grid at every joint: where PWA's schedule held
    (the linearization's premise), no realized ratio falls below the bound."""
    d = bound_json("--controllers", "pid,pwa", "--check", "6")
    held = [r for r in d["check"] if r["schedule_moved"] <= SCHEDULE_HELD]
    assert len(held) >= 4
    assert min(min(x for x in r["over_bound"] if x is not None) for r in held) >= 1 - LINEAR_TOL


def test_a_controller_without_a_linear_form_is_refused_before_any_run(tmp_path) -> None:
    f = tmp_path / "mypd.py"
    f.write_text(textwrap.dedent('''
        from controllers import Controller

        class PD(Controller):
            def __init__(self, robot, reference, config=None):
                super().__init__(robot, reference, config)
                self.K_P, self.K_V, self.u_ff = robot.defaults.K_P, robot.defaults.K_V, reference.u_hold

            def reset(self):
                pass

            def __call__(self, k, theta, dtheta):
                return self.u_ff[k] + self.K_P * (self.ref.theta_d[k] - theta)
        '''))
    r = cli("bound", "--controllers", "pid,mypd:PD", cwd=tmp_path)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "'mypd:PD' gives no linear form" in lines[0] and "--mode injected" in lines[0]


@pytest.mark.parametrize("args, says", [
    (("--controllers", "pid"), "name two or more"),
    (("--band", "5", "1"), "0 < low < high"),
    (("--band", "0", "1"), "a frequency (Hz) must be"),
    (("--check", "-1"), "the count"),
])
def test_bad_input_is_one_line(args: tuple[str, ...], says: str) -> None:
    r = cli("bound", *args)
    assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_the_docs_prose_follows_from_the_committed_bound() -> None:
    """docs/study.md's "What one plant can produce" reads its claims off benchmarks/results/bound.json: ATV's row
    inside the any-joint class, PWA's but joint 4; below their own-joint bounds PWA's joints 1, 4, 5 and 6 and ATV's
    joint 3; the joint spectrum's weight on joint 4 at the band's top, and the joint factor above 1.5 there and
    larger with the band held lower."""
    from conftest import ROOT

    d = json.loads((ROOT / "benchmarks" / "results" / "bound.json").read_text())
    c = d["controllers"]
    assert not any(c["atv"]["outside"]["any_joint"])
    assert [i + 1 for i, o in enumerate(c["pwa"]["outside"]["any_joint"]) if o] == [4]
    assert [i + 1 for i, o in enumerate(c["pwa"]["outside"]["own_joint"]) if o] == [1, 4, 5, 6]
    assert [i + 1 for i, o in enumerate(c["atv"]["outside"]["own_joint"]) if o] == [3]
    top = d["joint"]["spectrum"][0]
    assert top["joint"] == 4 and top["hz"] == d["band_hz"][1] and top["share"] > 0.5
    by = {b["hz"]: b["factor"] for b in d["joint"]["by_band"]}
    assert 1.5 < by[d["band_hz"][1]] < by[20.0] < by[10.0]


def test_a_users_controller_with_a_linear_form_is_bounded(tmp_path) -> None:
    """docs/extending.md: a user's PD that gives its linear form runs through the bound study like a built-in
    one, on a robot folder of its own choosing (the toy), and its injected check holds."""
    (tmp_path / "mypd.py").write_text(textwrap.dedent('''
        import numpy as np
        from controllers import Controller, LinearFeedback

        class PD(Controller):
            def __init__(self, robot, reference, config=None):
                super().__init__(robot, reference, config)
                self.K_P, self.K_V = 1.5 * robot.defaults.K_P, 1.5 * robot.defaults.K_V
                self.u_ff, self.dtheta_ref = reference.u_hold, reference.dtheta_diff

            def reset(self):
                pass

            def __call__(self, k, theta, dtheta):
                e, de = self.ref.theta_d[k] - theta, self.dtheta_ref[k] - dtheta
                return self.u_ff[k] + self.K_P * e + self.K_V * de

            def linear_feedback(self, run):
                tile = np.ones((run.H, 1, 1))
                return LinearFeedback.of(tile * np.diag(self.K_P), tile * np.diag(self.K_V))
        '''))
    r = cli("bound", "--robot", "toy_2dof", "--controllers", "pid,mypd:PD", "--check", "2", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["controllers"]) == {"mypd:PD"}
    for row in d["check"]:
        assert min(x for x in row["over_bound"] if x is not None) >= 1 - LINEAR_TOL, row


def test_the_injected_mode_measures_what_the_linearization_bounds() -> None:
    """The fallback for a controller without a linear form, run on one that has one (the toy, PID against ATV,
    seed 3): its coarse grid of injected sinusoids finds least ratios no lower than the linearized loops' fine
    grid (beyond the linearization's error), and close to them (measured within 7 %)."""
    inj = bound_json("--robot", "toy_2dof", "--controllers", "pid,atv", "--seed", "3", "--mode", "injected")
    lin = bound_json("--robot", "toy_2dof", "--controllers", "pid,atv", "--seed", "3")
    assert inj["mode"] == "injected" and lin["mode"] == "linear"
    for a, b in zip(inj["controllers"]["atv"]["bound"], lin["controllers"]["atv"]["bound"]):
        if b is None:
            assert a is None
            continue
        assert a >= b * (1 - LINEAR_TOL) and a <= b * 1.25
