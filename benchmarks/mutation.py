"""A mutation run of the compiled kernels (issue 40, item 4): each mutation changes one line of a kernel module
in a copy of the checkout, and that kernel's oracle tests run on the copy. A mutation the tests do not catch is
a gap in them.

- planners/reach_kernels.py: tests/test_planners/test_reach_oracle.py (LPs, dense scans, 50-digit roots);
- controllers/tick_kernels.py and testbed/sim/loop_kernels.py: tests/test_controllers/test_kernels.py (the
  ticks written out in numpy, benchmarks/tick.py).

Run: python -m benchmarks.mutation   (about a minute per mutation on 2 cores; the checkout is not touched;
     the results: benchmarks/results/mutation.json, docs/planner.md's block ``mutation``)
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REACH = (Path("planners") / "reach_kernels.py", "tests/test_planners/test_reach_oracle.py")
TICK = (Path("controllers") / "tick_kernels.py", "tests/test_controllers/test_kernels.py")
LOOP = (Path("testbed") / "sim" / "loop_kernels.py", "tests/test_controllers/test_kernels.py")
# (what it breaks, the line as shipped, the mutated line), per kernel module
REACH_MUTATIONS = (
    ("step interval, end 0, lower bound of a rising row", "lo, hi = pmax(lo, (-1.0 - q) / p), pmin(hi, (1.0 - q) / p)",
     "lo, hi = pmax(lo, (-1.0 + q) / p), pmin(hi, (1.0 - q) / p)"),
    ("step interval, end 0, a falling row", "lo, hi = pmax(lo, (1.0 - q) / p), pmin(hi, (-1.0 - q) / p)",
     "lo, hi = pmax(lo, (1.0 - q) / p), pmin(hi, (-1.0 + q) / p)"),
    ("step interval, end 1, the b_j term", "C0 = g1[j, i] - p1[j, i] * X", "C0 = g1[j, i] + p1[j, i] * X"),
    ("step interval, a point row's test", "elif abs(q) > 1.0 + 1e-12:", "elif abs(q) > 2.0:"),
    ("quadratic roots, the stable form", "qq = -0.5 * (B + sq) if B >= 0 else -0.5 * (B - sq)",
     "qq = -0.5 * (B - sq) if B >= 0 else -0.5 * (B + sq)"),
    ("quadratic, the concave piece", "return (0.0, r1) if y_ref <= 0.5 * (r1 + r2) else (pmax(0.0, r2), inf)",
     "return (0.0, r2) if y_ref <= 0.5 * (r1 + r2) else (pmax(0.0, r2), inf)"),
    ("closed-form step, the larger root", "xr = (-Q[j, i] + math.sqrt(disc)) / (2.0 * P[j, i])",
     "xr = (-Q[j, i] - math.sqrt(disc)) / (2.0 * P[j, i])"),
    ("closed-form step, the vertex value", "v = pmax(v, g - f * f / (4 * e))", "v = pmax(v, g + f * f / (4 * e))"),
    ("closed-form step, the vertex test", "if e < 0 and 0 < f and f < -2 * e * y:",
     "if e < 0 and 0 < -f and -f < -2 * e * y:"),
    ("slow search, the feasible end moves", "a, fa = m, lo - hi", "b, fb = m, lo - hi"),
    ("coupled caps, the search's answer", "X[j] = x if found else 0.0", "X[j] = X[j] if found else 0.0"),
    ("emptiness slack", "return FEAS_TOL * pmax(1.0, abs(v)) if abs(v) < math.inf else 0.0",
     "return 1e-3 * pmax(1.0, abs(v)) if abs(v) < math.inf else 0.0"),
)
TICK_MUTATIONS = (
    ("PID, the integral's step", "step = e * Ts", "step = e * Ts * 0.5"),
    ("PID, the anti-windup's direction", "if (u[j] > u_max[j] and push > 0.0) or (u[j] < -u_max[j] and push < 0.0):",
     "if (u[j] > u_max[j] and push < 0.0) or (u[j] < -u_max[j] and push < 0.0):"),
    ("gain feedback, the speed term", "b += K_vel[i, r, c] * de[c]", "b += K_vel[i, r, c] * e[c]"),
    ("ATV, the alpha offset's sign", "u[j] = u_ff[k, j] - offset[k, j]", "u[j] = u_ff[k, j] + offset[k, j]"),
    ("PWA, the ellipsoid's bound", "if q <= 1.0:", "if q <= 1.1:"),
    ("PWA, the highest region first", "for i in range(hi - 1, lo - 1, -1):", "for i in range(lo, hi):"),
    ("PWA, the end of the trajectory", "    if k < H:\n        n = theta.shape[0]",
     "    if k <= H:\n        n = theta.shape[0]"),
)
LOOP_MUTATIONS = (
    ("the one-tick delay", "u_apply = u_prev if delay else u_sat", "u_apply = u_sat"),
    ("saturation, the upper limit", "u_sat[j] = u_max[j] if a > u_max[j] else a", "u_sat[j] = a"),
    ("the peak speed", "if v > out:", "if v < out:"),
)
MUTATIONS = ([(REACH, *m) for m in REACH_MUTATIONS] + [(TICK, *m) for m in TICK_MUTATIONS]
             + [(LOOP, *m) for m in LOOP_MUTATIONS])


def run(kernel: tuple[Path, str], label: str, old: str, new: str) -> tuple[bool, str]:
    """Apply one mutation to ``kernel`` (module, its oracle tests) in a copy and run the tests; (caught, the first
    failing test or '')."""
    module, tests = kernel
    with tempfile.TemporaryDirectory() as d:
        files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                               capture_output=True, text=True).stdout.split()
        for f in files:
            src, dst = ROOT / f, Path(d) / f
            if src.is_file():
                dst.parent.mkdir(parents=True, exist_ok=True)
                dst.write_bytes(src.read_bytes())
        k = Path(d) / module
        text = k.read_text()
        if text.count(old) != 1:
            raise SystemExit(f"mutation {label!r}: the line {old!r} is not in {module} exactly once")
        k.write_text(text.replace(old, new))
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", tests], cwd=d,
                           capture_output=True, text=True, env={**os.environ, "PYTHONPATH": d})
        failed = [ln.split(" ", 1)[1].split(" - ")[0] for ln in r.stdout.splitlines() if ln.startswith("FAILED")]
        return r.returncode != 0, (failed[0] if failed else "")


def section(data: dict) -> str:
    """docs/planner.md's block: each mutation, caught or missed, and by which test."""
    rows = data["mutations"]
    lines = ["| kernel | mutation | caught by |", "|---|---|---|"]
    lines += [f"| {r['kernel']} | {r['label']} | {r['first'] or 'MISSED'} |" for r in rows]
    caught = sum(bool(r["first"]) for r in rows)
    return "\n".join(lines) + f"\n\n{caught} of {len(rows)} mutations caught by their kernels' oracle tests.\n"


def from_log(text: str) -> list[dict]:
    """The mutations of a run's printed lines (``caught  MODULE: LABEL: TEST`` or ``MISSED ...``)."""
    out = []
    for ln in text.splitlines():
        if ln.startswith(("caught", "MISSED")):
            state, rest = ln.split(None, 1)
            kernel, label, first = (p.strip() for p in rest.split(": ", 2))
            out.append({"kernel": kernel, "label": label, "first": first if state == "caught" else ""})
    return out


def main() -> None:
    import argparse

    from benchmarks._util import save

    ap = argparse.ArgumentParser()
    ap.add_argument("--from-log", help="save the results a run printed (its log) instead of running")
    args = ap.parse_args()
    if args.from_log:
        print(save("mutation", {"mutations": from_log(Path(args.from_log).read_text())}))
        return
    rows = []
    for kernel, label, old, new in MUTATIONS:
        ok, first = run(kernel, label, old, new)
        rows.append({"kernel": str(kernel[0]), "label": label, "first": first if ok else ""})
        print(f"{'caught' if ok else 'MISSED'}  {kernel[0]}: {label}: {first}", flush=True)
    print(f"{sum(bool(r['first']) for r in rows)} of {len(MUTATIONS)} mutations caught by their kernels' oracle tests")
    print(save("mutation", {"mutations": rows}))


if __name__ == "__main__":
    main()
