"""The plans of the reachability passes before and after a change of their kernels (issue 40, item 4).

Run: python -m benchmarks.rebaseline --out FILE   (records t_f, status and repairs of every case)
     python -m benchmarks.rebaseline --compare BEFORE AFTER   (the table of differences)
     python -m benchmarks.rebaseline --save LABEL=FILE ...   (the records, in order, as
     ``benchmarks/results/rebaseline.json``: docs/planner.md's block ``rebaseline``)

156 cases: the robot's default path and twelve random paths (:func:`testbed.path.random.random_path`, seeds
1-12, every style), the time-optimal and accel variants with the ``reach`` method, N = 300 and 1200, each with
the defaults, without the rated speeds and without the servo-rate check (``servo_period=None``).
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

from testbed.model.robot import Robot
from testbed.path import thesis_path
from testbed.path.random import STYLES, random_path

VARIANTS = ("time-optimal", "accel")
GRIDS = (300, 1200)
OPTIONS = {"default": {}, "no-speed-limits": {"speed_limits": False}, "grid-only": {"servo_period": None}}
T_F_RTOL = 1e-6  # the issue's allowance on t_f


def cases(robot: Robot) -> list[tuple[str, object]]:
    """(name, path) of the 13 paths."""
    out = [("default", thesis_path(robot))]
    out += [(f"random{k}-{STYLES[k % len(STYLES)]}", random_path(robot, k, style=STYLES[k % len(STYLES)]))
            for k in range(1, 13)]
    return out


def record() -> list[dict]:
    """Every case's t_f (s), status and number of servo-rate repairs."""
    import planners

    robot = Robot.load()
    rows = []
    for name, path in cases(robot):
        for variant in VARIANTS:
            for N in GRIDS:
                for opt, kw in OPTIONS.items():
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        try:
                            plan = planners.make(variant, method="reach", N=N, grid_check=False, **kw).plan(path, robot)
                            row = {"t_f": plan.t_f, "status": plan.status, "repairs": plan.repairs}
                        except Exception as exc:  # an infeasible case is a result too
                            row = {"t_f": None, "status": f"error: {type(exc).__name__}", "repairs": None}
                    rows.append({"path": name, "variant": variant, "N": N, "options": opt, **row})
    return rows


def compare(before: list[dict], after: list[dict]) -> tuple[list[str], int]:
    """Table lines of the cases whose t_f moved or whose status changed, and the count outside the allowance."""
    lines = ["| path | variant | N | options | t_f before, s | t_f after, s | relative | status |",
             "|---|---|---|---|---|---|---|---|"]
    bad = 0
    worst = 0.0
    for a, b in zip(before, after, strict=True):
        key = (a["path"], a["variant"], a["N"], a["options"])
        assert key == (b["path"], b["variant"], b["N"], b["options"]), key
        same_status = a["status"] == b["status"]
        if a["t_f"] is None or b["t_f"] is None:
            rel = 0.0 if a["t_f"] == b["t_f"] else float("inf")
        else:
            rel = abs(b["t_f"] - a["t_f"]) / a["t_f"]
        worst = max(worst, rel)
        if rel > T_F_RTOL or not same_status:
            bad += 1
        if rel > 0 or not same_status:
            lines.append(f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {a['t_f']!r} | {b['t_f']!r} | {rel:.2e} | "
                         f"{a['status']} -> {b['status']} |")
    lines.append(f"\n{len(before)} cases; {len(lines) - 2} differ at all; {bad} outside t_f {T_F_RTOL:g} relative "
                 f"or with a changed status; largest relative change of t_f {worst:.2e}")
    return lines, bad


def section(data: dict) -> str:
    """docs/planner.md's block: each step of the rebaseline, its summary, and the cases that moved."""
    steps = data["steps"]
    out = []
    for (la, a), (lb, b) in zip(steps, steps[1:]):
        lines, _ = compare(a, b)
        out.append(f"**{la} -> {lb}.** " + lines[-1].strip())
        moved = [ln for ln in lines[2:-1] if float(ln.split("|")[7]) > T_F_RTOL]
        if moved:
            out += ["", *lines[:2], *moved]
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out")
    ap.add_argument("--compare", nargs=2, metavar=("BEFORE", "AFTER"))
    ap.add_argument("--save", nargs="+", metavar="LABEL=FILE")
    args = ap.parse_args()
    if args.save:
        from benchmarks._util import save

        steps = [(lf.split("=", 1)[0], json.loads(Path(lf.split("=", 1)[1]).read_text())) for lf in args.save]
        print(save("rebaseline", {"steps": steps}))
        return
    if args.compare:
        lines, bad = compare(*(json.loads(Path(p).read_text()) for p in args.compare))
        print("\n".join(lines))
        raise SystemExit(1 if bad else 0)
    rows = record()
    Path(args.out).write_text(json.dumps(rows, indent=1))
    print(f"{len(rows)} cases written to {args.out}")


if __name__ == "__main__":
    main()
