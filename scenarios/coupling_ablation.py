"""Coupling ablation: which gain entries of the MIMO trackers help, on the default plant.

Each of ATV, PWA and TV-LQR runs with ``coupling`` = ``full`` (the thesis), ``blocks``
(arm 1-3 and wrist 4-6 apart) and ``diagonal``, next to PID, over plant seeds, through
the campaign engine. Prints the mean RMS per axis and the finding: how much of the arm
joints' error the wrist-to-arm gains cause.

Run: python -m scenarios.coupling_ablation [--seeds 0-7] [--json]
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from scenarios._common import emit, out_dir, parser
from testbed import campaign
from testbed.defaults import robot_of

MIMO = ("atv", "pwa", "tvlqr")
COUPLINGS = ("full", "blocks", "diagonal")


def ablation(seeds: list[int], out: str, jobs: int = 2) -> dict[str, Any]:
    """Mean RMS per axis (theta rad, x y z m) of PID and of each MIMO controller per coupling."""
    specs = campaign.expand(seeds, ["pid"])
    for c in COUPLINGS:
        specs += campaign.expand(seeds, list(MIMO), options={m: {"coupling": c} for m in MIMO})
    res = campaign.run_campaign(specs, out, jobs=jobs)
    table: dict[str, list[float]] = {}
    cols = campaign.axes_of([r for r in res.rows if not r["error"]])
    for r in res.rows:
        if r["error"]:
            continue
        opt = json.loads(r["options"]).get("coupling", "")
        key = r["controller"] + (f" {opt}" if opt else "")
        table.setdefault(key, []).append([r[a] for a in cols])
    mean = {k: np.mean(v, axis=0).tolist() for k, v in table.items()}
    pid = np.array(mean["pid"])
    finding = {}
    arm, n = robot_of(None).defaults.arm_joints, len(pid) - 3  # the arm's joints, then the wrist's
    for m in MIMO:
        full, blocks = np.array(mean[f"{m} full"]), np.array(mean[f"{m} blocks"])
        finding[m] = {"arm_full_over_pid": (full[:arm] / pid[:arm]).tolist(),
                      "arm_blocks_over_pid": (blocks[:arm] / pid[:arm]).tolist(),
                      "wrist_blocks_over_pid": (blocks[arm:n] / pid[arm:n]).tolist(),
                      "arm_error_removed_by_blocks": float(1 - blocks[:arm].sum() / full[:arm].sum())}
    return {"seeds": seeds, "mean": mean, "finding": finding, "table": res.table}


def main(argv: list[str] | None = None) -> int:
    p = parser("coupling ablation of the MIMO trackers (default plant)")
    p.add_argument("--seeds", default="0-7", help="plant seeds, A-B (default %(default)s)")
    args = p.parse_args(argv)
    try:
        seeds = campaign.parse_seeds(args.seeds)
    except campaign.ConfigError as exc:
        p.error(str(exc))
    out = out_dir(args.out)
    data = ablation(seeds, str(out / "coupling_ablation"))
    emit(data, report(data), args.json)
    return 0


def seeds_text(seeds: list[int]) -> str:
    """Seeds as ``--seeds`` takes them: ``A-B`` for a run of consecutive seeds, else comma separated."""
    run = seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    return f"{seeds[0]}-{seeds[-1]}" if run and len(seeds) > 1 else ",".join(map(str, seeds))


def report(data: dict[str, Any]) -> str:
    """The ablation's text, a view of :func:`ablation`'s data alone (its JSON renders the same text)."""
    lines = [f"mean RMS over seeds {seeds_text(data['seeds'])} (theta rad, x y z mm)"]
    for k, v in data["mean"].items():
        lines.append(f"{k:15s} " + " ".join(f"{x:.4f}" for x in v[:-3]) + "   "
                     + " ".join(f"{1e3 * x:.3f}" for x in v[-3:]))
    for m, f in data["finding"].items():
        lines.append(f"{m.upper()}: joints 1-3 / PID {np.round(f['arm_full_over_pid'], 2).tolist()} with full "
                     f"coupling, {np.round(f['arm_blocks_over_pid'], 2).tolist()} with blocks "
                     f"({100 * f['arm_error_removed_by_blocks']:.0f} % of the arm error removed); wrist / PID "
                     f"{np.round(f['wrist_blocks_over_pid'], 2).tolist()}")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
