"""Where `testbed compare --json` spends its time (issue 54, its first item): a phase table, cached and uncached.

Each run is a fresh process of the README's main command with ``$TESTBED_PHASES`` naming a file, where the code's
phases (:func:`testbed.progress.phase`) append their wall times: the robot's load and compile (with the CLI's
option checks), the plan and its reference (or their cache read), each controller's synthesis (or its cache read)
and run in its worker, the recording, the cache write and the rendering. What is left of the command's wall time
measured from outside is the interpreter's start, the imports and the argument parsing ("start-up and the rest").
Uncached: ``--no-cache``; cached: a rerun on a cache the first run filled. Medians over :data:`REPEATS` runs of
each; the workers' phases are summed per run over the controllers (they run side by side on two processes, so the
main process's "syntheses and runs" span is less than their sum).

Run: python -m benchmarks.compare_phases   (results: benchmarks/results/compare_phases.json; the docs block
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

from benchmarks._util import save

REPEATS = 3
MODES = {"uncached": ["--no-cache"], "cached": None}  # None: the run's own cache folder, filled by a first run
STARTUP = "start-up and the rest (interpreter, imports, arguments: the wall time less the phases)"


def one_run(extra: list[str], env: dict[str, str]) -> dict[str, float]:
    """One ``testbed compare --json`` in a fresh process: its phases (main process by name, workers summed by
    name), its wall time and the start-up left over, s."""
    with tempfile.NamedTemporaryFile("w+", suffix=".jsonl", delete=False) as f:
        log = Path(f.name)
    try:
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--json", *extra],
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


def measure() -> dict[str, Any]:
    """Every mode's runs and the median of each phase."""
    env = dict(os.environ)
    modes: dict[str, Any] = {}
    for mode, extra in MODES.items():
        with tempfile.TemporaryDirectory() as d:
            args = extra if extra is not None else ["--cache", str(Path(d) / "cache")]
            rec = ["--rrd", str(Path(d) / "c.rrd")]
            if extra is None:
                one_run(args + rec, env)  # fills the cache
            runs = [one_run(args + rec, env) for _ in range(REPEATS)]
        names = list(dict.fromkeys(k for r in runs for k in r))
        modes[mode] = {"median_s": {k: statistics.median(r.get(k, 0.0) for r in runs) for k in names},
                       "runs": runs, "args": args}
        print(f"{mode}: wall {modes[mode]['median_s']['wall']:.2f} s (median of {REPEATS})", file=sys.stderr)
    return {"repeats": REPEATS, "command": "testbed compare --json", "modes": modes}


def main() -> None:
    """Measure; ``--before LABEL`` keeps the committed result's modes beside the new ones, as the table's
    "before" columns (LABEL: what they measured, a commit)."""
    import argparse

    from benchmarks._util import RESULTS

    ap = argparse.ArgumentParser()
    ap.add_argument("--before", metavar="LABEL", help="keep the committed result as the 'before' columns")
    args = ap.parse_args()
    data = measure()
    if args.before:
        old = json.loads((RESULTS / "compare_phases.json").read_text())
        data["before"] = {"label": args.before, "modes": old["modes"], "machine": old["machine"]}
    print(save("compare_phases", data))


if __name__ == "__main__":
    main()
