"""The identification pipeline (:func:`identify`): the three stages of :mod:`testbed.identify` run in order from
the prior, with the closed-loop rows reported and every parameter tabled with its interval and bound."""

from __future__ import annotations

import dataclasses
import os
import time
import warnings
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from testbed import BLAS_THREADS
from testbed.errors import TestbedWarning
from testbed.experiment import simulate_on, synthesize_on
from testbed.identify import travel
from testbed.identify.gains import gain_table
from testbed.identify.home import FAMILY, TARGETS, Z_SIGMA, Start, estimate_home, speed_profile, targets_of
from testbed.identify.model_io import check_estimates, write_model_xml
from testbed.identify.params import YAW_NUMERIC, ModelParams, consistency, link_inertia_of
from testbed.identify.posterior import posterior_json
from testbed.identify.prior import Prior, load_prior
from testbed.identify.stage1 import Stage1Result, combinations, fit_physical
from testbed.identify.stage2 import (
    FIT_RANGE,
    KI_PRIOR,
    KI_RANGE,
    SMOOTH_PLANT,
    PIDErrors,
    Stage2Result,
    factor_names,
    fit_pid_row,
    prior_scales,
    target,
)
from testbed.model.published import comparison_of
from testbed.model.robot import DEFAULT_MODEL, Robot
from testbed.model.robot_defaults import KI_NUMERIC, ki_rule
from testbed.procs import pool, warm

ROLES = {t: "fit" for t in TARGETS} | {"row_pid": "fit", "row_atv": "validation", "row_pwa": "validation"}
DELTA_NAMES = ("delta_payload", "delta_links", "delta_friction")  # the model file's numerics of Delta's sizes


def _plan(robot: Robot) -> Any:
    """The default study's plan (jerk, lambda 0.02, N = 1200, the robot's own speed-limit and ramp settings) of its
    default path on ``robot``, run at the default duration (:func:`testbed.defaults.duration_of`)."""
    import planners
    from testbed.defaults import DEFAULT_DURATION, DEFAULT_LAM, DEFAULT_N, DEFAULT_VARIANT, duration_of
    from testbed.defaults.setup import default_path, robot_plan_options

    plan = planners.make(DEFAULT_VARIANT, lam=DEFAULT_LAM, N=DEFAULT_N,
                         **robot_plan_options(robot, DEFAULT_VARIANT)).plan(default_path(robot), robot)
    t_f = duration_of(DEFAULT_DURATION, DEFAULT_VARIANT, DEFAULT_LAM, None)
    return plan.time_scaled(t_f, robot) if t_f is not None and t_f > plan.t_f else plan


def delta_numerics(s2: Stage2Result | None, n: int) -> dict[str, Any]:
    """The model file's numerics of ``Delta``: the payload's factor and the links' and friction's per joint (n),
    each with its interval (zeros before stage 2)."""
    if s2 is None:
        return {f"{nm}{sfx}": (0.0 if nm == "delta_payload" else np.zeros(n)) for nm in DELTA_NAMES
                for sfx in ("", "_lo", "_hi")}
    parts = {"delta_payload": slice(0, 1), "delta_links": slice(1, n + 1), "delta_friction": slice(n + 1, 2 * n + 1)}
    out: dict[str, Any] = {}
    for nm, sl in parts.items():
        one = nm == "delta_payload"
        out |= {nm: float(s2.delta[sl][0]) if one else s2.delta[sl],
                f"{nm}_lo": float(s2.delta_interval[sl, 0][0]) if one else s2.delta_interval[sl, 0],
                f"{nm}_hi": float(s2.delta_interval[sl, 1][0]) if one else s2.delta_interval[sl, 1]}
    return out


def rows_report(robot: Robot, names: tuple[str, ...] = ("pid", "atv", "pwa"), seed: int = 0) -> dict[str, Any]:
    """RMS rows of the controllers on the default plant of ``robot``, and their ratios to Table 5.1."""
    from testbed import metrics
    from testbed.defaults import default_plant

    ref = _plan(robot).sample(robot)
    out = {}
    for name in names:
        run = simulate_on(default_plant(robot, seed), synthesize_on(name, robot, ref), ref)
        r = metrics.rms(run)
        e = np.concatenate([r["rms_theta"], r["rms_xyz"]])
        out[name] = {"rms": e, "ratio": e / comparison_of(robot).table.motor_side(name, robot.G)}
    return out


def rounding_warning(env: Mapping[str, str] | None = None) -> str | None:
    """The warning for BLAS variables of ``env`` (default ``os.environ``) other than the testbed's one thread
    (:data:`testbed.BLAS_THREADS`), or None: stage 2's answer moves with the rounding of another thread
    count (``python -m scenarios.identify_rounding``), so the shipped model is reproduced under one thread."""
    env = os.environ if env is None else env
    other = [f"{k}={env[k]}" for k, v in BLAS_THREADS.items() if k in env and env[k] != v]
    if not other:
        return None
    return (f"{', '.join(other)} in the environment: stage 2's answer moves with the rounding of another BLAS "
            "thread count (python -m scenarios.identify_rounding); the shipped model was identified with one")


def identify(model: str | Path | None = None, prior_file: str | Path | None = None,
             progress: Callable[[str], None] = print, jobs: int = 2,
             starts: tuple[Start, ...] = FAMILY) -> dict[str, Any]:
    """Run the identification on model file ``model`` (default ``models/m16ib/m16ib.xml``) from ``prior_file``.

    Returns
    -------
    dict
        ``targets`` (role, error, band per printed gain and closed-loop row), ``parameters`` (name,
        prior, value, bounds, interval, at_bound, source), ``home`` (the stage-1a quantities with
        intervals), ``stage1``, ``stage2`` (status, iterations, starts, spread), ``widths``,
        ``consistency`` (violations; empty when consistent), ``timing`` and ``xml`` (the new model).
    """
    if (message := rounding_warning()) is not None:
        warnings.warn(message, TestbedWarning, stacklevel=2)
    # stage 2's workers start with the command (importing the simulation while stage 1 runs here); they die
    # with this process (testbed.procs), so a kill of identify at any stage leaves none behind
    workers = pool(jobs)
    warm(workers, jobs, "testbed.campaign.worker")
    try:
        return _identify(model, prior_file, progress, jobs, starts, workers)
    finally:
        workers.shutdown(cancel_futures=True)


def _identify(model: str | Path | None, prior_file: str | Path | None, progress: Callable[[str], None], jobs: int,
              starts: tuple[Start, ...], workers: ProcessPoolExecutor) -> dict[str, Any]:
    """:func:`identify` on the kept pool ``workers``."""
    t_all = time.perf_counter()
    path = Path(model) if model is not None else DEFAULT_MODEL
    prior = load_prior(prior_file)
    robot = Robot.load(path)
    check_estimates(path, robot.n)
    tg = targets_of(robot)  # refused in one line where the folder has no printed gains
    row = target(robot)  # and where it has no published PID row
    mp = ModelParams(robot, prior)
    v0 = prior.values()
    robot0 = mp.robot_of(v0)
    progress("stage 1a: the home quantities the printed gains fix (6 matrices, 5 starts) ...")
    t0 = time.perf_counter()
    plan0 = _plan(robot0)
    est = estimate_home(plan0, robot0, tg, starts, executor=workers)
    t1a = time.perf_counter() - t0
    progress(f"stage 1a done in {t1a:.1f} s; stage 1b: the physical parameters closest to the prior ...")
    from testbed.identify.posterior import rotor_floor

    floor = dict(zip([f"theta{i + 1}.J_m" for i in range(robot.n)], rotor_floor(robot).tolist()))
    dtheta = speed_profile(plan0, robot0, starts[0])
    s1 = fit_physical(mp, est, dtheta, floor=floor)
    v1 = v0.copy()
    v1[mp.positions(s1.names)] = s1.value
    s1b = s1
    progress(f"stage 1b done in {s1.wall_s:.1f} s (status {s1.status}); stage 1c: the thesis's travel times on the "
             "folder's path ...")
    s1c = _travel_update(robot, path, prior, v1, s1, workers, progress)
    if s1c is not None:
        v1 = travel.Model(path, prior.path, v1, s1c.posterior).values_at(s1c.z)
        s1 = dataclasses.replace(s1, value=s1c.posterior.values(s1c.z), z=s1c.z, cov=s1c.posterior.cov,
                                 interval=s1c.posterior.interval(Z_SIGMA))
        progress(f"stage 1c done in {s1c.wall_s:.1f} s (status {s1c.status}); stage 2: joint stiffness and model "
                 "error to the PID row ...")
    kpos = mp.positions([f"spring{i + 1}.K" for i in range(robot.n)])
    m1 = mp.apply(v1)
    I1 = np.diag(link_inertia_of(m1, robot))
    zeta = prior.damping_ratio.value
    lo = np.array([prior[f"spring{i + 1}.K"].lo for i in range(robot.n)])
    hi = np.array([prior[f"spring{i + 1}.K"].hi for i in range(robot.n)])

    def numerics(s2: Stage2Result | None, v: np.ndarray, K_lo: np.ndarray, K_hi: np.ndarray) -> dict[str, Any]:
        """The model's ``<custom>`` numbers: Delta's sizes, K_I's scale, payload yaw, stiffness interval, damping
        ratio."""
        ki = (1.0, 1.0, 1.0) if s2 is None else (s2.ki, *s2.ki_interval)
        return delta_numerics(s2, robot.n) | dict(zip((KI_NUMERIC, f"{KI_NUMERIC}_lo", f"{KI_NUMERIC}_hi"), ki)) | {
            YAW_NUMERIC: v[mp.index["payload.yaw"]], "stiffness_lo": K_lo, "stiffness_hi": K_hi,
            "damping_ratio": zeta, "damping_ratio_lo": prior.damping_ratio.lo,
            "damping_ratio_hi": prior.damping_ratio.hi}

    # every number the stage-2 runs could read comes from the prior, none from the file's last write
    xml1 = write_model_xml(path, mp, v1, numerics(None, v1, lo, hi))
    errors = PIDErrors(xml1, lambda K: 2.0 * zeta * np.sqrt(np.asarray(K) * I1), jobs=jobs, like=path,
                       executor=workers, K_I=ki_rule(robot.defaults.K_P))
    try:
        s2 = fit_pid_row(errors, v1[kpos], lo, hi, row, progress, concurrent=jobs)
        s2.profiles = stiffness_profiles(errors, s2.K, np.r_[s2.delta, np.log(s2.ki)], lo, hi, row)
    finally:
        errors.close()
    v2 = v1.copy()
    v2[kpos] = s2.K
    xml2 = write_model_xml(path, mp, v2, numerics(s2, v2, s2.interval[:, 0], s2.interval[:, 1]))
    progress(f"stage 2 done in {s2.wall_s:.1f} s ({s2.status}); reporting: the syntheses at every start and the "
             "closed-loop rows ...")
    import mujoco

    robot2 = Robot(mujoco.MjModel.from_xml_string(xml2), path)
    plan2 = _plan(robot2)
    gains = gain_table(robot2, plan2, starts, tg)
    rows = rows_report(robot2)
    targets: dict[str, Any] = {t: {"role": ROLES[t], "error": g["error"], "band": g["band"],
                                   "best_start": g["best_start"], "sign_mismatches": g["sign_mismatches"]}
                               for t, g in gains.items()}
    pid_ratio = np.exp(s2.residual)
    for name, r in rows.items():
        ratio = r["ratio"]
        if name == "pid":
            targets["row_pid"] = {"role": "fit", "error": float(np.max(np.abs(np.log(pid_ratio)))),
                                  "band": [float(pid_ratio.min()), float(pid_ratio.max())],
                                  "ratio_seeds_mean": pid_ratio, "ratio_seed0": ratio}
        else:
            targets[f"row_{name}"] = {"role": "validation", "error": float(np.max(np.abs(np.log(ratio)))),
                                      "band": [float(ratio.min()), float(ratio.max())], "ratio": ratio}
    parameters = parameter_table(prior, mp, v2, s1, s2)
    return {
        "model": str(path), "prior": str(prior.path), "targets": targets, "parameters": parameters,
        "home": {"names": est.names, "value": est.value, "half": est.half, "sigma": est.sigma, "spread": est.spread,
                 "weights": est.targets.weights, "starts": [s.label for s in starts],
                 "fits": [{"start": s.label, "status": f.status, "nfev": f.nfev, "cost": f.cost, "fixed": f.fixed,
                           "of": len(f.z)} for s, f in zip(starts, est.fits)]},
        "stage1": {"status": s1b.status, "message": s1b.message, "nfev": s1b.nfev, "cost": s1b.cost,
                   "cost0": s1b.cost0, "data_cost": s1b.data_cost, "fixed_combinations": combinations(s1b),
                   "fixed": s1b.fixed, "of": len(s1b.names), "at_bound": s1b.at_bound, "profiles": s1b.profiles},
        "stage1c": _travel_report(s1c, s1b, mp, est, dtheta),
        "stage2": {"status": s2.status, "iterations": s2.iterations, "evaluations": s2.evaluations,
                   "starts": [{"start": r.start, "K": r.K, "delta": r.delta, "ki": r.ki, "converged": r.converged,
                               "iterations": r.iterations, "residual": r.residual, "at_bound": r.at_bound,
                               "status": r.status, "cost": r.cost, "consistent": r.consistent}
                              for r in s2.starts],
                   "spread": s2.spread, "K": s2.K, "interval": s2.interval, "ratio": s2.ratio,
                   "profiles": s2.profiles, "rows": s2.rows, "smooth_plant": dict(SMOOTH_PLANT),
                   "identifiability": {"names": s2.names, "singular_values": s2.singular,
                                       "directions": s2.directions,
                                       "fixed": int(np.sum(s2.singular > 1.0))}},
        "delta": {"names": factor_names(robot.n), "value": s2.delta, "interval": s2.delta_interval,
                  "bounds": list(FIT_RANGE), "prior_scale": prior_scales(robot.n), "spread": s2.delta_spread,
                  "starts": [r.delta for r in s2.starts],
                  "at_bound": [nm for nm, v in zip(factor_names(robot.n), s2.delta)
                               if v <= FIT_RANGE[0] + 1e-6 or v >= FIT_RANGE[1] - 1e-6]},
        "K_I": {"scale": s2.ki, "interval": list(s2.ki_interval), "prior_log_scale": KI_PRIOR,
                "bounds": [float(np.exp(b)) for b in KI_RANGE], "starts": [r.ki for r in s2.starts],
                "at_bound": bool(np.log(s2.ki) <= KI_RANGE[0] + 1e-6 or np.log(s2.ki) >= KI_RANGE[1] - 1e-6),
                "K_I": ki_rule(robot.defaults.K_P) * s2.ki},
        "damping_ratio": {"value": zeta, "lo": prior.damping_ratio.lo, "hi": prior.damping_ratio.hi,
                                        "per_joint": robot2.damping_ratios()},
        "consistency": consistency(robot2, prior),
        "timing": {"stage1a_s": t1a, "stage1b_s": s1b.wall_s, "stage1c_s": 0.0 if s1c is None else s1c.wall_s,
                   "stage2_s": s2.wall_s,
                   "total_s": time.perf_counter() - t_all},
        "xml": xml2,
        "posterior": posterior_json(path, prior.path, s1, v2, prior.names, gains=None if s1c is None else s1b),
    }


def _travel_update(robot: Robot, path: Path, prior: Prior, v1: np.ndarray, s1: Stage1Result,
                   workers: ProcessPoolExecutor, progress: Callable[[str], None]) -> travel.Update | None:
    """Stage 1c (:mod:`testbed.identify.travel`) on the robot folder's path, or None where the folder has no
    travel times or its default path is not the thesis's family."""
    from testbed.path.shape import folder_shape

    if not comparison_of(robot).travel_times or robot.defaults.path != "thesis":
        progress("stage 1c: not run (the folder has no travel times, or its default path is not the thesis's)")
        return None
    post = travel.Gaussian(s1.names, s1.z, s1.cov, s1.log, s1.z_lo, s1.z_hi)
    return travel.fit_alpha(travel.Model(path, prior.path, v1, post), folder_shape(robot.defaults.path_shape),
                            executor=workers, progress=progress)


def _travel_report(u: travel.Update | None, s1: Stage1Result, mp: ModelParams, est: Any,
                   dtheta: np.ndarray) -> dict[str, Any] | None:
    """Stage 1c's record: the optimizer's report, the move, the times and the speed wall at the answer, the
    directions, and stage 1b's own objective at the moved parameters against its answer's."""
    from testbed.identify.stage1 import data_cost

    if u is None:
        return None
    n_t = len(travel.targets(mp.robot))
    data, whole = data_cost(mp, est, dtheta, s1.names, u.z)
    before = travel.Gaussian(s1.names, s1.z, s1.cov, s1.log, s1.z_lo, s1.z_hi)
    return {"status": u.status, "message": u.message, "nfev": u.nfev, "success": u.success, "cost": u.cost,
            "cost0": u.cost0, "alpha": u.alpha, "time_sigma": travel.TIME_SIGMA,
            "time_ratio": np.exp(u.residual[:n_t]), "speed_wall": u.residual[n_t:],
            "whitened_singular_values": u.directions.singular, "directions": u.directions.leading(s1.names),
            "clipped_at_bound": u.at_bound,
            "moved": travel.moved(before, u.z),
            "stage1b_at_answer": {"data_cost": s1.data_cost, "cost": s1.cost},
            "stage1b_at_moved": {"data_cost": data, "cost": whole}}


def stiffness_profiles(errors: PIDErrors, K: np.ndarray, rest: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                       row: np.ndarray, points: int = 7) -> dict[str, list[tuple[float, float]]]:
    """The stage-2 cost ``0.5 |log ratio|^2`` (joint entries) along the log range of every stiffness within
    :data:`~testbed.identify.stage1.AT_BOUND` of a bound, the others, the model error and K_I's scale (``rest``:
    the candidate's columns after the stiffness) held (a conditional profile): ``{"springI.K": [(K_i, cost),
    ...]}``, all runs in one batch."""
    from testbed.identify.stage1 import AT_BOUND
    from testbed.identify.stage2 import residual

    place = (np.log(K) - np.log(lo)) / (np.log(hi) - np.log(lo))
    at = [i for i in range(len(K)) if place[i] < AT_BOUND or place[i] > 1 - AT_BOUND]
    if not at:
        return {}
    grid = np.linspace(0.0, 1.0, points)
    Ks = []
    for i in at:
        for u in grid:
            k = K.copy()
            k[i] = np.exp(np.log(lo[i]) + u * (np.log(hi[i]) - np.log(lo[i])))
            Ks.append(k)
    r = residual(errors(np.column_stack([np.array(Ks), np.tile(rest, (len(Ks), 1))])), row)
    cost = 0.5 * np.sum(r**2, axis=1)
    return {f"spring{i + 1}.K": [(float(Ks[a * points + j][i]), float(cost[a * points + j])) for j in range(points)]
            for a, i in enumerate(at)}


def parameter_table(prior: Prior, mp: ModelParams, values: np.ndarray, s1: Stage1Result,
                    s2: Stage2Result) -> list[dict[str, Any]]:
    """Every parameter: prior, identified value, bounds, 90 % interval, at bound, source."""
    from testbed.identify.stage1 import AT_BOUND

    iv = {n: s1.interval[k] for k, n in enumerate(s1.names)}
    for i in range(mp.n):
        iv[f"spring{i + 1}.K"] = s2.interval[i]
    # stage 1's own bounds: the prior's, tightened where a floor applies (the rotors under the delayed PID)
    fit_lo = {n: float(np.exp(z) if lg else z) for n, z, lg in zip(s1.names, s1.z_lo, s1.log)}
    out = []
    for p, v in zip(prior.params, values):
        f = (lambda x: np.log(x)) if p.log else (lambda x: x)  # noqa: E731
        lo = max(p.lo, fit_lo.get(p.name, p.lo))
        place = (f(v) - f(lo)) / (f(p.hi) - f(lo))
        entry = {"name": p.name, "unit": p.unit, "prior": p.value, "value": float(v), "bounds": [lo, p.hi],
                 "interval": [float(x) for x in iv.get(p.name, (v, v))],
                 "at_bound": bool(place < AT_BOUND or place > 1 - AT_BOUND), "source": p.source}
        if lo > p.lo:
            entry["floor"] = "the rotor floor of the delayed PID (testbed/model/servo_loop.py)"
        out.append(entry)
    return out
