"""``testbed`` command line. Human tables by default, one JSON object with ``--json``.

Bad input prints one line on stderr and exits with code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from testbed.errors import TestbedError

DEFAULT_MODEL = "models/m16ib.xml"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        print(f"testbed: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return obj


def _emit(args: argparse.Namespace, data: dict, human: str) -> None:
    if args.json:
        print(json.dumps(_jsonable(data)))
    else:
        print(human)


def _fmt(v: Any, digits: int = 4) -> str:
    return " ".join(f"{x:.{digits}g}" for x in np.atleast_1d(v))


def _model(args: argparse.Namespace) -> str | None:
    return None if args.model == DEFAULT_MODEL and not Path(args.model).exists() else args.model


# ---- subcommands -----------------------------------------------------------------
def cmd_info(args: argparse.Namespace) -> None:
    from testbed.robot import Robot

    r = Robot.load(_model(args))
    flange = r.rigid.frame_pose(r.home_q, "flange")[0]
    tcp = r.rigid.tcp(r.home_q)
    modes = r.locked_rotor_modes()
    data = {
        "model": str(r.path), "dof": len(r.G), "G": r.G, "u_max": r.u_max, "tau_max": r.tau_max,
        "J_m": r.J_m, "K": r.drive.K, "payload_mass": r.payload_mass, "arm_mass": r.arm_mass,
        "home_q": r.home_q, "flange_home": flange, "tcp_home": tcp, "modes_hz": modes,
        "modes_definition": "links on the joint springs with rotors locked, at home, undamped",
        "gravity_home": r.rigid.g(r.home_q),
    }
    human = "\n".join([
        f"model            {r.path}",
        f"DOF              {len(r.G)} (plus {len(r.G)} rotors in the plant)",
        f"gear ratios G    {_fmt(r.G, 5)}",
        f"u_max (Nm)       {_fmt(r.u_max)}",
        f"tau_max (Nm)     {_fmt(r.tau_max, 5)}",
        f"arm / payload    {r.arm_mass:.2f} kg / {r.payload_mass:.2f} kg",
        f"home q (rad)     {_fmt(r.home_q)}",
        f"flange at home   {_fmt(flange)} m",
        f"TCP at home      {_fmt(tcp)} m",
        f"gravity at home  {_fmt(r.rigid.g(r.home_q))} Nm",
        f"modes (Hz)       {_fmt(modes)}  (rotors locked)",
    ])
    _emit(args, data, human)


def _plan_data(plan: Any, robot: Any) -> dict:
    from planners import full_model_torque

    data = {
        "variant": plan.variant, "t_f": plan.t_f, "solve_s": plan.solve_s, "compile_s": plan.compile_s,
        "n": plan.n, "gap_c_sqrt_b": plan.gap_c_sqrt_b, "feas_residual": plan.feas_residual,
        "torque_ratio": plan.torque_ratio, "status": plan.status, "iterations": plan.iterations,
        "restorations": plan.restorations, "viscous": plan.config.viscous, "sizes": plan.sizes,
        "full_model_torque_ratio": float(np.max(np.abs(full_model_torque(plan, robot)) / robot.tau_max)),
    }
    if hasattr(plan.config, "lam"):
        data["lam"] = plan.config.lam
    return data


def cmd_plan(args: argparse.Namespace) -> None:
    import planners
    from testbed.scenario import _path, _robot, log

    robot = _robot(_model(args))
    path = _path(_model(args), 1200)
    kw: dict[str, Any] = {"n": args.n, "viscous": not args.no_viscous, "coulomb": not args.no_coulomb}
    if args.variant == "jerk":
        kw["lam"] = args.lam
    elif args.lam is not None and args.lam != 0.02:
        raise TestbedError(f"--lam applies to the jerk variant only, not {args.variant!r}")
    log(f"planning {args.variant} on N = {args.n} ...")
    plan = planners.make(args.variant, **kw).plan(path, robot)
    data = _plan_data(plan, robot)
    human = "\n".join([
        f"variant            {plan.variant}" + (f" (lam = {kw['lam']})" if "lam" in kw else ""),
        f"t_f                {plan.t_f:.4f} s",
        f"solve / compile    {plan.solve_s:.3f} s / {plan.compile_s:.3f} s ({plan.iterations} iterations)",
        f"grid N             {plan.n} ({plan.sizes['variables']} variables, {plan.sizes['equalities']} equalities, "
        f"{plan.sizes['inequalities']} inequalities, {plan.sizes['cones']} cones)",
        f"max |c - sqrt(b)|  {plan.gap_c_sqrt_b:.2e} (restorations: {plan.restorations})",
        f"feasibility        {plan.feas_residual:.2e} Nm",
        f"max |tau|/tau_max  {plan.torque_ratio:.6f} (plan's model), "
        f"{data['full_model_torque_ratio']:.4f} (full model)",
    ])
    _emit(args, data, human)


def _lam_arg(value: str) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"lam must be a finite non-negative number, got {value}")
    return v


def _controllers_arg(value: str) -> list[str]:
    import controllers

    names = [v.strip() for v in value.split(",") if v.strip()]
    bad = [n for n in names if n not in controllers.REGISTRY]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller(s) {', '.join(bad) or value!r}; choose from {', '.join(controllers.REGISTRY)}")
    return names


def _run_one(setup: Any, name: str, seed: int, progress: bool = True) -> Any:
    import controllers
    from testbed import sim
    from testbed.scenario import default_plant, log

    log(f"synthesizing {name} ...")
    ctl = controllers.make(name, setup.robot, setup.reference)
    return ctl, sim.run(default_plant(setup.robot, seed), ctl, setup.reference, progress=progress)


def cmd_simulate(args: argparse.Namespace) -> None:
    from testbed import metrics, record
    from testbed.scenario import log, setup

    if args.rrd:
        record.check_writable(args.rrd)
    st = setup(_model(args), args.variant, args.lam, args.n)
    ctl, run = _run_one(st, args.controller, args.seed)
    data = {"controller": args.controller, "variant": args.variant, "t_f": st.plan.t_f, "seed": args.seed,
            "tau_limit_u_max": st.robot.u_max}
    data.update(metrics.summary(st.robot, run))
    if args.rrd:
        data["rrd"] = str(record.record(run, st.robot.mj_model, args.rrd, spawn=args.spawn))
        log(f"recording written to {data['rrd']} (replay: rerun {data['rrd']})")
    human = "\n".join([
        f"{args.controller} on the {args.variant} plan (t_f = {st.plan.t_f:.3f} s), seed {args.seed}",
        f"RMS theta (rad)   {_fmt(data['rms_theta'])}",
        f"RMS x y z (mm)    {_fmt(1e3 * np.array(data['rms_xyz']))}",
        f"peak |u|/u_max    {_fmt(data['u_peak_ratio'], 3)}",
        f"acc overshoot     {data['acc_overshoot']:.3f} m/s^2, peak jerk {data['peak_jerk']:.0f} m/s^3",
        f"recording         {data.get('rrd', '(none: pass --rrd PATH)')}",
    ])
    _emit(args, data, human)


def cmd_compare(args: argparse.Namespace) -> None:
    from testbed import compare

    if args.seeds is not None:
        data, human = compare.robustness(_model(args), args.seeds, args.jobs, args.controllers)
    else:
        data, human = compare.compare(_model(args), args.seed, args.rrd, args.controllers, args.spawn)
    _emit(args, data, human)


def cmd_sweep(args: argparse.Namespace) -> None:
    from testbed import sweep

    data, human = sweep.sweep_lambda(_model(args), args.n, args.png)
    _emit(args, data, human)


def cmd_export_urdf(args: argparse.Namespace) -> None:
    from testbed.robot import Robot

    r = Robot.load(_model(args))
    out = Path(args.out)
    if not out.parent.is_dir():
        raise TestbedError(f"cannot write {out}: directory {out.parent} does not exist")
    tmp = out.with_suffix(out.suffix + ".part")
    try:
        tmp.write_text(r.urdf)
        tmp.replace(out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise TestbedError(f"cannot write {out}: {exc.strerror}") from None
    _emit(args, {"urdf": str(out)}, f"URDF written to {out}")


def cmd_identify(args: argparse.Namespace) -> None:
    from testbed import identify
    from testbed.robot import DEFAULT_MODEL as MODEL_FILE
    from testbed.robot import Robot
    from testbed.scenario import log

    path = Path(args.model) if _model(args) is not None else MODEL_FILE
    readme = path.parent / "README.md"
    identify.check_targets()
    identify.check_estimates(path, Robot.load(path).n)
    if args.write:
        identify.check_writable(path)
        if readme.exists():
            identify.check_writable(readme)
    result = identify.identify(path, progress=log, jobs=args.jobs)
    if args.write:
        identify.replace_atomically(path, result["xml"])
        identify.replace_atomically(readme, identify.update_readme(readme, identify.provenance_table(result)))
        log(f"identified values written to {path}; provenance table in {readme}")
        result["written"] = str(path)
    data = {k: v for k, v in result.items() if k != "xml"}
    _emit(args, data, identify.human(result))


def _positive_int(value: str) -> int:
    try:
        v = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``testbed``."""
    p = _Parser(prog="testbed", description="FANUC M-16iB time-optimal planning and tracking testbed")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser)

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--model", default=DEFAULT_MODEL, help="MJCF plant (default %(default)s)")
        sp.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    sp = sub.add_parser("info", help="model facts")
    common(sp)
    sp.set_defaults(func=cmd_info)

    sp = sub.add_parser("plan", help="plan the default path")
    common(sp)
    sp.add_argument("--variant", choices=["time-optimal", "accel", "jerk"], default="jerk")
    sp.add_argument("--lam", type=_lam_arg, default=0.02, help="jerk weight (jerk variant)")
    sp.add_argument("--n", type=int, default=1200, help="grid size N")
    sp.add_argument("--no-viscous", action="store_true", help="drop viscous friction (Verscheure et al.)")
    sp.add_argument("--no-coulomb", action="store_true", help="drop Coulomb friction")
    sp.set_defaults(func=cmd_plan)

    sp = sub.add_parser("simulate", help="one closed-loop run on the default plant")
    common(sp)
    sp.add_argument("--controller", choices=["pid", "atv", "pwa"], default="pid")
    sp.add_argument("--variant", choices=["time-optimal", "accel", "jerk"], default="jerk")
    sp.add_argument("--lam", type=_lam_arg, default=0.02)
    sp.add_argument("--n", type=int, default=1200)
    sp.add_argument("--seed", type=int, default=0, help="plant mismatch seed")
    sp.add_argument("--rrd", help="write a rerun recording here")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording")
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("compare", help="the main job: PID vs ATV vs PWA (thesis Table 5.1)")
    common(sp)
    sp.add_argument("--seed", type=int, default=0, help="plant mismatch seed")
    sp.add_argument("--rrd", default="compare.rrd", help="recording of the three runs (default %(default)s)")
    sp.add_argument("--controllers", type=_controllers_arg, default=["pid", "atv", "pwa"],
                    help="comma-separated subset of pid,atv,pwa")
    sp.add_argument("--seeds", type=_positive_int, help="robustness study over this many perturbed plants")
    sp.add_argument("--jobs", type=_positive_int, default=2, help="processes for --seeds (default 2)")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording")
    sp.set_defaults(func=cmd_compare)

    sp = sub.add_parser("sweep", help="parameter sweeps")
    sw = sp.add_subparsers(dest="what", required=True, parser_class=_Parser)
    sl = sw.add_parser("lambda", help="t_f against lambda (thesis Table 3.1 / Fig. 3.5)")
    common(sl)
    sl.add_argument("--n", type=int, default=1200)
    sl.add_argument("--png", default="sweep_lambda.png", help="plot file (default %(default)s)")
    sl.set_defaults(func=cmd_sweep)

    sp = sub.add_parser(
        "identify", help="fit the model's estimates to the thesis's gains and PID row",
        description="Stage 1 fits the rigid model (link inertials, rotor inertias, friction) to the ATV gains "
        "K1(0), K2(0) printed in Sec. 4.3.2 (eta 5 and 25); stage 2 fits the plant-only parameters (joint "
        "stiffness, spring damping, mismatch widths) to the PID row of Table 4.1. The PWA gains of Sec. 5.5.3 "
        "and the ATV/PWA rows are validation, reported and never fitted. Prints per-target errors, moved "
        "parameters and identifiability; --write replaces the model file atomically and regenerates the "
        "provenance table in the model folder's README.md. Takes a few minutes on 2 cores.")
    common(sp)
    sp.add_argument("--write", action="store_true", help="write the identified values into the model file")
    sp.add_argument("--jobs", type=_positive_int, default=2, help="processes for the PID stage (default 2)")
    sp.set_defaults(func=cmd_identify)

    sp = sub.add_parser("export-urdf", help="write the link-side URDF (rigid twin)")
    common(sp)
    sp.add_argument("--out", default="m16ib.urdf")
    sp.set_defaults(func=cmd_export_urdf)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``testbed`` console script."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except TestbedError as exc:
        print(f"testbed: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("testbed: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
