"""Where `testbed compare --json` spends its time (issue 54, its first item): a phase table, cached and uncached.

Each run is a fresh process of the README's main command with ``$TESTBED_PHASES`` naming a file, where the code's
phases (:func:`testbed.progress.phase`) append their wall times: the robot's load and compile (with the CLI's
option checks), the plan and its reference (or their cache read), each controller's synthesis (or its cache read)
and run in its worker, the recording, the cache write and the rendering. What is left of the command's wall time
measured from outside is the interpreter's start, the imports and the argument parsing ("start-up and the rest").
Uncached: ``--no-cache``; cached: a rerun on a cache the first run filled. Medians over :data:`REPEATS` runs of
each; the workers' phases are summed per run over the controllers (they run side by side on two processes, so the
main process's "syntheses and runs" span is less than their sum).

``--before COMMIT`` measures that commit's tree in the same run, alternating with this one's, so that the
"before" and "now" columns meet the same machine (a shared one's speed drifts by tens of percent in an hour).

Run: python -m benchmarks.compare_phases [--before COMMIT]
(results: benchmarks/results/compare_phases.json; the docs block
``phases`` in docs/benchmarks.md is rendered from it by ``python -m testbed.docs phases``)
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks._util import machine, save

REPO_ROOT = Path(__file__).resolve().parent.parent

REPEATS = 3
MODES = {"uncached": ["--no-cache"], "cached": None}  # None: the run's own cache folder, filled by a first run
STARTUP = "start-up and the rest (interpreter, imports, arguments: the wall time less the phases)"


def one_run(extra: list[str], env: dict[str, str], cwd: Path | None = None) -> dict[str, float]:
    """One ``testbed compare --json`` in a fresh process (the code of the tree ``cwd``; None: this one): its phases
    (main process by name, workers summed by name), its wall time and the start-up left over, s."""
    with tempfile.NamedTemporaryFile("w+", suffix=".jsonl", delete=False) as f:
        log = Path(f.name)
    try:
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--json", *extra], cwd=cwd,
                           env=env | {"TESTBED_PHASES": str(log)}, capture_output=True, text=True, check=False)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"testbed compare failed ({r.returncode}): {r.stderr[-2000:]}")
        lines = [json.loads(x) for x in log.read_text().splitlines() if x.strip()]
    finally:
        log.unlink(missing_ok=True)
    main_pid = min(x["pid"] for x in lines if not x["phase"].startswith(("synthesis", "run:")))
    out: dict[str, float] = {}
    for x in lines:
        key = x["phase"] if x["pid"] == main_pid else f"  in a worker: {x['phase']}"
        out[key] = out.get(key, 0.0) + x["s"]
    out[STARTUP] = wall - sum(x["s"] for x in lines if x["pid"] == main_pid)
    out["wall"] = wall
    return out


STARTUP_COMMANDS = {"testbed --help": ["--help"],
                    "a refused bad input (plan --grid-points -5)": ["plan", "--grid-points", "-5"]}
STARTUP_REPEATS = 5


def startup(trees: dict[str, Path | None]) -> dict[str, dict[str, float]]:
    """Issue 54's start-up item: the wall time of ``testbed --help`` and of a bad input the CLI refuses (exit 2),
    each in fresh processes, median of :data:`STARTUP_REPEATS`, per tree (runs alternating), s."""
    walls: dict[str, dict[str, list[float]]] = {label: {k: [] for k in STARTUP_COMMANDS} for label in trees}
    for _ in range(STARTUP_REPEATS):
        for label, cwd in trees.items():
            for what, argv in STARTUP_COMMANDS.items():
                t0 = time.perf_counter()
                r = subprocess.run([sys.executable, "-m", "testbed.cli", *argv], cwd=cwd, capture_output=True,
                                   check=False)
                walls[label][what].append(time.perf_counter() - t0)
                if r.returncode != (0 if argv == ["--help"] else 2):
                    raise SystemExit(f"testbed {' '.join(argv)}: exit {r.returncode}: {r.stderr[-500:]!r}")
    return {label: {k: statistics.median(v) for k, v in w.items()} for label, w in walls.items()}


def measure(trees: dict[str, Path | None] | None = None) -> dict[str, dict[str, Any]]:
    """Every mode's runs and the median of each phase, per tree (label: its folder, None for this one). The trees'
    runs alternate, so that each repetition of every tree meets the same machine; each tree's first run (filling its
    cache, compiling its JIT kernels) is left out."""
    trees = trees or {"now": None}
    env = dict(os.environ)
    out: dict[str, dict[str, Any]] = {label: {} for label in trees}
    for mode, extra in MODES.items():
        with tempfile.TemporaryDirectory() as d:
            args = {label: extra if extra is not None else ["--cache", str(Path(d) / f"cache-{i}")]
                    for i, label in enumerate(trees)}
            rec = ["--rrd", str(Path(d) / "c.rrd")]
            for label, cwd in trees.items():
                one_run(args[label] + rec, env, cwd)  # fills the cache (and any JIT cache of the tree)
            runs: dict[str, list] = {label: [] for label in trees}
            for _ in range(REPEATS):
                for label, cwd in trees.items():
                    runs[label].append(one_run(args[label] + rec, env, cwd))
        for label in trees:
            rs = runs[label]
            names = list(dict.fromkeys(k for r in rs for k in r))
            out[label][mode] = {"median_s": {k: statistics.median(r.get(k, 0.0) for r in rs) for k in names},
                                "runs": rs, "args": args[label] if extra is not None else ["--cache", "DIR"]}
            print(f"{label} {mode}: wall {out[label][mode]['median_s']['wall']:.2f} s (median of {REPEATS})",
                  file=sys.stderr)
    return out


def main() -> None:
    """Measure; ``--before COMMIT`` measures that commit's tree in the same run (a temporary git worktree), its
    runs alternating with this tree's, as the table's "before" columns."""
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--before", metavar="COMMIT", help="measure this commit beside the working tree, in the same run")
    args = ap.parse_args()
    if not args.before:
        modes = measure()["now"]
        print(save("compare_phases", {"repeats": REPEATS, "command": "testbed compare --json", "modes": modes,
                                      "startup": startup({"now": None})["now"]}))
        return
    with tempfile.TemporaryDirectory() as d:
        tree = Path(d) / "before"
        subprocess.run(["git", "-C", str(REPO_ROOT), "worktree", "add", "--detach", "-q", str(tree), args.before],
                       check=True)
        try:
            both = measure({args.before: tree, "now": None})
            starts = startup({args.before: tree, "now": None})
        finally:
            subprocess.run(["git", "-C", str(REPO_ROOT), "worktree", "remove", "--force", str(tree)], check=False)
    data = {"repeats": REPEATS, "command": "testbed compare --json", "modes": both["now"], "startup": starts["now"],
            "before": {"label": args.before, "modes": both[args.before], "machine": machine(), "same_run": True,
                       "startup": starts[args.before]}}
    print(save("compare_phases", data))


if __name__ == "__main__":
    main()
