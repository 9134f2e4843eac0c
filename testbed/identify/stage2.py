"""Stage 2: the joint stiffnesses from the PID row of Table 4.1 (joint entries only).

Six stiffnesses for six numbers: each joint's motor-side RMS error under the thesis's PID depends
mostly on its own spring. The runs are on the identified model without parameter mismatch (the
flexible plant with stiction and 20-bit encoders): the stiffness is what explains the printed row
if the feedforward were exact, and the mismatch (set from the intervals, not fitted) is then the
default plant's uncertainty on top. The residual is ``log`` of the RMS minus ``log`` of the printed
row; the spring damping follows the cited damping ratio (:mod:`testbed.identify.params`), not fitted;
the Cartesian row is validation.

The objective is non-smooth at small steps (stiction, encoder quantization) and, for a joint whose
error has a floor, not matchable, so the method is bounded least squares in ``log K`` with a
finite-difference Jacobian of a fixed log-step (:data:`LOG_STEP`), from several starts; each start
reports the optimizer's status (converged by its step or cost tolerance, or stopped at
:data:`MAX_ITER` evaluations) and the starts' spread is reported.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from testbed import thesis

LOG_STEP = 0.05  # finite-difference step in log K (a 5 % change: above the stiction/quantization roughness)
TOL = 0.02  # the step tolerance in log K, and the RMS change (2 %) behind the stiffness interval
MAX_ITER = 10  # residual evaluations of one start (each Jacobian costs six more runs, in one batch)
SEEDS = (0,)  # the runs have no mismatch draw: one run per evaluation


@dataclass
class StartResult:
    """One start of stage 2: where it began and ended, how, and its residuals (log ratios)."""

    start: np.ndarray
    K: np.ndarray
    residual: np.ndarray
    converged: bool
    at_bound: list[int]
    iterations: int
    evaluations: int
    jacobian: np.ndarray


@dataclass
class Stage2Result:
    """The stiffnesses (Nm/rad), their intervals, and every start's report."""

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
    profiles: dict[str, list[tuple[float, float]]] = field(default_factory=dict)  # springs at a bound


class PIDErrors:
    """Closed-loop PID RMS errors of candidate stiffnesses, on the campaign engine (a kept process pool).

    The stage-1 model is written to a temporary folder; one call evaluates a batch of stiffness
    vectors on every seed (one campaign), each run a row.

    Parameters
    ----------
    xml : str
        MJCF text of the model after stage 1 (its widths already set).
    damping : callable
        ``K (n,) -> D_k (n,)``, the spring damping of a stiffness vector.
    """

    def __init__(self, xml: str, damping: Callable[[np.ndarray], np.ndarray], seeds: Sequence[int] = SEEDS,
                 jobs: int = 2) -> None:
        self.seeds = list(seeds)
        self.jobs = jobs
        self.damping = damping
        self.dir = tempfile.TemporaryDirectory(prefix="testbed-identify-")
        self.model = str(Path(self.dir.name) / "stage1.xml")
        Path(self.model).write_text(xml)
        self.pool = ProcessPoolExecutor(max_workers=jobs)
        self.runs = 0

    def __call__(self, Ks: np.ndarray) -> np.ndarray:
        """RMS errors (b, seeds, 9): theta_1..6 rad, x y z m (a diverged run: 1 rad, 1 m)."""
        from testbed import campaign
        from testbed.identify.model_io import fmt

        specs = []
        for K in Ks:
            # as the model file holds them: the runs are sensitive to the last bits of their inputs
            # (stiction, encoder quantization), so the candidates' rounding noise must not reach them
            K = np.array([float(fmt(v)) for v in K])
            plant = (("joint_damping", tuple(float(fmt(v)) for v in self.damping(K))),
                     ("joint_stiffness", tuple(float(v) for v in K)), ("perturb", False))
            specs += [campaign.RunSpec(s, "pid", plant, (), "rigid", self.model) for s in self.seeds]
        res = campaign.run_campaign(specs, Path(self.dir.name) / "runs", jobs=self.jobs, batch=1, progress=False,
                                    executor=self.pool)
        self.runs += len(specs)
        rows = np.array([[1.0] * 9 if r["error"] else [r[a] for a in campaign.AXES] for r in res.rows])
        return rows.reshape(len(Ks), len(self.seeds), 9)

    def close(self) -> None:
        """Stop the worker pool and remove its temporary model files."""
        self.pool.shutdown()
        self.dir.cleanup()


def residual(errors: np.ndarray) -> np.ndarray:
    """Log ratio of the seeds' geometric-mean joint RMS to the thesis's PID row, (..., 6)."""
    target = np.log(np.array(thesis.TABLE_5_1["pid"][:6]))
    return np.mean(np.log(errors[..., :6]), axis=-2) - target


def _solve(evaluate: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           progress: Callable[[str], None], label: str) -> StartResult:
    """One start: bounded least squares (scipy's TRF) on ``log K`` with a fixed-step finite-difference
    Jacobian (:data:`LOG_STEP`, the six perturbed runs in one batch). A joint whose row cannot be
    matched (the error has a floor: stiffer springs ring against the 1 kHz servo) ends at the
    stiffness of its smallest error."""
    from scipy.optimize import least_squares

    evals = 0
    cache: dict[bytes, np.ndarray] = {}

    def f(X: np.ndarray) -> np.ndarray:
        nonlocal evals
        todo = [x for x in X if x.tobytes() not in cache]
        if todo:
            evals += len(todo)
            for x, r in zip(todo, residual(evaluate(np.exp(np.array(todo))))):
                cache[x.tobytes()] = r
        return np.array([cache[x.tobytes()] for x in X])

    def fun(x: np.ndarray) -> np.ndarray:
        r = f(x[None])[0]
        progress(f"  stage 2, {label}: {evals} runs, max |log ratio| {np.abs(r).max():.3f}")
        return r

    def jac(x: np.ndarray) -> np.ndarray:
        h = np.where(x + LOG_STEP <= hi, LOG_STEP, -LOG_STEP)
        F = f(np.vstack([x[None], x[None] + np.diag(h)]))
        return (F[1:] - F[0]).T / h[None, :]

    x = np.clip(x0, lo + 1e-9, hi - 1e-9)
    sol = least_squares(fun, x, jac=jac, bounds=(lo, hi), method="trf", max_nfev=MAX_ITER, xtol=TOL / 4,
                        ftol=1e-3)
    fx = f(sol.x[None])[0]
    pressing = ((sol.x <= lo + 1e-6) & (sol.grad > 0)) | ((sol.x >= hi - 1e-6) & (sol.grad < 0))
    ok = bool(sol.status > 0)
    return StartResult(np.exp(x0), np.exp(sol.x), fx, ok, [int(i) for i in np.flatnonzero(pressing)],
                       int(sol.nfev), evals, jac(sol.x))


def fit_stiffness(evaluate: Callable[[np.ndarray], np.ndarray], K_prior: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  progress: Callable[[str], None] = print, n_starts: int = 5) -> Stage2Result:
    """Stage 2 from ``n_starts`` starts around the prior (the prior, x2 and /2, and two mixed ones).

    The answer is the converged start with the smallest residual; its interval is what a :data:`TOL`
    change of the matched RMS allows (through the inverse Jacobian), widened to hold every converged
    start's answer.
    """
    t0 = time.perf_counter()
    x0 = np.log(K_prior)
    L, U = np.log(lo), np.log(hi)
    n = len(x0)
    alt = np.where(np.arange(n) % 2 == 0, 0.7, -0.7)
    starts = [x0, x0 + 0.7, x0 - 0.7, x0 + alt, x0 - alt][:n_starts]
    results = [_solve(evaluate, np.clip(s, L, U), L, U, progress, f"start {k + 1}/{len(starts)}")
               for k, s in enumerate(starts)]
    conv = [r for r in results if r.converged] or results
    best = min(conv, key=lambda r: np.linalg.norm(r.residual))
    logs = np.log(np.array([r.K for r in conv]))
    spread = 0.5 * (logs.max(0) - logs.min(0))
    # what the tolerance allows: a TOL change of each matched log RMS through the inverse Jacobian, around
    # the answer, widened to hold every converged start's answer (their spread is part of the uncertainty)
    Jinv = np.linalg.pinv(best.jacobian)
    half = TOL * np.sqrt(np.sum(Jinv**2, axis=1))
    xb = np.log(best.K)
    interval = np.column_stack([np.exp(np.maximum(np.minimum(xb - half, logs.min(0)), L)),
                                np.exp(np.minimum(np.maximum(xb + half, logs.max(0)), U))])
    status = ("converged" if all(r.converged for r in results)
              else f"{sum(r.converged for r in results)} of {len(results)} starts converged")
    return Stage2Result(best.K, interval, best.residual, results, spread, status,
                        sum(r.iterations for r in results), sum(r.evaluations for r in results),
                        time.perf_counter() - t0, np.exp(best.residual))
