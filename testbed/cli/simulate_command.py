"""``testbed simulate``: one closed-loop run on the default plant."""

from __future__ import annotations

import argparse
from typing import Any

from testbed.cli.common import (
    common,
    controller_arg,
    duration,
    emit,
    fmt,
    log,
    model_of,
    option,
    plan_file,
    planner_constraints,
    planning,
    plant,
    reference,
    refuse_planning_with_plan,
    seed,
)


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("simulate", help="one closed-loop run on the default plant",
                        description="Plans the default path (or --path), runs one controller on the default plant "
                        "(flexible joints, the identified model error; --plant changes its fields) at 1 kHz and prints "
                        "the RMS tracking error per joint (motor side, rad) and of the TCP (mm), peak torques, the "
                        "payload accelerometer and the real-time factor. Writes a rerun recording only with --rrd.")
    common(sp)
    sp.add_argument("--controller", type=controller_arg, default="pid",
                    help="controller: a built-in or registered name (an unknown one's error lists them) or "
                    "module:Class (default %(default)s)")
    planning(sp)
    plan_file(sp)
    seed(sp)
    sp.add_argument("--rrd", help="write a rerun recording (.rrd) here (default: none)")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording, with --rrd "
                    "(default off)")
    reference(sp)
    duration(sp)
    option(sp)
    plant(sp)
    sp.set_defaults(func=run, parser=sp)


def study_options(args: argparse.Namespace, names: list[str]) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """The ``-o`` options per controller and the ``--plant`` fields, checked before any work."""
    import controllers
    from testbed.campaign import parse_options, parse_plant
    from testbed.defaults import robot_of
    from testbed.errors import ConfigError

    robot = robot_of(model_of(args))  # the model file's checks, before any work (compiled once: cached)
    robot.require_arm()
    options = parse_options(args.option or [], names, robot.n)
    for n in names:  # every controller resolves (a module:Class imports) before any work
        controllers.check_options(n, options.get(n, {}), robot.n)
    fields = {k: v[0] for k, v in parse_plant(args.plant_field or [], "--plant", single=True).items()}
    for k, v in fields.items():
        if isinstance(v, tuple) and len(v) != robot.n:
            raise ConfigError(f"--plant {k} must be {robot.n} values (one per joint), got {len(v)}: {v!r}")
    if "velocity" in fields:  # the controllers compare the speed the plant measures
        for n in names:
            options.setdefault(n, {}).setdefault("velocity", fields["velocity"])
    return options, fields


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from testbed import metrics
    from testbed.defaults import path_name
    from testbed.errors import ConfigError
    from testbed.experiment import Experiment, pairs, realize, run_controller
    from testbed.metrics import record

    if args.spawn and not args.rrd:
        raise ConfigError("--spawn opens the viewer on the recording: it needs --rrd PATH")
    if args.spawn:
        record.check_spawn()
    if args.rrd is not None:
        record.check_writable(args.rrd)
    options, fields = study_options(args, [args.controller])
    refuse_planning_with_plan(args, parser)
    exp = Experiment.of(options={args.controller: options.get(args.controller, {})}, plant=fields,
                        robot=model_of(args), path=args.path_file, plan=args.plan_file, variant=args.variant,
                        lam=args.lam, N=args.N, planner_options=pairs(planner_constraints(args)),
                        reference=args.reference, duration=args.duration, seed=args.seed,
                        controllers=(args.controller,))
    st = realize(exp)
    log(f"synthesizing {args.controller} ...")
    ctl, run_ = run_controller(st, args.controller, exp.seed, exp.options_of(args.controller), exp.plant_fields,
                               progress=True)
    for w in metrics.run_warnings(run_):
        log(f"testbed: warning: {w}")
    data = {"controller": args.controller, "variant": st.plan.variant, "t_f": st.plan.t_f, "seed": args.seed,
            "plan_file": args.plan_file,
            "reference": args.reference, "path": path_name(st.robot, args.path_file), "plant": fields,
            "options": options.get(args.controller, {}), "tau_limit_u_max": st.robot.u_max}
    data.update(metrics.summary(st.robot, run_))
    if args.rrd:
        data["rrd"] = str(record.record(run_, st.robot.mj_model, args.rrd, spawn=args.spawn))
        log(f"recording written to {data['rrd']} (replay: rerun {data['rrd']})")
    human = "\n".join([
        f"{args.controller} on the {args.variant} plan (t_f = {st.plan.t_f:.3f} s), seed {args.seed}",
        f"RMS theta (rad)   {fmt(data['rms_theta'])}",
        f"RMS x y z (mm)    {fmt([1e3 * v for v in data['rms_xyz']])}",
        f"peak |u|/u_max    {fmt(data['u_peak_ratio'], 3)}",
        f"acc overshoot     {data['acc_overshoot']:.3f} m/s^2, peak jerk {data['peak_jerk']:.0f} m/s^3",
        f"real time         {data['realtime_factor']:.1f}x (simulated s per wall s of the loop)",
        f"recording         {data.get('rrd', '(none: pass --rrd PATH)')}",
    ])
    emit(args, data, human)
