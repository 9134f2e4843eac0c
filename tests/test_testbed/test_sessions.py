"""The sessions study's fits (issue 52) on a constructed case with a known answer, and the comparison file's
sessions: refused in one line naming the file and the row where a hypothesis needs one that is not there."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from testbed.errors import ModelError
from testbed.identify import sessions as S
from testbed.identify.stage2 import FIT_RANGE


@pytest.fixture(scope="module")
def setting(robot):
    from testbed.identify.prior import load_prior

    return robot, load_prior(None), robot.mj_model.tendon_stiffness[: robot.n].copy()


class Fake:
    """Log entries that depend smoothly (a quadratic term) on each controller's physical unknowns: springs, payload,
    links, its session's friction, and PID's K_I and gain scales; the thesis's rows are made by the same function
    at a chosen truth where the PWA row has its own friction (H1's mechanism)."""

    def __init__(self, robot, rng):
        n = self.n = robot.n
        self.W = {c: rng.normal(scale=0.6, size=(n + 3, 3 * n + 4)) for c in S.CONTROLLERS}
        self.y0 = {c: rng.normal(size=n + 3) for c in S.CONTROLLERS}
        self.count = 0

    def physical(self, x, sp, c):
        n = self.n
        v = np.r_[x[:3 * n + 2], 0.0, 0.0]
        if c == "pwa" and "session.friction1" in sp.names:
            i = sp.names.index("session.friction1")
            v[2 * n + 1:3 * n + 1] = x[i:i + n]
        if c == "pid" and "pid.gain_scale.arm" in sp.names:
            i = sp.names.index("pid.gain_scale.arm")
            v[3 * n + 2:] = x[i:i + 2]
        if c != "pid":
            v[3 * n + 1:] = 0.0
        return v

    def entries(self, v, c, v_ref):
        z = self.W[c] @ (v - v_ref)
        return self.y0[c] + z + 0.1 * z**2

    def __call__(self, batch):
        self.count += len(batch)
        return np.array([self.entries(self.physical(x, sp, c), c, self.ref) for x, sp, c in batch])


def test_the_session_friction_hypothesis_is_found_where_it_made_the_rows(setting) -> None:
    robot, prior, K0 = setting
    rng = np.random.default_rng(52)
    fake = Fake(robot, rng)
    n = robot.n
    sp0 = S.space(robot, "H0", prior)
    x_id = S.identified(robot, K0, sp0)
    fake.ref = fake.physical(x_id, sp0, "pid")
    # the truth: one plant a little off the identified answer, and the PWA session's friction 0.3 above it
    truth = x_id + rng.normal(scale=0.02, size=len(x_id))
    sp1 = S.space(robot, "H1", prior)
    t1 = np.r_[truth, np.clip(truth[2 * n + 1:3 * n + 1] + 0.3, *S.FIT_RANGE)]
    thesis = {c: fake.entries(fake.physical(t1 if c == "pwa" else truth, sp1 if c == "pwa" else sp0, c), c,
                              fake.ref) for c in S.CONTROLLERS}
    fits = {h: S.fit(fake, robot, h, S.CONTROLLERS, thesis, K0, prior, progress=lambda s: None) for h in ("H0", "H1")}
    cmp = S.compare_hypotheses(fits, 3 * (n + 3))
    assert fits["H1"].chi2 < 0.25 * fits["H0"].chi2  # measured 0.11 (three steps from the identified answer)
    assert cmp["H1"]["added"] == n and cmp["H1"]["lr"] > 0 and cmp["H1"]["p"] < 0.01
    assert len(fits["H1"].starts) == S.STARTS
    # the fitted session friction moved towards the truth's (the priors pull it back a little)
    got = fits["H1"].x[sp1.names.index("session.friction1"):][:n] - x_id[2 * n + 1:3 * n + 1]
    assert np.mean(got) > 0.15


def test_a_linear_model_is_solved_in_one_step(setting) -> None:
    """With entries exactly linear in the unknowns, the first Gauss-Newton step is the bounded least-squares
    optimum: a second step cannot lower the objective (a converged start)."""
    robot, prior, K0 = setting
    fake = Fake(robot, np.random.default_rng(3))
    fake.entries = lambda v, c, ref: fake.y0[c] + fake.W[c] @ (v - ref)  # no quadratic term
    sp0 = S.space(robot, "H0", prior)
    x_id = S.identified(robot, K0, sp0)
    fake.ref = fake.physical(x_id, sp0, "pid")
    thesis = {c: fake.y0[c] + 0.05 for c in S.CONTROLLERS}
    r = S.solve(fake, x_id, sp0, thesis, progress=lambda s: None)
    assert r["converged"] and r["steps"] == 1


def test_the_comparison_file_names_each_rows_session(robot) -> None:
    t = robot.defaults.comparison.table
    assert t.session_of("pid") == t.session_of("atv") != t.session_of("pwa")


@pytest.mark.parametrize("edit, says", [
    (lambda s: s.pop("pwa"), "rows.pwa names no session"),
    (lambda s: s.update(lqr={"session": "x", "section": "y"}), "sessions.lqr names a row the table does not have"),
    (lambda s: s["pwa"].update(session=""), "non-empty 'session' and 'section'"),
])
def test_a_bad_session_is_one_line_naming_the_file_and_row(tmp_path, robot, edit, says) -> None:
    from conftest import ROOT, cli

    folder = tmp_path / "m16ib"
    shutil.copytree(ROOT / "models" / "m16ib", folder)
    f = folder / "comparison.json"
    data = json.loads(f.read_text())
    edit(data["tables"]["Table 5.1"]["sessions"])
    f.write_text(json.dumps(data))
    if "no session" in says:  # the file reads; the study that needs the session refuses
        from testbed.model.published import load_comparison

        table = load_comparison(f, robot.n).table
        with pytest.raises(ModelError, match=r"comparison.json: tables.Table 5.1.rows.pwa names no session"):
            table.session_of("pwa")
        return
    r = cli("info", "--robot", str(folder))
    assert r.returncode == 2 and says in r.stderr and str(f) in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_the_docs_prose_follows_from_the_committed_sessions() -> None:
    """docs/identification.md's "Table 5.1 by sessions" reads its claims off benchmarks/results/sessions.json."""
    from conftest import ROOT

    d = json.loads((ROOT / "benchmarks" / "results" / "sessions.json").read_text())
    h = d["hypotheses"]
    assert not h["H0"]["within"] and not h["H2"]["within"] and h["H1"]["within"]
    assert d["preferred"] == "H1" and h["H1"]["bic"] < h["H0"]["bic"] and h["H1"]["p"] < 1e-6
    assert h["H1"]["added"] == 6
    atv = np.array(d["validation"]["atv"]["H1"])
    assert int(np.sum(np.abs(np.log(atv)) <= np.log(S.WITHIN))) == len(atv) - 1
    assert all(s["converged"] for e in h.values() for s in e["starts"])
    # the polish: H0's answer undercut by its profiles three times and H2's once, each refit lower; H1's never; every
    # unknown left at a bound held by it, and only at the factor range (H3's spring aside)
    polished = {k: [s["objective"] for s in e["starts"] if s["origin"] != "start"] for k, e in h.items()}
    assert len(polished["H0"]) == 3 and len(polished["H2"]) == 1 and not polished["H1"]
    assert all(np.all(np.diff(v) < 0) for v in polished.values())
    lo, hi = FIT_RANGE
    for k, e in h.items():
        assert [p["name"] for p in e["profiles"]] == e["at_bound"]
        assert all(p["verdict"] == "held by the bound" for p in e["profiles"]), k
        assert all(p["bound"] in (lo, hi) for p in e["profiles"] if not p["name"].startswith("spring")), k
        assert [p["name"] for p in e["profiles"] if p["name"].startswith("spring")] == (["spring2.K"] if k == "H3"
                                                                                       else [])
    x = dict(zip(h["H1"]["names"], h["H1"]["x"]))
    assert h["H1"]["at_bound"] == ["friction1", "friction3", "friction4"]
    assert x["friction1"] == pytest.approx(hi) and all(x[f] == pytest.approx(lo) for f in ("friction3", "friction4"))
    assert x["links2"] > 0.8 and x["links2"] > 3 * S.PRIOR_SCALE["links"]  # link 2 about twice the model's
    assert all(x[f"session.friction{j}"] < x[f"friction{j}"] for j in (1, 6))
    assert all(x[f"session.friction{j}"] > x[f"friction{j}"] for j in (2, 3, 4, 5))
    # the validation's fits, polished: only H2's answer undercut by its profiles (twice, each refit lower), ending with
    # the lowest misfit on the PID and PWA rows yet predicting ATV worse than H1 (outside 1.5x on four axes, the wrist
    # under half the thesis's); every other validation answer is its best start's
    fits = d["validation"]["fits"]
    assert all(s["converged"] for e in fits.values() for s in e["starts"])
    refits = {k: [s["objective"] for s in e["starts"] if s["origin"] != "start"] for k, e in fits.items()}
    assert len(refits["H2"]) == 2 and np.all(np.diff(refits["H2"]) < 0)
    assert not any(refits[k] for k in fits if k != "H2")
    assert min(fits, key=lambda k: fits[k]["chi2"]) == "H2"
    atv2 = np.array(d["validation"]["atv"]["H2"])
    assert int(np.sum(np.abs(np.log(atv2)) > np.log(S.WITHIN))) == 4 and np.all(atv2[3:6] < 0.5)
    assert all(p["verdict"] == "held by the bound" for e in fits.values() for p in e["profiles"])
    # joint 1's PID entry within 1.5x under every hypothesis fitted to the three rows
    assert all(abs(np.log(e["entries"]["pid"][0])) <= np.log(S.WITHIN) for e in h.values())
    # H3, one plant's cross-joint error: worth its one unknown, not within, its turn a small fraction of the prior's
    # standard deviation and PWA's wrist entries still beyond 1.5x; H4, the PWA session's own mounting: better than
    # all but H1, not within
    assert not h["H3"]["within"] and not h["H4"]["within"]
    assert h["H3"]["added"] == h["H4"]["added"] == 1 and h["H3"]["bic"] < h["H0"]["bic"] and h["H3"]["p"] < 0.05
    from testbed.identify.posterior import load
    from testbed.model.robot import DEFAULT_MODEL

    s1 = load(DEFAULT_MODEL)["stage1"]
    k = s1["names"].index("payload.yaw")
    assert abs(h["H3"]["x"][-1]) < 0.3 * np.sqrt(s1["cov"][k][k])  # about a quarter
    assert min(h["H3"]["entries"]["pwa"][3:6]) > S.WITHIN
    assert sorted(h, key=lambda k: h[k]["bic"])[:2] == ["H1", "H4"]


def test_the_docs_rounding_claim_follows_from_the_two_thread_run() -> None:
    """The same study under two BLAS threads (benchmarks/results/sessions_blas2.json): the same verdicts, BIC order
    and predicted ATV rows (those where both runs fitted the validation alike: the committed two-thread run predates
    the validation's polish, which the docs say); H0, H3 and H4 end where they end with one thread (every unknown
    within 2e-3 in its fit coordinate), H1 along its springs' flat directions (objective to 1e-3, entries within
    5 %), and H2's refit in another basin (its objective higher, within 5 %)."""
    from conftest import ROOT

    one = json.loads((ROOT / "benchmarks" / "results" / "sessions.json").read_text())
    two = json.loads((ROOT / "benchmarks" / "results" / "sessions_blas2.json").read_text())
    assert two["blas_threads"] == 2 and two["preferred"] == one["preferred"] == "H1"
    h1, h2 = one["hypotheses"], two["hypotheses"]
    assert sorted(h1, key=lambda k: h1[k]["bic"]) == sorted(h2, key=lambda k: h2[k]["bic"])
    same_validation = two["settings"].get("validation_polished") == one["settings"].get("validation_polished")
    for h in h1:
        assert h2[h]["within"] == h1[h]["within"]
        if same_validation:  # the two-thread run predates the validation's polish: its fits are another method's
            np.testing.assert_allclose(two["validation"]["atv"][h], one["validation"]["atv"][h], rtol=1e-8)
        d = np.abs(np.array(h2[h]["x"]) - np.array(h1[h]["x"])).max()
        if h in ("H0", "H3", "H4"):
            assert d < 2e-3, (h, d)
    assert h2["H1"]["objective"] == pytest.approx(h1["H1"]["objective"], rel=1e-3)
    assert all(np.allclose(h2["H1"]["entries"][c], h1["H1"]["entries"][c], rtol=0.05) for c in S.CONTROLLERS)
    assert h1["H2"]["objective"] < h2["H2"]["objective"] < 1.05 * h1["H2"]["objective"]


def test_h3_adds_the_payload_turn_with_stage_1_s_uncertainty_as_its_prior(setting, tmp_path):
    """H3's one unknown is the plant's payload turn (every controller's runs), H4's the PWA session's (its runs
    alone), their prior scale the posterior's standard deviation of payload.yaw; the runs carry it to the plant;
    a robot without the posterior is refused in one line naming the file."""
    from testbed.identify.posterior import load
    from testbed.model.robot import Robot

    robot, prior, K0 = setting
    sp0, sp3 = S.space(robot, "H0", prior), S.space(robot, "H3", prior)
    assert sp3.names == sp0.names + ["plant.payload_turn"] and sp3.moves[-1] == set(S.CONTROLLERS)
    s1 = load(robot.path)["stage1"]
    i = s1["names"].index("payload.yaw")
    assert sp3.sigma[-1] == pytest.approx(np.sqrt(s1["cov"][i][i]), rel=1e-12)
    runs = S.Runs.__new__(S.Runs)  # spec() alone: no pool
    runs.robot, runs.n, runs.model, runs.ki_scale = robot, robot.n, str(robot.path), S.ki_scale(robot)
    runs.K0, runs.D0 = K0, robot.mj_model.tendon_damping[: robot.n].copy()
    x = S.identified(robot, K0, sp3)
    x[-1] = 0.25
    for c in S.CONTROLLERS:
        assert dict(runs.spec(x, sp3, c).plant)["payload_turn"] == 0.25
    assert "payload_turn" not in dict(runs.spec(x[:-1], sp0, "pid").plant)
    sp4 = S.space(robot, "H4", prior)  # the PWA session's own mounting: its runs alone
    assert sp4.names[-1] == "session.payload_turn" and sp4.moves[-1] == {"pwa"}
    assert [dict(runs.spec(x, sp4, c).plant).get("payload_turn") for c in S.CONTROLLERS] == [None, None, 0.25]
    folder = tmp_path / "m16ib"
    shutil.copytree(robot.path.parent, folder)
    (folder / "m16ib.posterior.json").unlink()
    with pytest.raises(ModelError, match="m16ib.posterior.json"):
        S.space(Robot.load(folder / robot.path.name), "H3", prior)


def test_identify_sessions_runs_the_study_on_the_identified_model_and_its_posterior(monkeypatch, setting):
    """``testbed identify --sessions`` hands the study the model identify just made: its MJCF text and its
    posterior, which H3 and H4 read (stage 1's uncertainty of the payload's turn), in a temporary folder with the
    robot's defaults; the study's answer comes back as its JSON. The robot there is the identified one (its
    masses) and the posterior's prior resolves from that folder."""
    from testbed.identify.posterior import load, posterior_path
    from testbed.model.overlay import model_text

    robot, prior, _ = setting
    seen = {}

    def study(r, jobs, progress):
        sp = S.space(r, "H3", prior)  # refused in one line where the folder has no posterior
        post = load(r.path)
        seen.update(sigma=sp.sigma[-1], mass=r.mj_model.body_mass.copy(), prior=post["prior"],
                    defaults=r.defaults.path_shape is not None)
        return {"validation": {"atv": {"H0": [1.0] * 9}}}

    monkeypatch.setattr(S, "sessions", study)
    out = S.on_identified(robot.path, model_text(robot.path), posterior_path(robot.path).read_text(), 1,
                          lambda m: None)
    s1 = load(robot.path)["stage1"]
    i = s1["names"].index("payload.yaw")
    assert seen["sigma"] == pytest.approx(np.sqrt(s1["cov"][i][i]), rel=1e-12)
    np.testing.assert_array_equal(seen["mass"], robot.mj_model.body_mass)
    from pathlib import Path

    assert Path(seen["prior"]).is_file() and seen["defaults"]
    assert out == {"validation": {"atv": {"H0": [1.0] * 9}}}
