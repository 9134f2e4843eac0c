"""Diff two ``testbed compare --json`` outputs field by field, timings left out.

Usage: ``python -m benchmarks.compare_diff before.json after.json``; exit 0 when every shared numeric
and text field other than the timing fields is equal to the last digit, 1 otherwise (each difference
printed). A restructure of the code must leave this at 0.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterator
from typing import Any

TIMING = ("wall_s", "realtime_factor", "controller_us_median", "solve_s", "synthesis_s", "elapsed_s", "timing")


def flat(d: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """``(dotted.path, value)`` of every leaf of a JSON document."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from flat(v, f"{prefix}.{k}")
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from flat(v, f"{prefix}[{i}]")
    else:
        yield prefix, d


def diff(a: dict, b: dict) -> tuple[list[str], list[str]]:
    """Fields that differ (timings left out), and fields only one side has."""
    fa, fb = dict(flat(a)), dict(flat(b))
    keep = [k for k in fa if not any(t in k for t in TIMING)]
    changed = [f"{k}: {fa[k]!r} -> {fb[k]!r}" for k in keep if k in fb and fa[k] != fb[k]]
    only = sorted(set(fa) ^ set(fb))
    return changed, only


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    a, b = (json.loads(open(p).read()) for p in argv)
    changed, only = diff(a, b)
    n = sum(1 for k, _ in flat(a) if not any(t in k for t in TIMING))
    for line in changed:
        print(line)
    for k in only:
        print(f"only in one: {k}")
    print(f"{n} fields compared (timings left out): {len(changed)} differ, {len(only)} only in one file")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
