"""Planner speed: the three variants at N = 300, 1200, 4800, and toppra on the same path.

Run: python -m benchmarks.planner [--quick]
Medians over repeats of the whole ``plan()`` call (assembly, Clarabel, checks, servo-rate
repairs). The toppra comparison drops viscous friction in both (toppra cannot model it) and
is made twice in the same run: against our grid-only plan (``servo_period=None``, what toppra
computes: limits at the grid points) and against our default plan, feasible at 1 kHz.
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import numpy as np

import planners
from benchmarks._util import median_time, save
from planners.peers import toppra_time
from testbed.model.robot import Robot
from testbed.path import thesis_path


def servo_ratio(plan, robot) -> float:
    """Max |u_d| / u_max and |u_hold| / u_max over the moving ticks of the 1 kHz reference."""
    ref = plan.sample(robot)
    return float(max(np.max(np.abs(ref.u_d[:ref.H]) / robot.u_max), np.max(np.abs(ref.u_hold[:ref.H]) / robot.u_max)))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="N up to 1200, fewer repeats")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    robot = Robot.load()
    path = thesis_path(robot)
    sizes = [300, 1200] if args.quick else [300, 1200, 4800]
    rows = []
    for n in sizes:
        reps = 5 if n <= 1200 else 3
        for variant in ("time-optimal", "accel", "jerk"):
            walls, failures, plan = [], 0, None
            for _ in range(reps):
                try:
                    wall, plan = median_time(lambda v=variant, n=n: planners.make(v, n=n).plan(path, robot), 1)
                except Exception as exc:  # noqa: BLE001 - a failure is a result here
                    failures += 1
                    print(f"  {variant} N={n} FAILED: {exc}")
                    continue
                walls.append(wall)
            row = {"variant": variant, "n": n, "repeats": reps, "failures": failures,
                   "wall_s": statistics.median(walls) if walls else None,
                   "solve_s": plan.solve_s if plan else None, "iterations": plan.iterations if plan else None,
                   "repairs": plan.repairs if plan else None, "restorations": plan.restorations if plan else None,
                   "t_f": plan.t_f if plan else None, "servo_ratio": servo_ratio(plan, robot) if plan else None}
            rows.append(row)
            print(f"{variant:13s} N={n:5d} wall {row['wall_s']:.3f} s (Clarabel {row['solve_s']:.3f} s, "
                  f"{row['repairs']} repairs) t_f {row['t_f']:.4f} max|u|/u_max {row['servo_ratio']:.7f} "
                  f"failures {failures}", flush=True)
    peer = []
    for n in sizes:
        reps = 5 if n <= 1200 else 3
        grid_t, grid = median_time(lambda n=n: planners.make("time-optimal", viscous=False, n=n,
                                                              servo_period=None).plan(path, robot), reps)
        servo_t, servo = median_time(lambda n=n: planners.make("time-optimal", viscous=False, n=n).plan(path, robot),
                                     reps)
        top_t, top_tf = median_time(lambda n=n: toppra_time(path, robot, n), reps)
        peer.append({"n": n, "grid_wall_s": grid_t, "servo_wall_s": servo_t, "toppra_wall_s": top_t,
                     "grid_t_f": grid.t_f, "servo_t_f": servo.t_f, "toppra_t_f": float(top_tf),
                     "t_f_rel_diff": abs(grid.t_f - top_tf) / top_tf,
                     "ratio_grid": grid_t / top_t, "ratio_servo": servo_t / top_t})
        print(f"peer N={n}: ours grid-only {grid.t_f:.4f} s in {grid_t:.3f} s, 1 kHz-feasible {servo.t_f:.4f} s in "
              f"{servo_t:.3f} s, toppra {top_tf:.4f} s in {top_t:.3f} s (ratios {grid_t / top_t:.1f}x, "
              f"{servo_t / top_t:.1f}x)", flush=True)
    print("wrote", save("planner", {"rows": rows, "peer": peer}))


if __name__ == "__main__":
    main()
