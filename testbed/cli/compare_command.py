"""``testbed compare``: the main job, PID vs ATV vs PWA on one plant (thesis Table 5.1), or over plants."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from testbed.experiment import Experiment

from testbed.cli.common import (
    CACHE_DIR,
    DEFAULT_CONTROLLERS,
    RUNS_FILE,
    backend,
    check_backend,
    common,
    controllers_arg,
    duration,
    emit,
    jobs,
    model_of,
    option,
    path_file,
    plan_file,
    plant,
    positive_int,
    reference,
    refuse_planning_with_plan,
    refuse_unused,
    seed,
    study_fields,
    time_budget,
)


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("compare", help="the main job: PID vs ATV vs PWA (thesis Table 5.1)",
                        description="Runs each controller on the default plan and plant and prints the RMS table "
                        "per joint (rad at the joint) and TCP axis (mm) with the ratios to PID, next to the thesis's "
                        "rows, and the gain-comparability table; writes one rerun recording of all runs (--rrd, "
                        "default compare.rrd in the user cache folder, $XDG_CACHE_HOME/testbed or "
                        "~/.cache/testbed). With --seeds A-B: a robustness campaign over those plants into "
                        f"--out/{RUNS_FILE}, mean +- std and win counts, no recording.")
    common(sp)
    seed(sp, unset=True)
    sp.add_argument("--rrd", help="recording of the runs (default compare.rrd in the user cache folder, "
                    "$XDG_CACHE_HOME/testbed or ~/.cache/testbed; its cache beside it)")
    sp.add_argument("--controllers", type=controllers_arg, default=list(DEFAULT_CONTROLLERS),
                    help=f"comma-separated names or module:Class (default {','.join(DEFAULT_CONTROLLERS)})")
    sp.add_argument("--seeds", help="robustness study over the plants of these seeds (model error and stiffness "
                    "drawn per seed): A-B (inclusive), A, or a comma list, as campaign --seeds; a campaign into --out "
                    "(default: none, one plant)")
    sp.add_argument("--ensemble", type=positive_int, metavar="N",
                    help="the comparison with its uncertainty: N members drawn from the identified uncertainty "
                    "(robots from stage 1, model error, joint stiffness, damping ratio), every controller on each; "
                    "prints each controller's ratio to PID per axis with a 90 %% interval next to the thesis's and a "
                    "verdict per axis, a campaign into --out (default: none)")
    sp.add_argument("--out", help="campaign folder for --seeds / --ensemble (default compare-seeds, "
                    "compare-ensemble in the user cache folder)")
    sp.add_argument("--allow-failures", action="store_true",
                    help="--ensemble: summarize the members that finished when some runs fail (default off: a failed "
                    "run exits non-zero, naming the count and the first error)")
    backend(sp, "--seeds / --ensemble")
    jobs(sp, "processes: the controllers run in parallel, or the --seeds campaign's workers")
    sp.add_argument("--spawn", action="store_true", help="open the rerun viewer on the recording (default off)")
    sp.add_argument("--cache", metavar="DIR",
                    help="folder of plans and syntheses by content hash: a rerun with the same inputs (robot, path, "
                    "plan, controller options, code) reuses them and says so; a corrupt entry is recomputed "
                    f"(default: {CACHE_DIR} beside the recording)")
    sp.add_argument("--no-cache", action="store_true",
                    help="plan and synthesize afresh, store nothing (default off: the cache is used)")
    reference(sp)
    duration(sp)
    time_budget(sp)
    option(sp)
    plant(sp)
    path_file(sp)
    plan_file(sp)
    sp.add_argument("--experiment", metavar="FILE",
                    help="run the experiment of a JSON file (testbed.experiment.Experiment's fields: robot, path, "
                    "plan, variant, lam, N, reference, duration, plant, seed, controllers, options; files relative "
                    "to it) instead of these flags (default: the flags' experiment)")
    sp.set_defaults(func=run, parser=sp)


# the flags an experiment file replaces (refused beside --experiment)
EXPERIMENT_FLAGS = ("robot", "model", "seed", "controllers", "option", "plant_field", "path_file", "plan_file",
                    "reference", "duration", "seeds", "ensemble", "out", "backend", "address", "time_budget",
                    "allow_failures")


def experiment_of(args: argparse.Namespace, options: dict, fields: dict) -> Experiment:
    """The single-plant comparison's experiment of the command line (its robot, path or plan, reference, travel
    time, plant fields and seed, controllers and their options)."""
    from testbed.defaults import DEFAULT_SEED
    from testbed.experiment import Experiment

    return Experiment.of(options={c: options.get(c, {}) for c in args.controllers}, plant=fields,
                         robot=model_of(args), path=args.path_file, plan=args.plan_file, reference=args.reference,
                         duration=args.duration, seed=DEFAULT_SEED if args.seed is None else args.seed,
                         controllers=tuple(args.controllers))


def single_plant(args: argparse.Namespace) -> tuple[str]:
    """The single-plant comparison's recording (``--rrd``, else compare.rrd in the user cache folder), checked."""
    from testbed.cache import user_cache_dir
    from testbed.metrics.record_checks import check_spawn

    if args.spawn:
        check_spawn()
    if args.rrd is None:
        user_cache_dir().mkdir(parents=True, exist_ok=True)
    return (args.rrd or str(user_cache_dir() / "compare.rrd"),)


def cache_of(args: argparse.Namespace) -> str | None:
    """The cache folder of the plans and syntheses (``--cache``, else beside the recording; ``--no-cache``:
    none)."""
    from pathlib import Path

    from testbed.cache import user_cache_dir
    from testbed.errors import ConfigError

    if args.cache is not None and args.no_cache:
        raise ConfigError("--cache DIR and --no-cache contradict each other: give one")
    if args.cache is not None:
        c = Path(args.cache)
        if c.exists() and not c.is_dir():
            raise ConfigError(f"--cache {c} exists and is not a directory")
    if args.no_cache:
        return None
    return args.cache or str((Path(args.rrd).parent if args.rrd else user_cache_dir()) / CACHE_DIR)


def run_experiment_file(args: argparse.Namespace, file: str) -> None:
    """The comparison of the experiment file ``file`` (:meth:`testbed.experiment.Experiment.load`), its robot
    folder checked before any work; the recording and the cache as ``args`` say (``--rrd``, ``--cache``,
    ``--no-cache``, ``--spawn``, ``--jobs``; ``testbed run FILE.json`` passes none: the user cache folder, 2
    processes)."""
    from testbed.cli.common import checked, emit
    from testbed.experiment import Experiment
    from testbed.studies import compare

    exp = Experiment.load(file)
    checked(exp.robot)
    data, human = compare.compare(exp, *single_plant(args), args.spawn, args.jobs, cache_of(args))
    emit(args, data, human)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from pathlib import Path

    from testbed.cache import user_cache_dir
    from testbed.cli.simulate_command import study_options
    from testbed.errors import ConfigError
    from testbed.studies import compare

    check_backend(args)
    if args.experiment is not None:
        refuse_unused(args, parser, "with --experiment (the file holds the experiment)", EXPERIMENT_FLAGS)
        run_experiment_file(args, args.experiment)
        return
    from testbed.progress import phase

    with phase("robot: load and compile, the options' checks"):
        options, fields = study_options(args, args.controllers)
    if (args.seeds is not None or args.ensemble is not None) and (args.cache is not None or args.no_cache):
        raise ConfigError("--cache / --no-cache belong to the single-plant comparison: --seeds and --ensemble reuse "
                          "their campaign's finished runs in --out")
    cache = None if args.seeds is not None or args.ensemble is not None else cache_of(args)  # checked before work

    if args.ensemble is not None:
        from testbed import campaign
        from testbed.studies import ensemble

        if args.seeds is not None or args.seed is not None or args.rrd is not None or args.spawn:
            raise ConfigError("--ensemble runs a campaign over drawn plants: drop --seeds, --seed, --rrd and --spawn")
        if fields:
            raise ConfigError("--ensemble draws the plants itself: drop --plant")
        study = study_fields(args, model_of(args))
        out = args.out or str(user_cache_dir() / "compare-ensemble")
        campaign.check_out(Path(out))
        data, human = ensemble.ensemble(model_of(args), args.ensemble, args.controllers, out, args.backend, args.jobs,
                                        args.address, options, args.reference, args.time_budget,
                                        args.allow_failures, study=study)
        emit(args, data, human)
        return
    if args.seeds is not None:
        from testbed import campaign

        if args.seed is not None or args.rrd is not None or args.spawn:
            raise ConfigError("--seeds runs a campaign without a recording; drop --seed, --rrd and --spawn")
        study = study_fields(args, model_of(args))
        seeds = campaign.parse_seeds(args.seeds)
        out = args.out or str(user_cache_dir() / "compare-seeds")
        campaign.check_out(Path(out))
        data, human = compare.robustness(model_of(args), seeds, args.jobs, args.controllers, out, args.backend,
                                         args.address, options, args.reference, fields, args.time_budget, study)
    else:
        refuse_unused(args, parser, "without --seeds or --ensemble", ("backend", "address", "out", "time_budget",
                                                                        "allow_failures"))
        refuse_planning_with_plan(args, parser)
        data, human = compare.compare(experiment_of(args, options, fields), *single_plant(args), args.spawn,
                                      args.jobs, cache)
    emit(args, data, human)
