"""Table 5.1 as the sessions it was measured in (issue 52): all 27 entries fitted under stated hypotheses, on the
identified plant, and the ATV row predicted from a fit that never saw it.

The rows' sessions are the comparison file's (``sessions``: Table 5.1's PID and ATV rows are Table 4.1's,
measured in Sec. 4.4; its PWA row in Sec. 5.5.4). The unknowns of every hypothesis start with stage 2's
(:mod:`testbed.identify.stage2`: ``log K`` per spring, the model error's 2n + 1 factors, ``log`` of K_I's scale)
with stage 2's priors, and add a hypothesis's own:

- ``H0``: one plant for every row, nothing added;
- ``H1``: the PWA session's own friction: every joint's viscous and Coulomb friction factor of the runs of the row
  of another session than PID's is its own unknown, with Delta's friction prior (:data:`PRIOR_SCALE`), in place of
  the Chapter 4 session's (which the PID and ATV rows keep);
- ``H2``: the Chapter 4 PID at an effective gain scale per joint group (:data:`GAIN_GROUPS`: arm, wrist), ``K_P``
  and ``K_V`` together, in log with the prior :data:`GAIN_PRIOR`;
- ``H3``: one plant for every row with a cross-joint model error: its payload's mass turned about the flange axis
  against the controllers' model (``PlantConfig.payload_turn``: the L's centre of mass, 56 mm off that axis by its
  geometry, moves sideways and its products of inertia change, so a wrist joint's motion puts a torque on the
  others that no controller's model has), with stage 1's own uncertainty of the payload's turn as the prior (the
  posterior's standard deviation of ``payload.yaw``: how well the printed gains fix where the L points);
- ``H4``: the PWA session's own payload mounting: the same turn, with the same prior, in the PWA row's runs alone
  (the thesis never says the sessions share one mounting of the payload).

The fit is Gauss-Newton on the log entries over :data:`SIGMA_ROW` and the prior rows, each step the bounded linear
least squares of the runs' finite-difference Jacobian (stage 2's steps) inside a trust region, re-linearized
:data:`ITERATIONS` times, from :data:`STARTS` starts. A hypothesis is compared with ``H0`` by the data's chi-square
(the entries' normalized residuals), by a likelihood-ratio test of its added parameters and by AIC and BIC.
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from testbed.identify.profiles import polish
from testbed.identify.profiles import render as render_profiles
from testbed.identify.sessions_solver import (
    ITERATIONS,
    Space,
    at_bound,
    entries_at,
    jacobian,
    solve,
)
from testbed.identify.stage2 import (
    FACTOR_STEP,
    FIT_RANGE,
    KI_PRIOR,
    KI_RANGE,
    LOG_K_SHARE,
    LOG_STEP,
    PRIOR_SCALE,
    SIGMA_ROW,
    factor_names,
    prior_scales,
)

GAIN_GROUPS = ((0, 1, 2), (3, 4, 5))  # H2's joint groups: the arm, the wrist
# H2's prior: log of the effective gain scale, one standard deviation of a factor of 2 (a servo's effective gain
# moves with its amplifier's current loop and the load's inertia; the thesis prints the gains, not what the amplifiers
# realized): a scale of our choosing
GAIN_PRIOR = float(np.log(2.0))
GAIN_RANGE = (float(np.log(0.2)), float(np.log(5.0)))
TRUST = (0.5, 0.3)  # a step's largest change: in log (K, K_I's and the gains' scales), in a factor
STARTS = 2  # per fit: the identified answer, and the added unknowns at half their prior scale (H0: Delta at 0)
HYPOTHESES = {
    "H0": "one plant for every row",
    "H1": "the PWA session's own friction factor per joint (Delta's prior)",
    "H2": "the Chapter 4 PID at an effective gain scale per joint group (arm, wrist)",
    "H3": "one plant with a cross-joint error: the payload's mass turned about the flange axis (stage 1's yaw prior)",
    "H4": "the PWA session's own payload mounting: its payload turned about the flange axis (the same prior)",
}
TURN_RANGE = (-1.0, 1.0)  # rad: H3's payload turn, about 7 of the prior's standard deviations
TURN_STEP = 0.02  # rad: H3's finite-difference step
TURN_TRUST = 0.3  # rad: H3's largest change in a step
CONTROLLERS = ("pid", "atv", "pwa")
WITHIN = 1.5  # the test of a hypothesis: all 27 entries within this factor of the thesis's


@dataclass
class Fit:
    """One hypothesis fitted from several starts: the answer (least objective) and every start."""

    hypothesis: str
    rows: tuple[str, ...]
    x: np.ndarray
    entries: dict[str, np.ndarray]  # per controller, ours / thesis (n + 3,)
    chi2: float
    objective: float
    starts: list[dict[str, Any]] = field(default_factory=list)
    at_bound: list[str] = field(default_factory=list)
    runs: int = 0
    profiles: list[dict[str, Any]] = field(default_factory=list)  # the answer's unknowns at a bound, profiled


# Where each family of unknowns' bounds come from (the springs': the prior file's own source of the parameter)
SOURCES = {
    "factor": (f"FIT_RANGE {FIT_RANGE[0]:+.2f}..{FIT_RANGE[1]:+.2f} (testbed.identify.stage2): a range of our choosing "
               "inside PlantConfig's FACTOR_RANGE, no physical source; the prior's scale is Delta's PRIOR_SCALE"),
    "K_I.scale": (f"KI_RANGE {np.exp(KI_RANGE[0]):.2f}..{np.exp(KI_RANGE[1]):.0f} x the rule 2 K_P (testbed.identify."
                  "stage2): ours, the integral corner kept below 8 rad/s, under the PD corners (10-23 rad/s); the "
                  "thesis prints no K_I"),
    "gain": (f"GAIN_RANGE {np.exp(GAIN_RANGE[0]):g}..{np.exp(GAIN_RANGE[1]):g} (testbed.identify.sessions): ours; the "
             "thesis prints the gains, not what was realized"),
    "turn": (f"TURN_RANGE {TURN_RANGE[0]:g}..{TURN_RANGE[1]:g} rad (testbed.identify.sessions): ours, about 7 of the "
             "prior's standard deviations"),
}


def source(name: str, prior: Any) -> str:
    """Where the bounds of the unknown ``name`` come from."""
    if name.startswith("spring"):
        return prior[name].source
    if name == "K_I.scale":
        return SOURCES["K_I.scale"]
    if name.startswith("pid.gain_scale"):
        return SOURCES["gain"]
    if name.endswith("payload_turn"):
        return SOURCES["turn"]
    return SOURCES["factor"]


def space(robot: Any, hypothesis: str, prior: Any) -> Space:
    """The unknowns of ``hypothesis`` on ``robot`` (the prior file ``prior``'s springs)."""
    n = robot.n
    spring = [prior[f"spring{i + 1}.K"] for i in range(n)]
    lo_k, hi_k = np.log([p.lo for p in spring]), np.log([p.hi for p in spring])
    names = [f"spring{i + 1}.K" for i in range(n)] + factor_names(n) + ["K_I.scale"]
    mu = np.r_[np.log([p.value for p in spring]), np.zeros(2 * n + 1), 0.0]
    sigma = np.r_[LOG_K_SHARE * (hi_k - lo_k), prior_scales(n), KI_PRIOR]
    lo = np.r_[lo_k, np.full(2 * n + 1, FIT_RANGE[0]), KI_RANGE[0]]
    hi = np.r_[hi_k, np.full(2 * n + 1, FIT_RANGE[1]), KI_RANGE[1]]
    moves: list[set[str]] = [set(CONTROLLERS)] * (3 * n + 1) + [{"pid"}]
    steps = np.r_[np.full(n, LOG_STEP), np.full(2 * n + 1, FACTOR_STEP), LOG_STEP]
    trust = np.r_[np.full(n, TRUST[0]), np.full(2 * n + 1, TRUST[1]), TRUST[0]]
    if hypothesis == "H1":
        names += [f"session.friction{i + 1}" for i in range(n)]
        mu, sigma = np.r_[mu, np.zeros(n)], np.r_[sigma, np.full(n, PRIOR_SCALE["friction"])]
        lo, hi = np.r_[lo, np.full(n, FIT_RANGE[0])], np.r_[hi, np.full(n, FIT_RANGE[1])]
        # the Chapter 4 session's friction no longer moves the PWA row, its own session's does
        moves = [m - {"pwa"} if i >= 2 * n + 1 and i < 3 * n + 1 else m for i, m in enumerate(moves)]
        moves = moves + [{"pwa"}] * n
        steps, trust = np.r_[steps, np.full(n, FACTOR_STEP)], np.r_[trust, np.full(n, TRUST[1])]
    elif hypothesis == "H2":
        g = len(GAIN_GROUPS)
        names += [f"pid.gain_scale.{'arm' if i == 0 else 'wrist'}" for i in range(g)]
        mu, sigma = np.r_[mu, np.zeros(g)], np.r_[sigma, np.full(g, GAIN_PRIOR)]
        lo, hi = np.r_[lo, np.full(g, GAIN_RANGE[0])], np.r_[hi, np.full(g, GAIN_RANGE[1])]
        moves = moves + [{"pid"}] * g
        steps, trust = np.r_[steps, np.full(g, LOG_STEP)], np.r_[trust, np.full(g, TRUST[0])]
    elif hypothesis in ("H3", "H4"):
        names += ["plant.payload_turn" if hypothesis == "H3" else "session.payload_turn"]
        mu, sigma = np.r_[mu, 0.0], np.r_[sigma, turn_prior(robot)]
        lo, hi = np.r_[lo, TURN_RANGE[0]], np.r_[hi, TURN_RANGE[1]]
        moves = moves + [set(CONTROLLERS) if hypothesis == "H3" else {"pwa"}]
        steps, trust = np.r_[steps, TURN_STEP], np.r_[trust, TURN_TRUST]
    elif hypothesis != "H0":
        raise ValueError(f"unknown hypothesis {hypothesis!r}; the hypotheses: {', '.join(HYPOTHESES)}")
    return Space(names, mu, sigma, lo, hi, moves, steps, trust)


def turn_prior(robot: Any) -> float:
    """H3's prior scale, rad: stage 1's standard deviation of ``payload.yaw`` (the robot's posterior file).

    Raises
    ------
    ModelError
        The robot has no payload or no posterior with the payload's turn (H3 needs both)."""
    from testbed.errors import ModelError
    from testbed.identify.posterior import load, posterior_path

    where = posterior_path(Path(robot.path))
    try:
        s1 = load(Path(robot.path))["stage1"]
        i = s1["names"].index("payload.yaw")
    except (OSError, KeyError, ValueError) as exc:
        raise ModelError(f"{where}: H3 needs stage 1's uncertainty of payload.yaw ({exc})") from None
    return float(np.sqrt(np.asarray(s1["cov"], float)[i, i]))


def ki_scale(robot: Any) -> float:
    """The identified K_I's scale over the rule ``2 K_P`` (the model's numeric, 1 where it has none)."""
    from testbed.identify.params import numeric
    from testbed.model.robot_defaults import KI_NUMERIC

    return numeric(robot.mj_model, KI_NUMERIC, 1.0)


def identified(robot: Any, K0: np.ndarray, sp: Space) -> np.ndarray:
    """The identified answer in ``sp``'s coordinates: H1's session friction at the identified friction (one plant),
    H2's gain scales at 1."""
    n = robot.n
    own = sp.mu[3 * n + 2:].copy()
    if "session.friction1" in sp.names:
        own = plant_factors(robot)[n + 1:]
    return np.r_[np.log(K0), plant_factors(robot), np.log(ki_scale(robot)), own]


def plant_factors(robot: Any) -> np.ndarray:
    """The identified model error's factors (2n + 1,) in :func:`factor_names`' order (the plant's defaults)."""
    d = robot.plant_defaults
    return np.r_[d["payload_rel"], d["links_rel"], d["friction_rel"]]


class Runs:
    """The 27 entries' runs of candidate unknowns on the campaign engine: each candidate and controller one run of
    the default plant with exact encoders (stage 2's smooth plant), its stiffness, damping (at the identified
    damping ratio), model error and PID gains set from the unknowns.

    Parameters
    ----------
    robot : Robot
        The identified robot (its model file is the campaign's).
    executor : ProcessPoolExecutor, optional
        A pool to run on (kept open); default one of ``jobs`` workers.
    """

    def __init__(self, robot: Any, jobs: int = 2, executor: Any = None) -> None:
        from testbed.procs import pool

        self.robot, self.n, self.jobs = robot, robot.n, jobs
        self.model = str(robot.path)
        self.K0 = robot.mj_model.tendon_stiffness[: self.n].copy()
        self.D0 = robot.mj_model.tendon_damping[: self.n].copy()
        self.own = executor is None
        self.pool = pool(jobs) if executor is None else executor
        self.dir = tempfile.TemporaryDirectory(prefix="testbed-sessions-")
        self.ki_scale = ki_scale(robot)
        self.count = 0
        self._calls = 0

    def spec(self, x: np.ndarray, sp: Space, controller: str) -> Any:
        """The run of ``controller`` at unknowns ``x`` (of ``sp``)."""
        from testbed import campaign
        from testbed.identify.model_io import fmt

        n, names = self.n, sp.names
        r = lambda v: float(fmt(v))  # noqa: E731 - as a model file holds them: no last bits reach the runs
        K = np.exp(x[:n])
        delta = x[n:3 * n + 1].copy()
        if controller == "pwa" and "session.friction1" in names:
            i = names.index("session.friction1")
            delta[n + 1:] = x[i:i + n]
        turn: tuple[tuple[str, float], ...] = ()
        if "plant.payload_turn" in names:
            turn = (("payload_turn", r(x[names.index("plant.payload_turn")])),)
        elif "session.payload_turn" in names and controller == "pwa":
            turn = (("payload_turn", r(x[names.index("session.payload_turn")])),)
        plant = (("joint_stiffness", tuple(r(v) for v in K)),
                 ("joint_damping", tuple(r(v) for v in self.D0 * np.sqrt(K / self.K0))),
                 ("payload_rel", r(delta[0])), ("links_rel", tuple(r(v) for v in delta[1:n + 1])),
                 ("friction_rel", tuple(r(v) for v in delta[n + 1:])), ("encoder_bits", None), *turn)
        d = self.robot.defaults
        options: tuple[tuple[str, Any], ...] = ()
        if controller == "pid":
            ki = d.K_I / self.ki_scale * np.exp(x[3 * n + 1])  # x: log of the scale over the rule
            options = (("K_I", tuple(r(v) for v in ki)),)
            if "pid.gain_scale.arm" in names:
                i = names.index("pid.gain_scale.arm")
                s = np.ones(n)
                for g, joints in enumerate(GAIN_GROUPS):
                    s[list(joints)] = np.exp(x[i + g])
                options = (("K_P", tuple(r(v) for v in d.K_P * s)), ("K_V", tuple(r(v) for v in d.K_V * s)),
                           *options)
        return campaign.RunSpec(0, controller, plant, options, "rigid", self.model)

    def __call__(self, batch: Sequence[tuple[np.ndarray, Space, str]]) -> np.ndarray:
        """Log RMS entries (b, n + 3) (motor side rad, m) of ``(x, space, controller)`` runs; a failed run raises."""
        from testbed import campaign
        from testbed.errors import TestbedError

        specs = [self.spec(x, sp, c) for x, sp, c in batch]
        self._calls += 1
        res = campaign.run_campaign(specs, Path(self.dir.name) / f"runs-{self._calls}", jobs=self.jobs, batch=1,
                                    progress=False, executor=self.pool)
        self.count += len(specs)
        cols = campaign.axes(self.n)
        bad = [r["error"] for r in res.rows if r["error"]]
        if bad:
            raise TestbedError(f"sessions: a run failed: {bad[0]}")
        return np.log(np.array([[r[a] for a in cols] for r in res.rows]))

    def close(self) -> None:
        """Stop the pool (where it is this object's) and remove the campaign folders."""
        if self.own:
            self.pool.shutdown()
        self.dir.cleanup()


def fit(runs: Callable, robot: Any, hypothesis: str, rows: Sequence[str], thesis: dict[str, np.ndarray], K0: np.ndarray,
        prior: Any, predict: Sequence[str] = (), base: tuple[dict, dict] | None = None,
        progress: Callable[[str], None] = print, starts: int = STARTS, nested: np.ndarray | None = None,
        polish_fit: bool = False) -> Fit:
    """``hypothesis`` fitted to the entries of ``rows`` from ``starts`` starts (:data:`STARTS`); ``base``: the
    entries and the Jacobian at the identified answer (H0's unknowns: H0's first start begins with them).

    H0's starts: the identified answer, and the model error at 0 (the prior's centre). A hypothesis with
    unknowns of its own starts from ``nested`` (H0's answer on the same rows: the added unknowns where they change
    nothing, so that it can do no worse than H0), and from there with the added unknowns at half their prior
    scale; without ``nested``, from the identified answer. ``polish_fit``: the best start's unknowns at a bound are
    profiled, and a profile's point below the answer starts a free refit that replaces it
    (:func:`testbed.identify.profiles.polish`); the final answer's profiles come back with the fit."""
    sp = space(robot, hypothesis, prior)
    n = robot.n
    x_id = identified(robot, K0, sp)
    first = x_id.copy()
    if nested is not None:
        first[:3 * n + 2] = nested[:3 * n + 2]
        if "session.friction1" in sp.names:  # the PWA session's friction where it is the Chapter 4 one
            first[3 * n + 2:] = nested[2 * n + 1:3 * n + 1]
    second = first.copy()
    if sp.k > 3 * n + 2:
        second[3 * n + 2:] = np.clip(first[3 * n + 2:] + sp.sigma[3 * n + 2:] / 2, sp.lo[3 * n + 2:],
                                     sp.hi[3 * n + 2:])
    else:
        second[n:3 * n + 1] = 0.0
    target = {c: thesis[c] for c in rows}
    used = 0 if not hasattr(runs, "count") else runs.count
    n_starts, starts = starts, []
    for s, x0 in enumerate((first, second)[:n_starts]):
        y0 = J0 = None
        if s == 0 and base is not None and sp.k == len(base[1][rows[0]][0]):  # H0 from the identified answer
            y0, J0 = base[0], {c: base[1][c].copy() for c in rows}
        r = solve(runs, x0, sp, target, predict, y0, J0, progress,
                  f"{hypothesis} on {', '.join(rows)}, start {s + 1}")
        starts.append(r)
    best = min(starts, key=lambda r: r["objective"])
    profiles: list[dict[str, Any]] = []
    if polish_fit:
        best, profiles, restarts = polish(runs, sp, best, target, progress, f"{hypothesis} on {', '.join(rows)}",
                                          predict=predict)
        starts += restarts
        profiles = [{**pr, "source": source(pr["name"], prior)} for pr in profiles]
    at = at_bound(sp, best["x"])
    entries = {c: np.exp(best["y"][c] - thesis[c]) for c in best["y"] if c in thesis}
    report = [{"objective": r["objective"], "chi2": r["chi2"], "converged": r["converged"], "steps": r["steps"],
               "jacobians": r["jacobians"], "x": r["x"], "origin": r.get("origin", "start")} for r in starts]
    return Fit(hypothesis, tuple(rows), best["x"], entries, best["chi2"], best["objective"], report, at,
               (runs.count - used) if hasattr(runs, "count") else 0, profiles)


def compare_hypotheses(fits: dict[str, Fit], n_entries: int) -> dict[str, dict[str, float]]:
    """Against H0: the likelihood-ratio statistic of the data's chi-square and its p-value (chi-square with the
    added unknowns' count), AIC and BIC of the data's chi-square plus the unknowns."""
    from scipy.stats import chi2

    h0 = fits["H0"]
    k0 = len(h0.x)
    out = {}
    for h, f in fits.items():
        k = len(f.x)
        lr = h0.chi2 - f.chi2
        out[h] = {"unknowns": k, "added": k - k0, "chi2": f.chi2, "lr": lr,
                  "p": float(chi2.sf(lr, k - k0)) if k > k0 else None,
                  "aic": f.chi2 + 2 * k, "bic": f.chi2 + k * float(np.log(n_entries))}
    return out


def targets(robot: Any) -> tuple[Any, dict[str, np.ndarray]]:
    """The robot's comparison table and the log of its :data:`CONTROLLERS`' rows, motor side (n + 3,) each.

    Raises
    ------
    ModelError
        The table lacks one of the rows, or its PWA row shares PID's session (H1 needs another)."""
    from testbed.errors import ModelError
    from testbed.model.published import comparison_of

    table = comparison_of(robot).table
    for c in CONTROLLERS:
        if c not in table.rows:
            raise ModelError(f"{table.file}: tables.{table.source} has no row {c!r}; the sessions study fits "
                             f"{', '.join(CONTROLLERS)}")
    session = {c: table.session_of(c) for c in CONTROLLERS}
    if session["pwa"] == session["pid"]:
        raise ModelError(f"{table.file}: tables.{table.source}.rows.pwa names session {session['pwa']!r}, PID's own: "
                         "H1 needs the PWA row in another session than PID's")
    return table, {c: np.log(table.motor_side(c, robot.G)) for c in CONTROLLERS}


def sessions(robot: Any, jobs: int = 2, executor: Any = None,
             progress: Callable[[str], None] = print) -> dict[str, Any]:
    """The sessions study on the identified ``robot``: H0, H1 and H2 on all 27 entries, the comparison, and the ATV
    row predicted from each hypothesis's fit on the PID and PWA rows alone (``validation.atv``: ours / thesis per
    entry in the compare table's axis order)."""
    from testbed.identify.prior import load_prior

    t0 = time.perf_counter()
    table, thesis = targets(robot)
    prior = load_prior(None)
    K0 = robot.mj_model.tendon_stiffness[: robot.n].copy()
    runs = Runs(robot, jobs, executor)
    try:
        sp0 = space(robot, "H0", prior)
        x_id = identified(robot, K0, sp0)
        progress("sessions: the entries and their Jacobian at the identified answer ...")
        y_id = entries_at(runs, x_id, sp0, CONTROLLERS)
        J_id = jacobian(runs, x_id, sp0, CONTROLLERS, y_id)
        base = (y_id, J_id)
        fits = {"H0": fit(runs, robot, "H0", CONTROLLERS, thesis, K0, prior, (), base, progress, polish_fit=True)}
        for h in list(HYPOTHESES)[1:]:
            fits[h] = fit(runs, robot, h, CONTROLLERS, thesis, K0, prior, (), base, progress, nested=fits["H0"].x,
                          polish_fit=True)
        cmp = compare_hypotheses(fits, 3 * (robot.n + 3))
        best = min(cmp, key=lambda h: cmp[h]["bic"])
        # the validation: the same fits on the PID and PWA rows alone (never the ATV row, nor an answer that saw
        # it), the ATV row computed at each answer
        # it), the ATV row computed at each answer; polished as the fits on all 27 entries are, so that the row is
        # predicted from a minimum of the data it had, not from a start stopped beside a lower basin
        held_out = {"H0": fit(runs, robot, "H0", ("pid", "pwa"), thesis, K0, prior, ("atv",), base, progress,
                              polish_fit=True)}
        for h in list(HYPOTHESES)[1:]:
            held_out[h] = fit(runs, robot, h, ("pid", "pwa"), thesis, K0, prior, ("atv",), base, progress,
                              nested=held_out["H0"].x, polish_fit=True)
    finally:
        runs.close()
    from testbed.identify.profiles import LOWER, POINTS, ROUNDS
    from testbed.identify.stage2 import COST_90

    names = {h: space(robot, h, prior).names for h in HYPOTHESES}
    return {
        "rows": {c: {"session": table.sessions[c][0], "section": table.sessions[c][1]} for c in CONTROLLERS},
        "hypotheses": {h: {"says": HYPOTHESES[h], "names": names[h], **status(f),
                           "entries": {c: v.tolist() for c, v in f.entries.items()},
                           "within": bool(all(np.all(np.abs(np.log(v)) <= np.log(WITHIN)) for v in f.entries.values())),
                           **cmp[h]}
                       for h, f in fits.items()},
        "preferred": best,
        "validation": {"atv": {h: f.entries["atv"].tolist() for h, f in held_out.items()},
                       "fit_on": ["pid", "pwa"], "preferred": best,
                       "fitted": {h: {c: f.entries[c].tolist() for c in ("pid", "pwa")} for h, f in held_out.items()},
                       "fits": {h: status(f) for h, f in held_out.items()}},
        "identified": {c: np.exp(y_id[c] - thesis[c]).tolist() for c in CONTROLLERS},
        "runs": runs.count, "wall_s": time.perf_counter() - t0,
        "settings": {"iterations": ITERATIONS, "starts": STARTS, "trust": list(TRUST), "sigma_row": SIGMA_ROW,
                     "profile_points_sd": list(POINTS), "polish_rounds": ROUNDS, "lower": LOWER, "cost_90": COST_90,
                     "gain_prior": GAIN_PRIOR, "gain_groups": [list(g) for g in GAIN_GROUPS],
                     "validation_polished": True},
    }


def status(f: Fit) -> dict[str, Any]:
    """A fit's answer with its status, as the study's JSON holds it: the unknowns, every start (and refit from a
    profile) with its objective and convergence, the starts' spread (half the range per unknown), the unknowns at a
    bound with their profiles, the objective and the data's chi-square."""
    return {"x": f.x.tolist(), "starts": [{**s, "x": s["x"].tolist()} for s in f.starts],
            "spread": (0.5 * np.ptp([s["x"] for s in f.starts], axis=0)).tolist(), "at_bound": f.at_bound,
            "objective": f.objective, "chi2": f.chi2, "profiles": f.profiles}


def _starts(starts: list[dict[str, Any]]) -> str:
    """A fit's starts, in the table's cell: objective and convergence of each, where a refit came from."""
    return "; ".join(f"{s['objective']:.2f}, {'yes' if s['converged'] else 'no'}"
                     + ("" if s.get("origin", "start") == "start" else f" (from {s['origin']})") for s in starts)


def render(data: dict[str, Any]) -> str:
    """The sessions table: per hypothesis its unknowns, chi-square, comparison statistics and misfit per entry
    (ours / thesis), then the ATV row predicted from the PID and PWA rows."""
    hs = data["hypotheses"]
    lines = ["Table 5.1 by sessions: " + "; ".join(f"{c} {r['session']} ({r['section']})"
                                                 for c, r in data["rows"].items()),
             "| hypothesis | unknowns | chi2 (27 entries) | LR vs H0 | p | AIC | BIC | all within 1.5x | starts: "
             "objective, converged | at a bound |", "|---|---|---|---|---|---|---|---|---|---|"]
    for h, e in hs.items():
        p = "" if e["p"] is None else f"{e['p']:.3g}"
        starts = _starts(e["starts"])
        lines.append(f"| {h}: {e['says']} | {e['unknowns']} | {e['chi2']:.2f} | {e['lr']:.2f} | {p} | {e['aic']:.1f} "
                     f"| {e['bic']:.1f} | {'yes' if e['within'] else 'no'} | {starts} | "
                     f"{', '.join(e['at_bound']) or 'none'} |")
    if any(e.get("profiles") for e in hs.values()):
        lines += ["", render_profiles(hs, data["settings"]["profile_points_sd"], data["settings"]["cost_90"])]
    lines += ["", "ours / thesis per entry (joints 1-6, x, y, z):"]
    cell = lambda v: " ".join(f"{x:5.2f}" for x in v)  # noqa: E731
    lines.append(f"{'identified (stage 2)':22s}" + " | ".join(f"{c} {cell(v)}" for c, v in data["identified"].items()))
    for h, e in hs.items():
        lines.append(f"{h:22s}" + " | ".join(f"{c} {cell(v)}" for c, v in e["entries"].items()))
    v = data["validation"]
    lines += ["", f"ATV predicted, never fitted (fits on {' and '.join(v['fit_on'])} alone), ours / thesis:"]
    for h, row in v["atv"].items():
        lines.append(f"{h:22s}atv {cell(row)}")
    if "fits" in v:  # the validation fits' own status (studies before the polish of the validation carry none)
        n_fit = sum(len(r) for r in v["fitted"]["H0"].values())
        lines += ["", f"The validation fits ({n_fit} entries of {' and '.join(v['fit_on'])}; polished as the fits on "
                  "all 27):", "| hypothesis | chi2 | starts: objective, converged | at a bound |", "|---|---|---|---|"]
        for h, e in v["fits"].items():
            lines.append(f"| {h} | {e['chi2']:.2f} | {_starts(e['starts'])} | {', '.join(e['at_bound']) or 'none'} |")
        if any(e["profiles"] for e in v["fits"].values()):
            lines += ["", render_profiles(v["fits"], data["settings"]["profile_points_sd"], data["settings"]["cost_90"],
                                          "The validation fits' profiles of the unknowns at a bound")]
    lines.append(f"preferred by BIC: {data['preferred']}; {data['runs']} runs in {data['wall_s']:.0f} s")
    return "\n".join(lines)


def on_identified(model: str | Path, xml: str, posterior: str, jobs: int = 2,
                  progress: Callable[[str], None] = print) -> dict[str, Any]:
    """:func:`sessions` on a model just identified (its MJCF text ``xml`` and its posterior file's text
    ``posterior``, which H3 and H4 read), written to a temporary folder with the robot folder's defaults of
    ``model`` (``testbed identify --sessions``); the posterior's prior is named by its absolute path there."""
    from testbed.identify.posterior import posterior_path
    from testbed.model.robot import Robot
    from testbed.model.robot_defaults import copy_defaults
    from testbed.util import jsonable

    with tempfile.TemporaryDirectory(prefix="testbed-identified-") as folder:
        f = Path(folder) / Path(model).name
        f.write_text(xml)
        post = json.loads(posterior)
        post["prior"] = str((Path(model).resolve().parent / post["prior"]).resolve())
        posterior_path(f).write_text(json.dumps(post, indent=1) + "\n")
        copy_defaults(model, folder)
        return jsonable(sessions(Robot.load(f), jobs, progress=progress))
