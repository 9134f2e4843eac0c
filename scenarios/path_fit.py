"""The thesis's path, reconstructed from its planner numbers: the shape of the Sec. 2.5 family its travel times need.

The thesis prints no control points, but it prints what its planner made of the path on its robot: the pure
time-optimal plan's travel time (3.447 s, Sec. 2.5.1), the acceleration-limited plan's (3.987 s, Sec. 3.1.2) and
the jerk plan's at ten values of lambda (Table 3.1). This fits the four scales of the path family
(:mod:`testbed.path.shape`: swing, reach, lift, turn) to those twelve times, each plan with the thesis's constraint
set (torque limits, viscous and Coulomb friction; the acceleration limits and the jerk term where the plan has
them; no rated speeds, on the grid alone as the thesis's problem), in log of the times, by bounded least squares
from several starts. The link inertias are stage 1's (the shipped model): the path is fitted on them, not jointly
(the printed gains pin the home inertia; a joint fit is left open, see the README).

Validation, never fitted: lambda = 0.2 (6.863 s, Sec. 3.3.1); in the time-optimal plan, the share of samples with
joint 1 or joint 2 within 2 % of its torque limit (the thesis: all of them, taking turns); which joints' accelerations
saturate in the accel plan (the thesis: joint 4 only, Sec. 3.1.2); whether tau_1 saturates in the jerk plan at
lambda = 0.02 (the thesis: at some instants, Sec. 3.2); and whether the fitted plans pass the rated joint speeds.

Run: python -m scenarios.path_fit [--fit] [--json] [--shape FILE]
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
from testbed.path.shape import NAMES, SHAPE_BOUNDS, PathShape, load_shape, shape_json
from testbed.study_defaults import DEFAULT_N

SHAPE_FILE = Path(__file__).resolve().parent.parent / "models" / "m16ib" / "path.json"  # DESIGN: the folder's path.json
FIT_N = 600  # grid of the fit's plans (the answer is checked at N = 1200: t_f moves < 0.3 %)
CHECK_N = DEFAULT_N  # the default study's grid
STARTS = ((1.0, 1.0, 1.0, 1.0), (0.8, 1.3, 0.8, 1.6), (1.15, 0.8, 1.1, 1.3))
SAT = 0.98  # within 2 % of a limit counts as saturated
MAX_NFEV = 40  # evaluations per start (each plans the twelve targets: about 6 s)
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




def plan_of(robot: Robot, path: Any, variant: str, lam: float | None, n: int, speed_limits: bool = False) -> Any:
    """One plan with the thesis's constraint set (module doc), on the grid alone."""
    kw = {} if lam is None else {"lam": lam}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TestbedWarning)
        return planners.make(variant, N=n, speed_limits=speed_limits, servo_period=None, **kw).plan(path, robot)


def travel_times(robot: Robot, shape: PathShape, n: int = FIT_N) -> np.ndarray | None:
    """The twelve targets' t_f (s) on the path of ``shape``, or None where it cannot be planned."""
    try:
        path = thesis_path(robot, shape=shape)
        return np.array([plan_of(robot, path, v, lam, n).t_f for v, lam, _ in targets(robot)])
    except (PathError, PlanningError):
        return None


def residual(robot: Robot, x: np.ndarray, log: list[dict[str, Any]]) -> np.ndarray:
    """Log ratio of the model's twelve travel times to the thesis's at the log-scales ``x`` (4,)."""
    shape = PathShape(*np.exp(x))
    t = travel_times(robot, shape)
    goal = np.array([tt for _, _, tt in targets(robot)])
    r = np.full(len(goal), PENALTY) if t is None else np.log(t / goal)
    log.append({"shape": shape.as_tuple(), "cost": float(0.5 * r @ r)})
    return r


def fit(robot: Robot, progress: bool = True) -> dict[str, Any]:
    """Bounded least squares in the log-scales from :data:`STARTS` (scipy's TRF, finite differences)."""
    from scipy.optimize import least_squares

    lo, hi = np.log(SHAPE_BOUNDS[0]), np.log(SHAPE_BOUNDS[1])
    starts = []
    t0 = time.perf_counter()
    for i, x0 in enumerate(STARTS):
        log: list[dict[str, Any]] = []
        res = least_squares(lambda x, log=log: residual(robot, x, log), np.log(x0), bounds=(lo, hi),
                            diff_step=0.02, xtol=1e-4, ftol=1e-6, max_nfev=MAX_NFEV)
        shape = np.exp(res.x)
        starts.append({"start": list(x0), "shape": shape.tolist(), "cost": float(res.cost), "status": int(res.status),
                       "message": res.message, "nfev": int(res.nfev), "success": bool(res.success),
                       "at_bound": [NAMES[k] for k in range(len(shape))
                                    if np.isclose(res.x[k], lo, atol=1e-3) or np.isclose(res.x[k], hi, atol=1e-3)],
                       "jacobian": res.jac.tolist()})
        if progress:
            print(f"start {i + 1}/{len(STARTS)}: shape {np.round(shape, 4).tolist()}, cost {res.cost:.3g}, "
                  f"{res.nfev} evaluations, {res.message} ({time.perf_counter() - t0:.0f} s)", file=sys.stderr,
                  flush=True)
    best = min(starts, key=lambda s: s["cost"])
    edge = _edges(robot, np.array(best["shape"]))
    J = np.array(best["jacobian"])
    U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    good = [s for s in starts if s["cost"] <= 2 * best["cost"] + 1e-6]
    spread = np.ptp(np.array([s["shape"] for s in good]), axis=0) if len(good) > 1 else np.zeros(len(NAMES))
    return {"shape": dict(zip(NAMES, best["shape"], strict=True)), "starts": starts, "seconds":
            time.perf_counter() - t0, "singular_values": sv.tolist(), "directions": Vt.tolist(),
            "converged_starts": sum(s["success"] for s in starts), "near_best_starts": len(good),
            "spread": dict(zip(NAMES, spread.tolist(), strict=True)), "fit_n": FIT_N, "edges": edge}


EDGE_STEP = 0.02  # relative step that tests whether a scale sits at the edge of the reachable family
PROFILE = (0.90, 0.94, 0.97, 1.0)  # the profile of a scale at an edge: these fractions of its fitted value


def _edges(robot: Robot, shape: np.ndarray) -> dict[str, Any]:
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
                thesis_path(robot, shape=PathShape(*np.clip(x, *SHAPE_BOUNDS)))
            except PathError as exc:
                prof = []
                for f in PROFILE:
                    y = shape.copy()
                    y[k] = shape[k] * (f if sign > 0 else 2.0 - f)
                    t = travel_times(robot, PathShape(*np.clip(y, *SHAPE_BOUNDS)))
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
        rows.append({"variant": v, "lam": lam, "t_f": p.t_f, "thesis": goal, "ratio": p.t_f / goal,
                     "role": "validation" if (v, lam, goal) == validation(robot) else "fit",
                     "t_f_rated_speeds": fast.t_f, "rated_speeds_bind": bool(fast.t_f > p.t_f * (1 + 1e-3))})
    topt = plan_of(robot, path, "time-optimal", None, CHECK_N)
    tor = _saturation(robot, topt) | {"joint1_inertial": _joint1_inertial(robot, topt)}
    acc_plan = plan_of(robot, path, "accel", None, CHECK_N)
    jerk = _saturation(robot, plan_of(robot, path, "jerk", 0.02, CHECK_N))
    return {"rows": rows, "time_optimal": tor, "accel_saturated_joints": _accel_saturated(acc_plan),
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
                     + f"; singular values of the log-time Jacobian {np.round(f['singular_values'], 4).tolist()}")
        best = min(f["starts"], key=lambda s: s["cost"])
        lines.append(f"best start {best['start']}: cost {best['cost']:.3g}, {best['message']}; at a box bound: "
                     f"{', '.join(best['at_bound']) or 'none'}")
        for name, e in f.get("edges", {}).items():
            prof = ", ".join(f"{x:.3f}: {c:.3g}" if c is not None else f"{x:.3f}: -" for x, c in e["profile"])
            lines.append(f"at the edge of the reachable family: {name} ({EDGE_STEP:.0%} {e['side']} leaves it: "
                         f"{e['why']}); the cost's profile along it: {prof}")
        v0 = np.array(f["directions"][0])
        lines.append("best-fixed combination (log scales): " + " ".join(f"{c:+.2f} {k}" for c, k in zip(v0, NAMES,
                                                                                                      strict=True)))
    lines.append("| plan | lambda | ours t_f | thesis | ratio | role | with rated speeds |")
    for r in d["validation"]["rows"]:
        lam = "" if r["lam"] is None else f"{r['lam']:g}"
        lines.append(f"| {r['variant']} | {lam} | {r['t_f']:.3f} s | {r['thesis']:.3f} s | {r['ratio']:.3f} | "
                     f"{r['role']} | {r['t_f_rated_speeds']:.3f} s{' (bind)' if r['rated_speeds_bind'] else ''} |")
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


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--fit", action="store_true", help="refit the shape (slow) and write it to the shape file")
    ap.add_argument("--shape", default=str(SHAPE_FILE), help="shape file to read or write (default %(default)s)")
    args = ap.parse_args()
    robot = Robot.load()
    try:
        if args.fit:
            f = fit(robot)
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
