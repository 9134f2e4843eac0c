"""Why the ATV K(0) pairs stay above 0.10 (README Identification): the experiment that isolates it.

1. **The effective home model alone** (48 free home quantities, no physics; the search box of
   :class:`testbed.identify.home.Coordinates` only), fitted at three stated weightings: the four ATV
   matrices alone (weight 1 each, PWA 0), the PWA pair alone (1 each, ATV 0), and all six at weight 1;
   at every start of a widened family (rest 0, 10, 30 and 100 ms; time x0.8, x1.25, and the planned
   duration against the thesis's, which the default plan now runs at). Each fit's link-side friction is
   set against its own cited bound: the viscous ``D_v`` against ``q_i.viscous``'s, the Coulomb ``F_C``
   (which ``satur`` linearizes as ``F_C G dsatur(0)``) against ``q_i.coulomb``'s.
2. **The physical fit with its bounds relaxed** (rotor inertias 1e-5..1e-2 kg m^2, friction 10x wider, link
   masses and second moments 5x wider): whether any cited range is what holds K(0) back.

The conclusion line says whether the ATV matrices can be met within 0.10 together with the PWA pair, and
if not, which friction leaves its cited range in the fits that meet them.

Run: python -m scenarios.identify_k0_floor [--json]   (several minutes on 2 cores)
"""

from __future__ import annotations

import dataclasses
from typing import Any

from scenarios._common import emit, parser


def relaxed(prior: Any, match: Any, bounds: Any) -> Any:
    """The prior with the bounds of the parameters ``match(name)`` replaced by ``bounds(param)``."""
    params = [dataclasses.replace(p, lo=bounds(p)[0], hi=bounds(p)[1]) if match(p.name) else p for p in prior.params]
    return dataclasses.replace(prior, params=tuple(params))


ATV = ("atv_k1_eta25", "atv_k2_eta25", "atv_k1_eta5", "atv_k2_eta5")
PWA = ("pwa_kpos_1", "pwa_kvel_1")
WEIGHTINGS = {"ATV only": dict.fromkeys(ATV, 1.0) | dict.fromkeys(PWA, 0.0),
              "PWA only": dict.fromkeys(ATV, 0.0) | dict.fromkeys(PWA, 1.0),
              "all six": dict.fromkeys(ATV + PWA, 1.0)}
GOAL = 0.10  # the relative Frobenius error the issue asks of every printed matrix


def family(plan: Any) -> tuple[Any, ...]:
    """The widened family of starts: longer rests, and the planned duration beside the thesis's."""
    from testbed.identify.home import Start

    planned = 1.0 / getattr(plan, "time_scale", 1.0)
    return (Start(), Start(0.010), Start(0.030), Start(0.100), Start(0.0, 0.8), Start(0.0, 1.25),
            Start(0.0, round(planned, 4)))


def study(relax: bool = True, starts: int | None = None) -> dict[str, Any]:
    """Parts 1 and 2 (``relax``) of the module doc; ``starts``: only the first of the widened family's starts."""
    from testbed.identify import _plan, load_prior
    from testbed.identify import home as H
    from testbed.identify import stage1 as S1
    from testbed.identify.params import ModelParams
    from testbed.model.robot import Robot
    from testbed.util import dsatur

    prior = load_prior()
    robot = Robot.load()
    mp = ModelParams(robot, prior)
    r0 = mp.robot_of(prior.values())
    plan0 = _plan(r0)
    n = robot.n
    visc_hi = [prior[f"q{i + 1}.viscous"].hi for i in range(n)]
    coul_hi = [prior[f"q{i + 1}.coulomb"].hi for i in range(n)]
    coords = H.Coordinates(H.home_of(r0))
    tg = H.targets_of(robot)
    out: dict[str, Any] = {"weightings": {}, "viscous_bound": visc_hi, "coulomb_bound": coul_hi, "relaxed": {}}
    for wname, weights in WEIGHTINGS.items():
        rows: dict[str, Any] = {}
        z = None
        for s in family(plan0)[:starts]:
            d = H.speed_profile(plan0, r0, s)
            f = H.fit_home(coords, d, tg.weighted(weights), z_start=z)
            z = f.z if z is None else z  # later starts begin at the nominal start's answer
            p = H.predict([f.home], d, tg)
            errs = {t: H.rel_fro(p[t][0], tg.printed[t]) for t in H.TARGETS}
            fitted = [t for t, w in weights.items() if w > 0]
            rows[s.label] = {
                "errors": errs, "max_fitted": max(errs[t] for t in fitted), "status": f.status,
                "D_v": f.home.D_v.tolist(), "F_C": f.home.F_C.tolist(),
                "satur_coulomb": (f.home.F_C * f.home.G * float(dsatur(0.0, H.PWA_ETA))).tolist(),
                "viscous_over": [i + 1 for i in range(n) if f.home.D_v[i] > visc_hi[i]],
                "coulomb_over": [i + 1 for i in range(n) if f.home.F_C[i] > coul_hi[i]]}
        out["weightings"][wname] = rows
    both = out["weightings"]["all six"]
    best = min(both, key=lambda k: both[k]["max_fitted"])
    out["best_all_six"] = {"start": best, **both[best]}
    met = [k for k, r in both.items() if r["max_fitted"] <= GOAL]
    inside = [k for k in met if not both[k]["viscous_over"] and not both[k]["coulomb_over"]]
    if inside:
        out["conclusion"] = (f"the ATV matrices and the PWA pair can be met within {GOAL} together with every friction "
                             f"inside its cited range (start {inside[0]}): fit them")
    elif met:
        over = sorted({(kind, j) for k in met for kind in ("viscous", "coulomb") for j in both[k][f"{kind}_over"]})
        r = both[best]
        out["conclusion"] = (
            f"met within {GOAL} together at {len(met)} of {len(both)} starts (best {best}, max {r['max_fitted']:.3f}) "
            "only with " + ", ".join(f"joint {j}'s {kind} friction" for kind, j in over) + " above its cited bound "
            "(D_v " + " ".join(f"{v:.4g}" for v in r["D_v"]) + " Nm s/rad against "
            + " ".join(f"{v:.4g}" for v in visc_hi) + "): these are the parameters that would have to leave their "
            "cited ranges; the physical fit keeps them inside and is not fitted to the ATV pairs")
    else:
        atv = out["weightings"]["ATV only"]
        met = [k for k, r in atv.items() if r["max_fitted"] <= GOAL]
        over = sorted({(kind, j) for k in met for kind in ("viscous", "coulomb") for j in atv[k][f"{kind}_over"]})
        out["conclusion"] = (
            f"not met together: best max error {both[best]['max_fitted']:.3f} over the six (start {best}); the ATV "
            f"matrices alone are met within {GOAL} at {len(met)} of {len(atv)} starts"
            + (", where " + ", ".join(f"joint {j}'s {kind} friction" for kind, j in over)
               + " leaves its cited range" if over else
               ", every friction inside its cited range there: the PWA pair and the ATV matrices disagree about "
               "the same home quantities, not about a bound"))
    if relax:
        d = H.speed_profile(plan0, r0, H.FAMILY[0])
        est = H.estimate_home(plan0, r0, tg)
        cases = {
            "as cited": prior,
            "rotors 1e-5..1e-2": relaxed(prior, lambda n: ".J_m" in n, lambda p: (1e-5, 1e-2)),
            "friction 10x wider": relaxed(prior, lambda n: "viscous" in n or "coulomb" in n,
                                          lambda p: (p.lo / 10, p.hi * 10)),
            "masses, inertias 5x wider": relaxed(prior, lambda n: ".mass" in n or ".sigma" in n,
                                                 lambda p: (p.lo / 5, p.hi * 5)),
        }
        for name, pr in cases.items():
            m = ModelParams(robot, pr)
            s1 = S1.fit_physical(m, est, d)
            v = pr.values()
            v[m.positions(s1.names)] = s1.value
            h = H.home_of(m.robot_of(v))
            p = H.predict([h], d, tg)
            out["relaxed"][name] = {"status": s1.status,
                                    "errors": {t: H.rel_fro(p[t][0], tg.printed[t]) for t in H.TARGETS},
                                    "at_bound": len(s1.at_bound)}
    return out


def main(argv: list[str] | None = None) -> int:
    p = parser("why the ATV K(0) pairs stay above 0.10")
    p.add_argument("--no-relax", action="store_true", help="skip part 2, the relaxed physical fits")
    args = p.parse_args(argv)
    res = study(relax=not args.no_relax)
    emit(res, report(res), args.json)
    return 0


def report(res: dict[str, Any]) -> str:
    """The study's text, a view of :func:`study`'s data alone (its JSON renders the same text)."""
    lines = ["effective home model alone: relative Frobenius error per printed matrix at each weighting and start; "
             "link-side friction against its cited bound"]
    for wname, rows in res["weightings"].items():
        lines.append(f"{wname}:")
        for label, r in rows.items():
            lines.append(f"  {label:24s} " + " ".join(f"{t} {e:.3f}" for t, e in r["errors"].items())
                         + f" | D_v over bound: {r['viscous_over'] or 'none'}, F_C over bound: "
                         f"{r['coulomb_over'] or 'none'}")
    lines.append("  bounds (link side): viscous " + " ".join(f"{v:.4g}" for v in res["viscous_bound"])
                 + " Nm s/rad; Coulomb " + " ".join(f"{v:.4g}" for v in res["coulomb_bound"]) + " Nm")
    b = res["best_all_six"]
    lines.append(f"  all six, best start {b['start']}: D_v " + " ".join(f"{v:.4g}" for v in b["D_v"])
                 + "; F_C G dsatur(0) " + " ".join(f"{v:.4g}" for v in b["satur_coulomb"]))
    if res["relaxed"]:
        lines.append("physical fit with relaxed bounds, nominal start:")
        for name, r in res["relaxed"].items():
            lines.append(f"  {name:26s} status {r['status']}, "
                         + " ".join(f"{t} {e:.3f}" for t, e in r["errors"].items()) + f", {r['at_bound']} at a bound")
    lines.append("conclusion: " + res["conclusion"])
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
