"""t_f against the jerk weight lambda (thesis Table 3.1 / Fig. 3.5)."""

from __future__ import annotations

import numpy as np

import planners
from testbed.defaults import log, path_of, robot_of
from testbed.defaults.setup import robot_plan_options
from testbed.metrics.plots import pyplot, save_png

LAMBDAS = (0.0, 0.004, 0.008, 0.01, 0.02, 0.06, 0.1, 0.4, 0.8, 1.0)  # the lambdas of thesis Table 3.1


def sweep_lambda(model: str | None, n: int, png: str | None,
                 lambdas: tuple[float, ...] = LAMBDAS) -> tuple[dict, str]:
    """Solve the jerk variant for each lambda of Table 3.1 as the study plans it (the robot folder's planner
    options: its ramp and speed limits, :func:`robot_plan_options`, so each t_f is ``testbed plan``'s at that
    lambda); write a Fig. 3.5 style PNG."""
    if png is not None:
        from testbed.artifacts import check_writable

        out = check_writable(png, "--png", (".png",))
    robot = robot_of(model)
    published = robot.defaults.comparison  # the travel times of the robot's source, where it has them
    rows = []
    path = path_of(robot)
    options = robot_plan_options(robot, "jerk")  # the study's own (testbed.defaults.setup plans with them)
    for i, lam in enumerate(lambdas):  # plans only: a sweep samples no reference and runs no controller
        plan = planners.make("jerk", lam=lam, N=n, **options).plan(path, robot)
        log(f"  lambda = {lam:<6g} t_f = {plan.t_f:.3f} s ({i + 1}/{len(lambdas)})")
        rows.append({"lam": lam, "t_f": plan.t_f, "solve_s": plan.solve_s, "gap_c_sqrt_b": plan.gap_c_sqrt_b,
                     "thesis_t_f": None if published is None else published.travel_time("jerk", lam)})
    data: dict = {"n": n, "rows": rows, "planner_options": options}
    if png:
        plt = pyplot()
        lam = np.array([r["lam"] for r in rows])
        tf = np.array([r["t_f"] for r in rows])
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
        for a, log_x in zip(ax, (False, True)):
            m = lam > 0 if log_x else np.ones_like(lam, bool)
            a.plot(lam[m], tf[m], "o-", label="this testbed")
            if all(r["thesis_t_f"] is not None for r in rows):
                a.plot(lam[m], np.array([r["thesis_t_f"] for r in rows])[m], "s--",
                       label="thesis Table 3.1 (its robot and path)")
            a.set_xlabel("lambda")
            a.set_ylabel("t_f (s)")
            a.grid(True, which="both", alpha=0.3)
            if log_x:
                a.set_xscale("log")
            a.legend()
        fig.suptitle("Travel time against the jerk weight (cf. thesis Fig. 3.5)")
        fig.tight_layout()
        data["png"] = str(save_png(fig, out, dpi=110))
    lines = ["lambda    t_f (s)   thesis t_f (s)"]
    lines += [f"{r['lam']:<8g}  {r['t_f']:7.3f}   "
              + ("      -" if r["thesis_t_f"] is None else f"{r['thesis_t_f']:7.3f}") for r in rows]
    if png:
        lines.append(f"plot: {png}")
    return data, "\n".join(lines)
