"""Stage 1c: the thesis's travel times as data on the rigid model's inertias (issue 51).

The thesis prints what its planner made of its path on its robot: the pure time-optimal plan's travel time
(Sec. 2.5.1), the acceleration-limited plan's (Sec. 3.1.2) and the jerk plan's at ten values of lambda (Table 3.1):
the folder's ``comparison.json`` ``travel_times``. Each is planned here as the thesis planned it: its constraint
set (torque limits, viscous and Coulomb friction; the acceleration limits and the jerk term where the plan has
them; no rated speeds), its problem (the SOCPs (2.23), (3.5), (3.13)), the grid alone at N = 1200 and the folder's
ramps. The torque-limited times (time-optimal, accel, small lambda) follow the inertias and the friction the
motors push against; the jerk-dominated ones (lambda >= 0.4) follow the path alone (the jerk term (3.10) is a
kinematic measure). So the times trade the path's shape against the inertias: the path fit
(``scenarios.path_fit --fit``) fits both, and identification (:mod:`testbed.identify.pipeline`) updates stage 1b's
parameters with the times on the folder's path.

The update is Bayesian, stage 1b's fit as the prior: its posterior (a Gaussian in the optimizer coordinates,
``stage1.cov``) whitened, the times' Jacobian in those coordinates, and its leading right singular vectors (the
combinations of inertias and friction the times see: :data:`DIRECTIONS` of them carry all but a few per cent of
it) the directions the parameters move along, ``z = z_1b + D alpha``, ``alpha`` with a unit Gaussian prior against
log-time residuals of :data:`TIME_SIGMA`. The other combinations stay at stage 1b's answer (the times do not see
them, to first order); the covariance is the linearized Gaussian update with the full Jacobian.

A hard constraint, as in the path fit: the plans the thesis ran on the robot (the jerk plans at lambda = 0.02 and
0.2, Fig. 3.7 and 3.9) keep every joint at or below its rated speed, a wall of residuals ``SPEED_WEIGHT
log(ratio)`` above it (the plans' own 1 kHz samples).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from testbed.errors import ConfigError, PathError, PlanningError, TestbedWarning
from testbed.model.published import comparison_of
from testbed.model.robot import Robot
from testbed.study_defaults import DEFAULT_N

FIT_N = DEFAULT_N  # the thesis's grid (Sec. 2.5): with the linear ramps t_f depends on it
EXECUTED = (0.02, 0.2)  # lambda of the jerk plans the thesis ran on the robot (Fig. 3.7, 3.9): rated speeds bind them
SPEED_WEIGHT = 10.0  # a residual per executed plan and joint, SPEED_WEIGHT log(ratio) above the rated speed: 1 %
# over it costs as much as a travel time 10 % off (a hard constraint held by a steep wall, checked at the answer)
PENALTY = 3.0  # log-residual of every target where the path cannot be planned (out of reach)
# the times' log residual that costs as much as one standard deviation of stage 1b's posterior: half the 2 % to
# which the path fit holds the times (the thesis prints them to 1 ms, 0.03 %; the model family is coarser)
TIME_SIGMA = 0.01
DIRECTIONS = 2  # whitened directions moved: measured, the times' whitened Jacobian's singular values 0.156, 0.016,
# 0.0055, 0.0028 ... on the folder's fitted path (a third adds under 0.4 % of its norm)
SD_STEP = 0.25  # the Jacobian's step in each stage-1 coordinate: a quarter of its posterior standard deviation
ALPHA_STEP = 0.05  # the alpha fit's finite-difference step (posterior standard deviations)
ALPHA_BOUND = 4.0  # |alpha| <= this many standard deviations
MAX_NFEV = 12  # steps of the alpha fit (each plans the twelve targets and the second executed plan three times)


def targets(robot: Robot) -> list[tuple[str, float | None, float]]:
    """The twelve targets: (variant, lambda, published t_f in s), from the robot folder's ``comparison.json``
    (its ``travel_times``)."""
    tt = comparison_of(robot).travel_times
    out: list[tuple[str, float | None, float]] = [("time-optimal", None, tt["time-optimal"][0.0]),
                                                  ("accel", None, tt["accel"][0.0])]
    out += [("jerk", lam, t) for lam, t in tt["jerk"].items()]
    return out


def validation(robot: Robot) -> tuple[str, float, float]:
    """The held-out travel time (variant, lambda, t_f in s): the folder's ``validation_times``' jerk entry."""
    (lam, t), = comparison_of(robot).validation_times["jerk"].items()
    return "jerk", lam, t


def plan_of(robot: Robot, path: Any, variant: str, lam: float | None, n: int, speed_limits: bool = False,
            ramp: str | None = None) -> Any:
    """One plan with the thesis's constraint set, problem and ramps (module doc), on the grid alone; ``ramp``:
    another ramp than the robot folder's (``cbrt``: the experiment that shows what the linear one does)."""
    import planners
    from testbed.defaults.setup import robot_plan_options

    kw = robot_plan_options(robot, variant) | {"speed_limits": speed_limits}
    if ramp is not None and "ramp" in kw:
        kw["ramp"] = ramp
    if lam is not None:
        kw["lam"] = lam
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TestbedWarning)
        return planners.make(variant, N=n, servo_period=None, **kw).plan(path, robot)


def times_and_speeds(robot: Robot, shape: Any, n: int = FIT_N, ramp: str | None = None,
                     speeds: bool = True) -> tuple[np.ndarray, np.ndarray] | None:
    """The twelve targets' t_f (s) on the path of ``shape`` (a :class:`~testbed.path.shape.PathShape`) and, with
    ``speeds``, the executed plans' peak joint speed over the rated (:data:`EXECUTED`, each planned with the
    thesis's constraint set, torque limits alone: shape (2, n)); None where the path cannot be planned."""
    from planners.measures import speed_ratio
    from testbed.path import thesis_path

    try:
        path = thesis_path(robot, shape=shape)
        plans = {(v, lam): plan_of(robot, path, v, lam, n, ramp=ramp) for v, lam, _ in targets(robot)}
        t = np.array([plans[(v, lam)].t_f for v, lam, _ in targets(robot)])
        if not speeds:
            return t, np.zeros((0, robot.n))
        ex = [plans.get(("jerk", lam)) or plan_of(robot, path, "jerk", lam, n, ramp=ramp) for lam in EXECUTED]
        return t, np.array([speed_ratio(p, robot) for p in ex])
    except (PathError, PlanningError):
        return None


def residuals(robot: Robot, shape: Any, ramp: str | None = None) -> np.ndarray:
    """Log ratio of the model's twelve travel times to the thesis's on the path of ``shape``, then the speed wall
    (:data:`SPEED_WEIGHT`) of each executed plan's joints: shape (12 + 2 n,); :data:`PENALTY` everywhere where the
    path cannot be planned."""
    goal = np.array([tt for _, _, tt in targets(robot)])
    got = times_and_speeds(robot, shape, ramp=ramp)
    if got is None:
        return np.full(len(goal) + len(EXECUTED) * robot.n, PENALTY)
    t, rho = got
    return np.concatenate([np.log(t / goal), SPEED_WEIGHT * np.maximum(np.log(rho.ravel()), 0.0)])


@dataclass
class Gaussian:
    """Stage 1b's posterior in its optimizer coordinates (the posterior file's ``stage1`` entry).

    Attributes
    ----------
    names : (P,) the stage-1 parameters; z : (P,) the mean; cov : (P, P) the covariance
    log : (P,) which coordinates are log of the value; lo, hi : (P,) the prior's bounds in those coordinates
    """

    names: list[str]
    z: np.ndarray
    cov: np.ndarray
    log: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    @classmethod
    def of(cls, entry: dict[str, Any]) -> Gaussian:
        """From a posterior file's ``stage1`` (or ``stage1_gains``) entry."""
        return cls(list(entry["names"]), np.asarray(entry["z"], float), np.asarray(entry["cov"], float),
                   np.asarray(entry["log"], bool), np.asarray(entry["z_lo"], float), np.asarray(entry["z_hi"], float))

    def values(self, z: np.ndarray) -> np.ndarray:
        """Physical values (P,) of coordinates ``z``."""
        return np.where(self.log, np.exp(z), z)

    def interval(self, z_sigma: float) -> np.ndarray:
        """(P, 2) each parameter's interval, the mean plus and minus ``z_sigma`` standard deviations inside the
        bounds, in physical units (stage 1b's intervals, :class:`~testbed.identify.stage1.Stage1Result`)."""
        from testbed.identify.stage1 import interval

        return interval(self.z, self.cov, self.lo, self.hi, self.values, z_sigma)

    def root(self) -> np.ndarray:
        """A square root ``L`` of the covariance (``L L^T = cov``; the whitening)."""
        w, V = np.linalg.eigh(0.5 * (self.cov + self.cov.T))
        return V * np.sqrt(np.maximum(w, 0.0))


_PARAMS: dict[tuple[str, str], Any] = {}  # per process: the structure each (model file, prior) compiles to


class Model:
    """Robots with stage 1's coordinates ``z`` written into the identified values ``values`` (every prior
    parameter), on the model file ``model``'s structure with the prior ``prior``: what a worker needs to plan on a
    candidate (a :class:`~testbed.identify.params.ModelParams` made once per process)."""

    def __init__(self, model: str | Path, prior: str | Path, values: np.ndarray, post: Gaussian) -> None:
        self.model, self.prior = str(model), str(prior)
        self.base = np.asarray(values, float)
        self.post = post
        self._mp: Any = None

    def __getstate__(self) -> dict[str, Any]:
        return self.__dict__ | {"_mp": None}  # the compiled models are rebuilt in the worker, once (_PARAMS)

    def params(self) -> Any:
        """The :class:`~testbed.identify.params.ModelParams` of the model file and prior."""
        if self._mp is None:
            key = (self.model, self.prior)
            if key not in _PARAMS:
                from testbed.identify.params import ModelParams
                from testbed.identify.prior import load_prior

                _PARAMS[key] = ModelParams(Robot.load(self.model), load_prior(self.prior))
            self._mp = _PARAMS[key]
        return self._mp

    def values_at(self, z: np.ndarray) -> np.ndarray:
        """Every prior parameter's value with the stage-1 coordinates ``z`` (clipped to the prior's bounds)."""
        mp = self.params()
        v = self.base.copy()
        v[mp.positions(self.post.names)] = self.post.values(np.clip(z, self.post.lo, self.post.hi))
        return v

    def robot_at(self, z: np.ndarray) -> Robot:
        """The robot (plant and rigid twin) at the stage-1 coordinates ``z``."""
        return self.params().robot_of(self.values_at(z))


def _residuals_at(args: tuple[Model, np.ndarray, Any, str | None]) -> np.ndarray:
    """:func:`residuals` of ``shape`` on the model's robot at coordinates ``z`` (a worker's task)."""
    model, z, shape, ramp = args
    return residuals(model.robot_at(z), shape, ramp)


def _map(executor: Executor | None, tasks: list[Any]) -> list[np.ndarray]:
    return [_residuals_at(t) for t in tasks] if executor is None else list(executor.map(_residuals_at, tasks))


@dataclass
class Directions:
    """The combinations of stage 1's parameters the times see (module doc).

    Attributes
    ----------
    D : (P, k) the directions in the optimizer coordinates, one posterior standard deviation each (``L v``), signed
    so that each lengthens the time-optimal plan; singular : (12,) the whitened Jacobian's singular values (d log
    t_f per standard deviation); jacobian : (12, P) d log t_f / d z at stage 1b's answer; sd : (P,) each
    coordinate's posterior standard deviation
    """

    D: np.ndarray
    singular: np.ndarray
    jacobian: np.ndarray
    sd: np.ndarray

    def leading(self, names: list[str], top: int = 5) -> list[dict[str, float]]:
        """Each direction's ``top`` largest moves, in standard deviations of each parameter's own posterior."""
        scaled = self.D / self.sd[:, None]
        return [{names[i]: float(d[i]) for i in np.argsort(-np.abs(d))[:top]} for d in scaled.T]


def directions(model: Model, shape: Any, k: int = DIRECTIONS, executor: Executor | None = None,
               ramp: str | None = None) -> Directions:
    """The times' Jacobian in stage 1's coordinates at its answer (one-sided steps of :data:`SD_STEP` standard
    deviations, inward at a bound) and its ``k`` leading whitened directions (:class:`Directions`)."""
    post = model.post
    sd = np.sqrt(np.maximum(np.diag(post.cov), 0.0))
    h = SD_STEP * sd
    sign = np.where(post.z + h <= post.hi, 1.0, -1.0)
    Z = [post.z] + [post.z + sign[j] * h[j] * np.eye(len(post.z))[j] for j in range(len(post.z))]
    R = _map(executor, [(model, z, shape, ramp) for z in Z])
    n_t = len(targets(model.params().robot))
    if np.any(np.array([r[:n_t] for r in R]) == PENALTY):
        raise PlanningError("stage 1c: the folder's path cannot be planned at stage 1b's answer or a step from it")
    T = np.array([r[:n_t] for r in R])
    J = ((T[1:] - T[0]) / (sign * h)[:, None]).T
    L = post.root()
    _, s, Vt = np.linalg.svd(J @ L, full_matrices=False)
    D = L @ Vt[:k].T
    D *= np.where(J[0] @ D < 0, -1.0, 1.0)[None]
    return Directions(D, s, J, sd)


@dataclass
class Update:
    """Stage 1c's answer.

    Attributes
    ----------
    alpha : (k,) the move along the directions (standard deviations); z : (P,) the coordinates there; posterior :
    the updated Gaussian (mean ``z``); directions; status, message, nfev, success : the optimizer's report; cost,
    cost0 : the objective at the answer and at stage 1b's; residual : (12 + 2 n,) the times' log residuals and
    the speed wall at the answer; at_bound : the stage-1 parameters the move clipped at a bound; wall_s
    """

    alpha: np.ndarray
    z: np.ndarray
    posterior: Gaussian
    directions: Directions
    status: int
    message: str
    nfev: int
    success: bool
    cost: float
    cost0: float
    residual: np.ndarray
    at_bound: list[str]
    wall_s: float


def objective(r: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """The stage-1c residual vector: the times' and the wall's (:func:`residuals`), then the prior's,
    ``TIME_SIGMA alpha`` (one standard deviation costs as much as a time :data:`TIME_SIGMA` off)."""
    return np.concatenate([r, TIME_SIGMA * np.asarray(alpha, float)])


def fit_alpha(model: Model, shape: Any, executor: Executor | None = None, ramp: str | None = None,
              progress: Callable[[str], None] | None = None) -> Update:
    """Stage 1c: ``alpha`` minimizing :func:`objective` with the path ``shape`` held (bounded TRF from 0, forward
    differences of :data:`ALPHA_STEP` in parallel on ``executor``), and the Gaussian update (module doc)."""
    from scipy.optimize import least_squares

    t0 = time.perf_counter()
    post = model.post
    dirs = directions(model, shape, executor=executor, ramp=ramp)
    k = dirs.D.shape[1]
    seen: dict[tuple[float, ...], np.ndarray] = {}

    def batch(A: list[np.ndarray]) -> list[np.ndarray]:
        new = [a for a in A if tuple(a) not in seen]
        for a, r in zip(new, _map(executor, [(model, post.z + dirs.D @ a, shape, ramp) for a in new]), strict=True):
            seen[tuple(a)] = objective(r, a)
        return [seen[tuple(a)] for a in A]

    def fun(a: np.ndarray) -> np.ndarray:
        return batch([np.asarray(a, float)])[0]

    def jac(a: np.ndarray) -> np.ndarray:
        a = np.asarray(a, float)
        steps = [a + ALPHA_STEP * np.eye(k)[j] * (1.0 if a[j] + ALPHA_STEP <= ALPHA_BOUND else -1.0)
                 for j in range(k)]
        R = batch([a, *steps])
        return np.column_stack([(R[j + 1] - R[0]) / (steps[j][j] - a[j]) for j in range(k)])

    a0 = np.zeros(k)
    r0 = fun(a0)
    sol = least_squares(fun, a0, jac=jac, bounds=(-ALPHA_BOUND, ALPHA_BOUND), xtol=1e-4, ftol=1e-6,
                        max_nfev=MAX_NFEV)
    z = post.z + dirs.D @ sol.x
    at_bound = [n for n, v, lo, hi in zip(post.names, z, post.lo, post.hi, strict=True) if v < lo or v > hi]
    z = np.clip(z, post.lo, post.hi)
    Jz = dirs.jacobian
    S = Jz @ post.cov @ Jz.T + TIME_SIGMA ** 2 * np.eye(len(Jz))
    G = post.cov @ Jz.T @ np.linalg.inv(S)
    cov = post.cov - G @ Jz @ post.cov
    if progress is not None:
        progress(f"stage 1c: alpha {np.round(sol.x, 3).tolist()} ({sol.nfev} steps, {sol.message})")
    return Update(sol.x, z, Gaussian(post.names, z, 0.5 * (cov + cov.T), post.log, post.lo, post.hi), dirs,
                  int(sol.status), str(sol.message), int(sol.nfev), bool(sol.success), float(sol.cost),
                  0.5 * float(r0 @ r0), np.asarray(sol.fun[:len(r0) - k]), at_bound, time.perf_counter() - t0)


MOVED = 0.1  # a parameter counts as moved beyond this many of its posterior standard deviations


def moved(post: Gaussian, z: np.ndarray) -> dict[str, list[float]]:
    """The parameters that coordinates ``z`` move from ``post``'s mean by more than :data:`MOVED` standard
    deviations: name -> [value at the mean, value at ``z``, the move in standard deviations]."""
    sd = np.sqrt(np.maximum(np.diag(post.cov), 0.0))
    z = np.clip(z, post.lo, post.hi)
    v0, v1 = post.values(post.z), post.values(z)
    return {n: [float(a), float(b), float(d / s)] for n, a, b, d, s in zip(post.names, v0, v1, z - post.z, sd,
                                                                            strict=True) if abs(d) > MOVED * s}


def model_of(robot: Robot, post: dict[str, Any]) -> Model:
    """The :class:`Model` of a robot folder's model and its posterior file's contents ``post``: stage 1b's
    Gaussian (``stage1_gains``, or ``stage1`` where no travel times were used)."""
    from testbed.identify.posterior import posterior_path

    entry = post.get("stage1_gains", post.get("stage1"))
    if entry is None:
        raise ConfigError(f"posterior file {posterior_path(Path(robot.path))} has no stage-1 entry")
    return Model(robot.path, (Path(robot.path).resolve().parent / post["prior"]).resolve(),
                 np.asarray(post["values"], float), Gaussian.of(entry))
