"""Stage 2: the joint stiffnesses and the model error ``Delta`` from the whole PID row of Table 5.1.

The plant of stage 2 is the default plant (the synthesis model of stage 1 with its springs, the model error,
the computation delay, stiction) on the default study's plan, with one change that makes the objective
smooth: its runs read the encoders exactly (no quantization chatter; the answer is rerun on the full plant,
20-bit encoders, and reported beside it). The data are the nine entries of PID's row, the joints in the
thesis's unit (rad at the joint: the table's ``joint_unit`` in ``models/m16ib/comparison.json``,
``python -m scenarios.table_units``)
and x y z; the residual is ``log`` of the simulated RMS minus ``log`` of the entry over :data:`SIGMA_ROW`, and one
one-sided row keeps PID's commanded torque within the motors' limits (:func:`saturation_row`).

The unknowns are ``log K`` (n springs, free inside their cited range, a pull to the prior over :data:`LOG_K_SHARE`
of its cited log range, as stage 1's priors) and the signed, percent-sized model error the thesis names for its
joints 4-6 ("modeling errors and parameter uncertainty", Sec. 3.3.1): the payload's mass and inertia (one factor),
each link's mass and inertia and each joint's viscous and Coulomb friction (one factor each per joint), each with a
Gaussian prior about 0 of scale :data:`PRIOR_SCALE` (its reason there). The spring damping follows the cited damping
ratio (:mod:`testbed.identify.params`), not fitted. ``K_I`` is not printed in the thesis: it is a nuisance unknown,
one scale of the rule ``K_I = 2 K_P`` (``testbed/model/robot_defaults.py``) for every joint, fitted in log with
the prior :data:`KI_PRIOR` about the rule; the study's PID runs at the identified scale (``robot.json``
``"K_I": "identified"``: the model's numeric ``ki_scale``).

Bounded least squares (scipy's TRF) with a fixed-step finite-difference Jacobian (:data:`LOG_STEP` in
``log K``, :data:`FACTOR_STEP` in a factor) from several starts; each start reports its status, and the
answer is the converged start of least cost. The intervals (90 %) come from the Gauss-Newton covariance of
the normalized residual at the answer (data and prior rows), widened to hold the answer of every converged start
whose cost is within :data:`COST_90` of the least (the others end in local minima the data reject at 90 %: they
are reported with their cost, not held in the intervals).
The singular values of the data rows' Jacobian (scaled by the prior) say which combinations the nine entries
fix (above 1) and which stay at their prior.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from testbed.identify.home import Z_SIGMA
from testbed.procs import pool

LOG_STEP = 0.05  # finite-difference step in log K (a 5 % change)
FACTOR_STEP = 0.01  # finite-difference step of a factor of Delta (1 %)
XTOL = 1e-6  # scipy's step tolerance, relative to |x|
FTOL = 1e-2  # relative cost change that ends a start (1 %: below what a 2 % RMS change of one entry moves)
COST_90 = 1.3527717  # chi2(1)'s 90 % quantile 2.7055435 over 2 (the cost is half the squared normalized residual):
# a start above the least cost by more is rejected at 90 % by the likelihood-ratio test of one unknown. Measured
# before this rule (shipped model, issue 39): starts at 1.1x-12.6x the least cost set 16 of the 40 interval ends,
# and one of them (+7.5 in cost) ended 0.31 of a half-width elsewhere under two BLAS threads, the best within 5e-5
MAX_ITER = 15  # residual evaluations of one start (each Jacobian costs 3n + 2 more runs, in one batch)
SEEDS = (0,)  # seed 0: the identified model error itself, no draw
SIGMA_ROW = 0.10  # log scale of a PID entry's mismatch: the row is printed to one or two digits (0.0006..0.0089:
# up to +-8 % rounding) and the path is a reconstruction; a 10 % RMS change counts as one standard deviation
LOG_K_SHARE = 0.25  # the stiffness prior's scale: a quarter of each spring's cited log range (as stage 1's)
TRUST = (0.25, 0.05)  # the stationarity test's trust region: log K, a factor of Delta
# Prior scales of the model error (one standard deviation of the factor), with their reasons:
PRIOR_SCALE = {
    # weighed by the thesis (18.37 kg to four digits); its inertia from the L-shape's geometry: a few percent
    "payload": 0.05,
    # the links' masses and inertias are the round-1 estimate fitted to the printed gains at home (stage 1), which
    # fix only some combinations: a scale of our choosing for what cables, motors and reducers add
    "links": 0.20,
    # an industrial joint's friction moves with its temperature and load torque (Bittencourt, Wernholt,
    # Sander-Tavallaey, Brogardh, IROS 2010: an ABB robot's joint, where modelling both cut the friction model's
    # error six-fold); the thesis gives neither, so the scale is wide: a scale of our choosing
    "friction": 0.50,
}
FIT_RANGE = (-0.45, 1.4)  # each factor's bounds in the fit (inside PlantConfig's FACTOR_RANGE)
# K_I's scale over the rule 2 K_P, in log: the thesis prints K_P and K_V only (Sec. 4.3), and the rule is ours (its
# integral corner at 2 rad/s); one standard deviation of a factor of 2 keeps the corner within 0.5-8 rad/s at two,
# below the PD corners K_P / K_V (10-23 rad/s), where the integral cannot change the transient: a scale of our choosing
KI_PRIOR = float(np.log(2.0))
KI_RANGE = (float(np.log(0.05)), float(np.log(4.0)))  # the fit's bounds of log(scale): the corner below 8 rad/s
# PID's commanded torque: the thesis ran its PID at the printed gains on its robot and reports no saturation, and the
# default plant must keep PID's peak |u_cmd| / u_max at most 1.02 (issue 39). A stiff one-sided row keeps the fit
# there: log(peak / SAT_LIMIT) over SIGMA_SAT where the peak (over the joints, the seeds' mean) passes the limit
SAT_LIMIT = 1.0
SIGMA_SAT = 0.005
SMOOTH_PLANT = (("encoder_bits", None),)  # the fit's runs: exact encoders (the module doc)
def factor_names(n: int) -> list[str]:
    """Names of the model error's factors in the fit's order: the payload, then per joint the links, then the
    friction (``links1`` .. ``linksn``, ``friction1`` .. ``frictionn``)."""
    return ["payload"] + [f"links{i + 1}" for i in range(n)] + [f"friction{i + 1}" for i in range(n)]


def prior_scales(n: int) -> np.ndarray:
    """:data:`PRIOR_SCALE` per factor, in :func:`factor_names`' order, (2n + 1,)."""
    return np.array([PRIOR_SCALE["payload"]] + [PRIOR_SCALE["links"]] * n + [PRIOR_SCALE["friction"]] * n)


def unknown_steps(n: int, log_k: float, factor: float, log_ki: float) -> np.ndarray:
    """A per-unknown vector in the fit's order (3n + 2,): ``log_k`` for the n springs, ``factor`` for the 2n + 1
    factors of Delta, ``log_ki`` for the K_I scale."""
    return np.r_[np.full(n, log_k), np.full(2 * n + 1, factor), log_ki]


def split(delta: np.ndarray, n: int) -> dict[str, float | tuple[float, ...]]:
    """The PlantConfig fields of factors ``delta`` (2n + 1,) (:func:`factor_names`' order)."""
    return {"payload_rel": float(delta[0]), "links_rel": tuple(float(v) for v in delta[1:n + 1]),
            "friction_rel": tuple(float(v) for v in delta[n + 1:])}


@dataclass
class StartResult:
    """One start of stage 2: where it began and ended (stiffness ``K``, factors ``delta``), how, its residuals."""

    start: np.ndarray
    K: np.ndarray
    residual: np.ndarray
    converged: bool
    at_bound: list[int]
    iterations: int
    evaluations: int
    jacobian: np.ndarray
    rows: np.ndarray  # the nine RMS of the answer (rad motor side, m)
    status: str = ""
    cost: float = 0.0
    consistent: bool = False  # converged within COST_90 of the least cost (its answer is held in the intervals)
    delta: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the factors of Delta (after the split)
    ki: float = 1.0  # the K_I scale over the rule (after the split)


@dataclass
class Stage2Result:
    """The stiffnesses (Nm/rad) and model-error factors, their intervals, and every start's report."""

    K: np.ndarray
    interval: np.ndarray
    residual: np.ndarray
    starts: list[StartResult]
    spread: np.ndarray
    status: str
    iterations: int
    evaluations: int
    wall_s: float
    ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    profiles: dict[str, list[tuple[float, float]]] = field(default_factory=dict)  # parameters at a bound
    delta: np.ndarray = field(default_factory=lambda: np.zeros(0))  # factors (factor_names' order)
    delta_interval: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    rows: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the nine RMS of the answer (rad, m)
    singular: np.ndarray = field(default_factory=lambda: np.zeros(0))  # of the data rows' scaled Jacobian
    directions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # their right singular vectors
    names: list[str] = field(default_factory=list)  # the unknowns: springI.K, then factor_names
    delta_spread: np.ndarray = field(default_factory=lambda: np.zeros(0))  # half-range of the consistent starts'
    # factors (``spread``: of their log K)
    ki: float = 1.0  # K_I's scale over the rule 2 K_P
    ki_interval: tuple[float, float] = (1.0, 1.0)


class PIDErrors:
    """Closed-loop PID RMS errors of candidate stiffnesses and model errors, on the campaign engine (a kept
    process pool).

    The stage-1 model is written to a temporary folder; one call evaluates a batch of candidates
    ``(K (n), factors (2n + 1), log K_I scale)`` on every seed (one campaign), each run a row.

    Parameters
    ----------
    xml : str
        MJCF text of the model after stage 1 (its widths already set).
    damping : callable
        ``K (n,) -> D_k (n,)``, the spring damping of a stiffness vector.
    smooth : bool
        Run the fit's plant (:data:`SMOOTH_PLANT`: exact encoders) instead of the default plant.
    K_I : ndarray, shape (n,), optional
        The PID integral gain that a candidate's K_I scale multiplies (Nm/(rad s), the rule ``2 K_P``); needed
        for candidates of 3n + 2 columns.
    executor : ProcessPoolExecutor, optional
        A pool to run on, the caller's (it stays open at :meth:`close`); default a pool of ``jobs`` workers.
    """

    def __init__(self, xml: str, damping: Callable[[np.ndarray], np.ndarray], seeds: Sequence[int] = SEEDS,
                 jobs: int = 2, like: str | Path | None = None, smooth: bool = True,
                 executor: ProcessPoolExecutor | None = None, K_I: np.ndarray | None = None) -> None:
        self.seeds = list(seeds)
        self.K_I = None if K_I is None else np.asarray(K_I, float)
        self.jobs = jobs
        self.damping = damping
        self.smooth = smooth
        self.dir = tempfile.TemporaryDirectory(prefix="testbed-identify-")
        self.model = str(Path(self.dir.name) / "stage1.xml")
        Path(self.model).write_text(xml)
        if like is not None:  # the runs use the robot's own gains, path and plant (its robot.json)
            from testbed.model.robot_defaults import copy_defaults

            copy_defaults(like, self.dir.name)
        self.own = executor is None  # a pool the caller passes is the caller's to shut down
        self.pool = pool(jobs) if executor is None else executor
        self.runs = 0
        self._lock = threading.Lock()
        import mujoco

        self.n = int(mujoco.MjModel.from_xml_string(xml).nu)  # joints: one motor each

    def __call__(self, P: np.ndarray, smooth: bool | None = None, peak: bool = False) -> Any:
        """RMS errors (b, seeds, 9) of candidates ``P`` (b, 3n + 2): theta_1..n rad (motor side), x y z m (a
        diverged run: 1 rad, 1 m). Columns: the stiffness (Nm/rad), then the factors of ``Delta``
        (:func:`factor_names`), then log of K_I's scale; a candidate of n columns has no model error, one of
        3n + 1 the rule's K_I. ``smooth``: this call's plant (default: the evaluator's). ``peak``: also return
        each run's peak ``|u_cmd| / u_max`` over the joints, (b, seeds) (a diverged run: infinity)."""
        from testbed import campaign
        from testbed.identify.model_io import fmt

        n = self.n
        smooth = self.smooth if smooth is None else smooth
        specs = []
        for row in np.atleast_2d(P):
            # as the model file holds them: the candidates' last bits must not reach the runs
            row = np.array([float(fmt(v)) for v in row])
            K, delta = (row[:n], row[n:3 * n + 1]) if len(row) > n else (row, None)
            options: tuple[tuple[str, object], ...] = ()
            if len(row) > 3 * n + 1:
                if self.K_I is None:
                    raise ValueError("a candidate with a K_I scale needs the evaluator's K_I")
                options = (("K_I", tuple(float(fmt(v)) for v in self.K_I * np.exp(row[3 * n + 1]))),)
            plant: tuple[tuple[str, object], ...] = (
                ("joint_damping", tuple(float(fmt(v)) for v in self.damping(K))),
                ("joint_stiffness", tuple(float(v) for v in K)))
            plant += (("perturb", False),) if delta is None else tuple(split(delta, n).items())
            if smooth:
                plant += SMOOTH_PLANT
            specs += [campaign.RunSpec(s, "pid", plant, options, "rigid", self.model) for s in self.seeds]
        # one campaign folder per calling thread: concurrent starts (fit_pid_row) never write one table together
        out = Path(self.dir.name) / f"runs-{threading.get_ident()}"
        res = campaign.run_campaign(specs, out, jobs=self.jobs, batch=1, progress=False, executor=self.pool)
        with self._lock:
            self.runs += len(specs)
        cols = campaign.axes(n)
        rows = np.array([[1.0] * len(cols) if r["error"] else [r[a] for a in cols] for r in res.rows])
        shape = (len(np.atleast_2d(P)), len(self.seeds))
        out = rows.reshape(*shape, len(cols))
        if not peak:
            return out
        peaks = np.array([np.inf if r["error"] else max(r[f"u_peak_ratio_{i + 1}"] for i in range(n))
                          for r in res.rows]).reshape(shape)
        return out, peaks

    def close(self) -> None:
        """Stop the worker pool and remove its temporary model files."""
        if self.own:
            self.pool.shutdown()
        self.dir.cleanup()


def target(robot: Any) -> np.ndarray:
    """PID's row of the robot's published table on the motor side (n + 3,): the joint entries in their unit
    converted (rad at the joint times ``G``), x y z m (:func:`testbed.model.published.comparison_of`)."""
    from testbed.model.published import comparison_of

    return comparison_of(robot).table.motor_side("pid", robot.G)


def residual(errors: np.ndarray, row: np.ndarray) -> np.ndarray:
    """Log ratio of the seeds' geometric-mean RMS to PID's row (all nine entries), (..., 9)."""
    return np.mean(np.log(errors), axis=-2) - np.log(row)


def _solve(evaluate: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           x_prior: np.ndarray, row: np.ndarray, progress: Callable[[str], None], label: str) -> StartResult:
    """One start: bounded least squares (scipy's TRF) on ``x = (log K, factors of Delta, log K_I scale)`` with a
    fixed-step finite-difference Jacobian (the perturbed runs in one batch); the residual is the nine entries' log
    ratios over :data:`SIGMA_ROW`, the one-sided torque row (:func:`saturation_row`), then the priors' rows
    (:func:`prior_rows`)."""
    from scipy.optimize import least_squares

    n = len(row) - 3
    sigma_log_k = LOG_K_SHARE * (hi[:n] - lo[:n])

    steps = unknown_steps(n, LOG_STEP, FACTOR_STEP, LOG_STEP)
    evals = 0
    cache: dict[bytes, np.ndarray] = {}
    rows: dict[bytes, np.ndarray] = {}

    def f(X: np.ndarray) -> np.ndarray:
        nonlocal evals
        todo = [x for x in X if x.tobytes() not in cache]
        if todo:
            evals += len(todo)
            e, pk = evaluate(np.array([params(x, n) for x in todo]), peak=True)
            for x, r, got, p in zip(todo, residual(e, row), np.exp(np.mean(np.log(e), axis=-2)), pk):
                cache[x.tobytes()], rows[x.tobytes()] = np.r_[r / SIGMA_ROW, saturation_row(p)], got
        return np.array([np.concatenate([cache[x.tobytes()], prior_rows(x, x_prior, sigma_log_k)]) for x in X])

    def fun(x: np.ndarray) -> np.ndarray:
        r = f(x[None])[0]
        progress(f"  stage 2, {label}: {evals} runs, max |log ratio| {SIGMA_ROW * np.abs(r[:9]).max():.3f}")
        return r

    def jac(x: np.ndarray) -> np.ndarray:
        h = np.where(x + steps <= hi, steps, -steps)
        F = f(np.vstack([x[None], x[None] + np.diag(h)]))
        return (F[1:] - F[0]).T / h[None, :]

    x = np.clip(x0, lo + 1e-9, hi - 1e-9)
    # xtol compares a step with |x| (log K is about 14 in every coordinate): a small one, so that the cost
    # decides when a start has finished, not the size of the stiffness
    sol = least_squares(fun, x, jac=jac, bounds=(lo, hi), method="trf", max_nfev=MAX_ITER,
                        xtol=XTOL, ftol=FTOL, x_scale=steps)
    fx = f(sol.x[None])[0]
    J = jac(sol.x)
    pressing = ((sol.x <= lo + 1e-6 * steps) & (sol.grad > 0)) | ((sol.x >= hi - 1e-6 * steps) & (sol.grad < 0))
    trust = unknown_steps(n, TRUST[0], TRUST[1], TRUST[0])
    ok = bool(sol.status > 0) or stationary(fx, J, sol.x, lo, hi, trust)
    return StartResult(params(x0, n), params(sol.x, n), fx, ok, [int(i) for i in np.flatnonzero(pressing)],
                       int(sol.nfev), evals, J, rows[sol.x.tobytes()], str(sol.message), float(sol.cost))


def saturation_row(peaks: np.ndarray) -> float:
    """The fit's one-sided row on PID's commanded torque: ``log(peak / SAT_LIMIT) / SIGMA_SAT`` where the seeds'
    mean peak ``|u_cmd| / u_max`` (``peaks``, (seeds,)) passes :data:`SAT_LIMIT`, else 0 (a run that failed: the
    row of a peak of 100)."""
    m = float(np.mean(peaks))
    if not np.isfinite(m):
        m = 100.0
    return max(0.0, float(np.log(m / SAT_LIMIT))) / SIGMA_SAT


def prior_rows(x: np.ndarray, x_prior: np.ndarray, sigma_log_k: np.ndarray) -> np.ndarray:
    """The priors' residual rows at ``x`` (the fit's coordinates): ``(log K - log K_prior) / sigma_log_k`` (n,),
    then each factor over its :data:`PRIOR_SCALE`, then log of K_I's scale over :data:`KI_PRIOR`."""
    n = len(x_prior)
    return np.r_[(x[:n] - x_prior) / sigma_log_k, x[n:3 * n + 1] / prior_scales(n), x[3 * n + 1:] / KI_PRIOR]


def params(x: np.ndarray, n: int) -> np.ndarray:
    """Physical candidate ``(K (n) Nm/rad, factors (2n + 1), log K_I scale)`` of the optimizer coordinates
    ``(log K, factors, log K_I scale)``."""
    return np.r_[np.exp(x[:n]), x[n:]]


def stationary(r: np.ndarray, J: np.ndarray, x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               trust: np.ndarray) -> bool:
    """Whether the local linear model promises no step worth taking: the best Gauss-Newton step inside the bounds
    and the trust region ``trust`` (per coordinate, :data:`TRUST`) lowers ``0.5 |r|^2`` by under :data:`FTOL` of
    it (a start that ran out of evaluations at its optimum; scipy's own test compares successive costs)."""
    from scipy.optimize import lsq_linear

    step = lsq_linear(J, -r, bounds=(np.maximum(lo - x, -trust), np.minimum(hi - x, trust))).x
    now, then = 0.5 * float(r @ r), 0.5 * float(np.sum((r + J @ step) ** 2))
    return now - then < FTOL * now


def held_starts(results: Sequence[StartResult]) -> list[StartResult]:
    """The starts whose answers the intervals hold, the answer (least cost) first: the converged ones within
    :data:`COST_90` of the least converged cost (each start's ``consistent`` is set); where none converged, the
    start of least cost alone."""
    conv = [r for r in results if r.converged]
    for r in results:
        r.consistent = False
    if not conv:
        return [min(results, key=lambda r: r.cost)]
    least = min(r.cost for r in conv)
    for r in conv:
        r.consistent = r.cost <= least + COST_90
    return sorted((r for r in conv if r.consistent), key=lambda r: r.cost)


def fit_pid_row(evaluate: Callable[[np.ndarray], np.ndarray], K_prior: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                row: np.ndarray, progress: Callable[[str], None] = print, n_starts: int = 5,
                concurrent: int = 1) -> Stage2Result:
    """Stage 2 from ``n_starts`` starts: the stiffness at the prior, x2 and /2 and two mixed ones; the factors
    at 0, and at plus and minus half their prior scale (friction with links against it); K_I's scale at the
    rule, and at plus and minus half its prior scale.

    The answer is the converged start of least cost. The intervals (90 %) are the Gauss-Newton covariance's at
    the answer, widened to hold the answer of every converged start within :data:`COST_90` of its cost (each
    start's ``consistent``). ``concurrent``: starts solved at once (threads;
    ``evaluate`` must then be thread-safe, as :class:`PIDErrors` is).
    """
    t0 = time.perf_counter()
    n = len(K_prior)
    xk = np.log(K_prior)
    nf = 2 * n + 1
    L = np.r_[np.log(lo), np.full(nf, FIT_RANGE[0]), KI_RANGE[0]]
    U = np.r_[np.log(hi), np.full(nf, FIT_RANGE[1]), KI_RANGE[1]]
    alt = np.where(np.arange(n) % 2 == 0, 0.7, -0.7)
    ks = (xk, xk + 0.7, xk - 0.7, xk + alt, xk - alt)
    sc = prior_scales(n)
    mixed = np.r_[sc[0], sc[1:n + 1], -sc[n + 1:]] / 2
    ds = (np.zeros(nf), sc / 2, -sc / 2, mixed, -mixed)
    kis = (0.0, KI_PRIOR / 2, -KI_PRIOR / 2, -KI_PRIOR / 2, KI_PRIOR / 2)
    starts = [np.r_[k, d, ki] for k, d, ki in zip(ks, ds, kis)][:n_starts]

    def solve(k: int) -> StartResult:
        return _solve(evaluate, np.clip(starts[k], L, U), L, U, xk, row, progress, f"start {k + 1}/{len(starts)}")

    # the starts are independent: ``concurrent`` of them at once keep every worker of the evaluator's pool busy
    with ThreadPoolExecutor(max_workers=max(1, concurrent)) as ex:
        results = list(ex.map(solve, range(len(starts))))
    near = held_starts(results)
    best = near[0]
    xb = np.r_[np.log(best.K[:n]), best.K[n:]]
    xs = np.array([np.r_[np.log(r.K[:n]), r.K[n:]] for r in near])
    J = best.jacobian
    cov = np.linalg.pinv(J.T @ J)
    half = Z_SIGMA * np.sqrt(np.maximum(np.diag(cov), 0.0))
    lo_x = np.maximum(np.minimum(xb - half, xs.min(0)), L)
    hi_x = np.minimum(np.maximum(xb + half, xs.max(0)), U)
    # identifiability: the data rows' Jacobian in units of each unknown's prior scale (a singular value above 1:
    # the entries fix that combination better than its prior does)
    scale = np.r_[LOG_K_SHARE * (U[:n] - L[:n]), sc, KI_PRIOR]
    _, sv, Vt = np.linalg.svd(J[:9] * scale[None, :], full_matrices=False)
    status = ("converged" if all(r.converged for r in results)
              else f"{sum(r.converged for r in results)} of {len(results)} starts converged")
    for r in results:  # the answers split into their parts
        r.delta, r.ki, r.K = r.K[n:n + nf], float(np.exp(r.K[n + nf])), r.K[:n]
        r.start = r.start[:n]
    spread = 0.5 * (xs.max(0) - xs.min(0))
    return Stage2Result(best.K, np.column_stack([np.exp(lo_x[:n]), np.exp(hi_x[:n])]), best.residual[:9] * SIGMA_ROW,
                        results, spread[:n], status, sum(r.iterations for r in results),
                        sum(r.evaluations for r in results), time.perf_counter() - t0,
                        np.exp(best.residual[:9] * SIGMA_ROW), delta=best.delta,
                        delta_interval=np.column_stack([lo_x[n:n + nf], hi_x[n:n + nf]]), rows=best.rows,
                        singular=sv, directions=Vt,
                        names=[f"spring{i + 1}.K" for i in range(n)] + factor_names(n) + ["K_I.scale"],
                        delta_spread=spread[n:n + nf], ki=best.ki,
                        ki_interval=(float(np.exp(lo_x[-1])), float(np.exp(hi_x[-1]))))
