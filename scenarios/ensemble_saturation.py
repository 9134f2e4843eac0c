"""Why PID's torque passes the motors' limits on part of the ensemble (issue 39): one draw left out at a time.

``testbed compare --ensemble N`` makes member ``k >= 1`` from two draws: a *robot* from stage 1's fit (the
synthesis model: inertias, rotors, friction; its own plan and gains) and a *plant* on it from stage 2's intervals
(the model error's factors, the springs' stiffness log-uniform in their interval, a damping ratio). On part of
the members PID's commanded torque passes ``u_max``. This runs PID on the same members with one draw removed at
a time and counts the members that saturate (peak ``|u_cmd| / u_max`` over the run above 1):

- ``as drawn``: the ensemble's members;
- ``springs at the identified K``: the stiffness not drawn (``draw_stiffness = false``);
- ``no model error``: the payload, link and friction factors at 0, the springs drawn;
- ``shipped robot``: the plant draws of seed k on the identified model (no robot draw, no own plan);
- ``no delay``: the one-tick computation delay removed;
- ``flexible reference``: the members as drawn, tracking the flexible-joint-aware reference (the motors lead
  the links by the planned spring deflection, :mod:`testbed.reference.flexible`);
- ``no model error, flexible reference``: both.

A cause is isolated where removing its draw removes the saturation on (nearly) every member that had it and
the others do not. The worst member is named with its joint.

Run: python -m scenarios.ensemble_saturation [--members N] [--json] [--out DIR]
"""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed import campaign
from testbed.studies.ensemble import members

CASES: dict[str, dict[str, Any]] = {
    "as drawn": {},
    "springs at the identified K": {"draw_stiffness": False},
    "no model error": {"payload_rel": 0.0, "links_rel": 0.0, "friction_rel": 0.0},
    "shipped robot": {},
    "no delay": {"delay": 0},
    "flexible reference": {},
    "no model error, flexible reference": {"payload_rel": 0.0, "links_rel": 0.0, "friction_rel": 0.0},
}
LIMIT = 1.0  # peak |u_cmd| / u_max above this: the member saturates


def _specs(fields: list[dict[str, Any]], case: str) -> list[campaign.RunSpec]:
    specs = []
    for f in fields:
        own = {k: v for k, v in f.items() if k not in ("seed", "model")}
        if case == "shipped robot":  # the member's plant draw on the identified model: no robot of its own
            own, model = {}, None
        else:
            model = f["model"]
        own |= CASES[case]
        reference = "flexible" if "flexible reference" in case else "rigid"
        specs += campaign.expand([f["seed"]], ["pid"], {k: [v] for k, v in own.items()}, model=model,
                                 reference=reference)
    return specs


def study(n: int = 32, out: str | None = None) -> dict[str, Any]:
    """PID's peak torque ratio per member and case (module doc)."""
    res: dict[str, Any] = {"members": n, "cases": {}}
    with tempfile.TemporaryDirectory(prefix="testbed-saturation-") as tmp:
        folder = Path(out or tmp)
        fields = members(None, n, folder / "ensemble")
        for case in CASES:
            rows = campaign.run_campaign(_specs(fields, case), folder / case.replace(" ", "_"), batch=1).rows
            peak = np.array([[r[f"u_peak_ratio_{i}"] for i in range(1, campaign.joints_of([r]) + 1)] for r in rows])
            worst = np.max(peak, axis=1)
            res["cases"][case] = {"seeds": [int(r["seed"]) for r in rows], "peak": worst.tolist(),
                                  "saturated_any_ticks": [int(r["saturated_any_ticks"]) for r in rows],
                                  "joint": (np.argmax(peak, axis=1) + 1).tolist(),
                                  "saturated": [int(r["seed"]) for r, w in zip(rows, worst) if w > LIMIT],
                                  "errors": [r["error"] for r in rows if r["error"]]}
    return res


def report(d: dict[str, Any]) -> str:
    """Per case: how many members saturate, which, and the worst one."""
    base = set(d["cases"]["as drawn"]["saturated"])
    lines = [f"PID on {d['members']} ensemble members, one draw removed at a time: members whose peak |u_cmd| / u_max "
             f"passes {LIMIT:g} over the run (of those saturating as drawn: still / newly)"]
    for case, c in d["cases"].items():
        sat = set(c["saturated"])
        k = int(np.argmax(c["peak"]))
        lines.append(f"  {case:28s} {len(sat):2d} of {len(c['peak'])} (still {len(sat & base)}, new {len(sat - base)});"
                     f" worst member {c['seeds'][k]}: {c['peak'][k]:.2f} on joint {c['joint'][k]}"
                     + (f"; {len(c['errors'])} runs failed" if c["errors"] else ""))
    return "\n".join(lines)


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=32, help="ensemble members (default %(default)s)")
    args = ap.parse_args()
    d = study(args.members, None if args.out == ap.get_default("out") else args.out)
    emit(d, report(d), args.json)


if __name__ == "__main__":
    main()
