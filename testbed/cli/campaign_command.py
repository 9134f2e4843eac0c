"""``testbed campaign``: a grid of closed-loop runs into ``DIR/runs.parquet`` (resumable; local or Ray)."""

from __future__ import annotations

import argparse

from testbed.cli.common import (
    RUNS_FILE,
    backend,
    check_backend,
    common,
    controllers_arg,
    duration,
    emit,
    jobs,
    log,
    model_of,
    option,
    path_file,
    plan_file,
    positive_int,
    reference,
    study_fields,
    time_budget,
)

RUN_OPTIONS = ("controllers", "seeds", "grid", "reference", "backend", "address", "jobs", "out", "batch", "option",
               "time_budget", "model", "robot", "allow_failures", "path_file", "plan_file", "duration")


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser(
        "campaign", help=f"a grid of closed-loop runs into DIR/{RUNS_FILE} (resumable; local or Ray)",
        description=f"Runs seeds x plant fields (--grid) x controllers x options (-o), one row per run in "
        f"DIR/{RUNS_FILE} (inputs, rms_theta_1..6 in rad, rms_x/y/z in m, peaks, error; the table shows mm). Rows "
        "already there are reused; a folder that holds another model's runs is refused. Prints mean +- std per "
        "controller and setting (every input that varies) and win counts; --summarize DIR prints that for an "
        "existing campaign and writes nothing. A failed run: exit code 1 and one line with the count and the first "
        "error (its error is in the table too), unless --allow-failures.")
    common(sp)
    sp.add_argument("--controllers", type=controllers_arg,
                    help="comma-separated names or module:Class, e.g. pid,atv,pwa (required unless --summarize)")
    sp.add_argument("--seeds", help="plant seeds (0: the identified model error, k >= 1: drawn from its intervals): "
                    "A-B (inclusive), A, or a comma list (required unless --summarize)")
    sp.add_argument("--grid", action="append", metavar="FIELD=V1,V2",
                    help="plant field values in the field's unit (any PlantConfig field: the model error's sizes "
                    "payload_rel, links_rel, friction_rel as fractions, encoder_bits, velocity, delay in ticks, "
                    "rigid, ...; a vector value in brackets, [a, b, ...]) or a study field (the planner's variant, lam "
                    "and N, duration, path, plan: testbed.campaign.STUDY_FIELDS); repeatable (default: the default "
                    "plant and study)")
    reference(sp)
    time_budget(sp)
    backend(sp, "the runs")
    jobs(sp, "worker processes / CPUs")
    sp.add_argument("--out", help=f"campaign folder, created, {RUNS_FILE} inside (required unless --summarize)")
    sp.add_argument("--batch", type=positive_int, default=4,
                    help="runs per task; rows are saved after each batch (default %(default)s)")
    sp.add_argument("--summarize", metavar="DIR",
                    help="print the summary of an existing campaign and exit (default: run the campaign)")
    sp.add_argument("--allow-failures", action="store_true",
                    help="exit 0 when some runs fail (default off: exit 1, naming the count and the first error)")
    option(sp)
    path_file(sp)
    plan_file(sp)
    duration(sp)
    sp.set_defaults(func=run, parser=sp)


def check_study_grid(study_grid: dict[str, list], model: str | None) -> None:
    """Each path and plan file of a ``--grid`` over them loads on the robot, before any run."""
    from testbed.experiment import Experiment, check, realize

    for f in study_grid.get("path", []):
        check(Experiment(robot=model, path=f))
    for f in study_grid.get("plan", []):
        realize(Experiment(robot=model, plan=f))


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from pathlib import Path

    from testbed import campaign
    from testbed.cli.common import refuse_unused
    from testbed.errors import ConfigError, TestbedError

    if args.summarize:
        refuse_unused(args, parser, "with --summarize (it reads an existing campaign)", RUN_OPTIONS)
        rows = campaign.read_rows(Path(args.summarize))
        if not rows:
            raise TestbedError(f"no campaign rows in {args.summarize} ({campaign.RUNS_FILE} missing or empty)")
        summ = campaign.summarize(rows)
        emit(args, summ, campaign.summary_table(summ))
        return 0
    if not args.controllers or not args.seeds or not args.out:
        raise ConfigError("campaign needs --controllers, --seeds and --out (or --summarize DIR)")
    check_backend(args)
    seeds = campaign.parse_seeds(args.seeds)
    grid, study_grid = campaign.parse_grid(args.grid or [])
    from testbed.defaults import robot_of

    robot = robot_of(model_of(args))  # the model file's checks, before any run (compiled once: cached)
    robot.require_arm()
    options = campaign.parse_options(args.option or [], args.controllers, robot.n)
    for name in args.controllers:  # a module:Class imports here, once, before the workers do
        import controllers

        controllers.check_options(name, options.get(name, {}), robot.n)
    study = study_fields(args, model_of(args))  # the path, plan and travel time of every run, checked here
    check_study_grid(study_grid, model_of(args))
    specs = campaign.expand(seeds, args.controllers, grid, options, args.reference, model_of(args), study, study_grid)
    campaign.check_budget(len(specs), args.jobs, "the campaign", args.time_budget)
    campaign.check_out(Path(args.out))
    if args.backend == "ray" and args.address:
        campaign.check_address(args.address)
    res = campaign.run_campaign(specs, args.out, args.backend, args.jobs, args.address, args.batch)
    summ = campaign.summarize(res.rows)
    human = (f"{len(res.rows)} runs ({res.computed} computed, {res.reused} reused, {res.failed} failed, "
             f"{res.retried} re-submitted) on {res.backend} in {res.wall_s:.1f} s; table {res.table}\n"
             + campaign.summary_table(summ))
    emit(args, {**res.json(), "summary": summ}, human)
    if res.failed and not args.allow_failures:
        first = next(r for r in res.rows if r["error"])
        log(f"testbed: error: {res.failed} of {len(res.rows)} runs failed (their errors are in {res.table}); the "
            f"first, {first['controller']} seed {first['seed']}: {first['error']} (--allow-failures: exit 0)")
        return 1
    return 0
