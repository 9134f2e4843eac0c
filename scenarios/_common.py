"""Shared helpers of the scenario scripts: argument parsing, output folder, PNG figures."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from testbed.metrics.plots import pyplot, save_png

__all__ = ["emit", "finite", "out_dir", "parser", "result_main", "run_figure", "save_png"]


def parser(description: str) -> argparse.ArgumentParser:
    """Common options: ``--out DIR`` (default ``out/``), ``--json``, ``--seed``."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", default="out", help="folder for the recording and the PNG (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--seed", type=int, default=0, help="plant seed (0: the identified model error)")
    return p


def out_dir(path: str) -> Path:
    """Create the output folder, or exit 2 with a one-line message."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: cannot create output folder {p}: {exc.strerror}", file=sys.stderr)
        raise SystemExit(2) from None
    if not os.access(p, os.W_OK):
        print(f"error: output folder {p} is not writable", file=sys.stderr)
        raise SystemExit(2)
    return p


def result_main(doc: str, result: Path, compute: Any, render: Any, add_args: Any = None) -> None:
    """The command line of a scenario whose result is committed: ``--json`` (one JSON object) or the text
    ``render(data)``, and ``--save`` (``result``, written whole or not at all); ``compute(args)`` makes the data,
    ``add_args(parser)`` adds the script's own options."""
    from testbed.util import jsonable

    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print the result as one JSON object")
    ap.add_argument("--save", action="store_true", help=f"write the result to {result}")
    if add_args is not None:
        add_args(ap)
    args = ap.parse_args()
    data = jsonable(compute(args))
    if args.save:
        tmp = result.with_suffix(".json.part")
        tmp.write_text(json.dumps(data, indent=1) + "\n")
        tmp.replace(result)
    print(json.dumps(data) if args.json else render(data))


def emit(data: dict, human: str, as_json: bool) -> None:
    """Print the JSON object or the human summary."""
    from testbed.util import jsonable

    print(json.dumps(jsonable(data)) if as_json else human)


def run_figure(run: Any, title: str, path: Path) -> Path:
    """Thesis-style summary: applied torques and accelerometer, errors, feedback torques."""
    plt = pyplot()
    t = run.t
    fig, ax = plt.subplots(2, 2, figsize=(13, 8), sharex=True)
    ax[0, 0].plot(t, run.u / run.u_max)
    ax[0, 0].axhline(1, color="k", ls="--", lw=0.8)
    ax[0, 0].axhline(-1, color="k", ls="--", lw=0.8)
    ax[0, 0].set_title("applied torque / limit")
    ax[0, 1].plot(t, run.acc)
    ax[0, 1].set_title("accelerometer (m/s^2, sensor frame)")
    ax[1, 0].plot(t, run.reference.theta_d[: len(t)] - run.theta)
    ax[1, 0].set_title("motor-side error (rad)")
    ax[1, 1].plot(t, 1e3 * (run.tcp - run.tcp_ref))
    ax[1, 1].set_title("TCP error (mm)")
    for a in ax.ravel():
        a.axvline(run.reference.t[run.H - 1], color="gray", lw=0.6)
        a.grid(alpha=0.3)
    for a in ax[1]:
        a.set_xlabel("t (s)")
    ax[1, 0].legend([f"j{i + 1}" for i in range(run.theta.shape[1])], fontsize=7, ncol=3)
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def finite(v: Any) -> Any:
    """Round floats for printing."""
    return np.round(np.asarray(v, float), 5).tolist()
