"""Planner speed: the three variants at N = 300..4800, and toppra on the same path.

Run: python -m benchmarks.planner [--quick]
Medians over repeats; compile (cvxpy canonicalization) and solve (Clarabel) separately.
The toppra comparison drops viscous friction in both (toppra cannot model it).
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import planners
from benchmarks._util import median_time, save
from planners.peers import toppra_time
from testbed.path import thesis_path
from testbed.robot import Robot


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="N up to 1200, fewer repeats")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    robot = Robot.load()
    path = thesis_path(robot)
    sizes = [300, 600, 1200] if args.quick else [300, 600, 1200, 2400, 4800]
    rows = []
    for n in sizes:
        reps = 5 if n <= 1200 else 3
        for variant in ("time-optimal", "accel", "jerk"):
            walls, comps, solves, failures = [], [], [], 0
            plan = None
            for _ in range(reps):
                try:
                    wall, plan = median_time(lambda v=variant, n=n: planners.make(v, n=n).plan(path, robot), 1)
                except Exception as exc:  # noqa: BLE001 - a failure is a result here
                    failures += 1
                    print(f"  {variant} N={n} FAILED: {exc}")
                    continue
                walls.append(wall)
                comps.append(plan.compile_s)
                solves.append(plan.solve_s)
            row = {"variant": variant, "n": n, "repeats": reps, "failures": failures,
                   "wall_s": statistics.median(walls) if walls else None,
                   "compile_s": statistics.median(comps) if comps else None,
                   "solve_s": statistics.median(solves) if solves else None,
                   "t_f": plan.t_f if plan else None, "restorations": plan.restorations if plan else None}
            rows.append(row)
            print(f"{variant:13s} N={n:5d} wall {row['wall_s']:.3f} s (compile {row['compile_s']:.3f}, "
                  f"solve {row['solve_s']:.3f}) t_f {row['t_f']:.4f} failures {failures}", flush=True)
    peer = []
    for n in [n for n in sizes if n <= 2400]:
        ours_t, ours = median_time(lambda n=n: planners.make("time-optimal", viscous=False, n=n).plan(path, robot), 3)
        top_t, top_tf = median_time(lambda n=n: toppra_time(path, robot, n), 3)
        peer.append({"n": n, "ours_wall_s": ours_t, "toppra_wall_s": top_t, "ours_t_f": ours.t_f,
                     "toppra_t_f": float(top_tf), "t_f_rel_diff": abs(ours.t_f - top_tf) / top_tf,
                     "time_ratio_ours_over_toppra": ours_t / top_t})
        print(f"peer N={n}: ours {ours.t_f:.4f} s in {ours_t:.3f} s, toppra {top_tf:.4f} s in {top_t:.3f} s "
              f"(ratio {ours_t / top_t:.1f}x)", flush=True)
    print("wrote", save("planner", {"rows": rows, "peer": peer}))


if __name__ == "__main__":
    main()
