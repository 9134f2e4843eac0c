"""The thesis's path, reconstructed from its planner numbers: the shape of the Sec. 2.5 family its travel times need.

The thesis prints no control points, but it prints what its planner made of the path on its robot: the pure
time-optimal plan's travel time (3.447 s, Sec. 2.5.1), the acceleration-limited plan's (3.987 s, Sec. 3.1.2) and
the jerk plan's at ten values of lambda (Table 3.1). This fits the five numbers of the path family
(:mod:`testbed.path.shape`: swing, reach, lift, turn, ends) to those twelve times, each plan as the thesis made
it: its constraint set (torque limits, viscous and Coulomb friction; the acceleration limits and the jerk term
where the plan has them; no rated speeds), its problem (the SOCP (2.23), (3.5), (3.13): the accel plan too), its
grid (N = 1200, the grid alone) and the ramps of Fig. 3.1 as drawn (linear: their travel time is the grid's, so
the fit plans on the thesis's grid; the robot folder's ``ramp``). In log of the times, by bounded least squares
from several starts. The link inertias are stage 1's (the shipped model): the path is fitted on them, not jointly
(the printed gains pin the home inertia; a joint fit is left open, see the README).

Validation, never fitted: lambda = 0.2 (6.863 s, Sec. 3.3.1); in the time-optimal plan, the share of samples with
joint 1 or joint 2 within 2 % of its torque limit (the thesis: all of them, taking turns); which joints' accelerations
saturate in the accel plan (the thesis: joint 4 only, Sec. 3.1.2); whether tau_1 saturates in the jerk plan at
lambda = 0.02 (the thesis: at some instants, Sec. 3.2); and whether the fitted plans pass the rated joint speeds.

Run: python -m scenarios.path_fit [--fit [--ramp cbrt]] [--json] [--shape FILE]
(without --fit: the committed fit, ``models/m16ib/path.json``, and its validation)
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

import planners
from scenarios._common import emit, parser
from testbed.errors import ConfigError, PathError, PlanningError, TestbedWarning
from testbed.model.published import comparison_of
from testbed.model.robot import Robot
from testbed.path import thesis_path
from testbed.path.shape import NAMES, PathShape, bounds_of, load_shape, shape_json
from testbed.study_defaults import DEFAULT_N, RAMPS

SHAPE_FILE = Path(__file__).resolve().parent.parent / "models" / "m16ib" / "path.json"  # DESIGN: the folder's path.json
# the experiment: the same fit with the cube-root ramps (``--fit --ramp cbrt`` writes it; the report quotes it)
CUBE_ROOT_FILE = Path(__file__).resolve().parent.parent / "benchmarks" / "results" / "path_fit_cbrt.json"
FIT_N = DEFAULT_N  # the thesis's grid (Sec. 2.5): with the linear ramps t_f depends on it
CHECK_N = DEFAULT_N  # the default study's grid
STARTS = ((1.0, 1.7, 1.0, 1.6, 0.15), (1.0, 1.5, 1.0, 1.5, 0.3), (1.1, 1.6, 1.2, 1.5, 0.1))
SAT = 0.98  # within 2 % of a limit counts as saturated
MAX_NFEV = 50  # evaluations per start (each plans the twelve targets: about 6 s)
PENALTY = 3.0  # log-residual of every target where the path cannot be planned (out of reach)


def targets(robot: Robot) -> list[tuple[str, float | None, float]]:
    """The fit's twelve targets: (variant, lambda, published t_f in s), from the robot folder's
    ``comparison.json`` (its ``travel_times``)."""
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
    from testbed.defaults.setup import robot_plan_options

    kw = robot_plan_options(robot, variant) | {"speed_limits": speed_limits}
    if ramp is not None and "ramp" in kw:
        kw["ramp"] = ramp
    if lam is not None:
        kw["lam"] = lam
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TestbedWarning)
        return planners.make(variant, N=n, servo_period=None, **kw).plan(path, robot)


def travel_times(robot: Robot, shape: PathShape, n: int = FIT_N, ramp: str | None = None) -> np.ndarray | None:
    """The twelve targets' t_f (s) on the path of ``shape``, or None where it cannot be planned."""
    try:
        path = thesis_path(robot, shape=shape)
        return np.array([plan_of(robot, path, v, lam, n, ramp=ramp).t_f for v, lam, _ in targets(robot)])
    except (PathError, PlanningError):
        return None


def residual(robot: Robot, x: np.ndarray, log: list[dict[str, Any]], ramp: str | None = None) -> np.ndarray:
    """Log ratio of the model's twelve travel times to the thesis's at the log-scales ``x`` (5,)."""
    shape = PathShape(*np.exp(x))
    t = travel_times(robot, shape, ramp=ramp)
    goal = np.array([tt for _, _, tt in targets(robot)])
    r = np.full(len(goal), PENALTY) if t is None else np.log(t / goal)
    log.append({"shape": shape.as_tuple(), "cost": float(0.5 * r @ r)})
    return r


def fit(robot: Robot, progress: bool = True, ramp: str | None = None) -> dict[str, Any]:
    """Bounded least squares in the log-scales from :data:`STARTS` (scipy's TRF, finite differences); ``ramp``:
    another ramp than the robot folder's (:func:`plan_of`)."""
    from scipy.optimize import least_squares

    lo, hi = np.log(np.array([bounds_of(k) for k in NAMES])).T
    starts = []
    t0 = time.perf_counter()
    for i, x0 in enumerate(STARTS):
        log: list[dict[str, Any]] = []
        res = least_squares(lambda x, log=log: residual(robot, x, log, ramp), np.log(x0), bounds=(lo, hi),
                            diff_step=0.02, xtol=1e-4, ftol=1e-6, max_nfev=MAX_NFEV)
        shape = np.exp(res.x)
        starts.append({"start": list(x0), "shape": shape.tolist(), "cost": float(res.cost), "status": int(res.status),
                       "message": res.message, "nfev": int(res.nfev), "success": bool(res.success),
                       "at_bound": [NAMES[k] for k in range(len(shape)) if np.isclose(res.x[k], lo[k], atol=1e-3)
                                    or np.isclose(res.x[k], hi[k], atol=1e-3)],
                       "jacobian": res.jac.tolist()})
        if progress:
            print(f"start {i + 1}/{len(STARTS)}: shape {np.round(shape, 4).tolist()}, cost {res.cost:.3g}, "
                  f"{res.nfev} evaluations, {res.message} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr,
                  flush=True)
    best = min(starts, key=lambda s: s["cost"])
    edge = _edges(robot, np.array(best["shape"]), ramp)
    J = _jacobian(robot, np.array(best["shape"]), ramp)
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    good = [s for s in starts if s["cost"] <= 2 * best["cost"] + 1e-6]
    spread = np.ptp(np.array([s["shape"] for s in good]), axis=0) if len(good) > 1 else np.zeros(len(NAMES))
    return {"shape": dict(zip(NAMES, best["shape"], strict=True)), "starts": starts, "seconds":
            time.perf_counter() - t0, "singular_values": sv.tolist(), "directions": Vt.tolist(),
            "converged_starts": sum(s["success"] for s in starts), "near_best_starts": len(good),
            "spread": dict(zip(NAMES, spread.tolist(), strict=True)), "fit_n": FIT_N, "edges": edge,
            "jacobian": J.tolist(),
            "ramp": ramp or robot.defaults.ramp}


JAC_STEP = 0.01  # step in log of each number for the identifiability Jacobian


def _jacobian(robot: Robot, shape: np.ndarray, ramp: str | None = None) -> np.ndarray:
    """d log t_f / d log(number) at ``shape`` (12, 5): central differences of :data:`JAC_STEP`, one-sided where
    one side leaves the reachable family (the optimizer's last Jacobian is not used: a step out of reach there
    reads as the fit's penalty, not as the times' slope)."""
    base = travel_times(robot, PathShape(*shape), ramp=ramp)
    assert base is not None  # the answer plans
    cols = []
    for k in range(len(shape)):
        side = {}
        for sign in (1.0, -1.0):
            x = shape.copy()
            x[k] *= np.exp(sign * JAC_STEP)
            lo, hi = bounds_of(NAMES[k])
            t = travel_times(robot, PathShape(*x), ramp=ramp) if lo <= x[k] <= hi else None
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


def _clipped(x: np.ndarray) -> PathShape:
    """The shape of the numbers ``x`` (5,), each clipped into its field's range."""
    return PathShape(*(float(np.clip(v, *bounds_of(k))) for v, k in zip(x, NAMES, strict=True)))


EDGE_STEP = 0.02  # relative step that tests whether a scale sits at the edge of the reachable family
PROFILE = (0.90, 0.94, 0.97, 1.0)  # the profile of a scale at an edge: these fractions of its fitted value


def _edges(robot: Robot, shape: np.ndarray, ramp: str | None = None) -> dict[str, Any]:
    """The scales of ``shape`` whose step of ``EDGE_STEP`` up or down leaves the reachable family (a bound that
    the box does not state: the workspace, the joint ranges, the singularity margin), each with its profile: the
    fit's cost at ``PROFILE`` fractions of it, the others held."""
    goal = np.log(np.array([tt for _, _, tt in targets(robot)]))
    out: dict[str, Any] = {}
    for k, name in enumerate(NAMES):
        for sign in (1.0, -1.0):
            x = shape.copy()
            x[k] *= 1.0 + sign * EDGE_STEP
            try:
                thesis_path(robot, shape=_clipped(x))
            except PathError as exc:
                prof = []
                for f in PROFILE:
                    y = shape.copy()
                    y[k] = shape[k] * (f if sign > 0 else 2.0 - f)
                    t = travel_times(robot, _clipped(y), ramp=ramp)
                    prof.append([float(y[k]), None if t is None else float(0.5 * np.sum((np.log(t) - goal) ** 2))])
                out[name] = {"side": "up" if sign > 0 else "down", "why": str(exc), "profile": prof}
                break
    return out


def validate(robot: Robot, shape: PathShape) -> dict[str, Any]:
    """The fitted path at N = 1200: every target's t_f against the thesis's, and the validation (module doc)."""
    path = thesis_path(robot, shape=shape)
    rows = []
    for v, lam, goal in [*targets(robot), validation(robot)]:
        p = plan_of(robot, path, v, lam, CHECK_N)
        fast = plan_of(robot, path, v, lam, CHECK_N, speed_limits=True)
        cube = plan_of(robot, path, v, lam, CHECK_N, ramp="cbrt")
        rows.append({"variant": v, "lam": lam, "t_f": p.t_f, "thesis": goal, "ratio": p.t_f / goal,
                     "role": "validation" if (v, lam, goal) == validation(robot) else "fit",
                     "t_f_cube_root_ramp": cube.t_f,
                     "t_f_rated_speeds": fast.t_f, "rated_speeds_bind": bool(fast.t_f > p.t_f * (1 + 1e-3))})
    topt = plan_of(robot, path, "time-optimal", None, CHECK_N)
    tor = _saturation(robot, topt) | {"joint1_inertial": _joint1_inertial(robot, topt)}
    acc_plan = plan_of(robot, path, "accel", None, CHECK_N)
    jerk = _saturation(robot, plan_of(robot, path, "jerk", 0.02, CHECK_N))
    return {"rows": rows, "ramp": robot.defaults.ramp, "time_optimal": tor,
            "accel_saturated_joints": _accel_saturated(acc_plan),
            "jerk_002": jerk, "q5_min": float(np.min(np.abs(path.h(np.linspace(0, 1, 2400))[:, 4])))}


def _saturation(robot: Robot, plan: Any) -> dict[str, Any]:
    """Per joint, the share of the grid points with ``|tau| >= SAT tau_max``; and joint 1 or 2's share."""
    r = np.abs(plan.tau) / robot.tau_max
    sat = r >= SAT
    inner = slice(1, len(r) - 1)
    return {"share_per_joint": sat[inner].mean(axis=0).tolist(), "share_j1_or_j2": float((sat[inner, 0] |
                                                                                         sat[inner, 1]).mean()),
            "peak_ratio": r.max(axis=0).tolist()}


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


def report(d: dict[str, Any]) -> str:
    """The human summary of a fit's validation (and the fit's status where present)."""
    sh = d["shape"]
    lines = ["Path family of Sec. 2.5 (testbed.path.shape), fitted to the thesis's travel times; plans with the "
             "thesis's constraint set, grid only, N = 1200:",
             "shape: " + ", ".join(f"{k} {v:.4f}" for k, v in sh.items())]
    f = d.get("fit")
    if f:
        lines.append(f"fit: {len(f['starts'])} starts, {f['converged_starts']} converged, {f['near_best_starts']} "
                     f"within 2x of the best cost; spread over those: "
                     + ", ".join(f"{k} {v:.3g}" for k, v in f["spread"].items())
                     + f"; singular values of the log-time Jacobian {np.round(f['singular_values'], 4).tolist()} "
                     "(d log t_f / d log number, central differences at the answer)")
        best = min(f["starts"], key=lambda s: s["cost"])
        lines.append(f"best start {best['start']}: cost {best['cost']:.3g}, {best['message']}; at a box bound: "
                     f"{', '.join(best['at_bound']) or 'none'}")
        for name, e in f.get("edges", {}).items():
            prof = ", ".join(f"{x:.3f}: {c:.3g}" if c is not None else f"{x:.3f}: -" for x, c in e["profile"])
            lines.append(f"at the edge of the reachable family: {name} ({EDGE_STEP:.0%} {e['side']} leaves it: "
                         f"{e['why']}); the cost's profile along it: {prof}")
        for sv, v in zip(f["singular_values"], f["directions"], strict=True):
            v = np.array(v) * np.sign(v[int(np.argmax(np.abs(v)))])
            lines.append(f"combination fixed to {sv:.3g} (log scales): "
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
    if CUBE_ROOT_FILE.is_file() and d.get("fit") and d["fit"].get("ramp") != "cbrt":
        e = json.loads(CUBE_ROOT_FILE.read_text())
        rows = [r for r in e["validation"]["rows"] if r["role"] == "fit"]
        ratios = {_target(r): r["t_f_cube_root_ramp"] / r["thesis"] for r in rows}
        far = max(ratios, key=lambda k: abs(ratios[k] - 1))
        lines.append(f"the same fit with the cube-root ramps ({CUBE_ROOT_FILE.name}: shape "
                     + ", ".join(f"{k} {v:.3f}" for k, v in e["shape"].items())
                     + f"; cost {min(s['cost'] for s in e['fit']['starts']):.3g} against "
                     f"{min(s['cost'] for s in d['fit']['starts']):.3g}): worst target {far} at "
                     f"{100 * (ratios[far] - 1):+.1f} %, "
                     f"{sum(abs(v - 1) >= 0.02 for v in ratios.values())} of {len(ratios)} beyond 2 %")
    v = d["validation"]
    tor = v["time_optimal"]
    lines.append(f"time-optimal: joint 1 or 2 within 2 % of its limit on {100 * tor['share_j1_or_j2']:.0f} % of the "
                 f"grid (the thesis: all); per joint "
                 + " ".join(f"{100 * x:.0f}%" for x in tor["share_per_joint"]))
    if "joint1_inertial" in tor:
        j1 = tor["joint1_inertial"]
        lines.append(f"time-optimal, joint 1: its inertia's torque |M11 qdd1| peaks at {j1['peak_share']:.3f} of "
                     f"tau_max_1 (peak |qdd1| {j1['peak_qdd1']:.2f} rad/s^2; the limit alone at home needs "
                     f"{j1['qdd1_at_limit_home']:.1f} rad/s^2)")
    lines.append(f"accel: accelerations within 2 % of their bound on joints {v['accel_saturated_joints']} (the "
                 f"thesis: joint 4 only)")
    jk = v["jerk_002"]
    lines.append(f"jerk, lambda = 0.02: peak |tau_1| / tau_max = {jk['peak_ratio'][0]:.3f} (the thesis: tau_1 "
                 f"saturates at some instants); least |q5| on the path {v['q5_min']:.3f} rad")
    return "\n".join(lines)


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
    args = ap.parse_args()
    robot = Robot.load()
    if args.shape is None:
        args.shape = str(CUBE_ROOT_FILE if args.fit and args.ramp not in (None, robot.defaults.ramp) else SHAPE_FILE)
    try:
        if args.fit:
            f = fit(robot, ramp=args.ramp)
            shape = PathShape(**f["shape"])
        else:
            stored = json.loads(Path(args.shape).read_text()) if Path(args.shape).exists() else None
            shape = load_shape(args.shape)
            f = None if stored is None else stored.get("fit")
        try:
            d = {"shape": shape_json(shape), "fit": f, "validation": validate(robot, shape)}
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
