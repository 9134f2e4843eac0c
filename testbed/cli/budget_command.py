"""``testbed budget``: the error-budget ladder from each controller's own model to the default plant."""

from __future__ import annotations

import argparse

from testbed.cli.common import RUNS_FILE, common, controllers_arg, emit, jobs, model_of, option, reference, seed

# the ladder's steps in words (testbed.studies.budget.STEPS holds them with their plants; a test holds the two
# equal, so that the help loads no study)
LADDER = "exact -> +delay -> +stiction -> +encoders -> +flexibility -> +model error"


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser(
        "budget", help="error budget: each controller from its own model to the default plant",
        description=f"Runs each controller on the plant ladder {LADDER} (the default plant) through the campaign "
        "engine, with a progress bar; prints the RMS per axis "
        f"per step (rad, mm) and writes the runs into --out/{RUNS_FILE}; with --png, also stacked bars of what each "
        "effect adds.")
    common(sp)
    sp.add_argument("--controllers", type=controllers_arg, default=["pid", "atv", "pwa"],
                    help="comma-separated names or module:Class (default pid,atv,pwa)")
    seed(sp, "plant seed of the last step (0: the identified model error)")
    reference(sp)
    sp.add_argument("--png", help="stacked-bar plot of the budget, a .png file (default: none)")
    sp.add_argument("--out", default="out/budget", help="campaign folder (default %(default)s)")
    jobs(sp, "worker processes")
    option(sp)
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from pathlib import Path

    from testbed import artifacts, campaign
    from testbed.cli.simulate_command import study_options
    from testbed.studies import budget

    args.plant_field = None
    options, _ = study_options(args, args.controllers)
    if args.png:
        artifacts.check_writable(args.png, "--png", (".png",))
    campaign.check_out(Path(args.out))
    data = budget.budget(args.controllers, args.out, args.seed, options, args.reference, model_of(args), args.jobs)
    if args.png:
        data["png"] = str(budget.plot(data, args.png))
    emit(args, data, budget.render(data))
