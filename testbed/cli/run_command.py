"""``testbed run``: a registered experiment by its name (the thesis's studies and our findings, ``scenarios``), or
an experiment file (JSON, :class:`testbed.experiment.Experiment`'s fields) as ``testbed compare`` runs it."""

from __future__ import annotations

import argparse

from testbed.cli.common import log


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("run", help="a registered experiment by name (--list), or an experiment file",
                        description="Runs a registered experiment by its NAME (the scripts of the scenarios package, "
                        "as python -m scenarios.NAME runs them, with ARGS passed on: testbed run ch5_pwa -- --json), "
                        "or the experiment of a JSON FILE (.json: testbed.experiment.Experiment's fields) as testbed "
                        "compare --experiment FILE runs it (it prints the comparison's table, or with --json its JSON, "
                        "and writes its recording into the user cache folder). --list prints the registered "
                        "experiments, one line each, and writes nothing; a named experiment prints and writes what "
                        "its script does (its --help says).")
    sp.add_argument("name", nargs="?", metavar="NAME|FILE.json",
                    help="a registered experiment (testbed run --list) or an experiment file (default: --list)")
    sp.add_argument("args", nargs=argparse.REMAINDER, help="the experiment's own arguments, after -- (its --help says "
                    "them; default: none)")
    sp.add_argument("--list", action="store_true", help="list the registered experiments and exit (default off)")
    sp.add_argument("--json", action="store_true", help="an experiment file's result as one JSON object on stdout "
                    "(default off: the table)")
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from scenarios.registry import listing, registry
    from testbed.errors import ConfigError

    if args.list or args.name is None:
        if args.name is not None or args.args:
            raise ConfigError("--list takes no NAME or ARGS")
        print(listing())
        return 0
    if args.name.endswith(".json"):
        args.json = args.json or "--json" in args.args  # after the file, argparse leaves it among ARGS
        rest = [a for a in args.args if a != "--json"]
        if rest:
            raise ConfigError(f"an experiment file runs as it is written; {' '.join(rest)!r} is not used")
        from testbed.cli.compare_command import run_experiment_file

        defaults = argparse.Namespace(rrd=None, cache=None, no_cache=False, spawn=False, jobs=2, json=args.json)
        run_experiment_file(defaults, args.name)
        return 0
    reg = registry()
    if args.name not in reg:
        raise ConfigError(f"unknown experiment {args.name!r}; the registered ones: {', '.join(reg)} (testbed run "
                          "--list), or give an experiment file ending in .json")
    import runpy
    import sys

    log(f"running {args.name}: {reg[args.name]}")
    argv = list(args.args[1:] if args.args[:1] == ["--"] else args.args)
    old = sys.argv
    sys.argv = [f"scenarios.{args.name}", *argv]
    try:
        runpy.run_module(f"scenarios.{args.name}", run_name="__main__", alter_sys=True)
    except SystemExit as exc:
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    finally:
        sys.argv = old
    return 0
