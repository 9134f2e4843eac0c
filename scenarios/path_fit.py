"""The thesis's path, reconstructed from its planner numbers under the physics: the shape of the Sec. 2.5 family its
travel times need, with the plans the robot ran inside its rated joint speeds (issues 38, 51).

The thesis prints no control points, but it prints what its planner made of the path on its robot: the pure
time-optimal plan's travel time (3.447 s, Sec. 2.5.1), the acceleration-limited plan's (3.987 s, Sec. 3.1.2) and
the jerk plan's at ten values of lambda (Table 3.1). This fits the eight numbers of the path family
(:mod:`testbed.path.shape`: five scales, swing, reach, lift, turn, ends, and three offsets in metres, out, height,
wiggle) to those twelve times, each plan as the thesis made it: its constraint set (torque limits, viscous and
Coulomb friction; the acceleration limits and the jerk term where the plan has them; no rated speeds), its problem
(the SOCPs (2.23), (3.5), (3.13)), its grid (N = 1200, the grid alone) and the ramps of Fig. 3.1 as drawn (linear:
their travel time is the grid's, so the fit plans on the thesis's grid; the robot folder's ``ramp``). In log of the
times, by bounded least squares from several starts, side by side.

A hard constraint (issue 51): the plans the thesis ran on the robot, the jerk plans at lambda = 0.02 and 0.2
(Fig. 3.7, 3.9), keep every joint at or below its rated speed. They are planned with the torque limits alone and
their speeds checked afterwards (their 1 kHz samples), a wall of residuals ``SPEED_WEIGHT log(ratio)`` above the
rated speed; the answer is checked against it.

Jointly with the inertias (issue 51: the travel times trade the shape against them): stage 1b's posterior (the
printed gains' fit, the posterior file's ``stage1_gains``) moved along the combinations of inertias and friction the
times see, with its own Gaussian prior (:mod:`testbed.identify.travel`, stage 1c: identification moves them the same
way on the fitted path). ``--shape-only`` holds them at stage 1b's answer (the fit before: it cannot reach the times
with the executed plans inside the rated speeds).

Validation, never fitted: lambda = 0.2's t_f (6.863 s, Sec. 3.3.1); per plan (time-optimal, accel, jerk at 0.02
and 0.2), the share of samples per joint within 2 % of its torque limit, joint 1 or 2's, and the peak joint speeds,
each beside what the thesis says of it; which joints' accelerations saturate in the accel plan (the thesis: joint
4 only, Sec. 3.1.2).

Run: python -m scenarios.path_fit [--fit [--shape-only] [--ramp cbrt]] [--json] [--shape FILE]
(without --fit: the committed fit, ``models/m16ib/path.json``, and its validation)
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed.errors import ConfigError, PathError, PlanningError
from testbed.experiment.realize import SPEED_SLACK
from testbed.identify import travel
from testbed.identify.travel import EXECUTED, FIT_N, SPEED_WEIGHT, plan_of, targets, times_and_speeds, validation
from testbed.model.robot import Robot
from testbed.path import thesis_path
from testbed.path.shape import NAMES, OFFSETS, PathShape, bounds_of, folder_shape, load_shape, shape_json
from testbed.study_defaults import DEFAULT_N, RAMPS

SHAPE_FILE = Path(__file__).resolve().parent.parent / "models" / "m16ib" / "path.json"  # DESIGN: the folder's path.json
# the experiment: the same fit with the cube-root ramps (``--fit --ramp cbrt`` writes it; the report quotes it)
CUBE_ROOT_FILE = Path(__file__).resolve().parent.parent / "benchmarks" / "results" / "path_fit_cbrt.json"
CHECK_N = DEFAULT_N  # the default study's grid
# (swing, reach, lift, turn, ends, out, height, wiggle): the four answers of a first fit from round 6's shape and
# three shapes with the loop out and joint 1 turning back (each stopped at its step budget or at xtol)
STARTS = ((0.5795, 0.8823, 1.0976, 1.0696, 0.2468, 0.3383, -0.089, 0.3308),
          (0.6259, 1.0136, 1.0978, 1.0236, 0.1629, 0.3836, -0.117, 0.3003),
          (0.6632, 0.9146, 1.288, 0.9661, 0.2067, 0.3517, -0.0497, 0.2904),
          (0.6683, 0.9113, 1.275, 1.002, 0.1638, 0.338, -0.0353, 0.2793))
SAT = 0.98  # within 2 % of a limit counts as saturated
MAX_NFEV = 12  # steps per start (each plans the twelve targets and the two executed plans, about 4 s, and its
# finite-difference Jacobian ten times more: up to 9 minutes a start; the shape-only fit took 10 at most)


def travel_times(robot: Robot, shape: PathShape, n: int = FIT_N, ramp: str | None = None) -> np.ndarray | None:
    """The twelve targets' t_f (s) on the path of ``shape``, or None where it cannot be planned."""
    got = times_and_speeds(robot, shape, n, ramp, speeds=False)
    return None if got is None else got[0]


OFFSET_STEP = 0.02  # m: an offset's step where a scale takes a relative step


def coord(x: PathShape) -> np.ndarray:
    """The fit's coordinates of a shape: log of each scale, each offset in metres."""
    return np.array([v if k in OFFSETS else np.log(v) for k, v in zip(NAMES, x.as_tuple(), strict=True)])


def shape_of(c: np.ndarray) -> PathShape:
    """The shape at the fit's coordinates ``c`` (:func:`coord`'s inverse)."""
    return PathShape(*(float(v if k in OFFSETS else np.exp(v)) for k, v in zip(NAMES, c, strict=True)))


def _box() -> tuple[np.ndarray, np.ndarray]:
    """The fields' ranges in the fit's coordinates."""
    lo, hi = np.array([bounds_of(k) for k in NAMES], float).T
    scale = np.array([k not in OFFSETS for k in NAMES])
    log_lo, log_hi = np.log(np.where(scale, lo, 1.0)), np.log(np.where(scale, hi, 1.0))
    return np.where(scale, log_lo, lo), np.where(scale, log_hi, hi)


def _one_start(args: tuple[int, tuple[float, ...], tuple[float, ...], str | None, travel.Model,
                          travel.Directions | None]) -> dict[str, Any]:
    """One start of :func:`fit` (its own process: the starts run side by side): the shape's coordinates and, with
    ``dirs``, the inertias' ``alpha`` along them (stage 1c's objective, :func:`testbed.identify.travel.objective`)."""
    from scipy.optimize import least_squares

    i, x0, a0, ramp, model, dirs = args
    lo, hi = _box()
    k = 0 if dirs is None else dirs.D.shape[1]
    lo, hi = np.r_[lo, np.full(k, -travel.ALPHA_BOUND)], np.r_[hi, np.full(k, travel.ALPHA_BOUND)]
    n = len(NAMES)
    seen: dict[tuple[float, ...], np.ndarray] = {}

    def robot_of(x: np.ndarray) -> Robot:
        return model.params().robot if dirs is None else model.robot_at(model.post.z + dirs.D @ x[n:])

    def fun(x: np.ndarray) -> np.ndarray:
        key = tuple(np.asarray(x, float))
        if key not in seen:
            seen[key] = travel.objective(travel.residuals(robot_of(x), shape_of(x[:n]), ramp), x[n:])
        return seen[key]

    def jac(x: np.ndarray) -> np.ndarray:
        # absolute steps: a relative step at alpha = 0 is nothing (the shape's: DIFF_STEP relative, as before)
        h = np.r_[DIFF_STEP * np.maximum(1.0, np.abs(x[:n])), np.full(k, travel.ALPHA_STEP)]
        h = np.where(x + h <= hi, h, -h)
        r0 = fun(x)
        return np.column_stack([(fun(x + h[j] * np.eye(len(x))[j]) - r0) / h[j] for j in range(len(x))])

    t0 = time.perf_counter()
    res = least_squares(fun, np.r_[coord(PathShape(*x0)), np.asarray(a0, float)], jac=jac, bounds=(lo, hi), xtol=1e-4,
                        ftol=1e-6, max_nfev=MAX_NFEV)
    shape = shape_of(res.x[:n])
    got = times_and_speeds(robot_of(res.x), shape, ramp=ramp)
    width = hi - lo
    alpha = res.x[n:]
    out = {"start": list(x0), "start_alpha": list(a0), "shape": list(shape.as_tuple()), "alpha": alpha.tolist(),
           "cost": float(res.cost),
           "status": int(res.status), "message": res.message, "nfev": int(res.nfev), "success": bool(res.success),
           "at_bound": [([*NAMES, *(f"alpha{j + 1}" for j in range(k))])[j] for j in range(len(res.x))
                        if min(res.x[j] - lo[j], hi[j] - res.x[j]) <= 1e-3 * width[j]],
           "peak_speed_ratio": None if got is None else got[1].tolist(), "seconds": time.perf_counter() - t0}
    print(f"start {i + 1}: shape {np.round(shape.as_tuple(), 4).tolist()}, alpha {np.round(alpha, 3).tolist()}, "
          f"cost {res.cost:.3g}, {res.nfev} evaluations, {res.message} ({out['seconds']:.0f} s)", file=sys.stderr,
          flush=True)
    return out


DIFF_STEP = 0.02  # the shape coordinates' finite-difference step, relative (scipy's ``diff_step``)
# the joint fit's starts, (shape, alpha): the answers of a first joint fit from the shape-only fit's two basins
# (:data:`STARTS`' first two with alpha 0, 12 steps each, both stopped at the step cap with costs 1.8e-4 and 1.9e-4)
JOINT_STARTS = (((0.5684, 0.7793, 1.0829, 0.9413, 0.3215, 0.4717, -0.091, 0.3486), (0.726, 0.235)),
                ((0.7187, 0.823, 1.0713, 0.9256, 0.2207, 0.4661, -0.1862, 0.3134), (0.876, 0.265)))


def fit(robot: Robot, ramp: str | None = None, jobs: int = 2, joint: bool = True) -> tuple[dict[str, Any], Robot]:
    """Bounded least squares in the fit's coordinates (:func:`coord`) from :data:`STARTS` (scipy's TRF, finite
    differences), ``jobs`` starts side by side; ``ramp``: another ramp than the robot folder's
    (:func:`plan_of`). ``joint``: with the inertias (module doc): stage 1b's posterior (the posterior file's
    ``stage1_gains``) moved along the :data:`~testbed.identify.travel.DIRECTIONS` combinations the times see,
    found first at the folder's current shape, from :data:`JOINT_STARTS`. Returns the fit's record and the robot
    at its answer (the inertias moved; ``robot`` itself for the shape alone)."""
    from concurrent.futures import ProcessPoolExecutor

    from testbed.identify.posterior import load as load_posterior

    t0 = time.perf_counter()
    model = travel.model_of(robot, load_posterior(Path(robot.path)))
    starts_at = JOINT_STARTS if joint else tuple((x0, ()) for x0 in STARTS)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        dirs = travel.directions(model, folder_shape(robot.defaults.path_shape), executor=pool,
                                 ramp=ramp) if joint else None
        starts = list(pool.map(_one_start, [(i, x0, a0, ramp, model, dirs) for i, (x0, a0) in enumerate(starts_at)]))
    best = min(starts, key=lambda s: s["cost"])
    shape = PathShape(*best["shape"])
    at = model.params().robot if dirs is None else model.robot_at(model.post.z + dirs.D @ np.array(best["alpha"]))
    edge = _edges(at, shape, ramp)
    J = _jacobian(at, shape, ramp)
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    good = [s for s in starts if s["cost"] <= 2 * best["cost"] + 1e-6]
    spread = np.ptp(np.array([np.r_[coord(PathShape(*s["shape"])), s["alpha"]] for s in good]), axis=0) \
        if len(good) > 1 else np.zeros(len(NAMES) + len(best["alpha"]))
    names = [*NAMES, *(f"alpha{j + 1}" for j in range(len(best["alpha"])))]
    inertia = None if dirs is None else {
        "posterior": "stage1_gains", "time_sigma": travel.TIME_SIGMA, "alpha": best["alpha"],
        "whitened_singular_values": dirs.singular.tolist(), "directions": dirs.leading(model.post.names),
        "moved": travel.moved(model.post, model.post.z + dirs.D @ np.array(best["alpha"]))}
    return {"shape": shape_json(shape), "starts": starts, "seconds": time.perf_counter() - t0,
            "singular_values": sv.tolist(), "directions": Vt.tolist(),
            "converged_starts": sum(s["success"] for s in starts), "near_best_starts": len(good),
            "spread": dict(zip(names, spread.tolist(), strict=True)), "fit_n": FIT_N, "edges": edge,
            "jacobian": J.tolist(), "coordinates": {k: "m" if k in OFFSETS else "log" for k in NAMES},
            "speed_weight": SPEED_WEIGHT, "executed": list(EXECUTED), "joint": joint, "inertia": inertia,
            "ramp": ramp or robot.defaults.ramp}, at


JAC_STEP = 0.01  # step of each coordinate (log of a scale, m of an offset) for the identifiability Jacobian


def _jacobian(robot: Robot, shape: PathShape, ramp: str | None = None) -> np.ndarray:
    """d log t_f / d coordinate at ``shape`` (12, fields): central differences of :data:`JAC_STEP`, one-sided
    where one side leaves the reachable family (the optimizer's last Jacobian is not used: a step out of reach
    there reads as the fit's penalty, not as the times' slope)."""
    base = travel_times(robot, shape, ramp=ramp)
    assert base is not None  # the answer plans
    c0 = coord(shape)
    lo, hi = _box()
    cols = []
    for k in range(len(c0)):
        side = {}
        for sign in (1.0, -1.0):
            c = c0.copy()
            c[k] += sign * JAC_STEP
            t = travel_times(robot, shape_of(c), ramp=ramp) if lo[k] <= c[k] <= hi[k] else None
            if t is not None:
                side[sign] = np.log(t)
        if 1.0 in side and -1.0 in side:
            cols.append((side[1.0] - side[-1.0]) / (2 * JAC_STEP))
        elif side:
            (sign, lt), = side.items()
            cols.append(sign * (lt - np.log(base)) / JAC_STEP)
        else:
            cols.append(np.full(len(base), np.nan))
    return np.column_stack(cols)


def _clipped(c: np.ndarray) -> PathShape:
    """The shape at the coordinates ``c``, each clipped into its field's range."""
    lo, hi = _box()
    return shape_of(np.clip(c, lo, hi))


EDGE_STEP = 0.02  # step of a coordinate (log or m) that tests whether a field sits at the edge of the reachable family
PROFILE = (0.10, 0.06, 0.03, 0.0)  # the profile of a field at an edge: these steps back from its fitted coordinate


def _edges(robot: Robot, shape: PathShape, ramp: str | None = None) -> dict[str, Any]:
    """The fields of ``shape`` whose step of ``EDGE_STEP`` up or down leaves the reachable family (a bound that
    the box does not state: the workspace, the joint ranges, the singularity margin), each with its profile: the
    fit's cost at ``PROFILE`` steps back from it, the others held."""
    goal = np.log(np.array([tt for _, _, tt in targets(robot)]))
    c0 = coord(shape)
    out: dict[str, Any] = {}
    for k, name in enumerate(NAMES):
        for sign in (1.0, -1.0):
            c = c0.copy()
            c[k] += sign * EDGE_STEP
            try:
                thesis_path(robot, shape=_clipped(c))
            except PathError as exc:
                prof = []
                for f in PROFILE:
                    y = c0.copy()
                    y[k] -= sign * f
                    t = travel_times(robot, _clipped(y), ramp=ramp)
                    v = _clipped(y).as_tuple()[k]
                    prof.append([float(v), None if t is None else float(0.5 * np.sum((np.log(t) - goal) ** 2))])
                out[name] = {"side": "up" if sign > 0 else "down", "why": str(exc), "profile": prof}
                break
    return out


PLANS = (("time-optimal", None), ("accel", None), ("jerk", 0.02), ("jerk", 0.2))  # the validation's plans
THESIS_SAYS = {  # what the thesis says of each plan's torques (the validation's comparison, never fitted)
    "time-optimal": "there is always one actuator that saturates ... either u1* or u2* (Sec. 2.5.1)",
    "accel": "u1* saturates most of the time, and when it does not, u2* does (Sec. 3.1.2)",
    "jerk 0.02": "tau1* is still required to saturate at some instants (Sec. 3.2); run on the robot (Fig. 3.7)",
    "jerk 0.2": "run on the robot (Fig. 3.9): the motors followed it",
}


def validate(robot: Robot, shape: PathShape) -> dict[str, Any]:
    """The fitted path at N = 1200: every target's t_f against the thesis's, and the validation (module doc):
    per plan of :data:`PLANS`, the share of samples per joint within 2 % of its torque limit, joint 1 or 2's,
    the share with no torque there, the peak torque and the peak joint speed over the rated."""
    from planners.measures import speed_ratio

    path = thesis_path(robot, shape=shape)
    rows, made = [], {}  # made: each (variant, lambda)'s plan, planned once for the rows and the validation
    for v, lam, goal in [*targets(robot), validation(robot)]:
        p = made[(v, lam)] = plan_of(robot, path, v, lam, CHECK_N)
        fast = plan_of(robot, path, v, lam, CHECK_N, speed_limits=True)
        cube = plan_of(robot, path, v, lam, CHECK_N, ramp="cbrt")
        rows.append({"variant": v, "lam": lam, "t_f": p.t_f, "thesis": goal, "ratio": p.t_f / goal,
                     "role": "validation" if (v, lam, goal) == validation(robot) else "fit",
                     "t_f_cube_root_ramp": cube.t_f,
                     "t_f_rated_speeds": fast.t_f, "rated_speeds_bind": bool(fast.t_f > p.t_f * (1 + 1e-3))})
    plans = {}
    for v, lam in PLANS:
        p = made[(v, lam)]
        name = v if lam is None else f"{v} {lam:g}"
        plans[name] = _saturation(robot, p) | {"t_f": p.t_f, "status": p.status,
                                               "peak_speed_ratio": speed_ratio(p, robot).tolist()}
    plans["time-optimal"]["joint1_inertial"] = _joint1_inertial(robot, made[("time-optimal", None)])
    executed = {f"jerk {lam:g}": bool(max(plans[f"jerk {lam:g}"]["peak_speed_ratio"]) <= 1.0 + SPEED_SLACK)
                for lam in EXECUTED}
    return {"rows": rows, "ramp": robot.defaults.ramp, "plans": plans, "executed_within_rated": executed,
            "accel_saturated_joints": _accel_saturated(made[("accel", None)]),
            "q5_min": float(np.min(np.abs(path.h(np.linspace(0, 1, 2400))[:, 4])))}


def _saturation(robot: Robot, plan: Any) -> dict[str, Any]:
    """Per joint, the share of the inner grid points with ``|tau| >= SAT tau_max``; joint 1 or 2's share; the
    share with no joint there; the peak ``|tau| / tau_max`` per joint."""
    r = np.abs(plan.tau) / robot.tau_max
    sat = r >= SAT
    inner = slice(1, len(r) - 1)
    return {"share_per_joint": sat[inner].mean(axis=0).tolist(), "share_j1_or_j2": float((sat[inner, 0] |
                                                                                         sat[inner, 1]).mean()),
            "share_none": float((~sat[inner].any(axis=1)).mean()), "peak_ratio": r.max(axis=0).tolist()}


def _joint1_inertial(robot: Robot, plan: Any) -> dict[str, float]:
    """Why joint 1 is not at its limit: the largest share of ``tau_max_1`` its own inertia's torque
    ``|M_11(q) qdd_1|`` takes along the plan, and the acceleration that would take all of it at home."""
    s = plan.s
    q, dh, ddh = plan.path.h(s), plan.path.dh(s), plan.path.ddh(s)
    qdd1 = dh[:, 0] * plan.a + ddh[:, 0] * plan.b
    M11 = np.array([robot.rigid.M(qk)[0, 0] for qk in q])
    return {"peak_share": float(np.max(np.abs(M11 * qdd1)) / robot.tau_max[0]),
            "peak_qdd1": float(np.max(np.abs(qdd1))),
            "qdd1_at_limit_home": float(robot.tau_max[0] / robot.rigid.M(robot.home_q)[0, 0])}


def _accel_saturated(plan: Any) -> list[int]:
    """Joints whose acceleration reaches ``SAT`` of its profile bound somewhere inside the ramps (1-based)."""
    from planners.constraints import accel_profile

    cfg = plan.config
    s = plan.s
    dh, ddh = plan.path.dh(s), plan.path.ddh(s)
    qdd = dh * plan.a[:, None] + ddh * plan.b[:, None]
    bound = accel_profile(s, cfg)[:, None] * np.asarray(cfg.qdd_max)[None]
    inside = (s > cfg.s_lo) & (s < cfg.s_hi)
    ratio = np.abs(qdd[inside]) / bound[inside]
    return [j + 1 for j in range(qdd.shape[1]) if ratio[:, j].max() >= SAT]


def _pct(xs: list[float]) -> str:
    return " ".join(f"{100 * x:.0f}%" for x in xs)


def report(d: dict[str, Any]) -> str:
    """The human summary of a fit's validation (and the fit's status where present)."""
    sh = d["shape"]
    lines = ["Path family of Sec. 2.5 (testbed.path.shape), fitted to the thesis's travel times under the rated "
             "speeds of its executed plans; plans with the thesis's constraint set (torque limits alone), grid "
             "only, N = 1200:",
             "shape: " + ", ".join(f"{k} {v:.4f}" for k, v in sh.items())]
    f = d.get("fit")
    if f:
        lines.append(f"fit: {len(f['starts'])} starts, {f['converged_starts']} converged, {f['near_best_starts']} "
                     f"within 2x of the best cost; spread over those (fit coordinates): "
                     + ", ".join(f"{k} {v:.3g}" for k, v in f["spread"].items())
                     + f"; singular values of the log-time Jacobian {np.round(f['singular_values'], 4).tolist()} "
                     "(d log t_f / d coordinate: log of a scale, m of an offset; central differences at the answer)")
        for st in sorted(f["starts"], key=lambda s: s["cost"]):
            rho = st.get("peak_speed_ratio")
            top = "" if rho is None else "; executed plans' peak speed / rated " + " | ".join(
                " ".join(f"{x:.2f}" for x in row) for row in rho)
            lines.append(f"start {np.round(st['start'], 3).tolist()}: cost {st['cost']:.3g}, {st['nfev']} steps, "
                         f"{st['message']}; at a box bound: {', '.join(st['at_bound']) or 'none'}{top}")
        inertia = f.get("inertia")
        if inertia:
            lines.append(f"jointly with the inertias (stage 1b's posterior, {len(inertia['alpha'])} directions, a time "
                         f"{100 * inertia['time_sigma']:g} % off costs one standard deviation): alpha "
                         + ", ".join(f"{a:.3f}" for a in inertia["alpha"]) + " standard deviations; whitened singular "
                         "values " + " ".join(f"{v:.3g}" for v in inertia["whitened_singular_values"][:4]))
            for j, direction in enumerate(inertia["directions"]):
                lines.append(f"direction {j + 1} (per standard deviation of each parameter): "
                             + ", ".join(f"{k} {v:+.2f}" for k, v in direction.items()))
            lines.append("moved by more than 0.1 sd (stage 1b -> joint, sd): " + "; ".join(
                f"{k} {a:.4g} -> {b:.4g} ({m:+.2f})" for k, (a, b, m) in inertia["moved"].items()))
        elif f.get("joint") is False:
            lines.append("shape only: the inertias held at stage 1b's answer")
        for name, e in f.get("edges", {}).items():
            prof = ", ".join(f"{x:.3f}: {c:.3g}" if c is not None else f"{x:.3f}: -" for x, c in e["profile"])
            lines.append(f"at the edge of the reachable family: {name} ({EDGE_STEP:g} {e['side']} leaves it: "
                         f"{e['why']}); the cost's profile along it: {prof}")
        for sv, v in zip(f["singular_values"], f["directions"], strict=True):
            v = np.array(v) * np.sign(v[int(np.argmax(np.abs(v)))])
            lines.append(f"combination fixed to {sv:.3g}: "
                         + " ".join(f"{c:+.2f} {k}" for c, k in zip(v, NAMES, strict=True)))
    lines.append("| plan | lambda | ours t_f | thesis | ratio | role | with rated speeds | cube-root ramp, ratio |")
    for r in d["validation"]["rows"]:
        lam = "" if r["lam"] is None else f"{r['lam']:g}"
        lines.append(f"| {r['variant']} | {lam} | {r['t_f']:.3f} s | {r['thesis']:.3f} s | {r['ratio']:.3f} | "
                     f"{r['role']} | {r['t_f_rated_speeds']:.3f} s{' (bind)' if r['rated_speeds_bind'] else ''} | "
                     f"{r['t_f_cube_root_ramp']:.3f} s, {r['t_f_cube_root_ramp'] / r['thesis']:.3f} |")
    fit_rows = [r for r in d["validation"]["rows"] if r["role"] == "fit"]
    worst = max(fit_rows, key=lambda r: abs(r["ratio"] - 1))
    lines.append(f"worst fit target: {_target(worst)} at {100 * (worst['ratio'] - 1):+.1f} %; ramps "
                 f"{d['validation'].get('ramp', '?')}")
    lines.append(_finding(d["validation"]))
    if CUBE_ROOT_FILE.is_file() and d.get("fit") and d["fit"].get("ramp") != "cbrt":
        e = json.loads(CUBE_ROOT_FILE.read_text())
        rows = [r for r in e["validation"]["rows"] if r["role"] == "fit"]
        ratios = {_target(r): r["t_f_cube_root_ramp"] / r["thesis"] for r in rows}
        far = max(ratios, key=lambda k: abs(ratios[k] - 1))
        how = "jointly with the inertias" if e["fit"].get("joint") else "the shape alone"
        lines.append(f"the same fit with the cube-root ramps, {how} ({CUBE_ROOT_FILE.name}: shape "
                     + ", ".join(f"{k} {v:.3f}" for k, v in e["shape"].items())
                     + f"; {sum(s['success'] for s in e['fit']['starts'])} of {len(e['fit']['starts'])} starts "
                     f"converged; cost {min(s['cost'] for s in e['fit']['starts']):.3g} against "
                     f"{min(s['cost'] for s in d['fit']['starts']):.3g}): worst target {far} at "
                     f"{100 * (ratios[far] - 1):+.1f} %, "
                     f"{sum(abs(v - 1) >= 0.02 for v in ratios.values())} of {len(ratios)} beyond 2 %")
    v = d["validation"]
    lines.append("validation (never fitted), per plan: share of samples within 2 % of the torque limit, joints 1-6; "
                 "joint 1 or 2; none; peak joint speed / rated, joints 1-6 -- beside the thesis")
    for name, pl in v["plans"].items():
        lines.append(f"{name} ({pl['t_f']:.3f} s): {_pct(pl['share_per_joint'])}; 1 or 2 "
                     f"{100 * pl['share_j1_or_j2']:.0f}%; none {100 * pl['share_none']:.0f}%; speed "
                     + " ".join(f"{x:.2f}" for x in pl["peak_speed_ratio"]) + f" -- the thesis: {THESIS_SAYS[name]}")
    j1 = v["plans"]["time-optimal"]["joint1_inertial"]
    lines.append(f"time-optimal, joint 1: its inertia's torque |M11 qdd1| peaks at {j1['peak_share']:.3f} of "
                 f"tau_max_1 (peak |qdd1| {j1['peak_qdd1']:.2f} rad/s^2; the limit alone at home needs "
                 f"{j1['qdd1_at_limit_home']:.1f} rad/s^2)")
    lines.append(f"accel: accelerations within 2 % of their bound on joints {v['accel_saturated_joints']} (the "
                 f"thesis: joint 4 only)")
    ex = ", ".join(f"{k} {'within' if ok else 'over'}" for k, ok in v["executed_within_rated"].items())
    lines.append(f"executed plans against the rated speeds (the fit's constraint): {ex}; jerk, lambda = 0.02: peak "
                 f"|tau_1| / tau_max = {v['plans']['jerk 0.02']['peak_ratio'][0]:.3f}; least |q5| on the path "
                 f"{v['q5_min']:.3f} rad")
    return "\n".join(lines)


JERK_DOMINATED = 0.06  # lambda from which the jerk term, not the torque limits, sets a plan's travel time


def _finding(v: dict[str, Any]) -> str:
    """The fit's finding in one line: how many targets lie within 2 %, the torque-limited and the jerk-dominated
    plans' errors, the held-out time's, and whether the executed plans keep the rated speeds."""
    fit_rows = [r for r in v["rows"] if r["role"] == "fit"]
    near = sum(abs(r["ratio"] - 1) < 0.02 for r in fit_rows)

    def span(rows: list[dict[str, Any]]) -> str:
        e = sorted(100 * (r["ratio"] - 1) for r in rows)
        return f"{e[0]:+.1f} to {e[-1]:+.1f} %"

    fast = [r for r in fit_rows if r["lam"] is None or r["lam"] < JERK_DOMINATED]
    slow = [r for r in fit_rows if r["lam"] is not None and r["lam"] >= JERK_DOMINATED]
    held = [r for r in v["rows"] if r["role"] == "validation"]
    ok = all(v["executed_within_rated"].values())
    return (f"finding: {near} of {len(fit_rows)} targets within 2 %; the torque-limited plans (time-optimal, accel, "
            f"lambda < {JERK_DOMINATED:g}) {span(fast)}, the jerk-dominated ones {span(slow)}; held out: "
            f"{span(held)}; the executed plans {'within' if ok else 'over'} the rated speeds")


def _target(row: dict[str, Any]) -> str:
    """A target's name in the report: the variant, with lambda for the jerk plans."""
    return row["variant"] if row["lam"] is None else f"{row['variant']} lambda {row['lam']:g}"


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--fit", action="store_true", help="refit the shape (slow) and write it to the shape file")
    ap.add_argument("--shape", default=None, help=f"shape file to read or write (default {SHAPE_FILE}; with "
                    f"--ramp cbrt {CUBE_ROOT_FILE})")
    ap.add_argument("--ramp", choices=RAMPS, default=None, help="with --fit: fit with these acceleration ramps instead "
                    "of the robot folder's (cbrt: the experiment that shows what the thesis's linear ramps do)")
    ap.add_argument("--shape-only", action="store_true", help="with --fit: hold the inertias at stage 1b's answer (the "
                    "fit before issue 51's joint one: the experiment that shows what the inertias do)")
    args = ap.parse_args()
    robot = Robot.load()
    if args.shape is None:
        args.shape = str(CUBE_ROOT_FILE if args.fit and args.ramp not in (None, robot.defaults.ramp) else SHAPE_FILE)
    try:
        at = robot
        if args.fit:
            f, at = fit(robot, ramp=args.ramp, joint=not args.shape_only)
            shape = PathShape(**f["shape"])
        else:
            stored = json.loads(Path(args.shape).read_text()) if Path(args.shape).exists() else None
            shape = load_shape(args.shape)
            f = None if stored is None else stored.get("fit")
        try:
            d = {"shape": shape_json(shape), "fit": f, "validation": validate(at, shape)}
        except PathError as exc:
            raise PathError(f"path shape {shape.as_tuple()} (file {args.shape}): {exc}") from None
    except (ConfigError, PathError, PlanningError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None
    if args.fit:
        from testbed.artifacts import write_text
        from testbed.util import jsonable

        write_text(Path(args.shape), json.dumps(jsonable({"shape": d["shape"], "fit": f,
                                                          "validation": d["validation"]}), indent=1) + "\n")
    emit(d, report(d), args.json)


if __name__ == "__main__":
    main()
