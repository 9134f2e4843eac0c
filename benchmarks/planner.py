"""Planner speed: the three variants at N = 300, 1200, 4800, and toppra on the same path.

Run: python -m benchmarks.planner [--quick]
Medians over repeats of the whole ``plan()`` call (set-up, solver, checks, servo-rate repairs),
for each variant and method (``reach``: exact reachability, the default of pure and accel;
``socp``: Clarabel). The toppra comparison drops viscous friction in both (toppra cannot model
it) and is made in the same run against our grid-only plans (``servo_period=None``, what toppra
computes: limits at the grid points) and against our default plans, feasible at 1 kHz.
"""

from __future__ import annotations

import argparse
import json
import statistics
import warnings

import numpy as np

import planners
from benchmarks._util import RESULTS, median_time, save
from planners.peers import toppra_time
from testbed.model.robot import Robot
from testbed.path import thesis_path


def servo_ratio(plan, robot) -> float:
    """Max |u_d| / u_max and |u_hold| / u_max over the moving ticks of the 1 kHz reference."""
    ref = plan.sample(robot)
    return float(max(np.max(np.abs(ref.u_d[:ref.H]) / robot.u_max), np.max(np.abs(ref.u_hold[:ref.H]) / robot.u_max)))


CASES = (("time-optimal", "reach"), ("time-optimal", "socp"), ("accel", "reach"), ("accel", "socp"), ("jerk", "socp"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="N up to 1200, fewer repeats")
    ap.add_argument("--held-out", action="store_true",
                    help="only the held-out paths against toppra (the committed rows of the other tables kept)")
    ap.add_argument("--generators", action="store_true",
                    help="only the held-out paths of every generator against toppra (issue 54; the committed rows "
                    "of the other tables kept)")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    robot = Robot.load()
    if args.generators:
        from testbed.path.random import STYLES

        old = json.loads((RESULTS / "planner.json").read_text())
        mk_warm = planners.make("time-optimal", N=1200, viscous=False, coulomb=False, speed_limits=False,
                                servo_period=1e-3)
        mk_warm.plan(thesis_path(robot), robot)  # this process's compilation and caches, outside every timing
        toppra_time(thesis_path(robot), robot, 1200, speed_limits=False, coulomb=False)
        from benchmarks._util import machine

        old["generators"] = {style: held_out(robot, 5, style) for style in STYLES}
        old["generators_machine"] = machine()
        print("wrote", save("planner", old))
        return
    if args.held_out:
        old = json.loads((RESULTS / "planner.json").read_text())
        old.update({f"held_out{suffix}": held_out(robot, 5, style) for style, suffix in HELD_OUT_STYLES.items()})
        print("wrote", save("planner", old))
        return
    path = thesis_path(robot)
    sizes = [300, 1200] if args.quick else [300, 1200, 4800]
    rows = []
    for n in sizes:
        reps = 5 if n <= 1200 else 3
        for variant, method in CASES:
            walls, failures, plan = [], 0, None
            for _ in range(reps):
                try:
                    wall, plan = median_time(lambda v=variant, n=n, m=method: planners.make(v, N=n, method=m).plan(
                        path, robot), 1)
                except Exception as exc:  # noqa: BLE001 - a failure is a result here
                    failures += 1
                    print(f"  {variant} {method} N={n} FAILED: {exc}")
                    continue
                walls.append(wall)
            row = {"variant": variant, "method": method, "n": n, "repeats": reps, "failures": failures,
                   "wall_s": statistics.median(walls) if walls else None,
                   "solve_s": plan.solve_s if plan else None, "iterations": plan.iterations if plan else None,
                   "repairs": plan.repairs if plan else None, "restorations": plan.restorations if plan else None,
                   "status": plan.status if plan else None,
                   "t_f": plan.t_f if plan else None, "servo_ratio": servo_ratio(plan, robot) if plan else None}
            rows.append(row)
            print(f"{variant:13s} {method:5s} N={n:5d} wall {row['wall_s']:.3f} s (solver {row['solve_s']:.3f} s, "
                  f"{row['repairs']} repairs) t_f {row['t_f']:.4f} max|u|/u_max {row['servo_ratio']:.7f} "
                  f"failures {failures} [{row['status']}]", flush=True)
    peer = []
    for n in sizes:
        reps = 7 if n <= 1200 else 3
        entry = {"n": n}
        for method in ("reach", "socp"):
            for tag, sp in (("grid", None), ("servo", 1e-3)):
                wall, plan = median_time(lambda n=n, m=method, sp=sp: planners.make(
                    "time-optimal", viscous=False, N=n, servo_period=sp, method=m).plan(path, robot), reps)
                entry[f"{method}_{tag}_wall_s"], entry[f"{method}_{tag}_t_f"] = wall, plan.t_f
        top_t, top_tf = median_time(lambda n=n: toppra_time(path, robot, n), reps)
        entry.update({"toppra_wall_s": top_t, "toppra_t_f": float(top_tf)})
        for k in [k for k in entry if k.endswith("_wall_s") and k != "toppra_wall_s"]:
            entry["ratio_" + k.removesuffix("_wall_s")] = entry[k] / top_t
        peer.append(entry)
        print(f"peer N={n}: toppra {top_tf:.4f} s in {top_t:.4f} s; " + ", ".join(
            f"{m} {tag} {entry[f'{m}_{tag}_t_f']:.4f} s in {entry[f'{m}_{tag}_wall_s']:.4f} s "
            f"({entry[f'ratio_{m}_{tag}']:.1f}x)" for m in ("reach", "socp") for tag in ("grid", "servo")), flush=True)
    reps = 3 if args.quick else 5
    held = {f"held_out{suffix}": held_out(robot, reps, style) for style, suffix in HELD_OUT_STYLES.items()}
    print("wrote", save("planner", {"rows": rows, "peer": peer, **held}))


HELD_OUT_SEEDS = range(9000, 9030)  # never drawn by a test (their seeds stay below 2000)
HELD_OUT_PATHS = 10
# the two generators of testbed.path.random whose paths the ratio is measured on: "sines" (smooth waves on
# every joint) and "wrist" (issue 42's second character: Gaussian bumps, light arm, wide wrist swings)
HELD_OUT_STYLES = {"sines": "", "wrist": "_wrist"}


def held_out(robot, reps: int, style: str = "sines") -> dict:
    """Ours (time-optimal, no friction, no rated speeds, N = 1200, feasible at 1 kHz) against toppra on the
    same physics, end to end, on random paths of ``style`` no test draws: per-path medians of ``reps`` and
    their ratio."""
    from testbed.errors import PathError
    from testbed.path.random import random_path

    def mk(sp: float | None = 1e-3):
        return planners.make("time-optimal", N=1200, viscous=False, coulomb=False, speed_limits=False,
                             servo_period=sp)

    rows: list[dict] = []
    peer_failed: list[int] = []
    for seed in HELD_OUT_SEEDS:
        path = random_path(robot, seed, style=style)
        try:
            mk().plan(path, robot)
        except PathError:  # the draw leaves a joint range
            continue
        try:
            toppra_time(path, robot, 1200, speed_limits=False, coulomb=False)
        except RuntimeError:  # toppra finds no parameterization: no ratio to take (counted)
            peer_failed.append(seed)
            continue
        ours, plan = median_time(lambda p=path: mk().plan(p, robot), reps)
        grid, _ = median_time(lambda p=path: mk(None).plan(p, robot), reps)
        peer, t_f = median_time(lambda p=path: toppra_time(p, robot, 1200, speed_limits=False, coulomb=False), reps)
        sc = plan.servo_check or {}
        rows.append({"seed": seed, "ours_s": ours, "ours_grid_s": grid, "toppra_s": peer, "ratio": ours / peer,
                     "ratio_grid": grid / peer, "t_f": plan.t_f, "toppra_t_f": float(t_f),
                     "exact_fraction": sc.get("exact", 0) / max(sc.get("samples", 1), 1),
                     "solve_s": plan.solve_s, "repairs": plan.repairs, "servo_checks": sc.get("checks", 0),
                     "fallbacks": sc.get("fallbacks", 0), "knots": len(path.spline.x)})
        print(f"held-out seed {seed}: ours {ours:.3f} s (grid only {grid:.3f} s), toppra {peer:.3f} s: "
              f"{ours / peer:.2f}x ({grid / peer:.2f}x); t_f {plan.t_f:.4f} / {float(t_f):.4f} s", flush=True)
        if len(rows) == HELD_OUT_PATHS:
            break
    ratios = [r["ratio"] for r in rows]
    out = {"style": style, "paths": rows, "toppra_failed": peer_failed,
           "median_ratio": statistics.median(ratios), "max_ratio": max(ratios),
           "median_ratio_grid": statistics.median(r["ratio_grid"] for r in rows)}
    print(f"held-out {style}: median {out['median_ratio']:.2f}x toppra (max {out['max_ratio']:.2f}x), grid only "
          f"{out['median_ratio_grid']:.2f}x, over {len(rows)} paths", flush=True)
    return out


if __name__ == "__main__":
    main()
