"""Stage 2: the joint stiffnesses and the size of the model error from the PID row of Table 4.1.

The plant of stage 2 is the default plant: the synthesis model of stage 1 with its springs and the model
error ``Delta`` (:class:`testbed.model.plant.Delta`: payload, arm density and friction, three relative
sizes), the flexible plant with stiction and 20-bit encoders, on the default study's plan (the thesis's
travel time). The unknowns are ``log K`` (n) and ``log`` of the three sizes; the residual is ``log`` of
the PID RMS minus ``log`` of the printed row on the joint entries, plus a weak pull of ``log K`` towards
the prior (:data:`REG`: nine unknowns for six numbers). The Cartesian entries are not fitted: joint
compliance inside its cited range cannot reach them (``python -m scenarios.cartesian_floor``), and a fit
that chased them would trade the joints away for a floor it cannot move; they are reported. The spring
damping follows the cited damping ratio (:mod:`testbed.identify.params`), not fitted.

The objective is non-smooth at small steps (stiction, encoder quantization), so the method is bounded
least squares with a finite-difference Jacobian of a fixed log-step (:data:`LOG_STEP`), from several
starts; each start reports the optimizer's status (converged by its step or cost tolerance, or stopped at
:data:`MAX_ITER` evaluations) and the starts' spread is reported.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from testbed import thesis
from testbed.procs import pool

LOG_STEP = 0.05  # finite-difference step in log K (a 5 % change: above the stiction/quantization roughness)
DELTA_STEP = 1e-3  # finite-difference step of a size of Delta (0.1 %: measured to move joint 5's PID RMS by ~30 %)
TOL = 0.02  # the step tolerance in log K, and the RMS change (2 %) behind the intervals
TRUST = (0.5, 0.01)  # the stationarity test's trust region: log K (a factor 1.65), a size of Delta (1 %)
FTOL = 1e-2  # converged when no trusted step lowers the cost by 1 %: the RMS by 0.5 %, below TOL
MAX_ITER = 8  # residual evaluations of one start (each Jacobian costs n + 3 more runs, in one batch)
SEEDS = (0,)  # seed 0: the identified model error itself, no draw
REG = 0.1  # weight of log(K / K_prior) beside the log RMS ratios (a factor e in K costs as a 10 % RMS change)
DELTA_BOUNDS = (0.0, 0.3)  # sizes of Delta (relative), in linear coordinates: none up to 30 %
DELTA_STARTS = (1e-3, 0.0, 3e-3, 3e-3, 0.0)  # per start: 0.1 % (the feedforward accuracy the PID row suggests),
# none, and 0.3 %
PROFILE = (0.0, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)  # the sizes of a Delta profile (its interval)


@dataclass
class StartResult:
    """One start of stage 2: where it began and ended (stiffness ``K``, sizes ``delta``), how, and its residuals."""

    start: np.ndarray
    K: np.ndarray
    residual: np.ndarray
    converged: bool
    at_bound: list[int]
    iterations: int
    evaluations: int
    jacobian: np.ndarray
    rows: np.ndarray  # the nine RMS of the answer (rad, m)
    delta: np.ndarray = field(default_factory=lambda: np.zeros(0))  # sizes of Delta (after the split)


@dataclass
class Stage2Result:
    """The stiffnesses (Nm/rad) and model-error sizes, their intervals, and every start's report."""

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
    delta: np.ndarray = field(default_factory=lambda: np.zeros(0))  # sizes (payload, links, friction)
    delta_interval: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    rows: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the nine RMS of the answer (rad, m)


class PIDErrors:
    """Closed-loop PID RMS errors of candidate stiffnesses and model errors, on the campaign engine (a kept
    process pool).

    The stage-1 model is written to a temporary folder; one call evaluates a batch of candidates
    ``(K (n), sizes (3))`` on every seed (one campaign), each run a row.

    Parameters
    ----------
    xml : str
        MJCF text of the model after stage 1 (its widths already set).
    damping : callable
        ``K (n,) -> D_k (n,)``, the spring damping of a stiffness vector.
    executor : ProcessPoolExecutor, optional
        A pool to run on, the caller's (it stays open at :meth:`close`); default a pool of ``jobs`` workers.
    """

    def __init__(self, xml: str, damping: Callable[[np.ndarray], np.ndarray], seeds: Sequence[int] = SEEDS,
                 jobs: int = 2, like: str | Path | None = None,
                 executor: ProcessPoolExecutor | None = None) -> None:
        self.seeds = list(seeds)
        self.jobs = jobs
        self.damping = damping
        self.dir = tempfile.TemporaryDirectory(prefix="testbed-identify-")
        self.model = str(Path(self.dir.name) / "stage1.xml")
        Path(self.model).write_text(xml)
        if like is not None:  # the runs use the robot's own gains and path (its robot.json)
            from testbed.model.defaults import copy_defaults

            copy_defaults(like, self.dir.name)
        self.own = executor is None  # a pool the caller passes is the caller's to shut down
        self.pool = pool(jobs) if executor is None else executor
        self.runs = 0
        self._lock = threading.Lock()
        import mujoco

        self.n = int(mujoco.MjModel.from_xml_string(xml).nu)  # joints: one motor each

    def __call__(self, P: np.ndarray) -> np.ndarray:
        """RMS errors (b, seeds, 9) of candidates ``P`` (b, n + 3): theta_1..n rad, x y z m (a diverged run:
        1 rad, 1 m). Columns: the stiffness (Nm/rad), then the sizes of ``Delta`` (payload, links,
        friction); a candidate of n columns has no model error."""
        from testbed import campaign
        from testbed.identify.model_io import fmt
        from testbed.model.plant import DELTA_FIELDS

        specs = []
        for row in np.atleast_2d(P):
            # as the model file holds them: the runs are sensitive to the last bits of their inputs
            # (stiction, encoder quantization), so the candidates' rounding noise must not reach them
            row = np.array([float(fmt(v)) for v in row])
            K, sizes = (row[: self.n], row[self.n:]) if len(row) > self.n else (row, None)
            plant = (("joint_damping", tuple(float(fmt(v)) for v in self.damping(K))),
                     ("joint_stiffness", tuple(float(v) for v in K)))
            if sizes is None:
                plant += (("perturb", False),)
            else:
                plant += tuple((f, float(v)) for f, v in zip(DELTA_FIELDS, sizes))
            specs += [campaign.RunSpec(s, "pid", plant, (), "rigid", self.model) for s in self.seeds]
        # one campaign folder per calling thread: concurrent starts (fit_pid_row) never write one table together
        out = Path(self.dir.name) / f"runs-{threading.get_ident()}"
        res = campaign.run_campaign(specs, out, jobs=self.jobs, batch=1, progress=False, executor=self.pool)
        with self._lock:
            self.runs += len(specs)
        cols = campaign.axes(self.n)
        rows = np.array([[1.0] * len(cols) if r["error"] else [r[a] for a in cols] for r in res.rows])
        return rows.reshape(len(np.atleast_2d(P)), len(self.seeds), len(cols))

    def close(self) -> None:
        """Stop the worker pool and remove its temporary model files."""
        if self.own:
            self.pool.shutdown()
        self.dir.cleanup()


def residual(errors: np.ndarray) -> np.ndarray:
    """Log ratio of the seeds' geometric-mean joint RMS to the thesis's PID row, (..., n)."""
    target = np.log(thesis.fit_row("pid")[:-3])  # the joint entries (x, y, z last), as the model was fitted
    return np.mean(np.log(errors[..., :-3]), axis=-2) - target


def _solve(evaluate: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           x_prior: np.ndarray, progress: Callable[[str], None], label: str) -> StartResult:
    """One start: bounded least squares (scipy's TRF) on ``x = (log K, sizes of Delta)`` with a fixed-step
    finite-difference Jacobian (:data:`LOG_STEP` in log K, :data:`DELTA_STEP` in a size; the perturbed runs
    in one batch); the residual is the joint entries' log ratios and ``REG (log K - log K_prior)``."""
    from scipy.optimize import least_squares

    n = len(x_prior)
    steps = np.r_[np.full(n, LOG_STEP), np.full(len(x0) - n, DELTA_STEP)]
    evals = 0
    cache: dict[bytes, np.ndarray] = {}
    rows: dict[bytes, np.ndarray] = {}

    def f(X: np.ndarray) -> np.ndarray:
        nonlocal evals
        todo = [x for x in X if x.tobytes() not in cache]
        if todo:
            evals += len(todo)
            e = evaluate(np.array([params(x, n) for x in todo]))
            for x, r, row in zip(todo, residual(e), np.exp(np.mean(np.log(e), axis=-2))):
                cache[x.tobytes()], rows[x.tobytes()] = r, row
        return np.array([np.concatenate([cache[x.tobytes()], REG * (x[:n] - x_prior)]) for x in X])

    def fun(x: np.ndarray) -> np.ndarray:
        r = f(x[None])[0]
        progress(f"  stage 2, {label}: {evals} runs, max |log ratio| {np.abs(r[:-n]).max():.3f}")
        return r

    def jac(x: np.ndarray) -> np.ndarray:
        h = np.where(x + steps <= hi, steps, -steps)
        F = f(np.vstack([x[None], x[None] + np.diag(h)]))
        return (F[1:] - F[0]).T / h[None, :]

    x = np.clip(x0, lo + 1e-12, hi - 1e-9)
    sol = least_squares(fun, x, jac=jac, bounds=(lo, hi), method="trf", max_nfev=MAX_ITER,
                        xtol=TOL / 4, ftol=FTOL, x_scale=steps)
    fx = f(sol.x[None])[0]
    J = jac(sol.x)
    pressing = ((sol.x <= lo + 1e-6 * steps) & (sol.grad > 0)) | ((sol.x >= hi - 1e-6 * steps) & (sol.grad < 0))
    trust = np.r_[np.full(n, TRUST[0]), np.full(len(x0) - n, TRUST[1])]
    ok = bool(sol.status > 0) or stationary(fx, J, sol.x, lo, hi, trust)
    return StartResult(params(x0, n), params(sol.x, n), fx, ok, [int(i) for i in np.flatnonzero(pressing)],
                       int(sol.nfev), evals, J, rows[sol.x.tobytes()])


def params(x: np.ndarray, n: int) -> np.ndarray:
    """Physical candidate ``(K (n) Nm/rad, sizes (3))`` of the optimizer coordinates ``(log K, sizes)``."""
    return np.r_[np.exp(x[:n]), x[n:]]


def stationary(r: np.ndarray, J: np.ndarray, x: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               trust: np.ndarray) -> bool:
    """Whether the local linear model promises no step worth taking: the best step inside the bounds and the
    trust region ``trust`` (per coordinate, :data:`TRUST`) lowers ``0.5 |r|^2`` by under :data:`FTOL` of it.

    The stopping test of a noisy objective: scipy's own tests compare successive costs, which the stiction
    and encoder noise keep from settling, so a start that has reached the optimum can still run out of
    evaluations; this asks the model at the answer instead (a first-order stationarity test with bounds).
    """
    from scipy.optimize import lsq_linear

    step = lsq_linear(J, -r, bounds=(np.maximum(lo - x, -trust), np.minimum(hi - x, trust))).x
    now, then = 0.5 * float(r @ r), 0.5 * float(np.sum((r + J @ step) ** 2))
    return now - then < FTOL * now


def fit_pid_row(evaluate: Callable[[np.ndarray], np.ndarray], K_prior: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                progress: Callable[[str], None] = print, n_starts: int = 5, concurrent: int = 1) -> Stage2Result:
    """Stage 2 from ``n_starts`` starts: the stiffness at the prior, x2 and /2 and two mixed ones, the sizes of
    ``Delta`` at :data:`DELTA_STARTS`.

    The answer is the converged start with the smallest residual. The stiffness interval is what a
    :data:`TOL` change of the matched RMS allows (through the inverse Jacobian), widened to hold every
    converged start's answer; each size of ``Delta`` gets its interval from a profile (:func:`delta_profile`),
    widened likewise. ``concurrent``: starts solved at once (threads; ``evaluate`` must then be thread-safe,
    as :class:`PIDErrors` is).
    """
    t0 = time.perf_counter()
    n = len(K_prior)
    xk = np.log(K_prior)
    L = np.r_[np.log(lo), np.full(3, DELTA_BOUNDS[0])]
    U = np.r_[np.log(hi), np.full(3, DELTA_BOUNDS[1])]
    alt = np.where(np.arange(n) % 2 == 0, 0.7, -0.7)
    ks = (xk, xk + 0.7, xk - 0.7, xk + alt, xk - alt)
    starts = [np.r_[k, np.full(3, d)] for k, d in zip(ks, DELTA_STARTS)][:n_starts]
    def solve(k: int) -> StartResult:
        return _solve(evaluate, np.clip(starts[k], L, U), L, U, xk, progress, f"start {k + 1}/{len(starts)}")

    # the starts are independent: ``concurrent`` of them at once keep every worker of the evaluator's pool busy
    # (a start alone leaves workers idle during its single-run steps); each start's numbers are the same
    with ThreadPoolExecutor(max_workers=max(1, concurrent)) as ex:
        results = list(ex.map(solve, range(len(starts))))
    conv = [r for r in results if r.converged] or results
    best = min(conv, key=lambda r: np.linalg.norm(r.residual))
    logs = np.log(np.array([r.K[:n] for r in conv]))
    spread = 0.5 * (logs.max(0) - logs.min(0))
    # what the tolerance allows: a TOL change of each matched log RMS through the inverse Jacobian, around
    # the answer, widened to hold every converged start's answer (their spread is part of the uncertainty)
    Jinv = np.linalg.pinv(best.jacobian[:-n])
    half = TOL * np.sqrt(np.sum(Jinv**2, axis=1))[:n]
    xb = np.log(best.K[:n])
    interval = np.column_stack([np.exp(np.maximum(np.minimum(xb - half, logs.min(0)), L[:n])),
                                np.exp(np.minimum(np.maximum(xb + half, logs.max(0)), U[:n]))])
    status = ("converged" if all(r.converged for r in results)
              else f"{sum(r.converged for r in results)} of {len(results)} starts converged")
    d_iv = delta_profile(evaluate, best.K[:n], best.K[n:], np.array([r.K[n:] for r in conv]))
    for r in results:  # the answers split into their parts
        r.delta, r.K = r.K[n:], r.K[:n]
        r.start = r.start[:n]
    ratio = np.exp(best.residual[:-n])
    return Stage2Result(best.K, interval, best.residual[:-n], results, spread, status,
                        sum(r.iterations for r in results), sum(r.evaluations for r in results),
                        time.perf_counter() - t0, ratio, delta=best.delta, delta_interval=d_iv, rows=best.rows)


def delta_profile(evaluate: Callable[[np.ndarray], np.ndarray], K: np.ndarray, delta: np.ndarray,
                  answers: np.ndarray) -> np.ndarray:
    """Each size's interval (3, 2): the sizes of :data:`PROFILE` (and the answer's) at which no joint entry's
    log RMS moves by more than :data:`TOL` from the answer's, the other sizes and the stiffness held, widened
    to hold every converged start's size (``answers``, (m, 3)). The Jacobian cannot give it: near a size of 0
    the RMS is flat in it (quadratic), and a finite difference there measures the stiction noise."""
    cands = []
    for j in range(3):
        for v in PROFILE:
            d = delta.copy()
            d[j] = v
            cands.append(np.r_[K, d])
    base = residual(evaluate(np.r_[K, delta][None]))[0]
    r = residual(evaluate(np.array(cands))).reshape(3, len(PROFILE), -1)
    out = np.zeros((3, 2))
    for j in range(3):
        ok = [v for v, rr in zip(PROFILE, r[j]) if np.max(np.abs(rr - base)) <= TOL] + [float(delta[j])]
        out[j] = [min(min(ok), answers[:, j].min()), max(max(ok), answers[:, j].max())]
    return out
