"""``testbed sweep``: t_f against the jerk weight lambda (thesis Table 3.1 / Fig. 3.5)."""

from __future__ import annotations

import argparse

from testbed.cli.common import common, emit, grid, model_of


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("sweep", help="t_f against lambda (thesis Table 3.1 / Fig. 3.5)",
                        description="Plans the jerk variant at the thesis's lambda values and prints t_f (s) next "
                        "to Table 3.1 (and each plan's grid-error estimate on grids coarser than 1200); writes the "
                        "plot of Fig. 3.5 to --png.")
    sp.add_argument("what", nargs="?", choices=["lambda"], default="lambda",
                    help="the swept parameter (default %(default)s, the only one)")
    common(sp)
    grid(sp)
    sp.add_argument("--png", default="sweep_lambda.png", help="plot file, .png (default %(default)s)")
    sp.set_defaults(func=run, parser=sp)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    from testbed.studies import sweep

    data, human = sweep.sweep_lambda(model_of(args), args.N, args.png)
    emit(args, data, human)
