"""Profiles of a sessions fit's unknowns at a bound (issue 52), on log entries linear in the unknowns: the objective
is then quadratic, and the profile at each pinned value is the closed-form least squares of the other unknowns
(numpy's, independent of the fit's Gauss-Newton)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from testbed.identify import profiles as P
from testbed.identify.sessions import SIGMA_ROW, Space
from testbed.identify.stage2 import COST_90

CONTROLLERS = ("pid", "pwa")


class Linear:
    """``log entries = A_c x + b_c`` per controller (9 entries each)."""

    def __init__(self, rng: np.random.Generator, k: int) -> None:
        self.A = {c: rng.normal(scale=0.3, size=(9, k)) for c in CONTROLLERS}
        self.b = {c: rng.normal(size=9) for c in CONTROLLERS}
        self.count = 0

    def __call__(self, batch):
        self.count += len(batch)
        return np.array([self.A[c] @ x + self.b[c] for x, _, c in batch])


def stacked(lin: Linear, sp: Space, target: dict) -> tuple[np.ndarray, np.ndarray]:
    """The objective as ``0.5 |M x - r|^2``: the data rows over SIGMA_ROW, then the priors' rows."""
    M = np.vstack([np.vstack([lin.A[c] for c in CONTROLLERS]) / SIGMA_ROW, np.diag(1 / sp.sigma)])
    r = np.r_[np.concatenate([(target[c] - lin.b[c]) for c in CONTROLLERS]) / SIGMA_ROW, sp.mu / sp.sigma]
    return M, r


def case(seed: int, pull: float, weight: float = 1.0):
    """A space of 5 unknowns whose unconstrained optimum puts unknown 0 ``pull`` prior sds below its lower bound
    (the fit must stop at the bound); ``weight`` scales how strongly the entries see unknown 0."""
    rng = np.random.default_rng(seed)
    k = 5
    lin = Linear(rng, k)
    for c in CONTROLLERS:
        lin.A[c][:, 0] *= weight
    sigma = np.full(k, 0.5)
    sp = Space([f"u{i}" for i in range(k)], np.zeros(k), sigma, np.full(k, -3.0), np.full(k, 3.0),
               [set(CONTROLLERS)] * k, np.full(k, 0.01), np.full(k, 0.5))
    truth = rng.normal(scale=0.2, size=k)
    target = {c: lin.A[c] @ truth + lin.b[c] for c in CONTROLLERS}
    M, r = stacked(lin, sp, target)
    free = np.linalg.lstsq(M, r, rcond=None)[0]
    sp.lo[0] = free[0] + pull * sigma[0]
    x = lsq_linear(M, r, bounds=(sp.lo, sp.hi), tol=1e-12).x
    assert x[0] == pytest.approx(sp.lo[0], abs=1e-9)
    return lin, sp, target, x, M, r


def closed_form(M: np.ndarray, r: np.ndarray, i: int, v: float) -> float:
    """The least objective with unknown ``i`` at ``v`` (the others free: none of their bounds is active here)."""
    keep = [j for j in range(M.shape[1]) if j != i]
    rr = r - M[:, i] * v
    z = np.linalg.lstsq(M[:, keep], rr, rcond=None)[0]
    return 0.5 * float(np.sum((M[:, keep] @ z - rr) ** 2))


@pytest.mark.parametrize("seed", [3, 11])
def test_the_profile_is_the_closed_form_least_squares_of_the_others(seed) -> None:
    lin, sp, target, x, M, r = case(seed, pull=2.0)
    p = P.profile(lin, sp, x, target, "u0", points=(0.25, 0.5, 1.0), progress=lambda _: None)
    best = 0.5 * float(np.sum((M @ x - r) ** 2))
    assert p["objective"] == pytest.approx(best, rel=1e-9)
    assert p["side"] == "lo" and p["bound"] == pytest.approx(sp.lo[0])
    for q in p["points"]:
        assert q["value"] == pytest.approx(sp.lo[0] + q["sd"] * sp.sigma[0])
        assert q["converged"]
        assert q["d_objective"] == pytest.approx(closed_form(M, r, 0, q["value"]) - best, rel=1e-6, abs=1e-9)
    # pinned further inward, the objective rises further (the optimum lies outside the bound)
    rises = [q["d_objective"] for q in p["points"]]
    assert np.all(np.diff(rises) > 0)


def test_the_verdict_separates_a_bound_that_holds_the_answer_from_one_it_does_not_rest_on() -> None:
    lin, sp, target, x, *_ = case(5, pull=4.0)
    held = P.profile(lin, sp, x, target, "u0", progress=lambda _: None)
    assert held["points"][-1]["d_objective"] > COST_90 and held["verdict"] == "held by the bound"
    # entries that hardly see unknown 0 and an optimum just outside the bound: a point one sd inside costs about
    # what the prior alone charges (half a unit)
    lin, sp, target, x, *_ = case(5, pull=0.05, weight=0.01)
    loose = P.profile(lin, sp, x, target, "u0", progress=lambda _: None)
    assert 0 < loose["points"][-1]["d_objective"] < COST_90 and loose["verdict"] == "not resting on the bound"


def test_an_answer_that_is_not_a_minimum_is_named_and_polished_to_the_bounded_optimum() -> None:
    """An answer with unknown 0 at its bound but the others off their optimum (a fit stopped early): the profile
    finds points below it and says so, and the polish refits from the lowest to the bounded least squares, whose own
    profile then rises."""
    from testbed.identify.sessions import entries_at

    lin, sp, target, x, M, r = case(7, pull=2.0)
    best = 0.5 * float(np.sum((M @ x - r) ** 2))
    stopped = x.copy()
    stopped[1:] += sp.sigma[1:]
    p = P.profile(lin, sp, stopped, target, "u0", progress=lambda _: None)
    assert p["verdict"] == "not a minimum: a point inside is lower"
    y = entries_at(lin, stopped, sp, CONTROLLERS)
    start = {"x": stopped, "y": y, "objective": P.objective(y, target, stopped, sp)[0]}
    got, prof, restarts = P.polish(lin, sp, start, target, progress=lambda _: None)
    assert len(restarts) == 1 and restarts[0]["origin"].startswith("the profile of u0")
    assert got["converged"] and got["objective"] == pytest.approx(best, rel=1e-6)
    np.testing.assert_allclose(got["x"], x, atol=1e-5)
    assert [q["name"] for q in prof] == ["u0"] and prof[0]["verdict"] == "held by the bound"
    assert min(q["d_objective"] for q in prof[0]["points"]) > 0


def test_a_polished_fit_still_predicts_the_row_it_was_not_fitted_to() -> None:
    """A fit on PID's entries alone that predicts PWA's (the validation's shape): when the polish replaces the answer
    by a refit, the refit's answer carries the predicted row too, at its own unknowns."""
    from testbed.identify.sessions import entries_at

    lin, sp, _, x, _, _ = case(11, pull=2.0)
    target = {"pid": lin.A["pid"] @ x + lin.b["pid"]}
    stopped = x.copy()
    stopped[1:] += sp.sigma[1:]
    stopped[0] = sp.lo[0]
    y = entries_at(lin, stopped, sp, ["pid", "pwa"])
    start = {"x": stopped, "y": y, "objective": P.objective({"pid": y["pid"]}, target, stopped, sp)[0]}
    got, _, restarts = P.polish(lin, sp, start, target, progress=lambda _: None, predict=("pwa",))
    assert len(restarts) >= 1 and got["objective"] < start["objective"]
    assert "pwa" in got["y"] and "pwa" not in target
    np.testing.assert_allclose(got["y"]["pwa"], lin.A["pwa"] @ got["x"] + lin.b["pwa"], rtol=1e-12, atol=1e-12)


def test_an_unknown_inside_its_bounds_is_refused_by_name() -> None:
    lin, sp, target, x, *_ = case(3, pull=2.0)
    with pytest.raises(ValueError, match="u1 = .* is at neither of its bounds"):
        P.profile(lin, sp, x, target, "u1", progress=lambda _: None)


def test_every_committed_at_bound_unknown_has_its_profile_and_source() -> None:
    """The committed sessions study lists a profile with its source for every unknown its fits leave at a bound (on
    all 27 entries, and the validation's on the PID and PWA rows), each start and refit converged, and each verdict
    follows from the profile's numbers."""
    from scenarios.table_sessions import RESULT

    study = json.loads(RESULT.read_text())
    cost_90, lower = study["settings"]["cost_90"], study["settings"]["lower"]
    fits = [(h, e) for h, e in study["hypotheses"].items()]
    fits += [(f"{h} (validation)", e) for h, e in study["validation"]["fits"].items()]  # polished as well
    assert study["settings"]["validation_polished"]
    for h, e in fits:
        assert all(s["converged"] for s in e["starts"]), h
        assert [p["name"] for p in e["profiles"]] == e["at_bound"], h
        for p in e["profiles"]:
            assert p["source"] and all(q["converged"] for q in p["points"])
            rises = [q["d_objective"] for q in p["points"]]
            want = ("not a minimum: a point inside is lower" if min(rises) < -lower else
                    "held by the bound" if rises[-1] > cost_90 else "not resting on the bound")
            assert p["verdict"] == want, (h, p["name"])
