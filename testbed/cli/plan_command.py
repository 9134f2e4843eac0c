"""``testbed plan``: plan a path and report the plan's measures."""

from __future__ import annotations

import argparse
from typing import Any

from testbed.cli.common import DEFAULT_LAM, common, emit, fmt, log, model_of, planner_constraints, planning


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser(
        "plan", help="plan the default path (or --path FILE)",
        description="Solves the convex TOPP problem on the default path (or your --path) and prints t_f, solve time, "
        "problem sizes, the c-vs-sqrt(b) gap, the dynamic-feasibility residual, the peak speed over the rated "
        "speeds and, on grids coarser than 1200, the grid-error estimate. Writes the plan only with --out.")
    common(sp)
    planning(sp)
    speed = sp.add_mutually_exclusive_group()
    speed.add_argument("--speed-limits", dest="speed_limits", action="store_true", default=None,
                       help="keep the plan within the model's rated joint speeds (default: the robot's setting, "
                       "robot.json speed_limits)")
    speed.add_argument("--no-speed-limits", dest="speed_limits", action="store_false",
                       help="let the plan exceed the model's rated joint speeds (default: the robot's study setting, "
                       "robot.json speed_limits; the M-16iB's is off, as the thesis plans with torque limits alone)")
    sp.add_argument("--no-viscous", action="store_true",
                    help="drop viscous friction from the plan, as Verscheure et al. do (default on)")
    sp.add_argument("--no-coulomb", action="store_true", help="drop Coulomb friction from the plan (default on)")
    sp.add_argument("--out", help="write the plan to this .npz file (Plan.save; default: none)")
    sp.set_defaults(func=run, parser=sp)


def plan_data(plan: Any, robot: Any) -> dict:
    """The JSON fields of a plan."""
    import numpy as np

    import planners

    data = {
        "variant": plan.variant, "t_f": plan.t_f, "solve_s": plan.solve_s, "compile_s": plan.compile_s,
        "n": plan.N, "gap_c_sqrt_b": plan.gap_c_sqrt_b, "feas_residual": plan.feas_residual,
        "torque_ratio": plan.torque_ratio, "status": plan.status, "iterations": plan.iterations,
        "restorations": plan.restorations, "sizes": plan.sizes, "repairs": plan.repairs, "reading": plan.reading,
        "grid_error": plan.grid_error,
    }
    cfg = plan.config
    for k in ("viscous", "coulomb", "method", "speed_limits", "lam"):
        if hasattr(cfg, k):
            data[k] = getattr(cfg, k)
    if plan.variant in planners.BUILTIN:
        data["full_model_torque_ratio"] = float(np.max(np.abs(planners.full_model_torque(plan, robot))
                                                       / robot.tau_max))
    data["speed_ratio"] = planners.speed_ratio(plan, robot)
    return data


def tcp_speed_peak(plan: Any, robot: Any, Ts: float = 1e-3) -> float:
    """Largest TCP speed of the plan sampled at ``Ts`` (``|J_p(q) dq|``, pinocchio's frame Jacobian), m/s."""
    import numpy as np

    q, dq = plan.motion(np.arange(0.0, plan.t_f, Ts))[:2]
    return float(robot.rigid.frame_speed(q, dq).max())


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    import numpy as np

    import planners
    from testbed.artifacts import check_writable
    from testbed.defaults import path_name, path_of, robot_of
    from testbed.errors import TestbedError

    if args.out is not None:
        check_writable(args.out, "--out", (".npz",))
    builtin = args.variant in planners.BUILTIN
    kw: dict[str, Any] = {"N": args.N}
    if not builtin:  # a user's planner gets --grid-points (N) and --lam when its config has them
        from testbed.config import field_names
        from testbed.defaults import DEFAULT_N

        own = set(field_names(planners.resolve(args.variant).Config))
        kw = {}
        for key, value, default in (("N", args.N, DEFAULT_N), ("lam", args.lam, DEFAULT_LAM)):
            if key in own:
                kw[key] = value
            elif value != default:
                raise TestbedError(f"planner {args.variant!r} has no option {key!r} (--{key})")
    if builtin:
        from testbed.defaults.setup import robot_plan_options

        kw.update(robot_plan_options(robot_of(model_of(args)), args.variant))
        if args.speed_limits is not None:
            kw["speed_limits"] = args.speed_limits
        kw.update(viscous=not args.no_viscous, coulomb=not args.no_coulomb)
        if args.variant == "jerk":
            kw["lam"] = args.lam
    planner = planners.make(args.variant, **kw, **planner_constraints(args))  # config errors before any work
    robot = robot_of(model_of(args))
    path = path_of(model_of(args), args.path_file)
    log(f"planning {args.variant} on N = {args.N} ...")
    from testbed.errors import user_call

    plan = user_call(f"planner {args.variant!r}", "planning", planner.plan, path, robot)
    data = plan_data(plan, robot)
    data["path"] = path_name(robot, args.path_file)
    data["planner"] = args.variant  # what was asked for (a user's module:Class); "variant" is the plan's own
    data["tcp_speed_limit"] = args.tcp_speed
    if args.tcp_speed is not None:
        data["tcp_speed_peak"] = tcp_speed_peak(plan, robot)
    if np.max(data["speed_ratio"]) > 1 + 1e-6:
        j = int(np.argmax(data["speed_ratio"]))
        log(f"testbed: warning: the plan exceeds joint {j + 1}'s rated speed by "
            f"{100 * (data['speed_ratio'][j] - 1):.1f} %")
    if args.out is not None:
        data["file"] = str(plan.save(args.out))
    ge = "" if not np.isfinite(plan.grid_error) else f"; grid error about {100 * plan.grid_error:.2f} %"
    human = "\n".join([
        f"variant            {args.variant}" + (f" (lam = {kw['lam']})" if "lam" in kw else "")
        + ("" if plan.variant == args.variant else f"; the plan it returned: {plan.variant}"),
        f"path               {data['path']}",
        f"t_f                {plan.t_f:.4f} s{ge}",
        f"method             {data.get('method', '-')} (status {plan.status}; {plan.repairs} servo-rate repairs)",
        f"solve / compile    {plan.solve_s:.3f} s / {plan.compile_s:.3f} s ({plan.iterations} iterations)",
        f"grid N             {plan.N} (" + ", ".join(f"{v} {k}" for k, v in (plan.sizes or {}).items()) + ")",
        f"max sqrt(b) - c    {plan.gap_c_sqrt_b:.2e} (restorations: {plan.restorations})",
        f"feasibility        {plan.feas_residual:.2e} Nm",
        f"max |tau|/tau_max  {plan.torque_ratio:.6f} (plan's model)"
        + (f", {data['full_model_torque_ratio']:.4f} (full model)" if "full_model_torque_ratio" in data else ""),
        f"max |dq|/max_speed {fmt(data['speed_ratio'], 4)} (1 kHz samples"
        + (", rated speeds enforced)" if data.get("speed_limits", True) else "; rated speeds not enforced)"),
    ] + ([f"plan written to   {data['file']}"] if args.out is not None else []))
    emit(args, data, human)
