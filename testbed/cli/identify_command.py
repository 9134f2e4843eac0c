"""``testbed identify``: the model's estimates from the thesis's printed gains and PID row, from the prior."""

from __future__ import annotations

import argparse

from testbed.cli.common import common, emit, jobs, log, model_of


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser(
        "identify", help="identify the model from the thesis's gains and PID row, starting from the prior",
        description="Starting from the prior (models/m16ib/prior.json: the round-1 estimate with physical bounds and "
        "sources), estimates the home quantities the six printed gain matrices fix (ATV K1(0), K2(0) at eta 25 and 5, "
        "the PWA region-1 pair) with 90 % intervals over a family of reference starts; fits the physically "
        "consistent rigid model closest to the prior (the rotors above the delayed speed loop's floor); fits the joint "
        "stiffnesses and the signed model error (the payload, each link, each joint's friction) to the whole PID row "
        "(six joints and x y z) on the default plant (damping from the cited damping ratio). The ATV/PWA rows are "
        "reported, not fitted. Prints per-target errors, intervals, the fixed parameter combinations and every "
        "parameter at a bound; writes nothing unless --write, which writes the identified values beside the model "
        "file (<model>.identified.json) and its posterior file (<model>.posterior.json, the ensemble's draws) "
        "atomically and regenerates the "
        "provenance table in the model folder's README.md. Progress on stderr; the README gives its duration.")
    common(sp)
    sp.add_argument("--prior", help="prior file, JSON (default models/m16ib/prior.json)")
    sp.add_argument("--write", action="store_true",
                    help="write the identified values beside the model file (<name>.identified.json, with their "
                         "provenance), its posterior and the folder README's table (default off: report only)")
    sp.add_argument("--sessions", action="store_true",
                    help="after the fit, Table 5.1 as its sessions on the identified model (issue 52: hypotheses "
                         "H0-H2 on all 27 entries, the ATV row predicted from the PID and PWA rows; the JSON's "
                         "'sessions' and 'validation.atv'; its duration: docs/identification.md); default off")
    jobs(sp, "processes for the stiffness stage")
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from pathlib import Path

    from testbed import identify
    from testbed.identify.report import human, jsonable_result
    from testbed.model.robot import DEFAULT_MODEL as MODEL_FILE
    from testbed.model.robot import Robot

    path = Path(model_of(args, identified=False) or MODEL_FILE)
    readme = path.parent / "README.md"
    if args.prior is None and (path.parent / "prior.json").is_file():  # the robot folder's own prior
        args.prior = str(path.parent / "prior.json")
    identify.load_prior(args.prior)  # a bad prior file: one line before any work
    robot = Robot.load(path)
    from testbed.identify.home import targets_of
    from testbed.identify.stage2 import target

    targets_of(robot), target(robot)  # the folder's printed gains and PID row: one line where it lacks them
    identify.check_estimates(path, robot.n)
    if args.write:
        identify.check_writable(path)
    result = identify.identify(path, args.prior, progress=log, jobs=args.jobs)
    if args.write:
        import shlex
        import sys

        command = "testbed " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] else "testbed identify"
        files = identify.write_identified(path, result, command)
        log(f"identified values written to {files[0]} (the model file {path.name} unchanged); provenance table in "
            f"{readme}")
        result["written"] = str(files[0])
    text = human(result)
    if args.sessions:
        from testbed.identify.sessions import on_identified, render

        study = on_identified(path, result["xml"], result["posterior"], args.jobs, log)
        result["sessions"] = study
        result["validation"] = study["validation"]
        text += "\n\n" + render(study)
    emit(args, jsonable_result(result), text)
