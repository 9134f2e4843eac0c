"""Which model error favours which controller: the ensemble's verdict with each kind of error alone (issue 39).

The same ensemble as ``testbed compare --ensemble N`` (robots drawn from stage 1's fit, the plants' model error
and springs from stage 2's intervals) is run three times: with every factor of ``Delta`` drawn, with the
friction factors alone (the payload's and the links' set to 0), and with the inertia factors alone (the payload
and the links; friction set to 0). PID has integral action, the trackers (4.22) and (5.26) do not; a friction
error is a torque error the integral removes, an inertia error one that grows with the acceleration. The
verdict per axis is the ensemble's rule (:func:`testbed.studies.ensemble.decide`).

Run: python -m scenarios.error_types [--members N] [--json] [--out DIR]   (--out: keep the campaigns there;
default: a temporary folder)
"""

from __future__ import annotations

import tempfile
from typing import Any

from scenarios._common import emit, parser
from testbed.studies.ensemble import ensemble

KINDS = {"all": {}, "friction": {"payload_rel": 0.0, "links_rel": 0.0}, "inertia": {"friction_rel": 0.0}}
NAMES = ["pid", "atv", "pwa"]


def study(members: int = 32, out: str | None = None) -> dict[str, Any]:
    """The ensemble's verdicts per kind of model error (module doc)."""
    res: dict[str, Any] = {"members": members, "kinds": {}}
    with tempfile.TemporaryDirectory(prefix="testbed-error-types-") as tmp:
        for kind, plant in KINDS.items():
            data, _ = ensemble(None, members, NAMES, f"{out or tmp}/{kind}", plant=plant)
            e = data["ensemble"]
            res["kinds"][kind] = {"plant": plant, "verdict": e["verdict"], "median": {
                nm: e["ratio_to_pid"][nm]["median"] for nm in e["ratio_to_pid"]}}
    return res


def report(d: dict[str, Any]) -> str:
    """Per kind and controller: the median ratio to PID per axis and the verdict's counts."""
    axes = ("th1", "th2", "th3", "th4", "th5", "th6", "x", "y", "z")
    lines = [f"Ensemble of {d['members']} members per kind of model error: median ratio to PID per axis, and the "
             "verdict (b better, w worse, . undecided; the ensemble's rule)",
             f"{'':20s}" + " ".join(f"{a:>5s}" for a in axes) + "   better/worse/undecided"]
    for kind, k in d["kinds"].items():
        for nm, med in k["median"].items():
            v = k["verdict"][nm]
            marks = "".join({"better": "b", "worse": "w", "undecided": "."}[w] for w in v["axes"])
            lines.append(f"{kind + ' ' + nm:20s}" + " ".join(f"{m:5.2f}" for m in med)
                         + f"   {v['better']}/{v['worse']}/{v['undecided']} {marks}")
    return "\n".join(lines)


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--members", type=int, default=32, help="ensemble members per kind (default %(default)s)")
    args = ap.parse_args()
    d = study(args.members, None if args.out == ap.get_default("out") else args.out)
    emit(d, report(d), args.json)


if __name__ == "__main__":
    main()
