"""The PWA certificate of Sec. 5.3.4 on the default PWA, the thesis's literal variant, the H-infinity variant and
the two toy studies' own PWA controllers.

Each row: the regions, the certificate's status and kind, the decay rate of V, the margin, the solver's gap
against numpy's, random switching's largest V(k+1)/V(k), the switched system's spectral radius and the solve
(:func:`controllers.pwa.certify`). Below the table: how far the regions' local models [A B] spread.

Run: python -m scenarios.certificates [--json]
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from scenarios.toys import toy_pwa
from testbed.experiment import Experiment, realize, synthesize_on

TOY_LABEL = "toy {} (the toy study's PWA, `scenarios.toys`; not the CLI's default)"
CASES = (("pwa", "pwa", {}), ("pwa-thesis", "pwa-thesis", {}), ("pwa, synthesis=hinf", "pwa", {"synthesis": "hinf"}))


def toy_cases() -> list[tuple[str, Any]]:
    """The toy rows' controllers: each toy study's own PWA (its weights and gamma, ``scenarios.toys``), which is
    not what ``testbed certify --robot toy_2dof`` synthesizes with the default options."""
    return [(TOY_LABEL.format(toy), toy_pwa(toy)[2]) for toy in ("1dof", "2dof")]


def row(label: str, ctl: Any) -> dict[str, Any]:
    """The certificate of ``ctl`` (:func:`controllers.pwa.certify`) and its checks, as data."""
    from controllers.pwa import certify

    c = certify(ctl)
    return {"label": label, "regions": c.regions, "status": c.status, "kind": c.kind, "decay_rate": c.decay_rate,
            "min_margin": c.min_margin, "relative_gap": c.check.get("relative_gap"),
            "max_V_ratio": c.check.get("max_V_ratio", float("nan")), "spectral_radius": c.check["spectral_radius"],
            "solver": c.solver, "solver_status": c.solver_status, "wall_s": c.wall_s}


def study() -> dict[str, Any]:
    """Every row's certificate, and the spread of the default PWA's regions' [A B] from region 1's (relative
    Frobenius)."""
    t0 = time.perf_counter()
    st = realize(Experiment())
    cases = [(label, synthesize_on(name, st.robot, st.reference, **opts)) for label, name, opts in CASES]
    cases += toy_cases()
    ctl = cases[0][1]
    AB = np.concatenate([ctl.A, ctl.B], axis=2)
    spread = np.linalg.norm(AB - AB[0], axis=(1, 2)) / np.linalg.norm(AB[0])
    return {"rows": [row(label, c) for label, c in cases], "max_region_spread": float(spread.max()),
            "seconds": time.perf_counter() - t0}


def row_text(r: dict[str, Any]) -> str:
    """One row of the table (the last cell: solver, status and time)."""
    gap = r["relative_gap"]
    return (f"| {r['label']} | {r['regions']} | {r['status']} | {r['kind']} | {r['decay_rate']:.3g} | "
            f"{r['min_margin']:.3g} | {'n/a' if gap is None else f'{gap:.1e}'} | {r['max_V_ratio']:.6f} | "
            f"{r['spectral_radius']:.6f} | {r['solver']} {r['solver_status']}, {r['wall_s']:.1f} s |")


def report(d: dict[str, Any]) -> str:
    """The table, a view of :func:`study`'s data alone (its JSON renders the same text)."""
    lines = ["| controller | regions | status | kind | decay rate of V (1/s) | margin | numpy vs solver | "
             "random switching: max V(k+1)/V(k) | spectral radius | solve |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [row_text(r) for r in d["rows"]]
    lines.append(f"\nThe regions' local `[A B]` differ from region 1's by up to {100 * d['max_region_spread']:.1f} % "
                 "(relative Frobenius; consecutive regions by about 1 %, the selection criterion).")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parser("the PWA certificate on the default study and the toys").parse_args(argv)
    d = study()
    emit(d, report(d), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
