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
from testbed.util import jsonable

DEFAULT_MODEL = "models/m16ib.xml"
# the main job: the thesis's three controllers, ATV and PWA also as the thesis's literal variants
DEFAULT_COMPARE = ("pid", "atv", "pwa", "atv-thesis", "pwa-thesis")


def _planners() -> list[str]:
    import planners

    return list(planners.REGISTRY)


def _registry() -> list[str]:
    import controllers

    return list(controllers.REGISTRY)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2
        print(f"testbed: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _emit(args: argparse.Namespace, data: dict, human: str) -> None:
    if args.json:
        print(json.dumps(jsonable(data)))
    else:
        print(human)


def _fmt(v: Any, digits: int = 4) -> str:
    return " ".join(f"{x:.{digits}g}" for x in np.atleast_1d(v))


def _model(args: argparse.Namespace) -> str | None:
    return None if args.model == DEFAULT_MODEL and not Path(args.model).exists() else args.model


# ---- subcommands -----------------------------------------------------------------
def cmd_info(args: argparse.Namespace) -> None:
    from testbed.model.robot import Robot

    r = Robot.load(_model(args))
    r.require_arm()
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
        "method": plan.config.method, "repairs": plan.repairs, "reading": plan.reading,
        "full_model_torque_ratio": float(np.max(np.abs(full_model_torque(plan, robot)) / robot.tau_max)),
    }
    if hasattr(plan.config, "lam"):
        data["lam"] = plan.config.lam
    return data


def cmd_plan(args: argparse.Namespace) -> None:
    import planners
    from testbed.studies.study import DEFAULT_LAM, log, path_of, robot_of

    planners.make(args.variant, n=args.n)  # config errors (grid size, memory) before any work
    robot = robot_of(_model(args))
    path = path_of(_model(args))
    kw: dict[str, Any] = {"n": args.n, "viscous": not args.no_viscous, "coulomb": not args.no_coulomb,
                          "speed_limits": args.speed_limits}
    if args.variant == "jerk":
        kw["lam"] = args.lam
    elif args.lam is not None and args.lam != DEFAULT_LAM:
        raise TestbedError(f"--lam applies to the jerk variant only, not {args.variant!r}")
    log(f"planning {args.variant} on N = {args.n} ...")
    plan = planners.make(args.variant, **kw).plan(path, robot)
    data = _plan_data(plan, robot)
    data["speed_ratio"] = planners.speed_ratio(plan, robot)
    data["speed_limits"] = args.speed_limits
    if np.max(data["speed_ratio"]) > 1 + 1e-6:
        j = int(np.argmax(data["speed_ratio"]))
        log(f"warning: the plan exceeds joint {j + 1}'s rated speed by {100 * (data['speed_ratio'][j] - 1):.1f} % "
            "(pass --speed-limits to enforce the rated speeds)")
    human = "\n".join([
        f"variant            {plan.variant}" + (f" (lam = {kw['lam']})" if "lam" in kw else ""),
        f"t_f                {plan.t_f:.4f} s",
        f"method             {plan.config.method} (status {plan.status}; {plan.repairs} servo-rate repairs)",
        f"solve / compile    {plan.solve_s:.3f} s / {plan.compile_s:.3f} s ({plan.iterations} iterations)",
        f"grid N             {plan.n} (" + ", ".join(f"{v} {k}" for k, v in (plan.sizes or {}).items()) + ")",
        f"max |c - sqrt(b)|  {plan.gap_c_sqrt_b:.2e} (restorations: {plan.restorations})",
        f"feasibility        {plan.feas_residual:.2e} Nm",
        f"max |tau|/tau_max  {plan.torque_ratio:.6f} (plan's model), "
        f"{data['full_model_torque_ratio']:.4f} (full model)",
        f"max |dq|/max_speed {_fmt(data['speed_ratio'], 4)} (1 kHz samples"
        + (", rated speeds enforced)" if args.speed_limits else "; --speed-limits enforces them)"),
    ])
    _emit(args, data, human)


def _lam_arg(value: str) -> float:
    try:
        v = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"lam must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0:
        raise argparse.ArgumentTypeError(f"lam must be a finite non-negative number, got {value}")
    return v


def _controllers_arg(value: str) -> list[str]:
    import controllers

    names = [v.strip() for v in value.split(",") if v.strip()]
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"controller listed twice in {value!r}")
    bad = [n for n in names if n not in controllers.REGISTRY]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller(s) {', '.join(bad) or value!r}; choose from {', '.join(controllers.REGISTRY)}")
    return names


def _run_one(setup: Any, name: str, seed: int, progress: bool = True, options: dict | None = None) -> Any:
    import controllers
    from testbed import sim
    from testbed.studies.study import default_plant, log

    log(f"synthesizing {name} ...")
    ctl = controllers.make(name, setup.robot, setup.reference, **(options or {}).get(name, {}))
    return ctl, sim.run(default_plant(setup.robot, seed), ctl, setup.reference, progress=progress)


def cmd_simulate(args: argparse.Namespace) -> None:
    from testbed import metrics
    from testbed.metrics import record
    from testbed.studies.study import log, setup

    if args.rrd is not None:
        record.check_writable(args.rrd)
    options = _options(args, [args.controller])
    st = setup(_model(args), args.variant, args.lam, args.n, reference=args.reference)
    ctl, run = _run_one(st, args.controller, args.seed, options=options)
    data = {"controller": args.controller, "variant": args.variant, "t_f": st.plan.t_f, "seed": args.seed,
            "reference": args.reference, "options": options.get(args.controller, {}),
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


def _options(args: argparse.Namespace, names: list[str]) -> dict[str, dict[str, Any]]:
    from testbed.studies.campaign import parse_options

    return parse_options(args.option or [], names)


def cmd_compare(args: argparse.Namespace) -> None:
    from testbed.studies import compare
    from testbed.studies.study import DEFAULT_SEED

    options = _options(args, args.controllers)
    if args.rrd == "":
        raise TestbedError("--rrd: empty path")
    if args.seeds is not None:
        if args.seed is not None or args.rrd is not None:
            raise TestbedError("--seeds runs seeds 1..N without a recording; drop --seed and --rrd")
        from testbed.studies.campaign import check_out

        check_out(Path(args.out))
        data, human = compare.robustness(_model(args), args.seeds, args.jobs, args.controllers, args.out,
                                         args.backend, args.address, options, args.reference)
    else:
        data, human = compare.compare(_model(args), DEFAULT_SEED if args.seed is None else args.seed,
                                      args.rrd or "compare.rrd", args.controllers, args.spawn, options,
                                      args.reference)
    _emit(args, data, human)


def cmd_budget(args: argparse.Namespace) -> None:
    from testbed import artifacts
    from testbed.studies import budget
    from testbed.studies.campaign import check_out

    options = _options(args, args.controllers)
    if args.png:
        artifacts.check_writable(args.png, "--png", (".png",))
    check_out(Path(args.out))
    data = budget.budget(args.controllers, args.out, args.seed, options, args.reference, _model(args), args.jobs)
    human = budget.table(data)
    if args.png:
        data["png"] = str(budget.plot(data, args.png))
        human += f"\nplot: {data['png']}"
    _emit(args, data, human)


def cmd_campaign(args: argparse.Namespace) -> None:
    from testbed.studies import campaign

    if args.summarize:
        rows = campaign.read_rows(Path(args.summarize))
        if not rows:
            raise TestbedError(f"no campaign rows in {args.summarize} ({campaign.RUNS_FILE} missing or empty)")
        summ = campaign.summarize(rows)
        _emit(args, summ, campaign.summary_table(summ))
        return
    if not args.controllers or not args.seeds or not args.out:
        raise TestbedError("campaign needs --controllers, --seeds and --out (or --summarize DIR)")
    seeds = campaign.parse_seeds(args.seeds)
    grid = campaign.parse_grid(args.grid or [])
    options = _options(args, args.controllers)
    specs = campaign.expand(seeds, args.controllers, grid, options, args.reference, _model(args))
    campaign.check_out(Path(args.out))
    if args.backend == "ray" and args.address:
        campaign.check_address(args.address)
    res = campaign.run_campaign(specs, args.out, args.backend, args.jobs, args.address, args.batch)
    summ = campaign.summarize(res.rows)
    human = (f"{len(res.rows)} runs ({res.computed} computed, {res.reused} reused, {res.failed} failed, "
             f"{res.retried} re-submitted) on {res.backend} in {res.wall_s:.1f} s; table {res.table}\n"
             + campaign.summary_table(summ))
    _emit(args, res.json(), human)


def cmd_sweep(args: argparse.Namespace) -> None:
    from testbed.studies import sweep

    data, human = sweep.sweep_lambda(_model(args), args.n, args.png)
    _emit(args, data, human)


def cmd_export_urdf(args: argparse.Namespace) -> None:
    from testbed.model.robot import Robot

    r = Robot.load(_model(args))
    from testbed import artifacts

    artifacts.check_writable(args.out, "--out")
    out = artifacts.write_text(args.out, r.urdf)
    _emit(args, {"urdf": str(out)}, f"URDF written to {out}")


def cmd_identify(args: argparse.Namespace) -> None:
    from testbed.model.robot import DEFAULT_MODEL as MODEL_FILE
    from testbed.model.robot import Robot
    from testbed.studies import identify
    from testbed.studies.study import log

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


def _seed_arg(value: str) -> int:
    try:
        v = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {value!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"seed must be non-negative, got {v}")
    return v


def _positive_int(value: str) -> int:
    try:
        v = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``testbed``: every option's help gives its default and unit."""
    from testbed.studies.campaign import RUNS_FILE
    from testbed.studies.study import DEFAULT_LAM, DEFAULT_N, DEFAULT_SEED, DEFAULT_VARIANT

    p = _Parser(prog="testbed", description="FANUC M-16iB time-optimal planning and tracking testbed. Every "
                "subcommand prints a human table, or with --json exactly one JSON object on stdout; progress "
                "goes to stderr; bad input: one line on stderr and exit code 2. 'testbed CMD --help' says what "
                "CMD prints and writes.")
    sub = p.add_subparsers(dest="cmd", required=True, parser_class=_Parser, metavar="CMD")

    def reference(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--reference", choices=["rigid", "flexible"], default="rigid",
                        help="motor-side reference: rigid theta = G q, or flexible (theta = G (q + delta), the "
                        "planned spring deflection delta, rad); default %(default)s")

    def option(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("-o", dest="option", action="append", metavar="CTL.FIELD=VALUE",
                        help="controller config field in the field's own unit, e.g. -o pwa.gamma=8 (repeatable; "
                        "default: none, the thesis's values)")

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--model", default=DEFAULT_MODEL, help="MJCF plant file (default %(default)s)")
        sp.add_argument("--json", action="store_true", help="print one JSON object on stdout (default off: a table)")

    def grid(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--n", type=int, default=DEFAULT_N,
                        help=f"planner grid size N, points (default {DEFAULT_N}): the points on s in [0, 1] where "
                        "the dynamics are enforced. Time and memory grow about linearly to N = 1200 and faster "
                        "above (README, benchmarks)")

    def planning(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("--variant", choices=list(_planners()), default=DEFAULT_VARIANT,
                        help="planner variant (default %(default)s)")
        sp.add_argument("--lam", type=_lam_arg, default=DEFAULT_LAM,
                        help="jerk weight lambda, s: the time the objective trades for one unit of total jerk, "
                        "the sum of |change of ddq / qdd_max| between grid points, eq. (3.13) (jerk variant only; "
                        "default %(default)s)")
        grid(sp)

    def seed(sp: argparse.ArgumentParser, what: str = "plant mismatch seed", unset: bool = False) -> None:
        # unset: None by default, so that compare can refuse --seed together with --seeds
        sp.add_argument("--seed", type=_seed_arg, default=None if unset else DEFAULT_SEED,
                        help=f"{what}, an integer >= 0 (default {DEFAULT_SEED})")

    def jobs(sp: argparse.ArgumentParser, what: str) -> None:
        sp.add_argument("--jobs", type=_positive_int, default=2, help=f"{what} (default %(default)s)")

    sp = sub.add_parser("info", help="model facts",
                        description="Prints the model's facts: DOF, gear ratios, torque and speed limits, masses, "
                        "home TCP, the rigid twin's natural modes. Writes nothing.")
    common(sp)
    sp.set_defaults(func=cmd_info)

    sp = sub.add_parser(
        "plan", help="plan the default path",
        description="Solves the convex TOPP problem on the default path and prints t_f, solve time, problem "
        "sizes, the c-vs-sqrt(b) gap, the dynamic-feasibility residual and the peak speed over the rated speeds. "
        "Writes nothing.")
    common(sp)
    planning(sp)
    sp.add_argument("--speed-limits", action="store_true",
                    help="enforce the model's rated joint speeds, rad/s (default off)")
    sp.add_argument("--no-viscous", action="store_true",
                    help="drop viscous friction from the plan, as Verscheure et al. do (default on)")
    sp.add_argument("--no-coulomb", action="store_true", help="drop Coulomb friction from the plan (default on)")
    sp.set_defaults(func=cmd_plan)

    sp = sub.add_parser("simulate", help="one closed-loop run on the default plant",
                        description="Plans the default path, runs one controller on the default plant (flexible "
                        "joints, seeded mismatch) at 1 kHz and prints the RMS tracking error per joint (motor "
                        "side, rad) and of the TCP (mm), peak torques and the payload accelerometer. Writes a rerun "
                        "recording only with --rrd.")
    common(sp)
    sp.add_argument("--controller", choices=list(_registry()), default="pid", help="controller (default %(default)s)")
    planning(sp)
    seed(sp)
    sp.add_argument("--rrd", help="write a rerun recording (.rrd) here (default: none)")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording (default off)")
    reference(sp)
    option(sp)
    sp.set_defaults(func=cmd_simulate)

    sp = sub.add_parser("compare", help="the main job: PID vs ATV vs PWA (thesis Table 5.1)",
                        description="Runs each controller on the default plan and plant and prints the RMS table "
                        "per joint (rad, motor side) and TCP axis (mm) with the ratios to PID, next to the thesis's "
                        "rows; writes one rerun recording of all runs (--rrd). With --seeds N: a robustness "
                        f"campaign over plants 1..N into --out/{RUNS_FILE}, mean +- std and win counts, no "
                        "recording.")
    common(sp)
    seed(sp, unset=True)
    sp.add_argument("--rrd", help="recording of the runs (default compare.rrd)")
    sp.add_argument("--controllers", type=_controllers_arg, default=list(DEFAULT_COMPARE),
                    help=f"comma-separated, from {', '.join(_registry())} (default {','.join(DEFAULT_COMPARE)})")
    sp.add_argument("--seeds", type=_positive_int,
                    help="robustness study over plants 1..N: a campaign into --out (default: none, one plant)")
    sp.add_argument("--out", default="out/compare-seeds", help="campaign folder for --seeds (default %(default)s)")
    sp.add_argument("--backend", choices=["local", "ray"], default="local",
                    help="engine for --seeds: a local process pool or Ray tasks (default %(default)s)")
    sp.add_argument("--address", help="Ray cluster address HOST:PORT for --backend ray (default: a local cluster)")
    jobs(sp, "processes for --seeds")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording (default off)")
    reference(sp)
    option(sp)
    sp.set_defaults(func=cmd_compare)

    sp = sub.add_parser(
        "budget", help="error budget: each controller from its own model to the default plant",
        description="Runs each controller on the plant ladder exact -> +stiction -> +encoders -> +flexibility "
        "-> +mismatch (the default plant) through the campaign engine; prints the RMS per axis per step (rad, "
        f"mm) and writes the runs into --out/{RUNS_FILE}; with --png, also stacked bars of what each effect adds.")
    common(sp)
    sp.add_argument("--controllers", type=_controllers_arg, default=["pid", "atv", "pwa"],
                    help="comma-separated (default pid,atv,pwa)")
    seed(sp, "mismatch seed of the last step")
    reference(sp)
    sp.add_argument("--png", help="stacked-bar plot of the budget, a .png file (default: none)")
    sp.add_argument("--out", default="out/budget", help="campaign folder (default %(default)s)")
    jobs(sp, "worker processes")
    option(sp)
    sp.set_defaults(func=cmd_budget)

    sp = sub.add_parser(
        "campaign", help=f"a grid of closed-loop runs into DIR/{RUNS_FILE} (resumable; local or Ray)",
        description=f"Runs seeds x plant fields (--grid) x controllers x options (-o), one row per run in "
        f"DIR/{RUNS_FILE} (inputs, rms_theta_1..6 in rad, rms_x/y/z in mm, peaks, error). Rows already there "
        "are reused. Prints mean +- std per controller and win counts; --summarize DIR prints that for an "
        "existing campaign and writes nothing.")
    common(sp)
    sp.add_argument("--controllers", type=_controllers_arg,
                    help="comma-separated, e.g. pid,atv,pwa (required unless --summarize)")
    sp.add_argument("--seeds", help="mismatch seeds: A-B (inclusive), A, or a comma list (required unless --summarize)")
    sp.add_argument("--grid", action="append", metavar="FIELD=V1,V2",
                    help="plant field values in the field's unit (any PlantConfig field: mass_rel, friction_rel, "
                    "stiffness_rel as fractions, encoder_bits, delay in s, rigid, ...); repeatable (default: "
                    "the default plant)")
    reference(sp)
    sp.add_argument("--backend", choices=["local", "ray"], default="local",
                    help="local process pool or Ray tasks (default %(default)s)")
    sp.add_argument("--address", help="Ray cluster (HOST:PORT or auto); default: a local cluster of --jobs CPUs")
    jobs(sp, "worker processes / CPUs")
    sp.add_argument("--out", help=f"campaign folder, created, {RUNS_FILE} inside (required unless --summarize)")
    sp.add_argument("--batch", type=_positive_int, default=4,
                    help="runs per task; rows are saved after each batch (default %(default)s)")
    sp.add_argument("--summarize", metavar="DIR",
                    help="print the summary of an existing campaign and exit (default: run the campaign)")
    option(sp)
    sp.set_defaults(func=cmd_campaign)

    sp = sub.add_parser("sweep", help="parameter sweeps", description="Parameter sweeps; 'testbed sweep lambda "
                        "--help' for the one there is.")
    sw = sp.add_subparsers(dest="what", required=True, parser_class=_Parser, metavar="WHAT")
    sl = sw.add_parser("lambda", help="t_f against lambda (thesis Table 3.1 / Fig. 3.5)",
                       description="Plans the jerk variant at the thesis's lambda values and prints t_f (s) next "
                       "to Table 3.1; writes the plot of Fig. 3.5 to --png.")
    common(sl)
    grid(sl)
    sl.add_argument("--png", default="sweep_lambda.png", help="plot file, .png (default %(default)s)")
    sl.set_defaults(func=cmd_sweep)

    sp = sub.add_parser(
        "identify", help="fit the model's estimates to the thesis's gains and PID row",
        description="Stage 1 fits the rigid model (link inertials, rotor inertias, friction) to the ATV gains "
        "K1(0), K2(0) printed in Sec. 4.3.2 (eta 5 and 25); stage 2 fits the plant-only parameters (joint "
        "stiffness, spring damping, mismatch widths) to the PID row of Table 4.1. The PWA gains of Sec. 5.5.3 "
        "and the ATV/PWA rows are validation, reported and never fitted. Prints per-target errors, moved "
        "parameters and identifiability; writes nothing unless --write, which replaces the model file atomically "
        "and regenerates the provenance table in the model folder's README.md. Takes a few minutes on 2 cores.")
    common(sp)
    sp.add_argument("--write", action="store_true",
                    help="write the identified values into the model file (default off: report only)")
    jobs(sp, "processes for the PID stage")
    sp.set_defaults(func=cmd_identify)

    sp = sub.add_parser("export-urdf", help="write the link-side URDF (rigid twin)",
                        description="Writes the link-side URDF the rigid twin is built from (lengths m, masses kg, "
                        "inertias kg m^2, rotor inertia reflected) to --out and prints its path.")
    common(sp)
    sp.add_argument("--out", default="m16ib.urdf", help="URDF file to write (default %(default)s)")
    sp.set_defaults(func=cmd_export_urdf)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``testbed`` console script."""
    parser = build_parser()
    if not (sys.argv[1:] if argv is None else argv):
        parser.print_help(sys.stderr)
        return 2
    args = parser.parse_args(argv)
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
