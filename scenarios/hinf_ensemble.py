"""PWA synthesized by H-infinity against LQR: one plant, then the same ensemble of drawn plants.

First ``testbed compare --controllers pid,pwa -o pwa.synthesis=hinf`` on the default plant; then the ensemble of
``testbed compare --ensemble N --controllers pid,pwa``, once with each synthesis, on the same drawn members:
each axis's RMS over the members (mean and worst case) and the ratio to PID (median and the 5-95 % band). A
member whose synthesis fails is counted and left out, not the study's end.

Run: python -m scenarios.hinf_ensemble [--members N] [--json]
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed import campaign
from testbed.experiment import Experiment
from testbed.model.robot import Robot
from testbed.studies import compare, ensemble

AXES9 = ["th1", "th2", "th3", "th4", "th5", "th6", "x", "y", "z"]
SYNTHESES = {"LQR": {}, "H-infinity": {"pwa": {"synthesis": "hinf"}}}
COMMAND = "testbed compare --controllers pid,pwa -o pwa.synthesis=hinf"  # the one-plant run, as the block shows it


def study(members: int = 32) -> dict[str, Any]:
    """The one-plant comparison's data and, per synthesis, the ensemble's ratios to PID, the PWA rows' RMS per
    axis (theta rad, x y z m) and the members that failed."""
    one, _ = compare.compare(Experiment.of(options=SYNTHESES["H-infinity"], controllers=("pid", "pwa")), None,
                             jobs=2)
    out: dict[str, Any] = {"members": members, "compare": one, "ensembles": {}}
    for label, options in SYNTHESES.items():
        with tempfile.TemporaryDirectory() as d:
            res, _ = ensemble.ensemble(None, members, ["pid", "pwa"], d, options=options, allow_failures=True)
            every = [r for r in campaign.read_rows(Path(d)) if r["controller"] == "pwa"]
        rows = [r for r in every if not r["error"]]
        axes = campaign.axes_of(rows)
        out["ensembles"][label] = {
            "ratio_to_pid": res["ensemble"]["ratio_to_pid"]["pwa"], "rms": [[r[a] for a in axes] for r in rows],
            "failed": [{"seed": r["seed"], "error": r["error"].splitlines()[0]} for r in every if r["error"]],
            "of": len(every)}
    return out


def report(d: dict[str, Any]) -> str:
    """The study's text, a view of :func:`study`'s data alone (its JSON renders the same text)."""
    one = {k: v for k, v in d["compare"].items() if k != "rrd"}  # no recording: not the block's point
    lines = ["```", f"$ {COMMAND}", compare.render(one, Robot.load(one["robot"])).rstrip(), "```", "",
             f"Over the same {d['members']} ensemble plants (`testbed compare --ensemble {d['members']} --controllers "
             "pid,pwa`, with and without `-o pwa.synthesis=hinf`), RMS per axis (theta rad, x y z mm), mean and "
             "worst case:", "",
             "| PWA synthesis | | " + " | ".join(AXES9) + " |", "|---|---" + "|---" * 9 + "|"]
    ratios, failed = [], []
    for label, e in d["ensembles"].items():
        E = np.array(e["rms"], float)
        E[:, 6:] *= 1e3
        lines.append(f"| {label} | mean | " + " | ".join(f"{v:.4g}" for v in E.mean(0)) + " |")
        lines.append(f"| {label} | worst | " + " | ".join(f"{v:.4g}" for v in E.max(0)) + " |")
        r = e["ratio_to_pid"]
        ratios.append(f"{label} PWA / PID, median [5 %, 95 %]: " + ", ".join(
            f"{a} {m:.2f} [{lo:.2f}, {hi:.2f}]" for a, m, lo, hi in zip(AXES9, r["median"], r["lo"], r["hi"])))
        if e["failed"]:
            first = e["failed"][0]
            failed.append(f"{label}: {len(e['failed'])} of {e['of']} members' PWA syntheses failed, left out "
                          f"(first: seed {first['seed']}, {first['error']})")
    return "\n".join(lines + [""] + [x + "  " for x in ratios + failed])


def main(argv: list[str] | None = None) -> int:
    p = parser("PWA by H-infinity against LQR, on one plant and on the ensemble")
    p.add_argument("--members", type=int, default=32, help="ensemble members (default %(default)s)")
    args = p.parse_args(argv)
    d = study(args.members)
    emit(d, report(d), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
