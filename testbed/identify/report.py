"""The identification's report: the human text of ``testbed identify`` and the provenance table of
``models/m16ib/README.md``."""

from __future__ import annotations

from typing import Any

import numpy as np

PROVENANCE_BEGIN = "<!-- BEGIN identified -->"  # the provenance table's block in a model folder's README
PROVENANCE_END = "<!-- END identified -->"



def _g(v: float) -> str:
    return f"{v:.4g}"


def human(res: dict[str, Any]) -> str:
    """The identification report as text."""
    out = [f"identification of {res['model']} from the prior {res['prior']}"]
    out.append("targets: relative Frobenius error at the nominal start [band over the starts], sign mismatches "
               "(entries >= 5 % of their row's diagonal)")
    for name, t in res["targets"].items():
        if name.startswith("row"):
            continue
        out.append(f"  {name:14s} {t['role']:10s} {t['error']:.3f} [{t['band'][0]:.3f}, {t['band'][1]:.3f}] "
                   f"best: {t['best_start']:22s} signs {t['sign_mismatches'] or 'ok'}")
    lab = "th1 th2 th3 th4 th5 th6 x y z".split()
    out.append("closed-loop rows, ratio ours / Table 5.1 (joints in rad at the joint): "
               + " ".join(f"{c:>6s}" for c in lab))
    t = res["targets"]["row_pid"]
    out.append("  PID (fit, stage 2's plant: exact encoders) " + " ".join(f"{v:6.2f}" for v in t["ratio_seeds_mean"]))
    out.append("  PID (default plant, seed 0)                " + " ".join(f"{v:6.2f}" for v in t["ratio_seed0"]))
    for n in ("atv", "pwa"):
        out.append(f"  {n.upper()} (validation, default plant)           " + " ".join(
            f"{v:6.2f}" for v in res["targets"][f"row_{n}"]["ratio"]))
    h = res["home"]
    out.append("stage 1a, home quantities (value +- 90 % half-width), fits per start (status, evaluations):")
    out.append("  " + "; ".join(f"{f['start']}: {f['status']}, {f['nfev']}" for f in h["fits"]))
    for nm, v, hw in zip(h["names"], h["value"], h["half"]):
        if nm.startswith(("M_m[1,1]", "M_m[2,2]", "M_m[3,3]", "M_m[4,4]", "M_m[5,5]", "M_m[6,6]", "K_g[2,2]",
                          "K_g[3,3]", "K_g[5,5]", "D_v", "F_C")):
            out.append(f"  {nm:10s} {_g(v):>10s} +- {_g(hw)}")
    s1 = res["stage1"]
    out.append(f"stage 1b: status {s1['status']} ({s1['message']}), {s1['nfev']} evaluations, "
               f"cost {s1['cost0']:.4g} -> "
               f"{s1['cost']:.4g}; the data fix {s1['fixed']} of {s1['of']} parameter combinations:")
    for c in s1["fixed_combinations"][:8]:
        out.append(f"  sigma {c['singular_value']:8.3g}: "
                   + ", ".join(f"{k} {v:+.2f}" for k, v in c["parameters"].items()))
    c = res.get("stage1c")
    if c:
        out.append(f"stage 1c (the thesis's travel times on the folder's path): status {c['status']} ({c['message']}), "
                   f"{c['nfev']} evaluations, cost {c['cost0']:.4g} -> {c['cost']:.4g}; alpha "
                   + ", ".join(f"{a:.3f}" for a in c["alpha"]) + " standard deviations; time / thesis "
                   + " ".join(f"{t:.3f}" for t in c["time_ratio"]) + f"; speed wall {max(c['speed_wall']):.3g}; "
                   f"stage 1b's data cost {c['stage1b_at_answer']['data_cost']:.4g} -> "
                   f"{c['stage1b_at_moved']['data_cost']:.4g}")
        out.append("  moved by more than 0.1 sd: " + "; ".join(f"{k} {a:.4g} -> {b:.4g} ({m:+.2f} sd)"
                                                              for k, (a, b, m) in c["moved"].items()))
    s2 = res["stage2"]
    near = sum(bool(st["consistent"]) for st in s2["starts"])
    out.append(f"stage 2: {s2['status']}, {s2['iterations']} evaluations over {len(s2['starts'])} starts, {near} "
               "within the 90 % cost threshold of the least (held in the intervals); spread of their log K: "
               + " ".join(f"{v:.3f}" for v in s2["spread"]))
    for st in s2["starts"]:
        held = ", held in the intervals" if st["consistent"] else ""
        out.append(f"  start: cost {st['cost']:.4g}, {st['iterations']} evaluations, "
                   f"{'converged' if st['converged'] else 'not converged'} ({st['status']}){held}")
    for i, (k, iv) in enumerate(zip(s2["K"], s2["interval"])):
        out.append(f"  spring{i + 1}.K {k:10.4g} Nm/rad [{iv[0]:.4g}, {iv[1]:.4g}]")
    out.append(delta_line(res))
    if "K_I" in res:
        out.append(ki_line(res))
    idf = s2.get("identifiability")
    if idf:
        sv = np.asarray(idf["singular_values"])
        out.append(f"identifiability: the nine entries fix {idf['fixed']} of {len(idf['names'])} combinations better "
                   "than their priors (singular values of the prior-scaled Jacobian: "
                   + " ".join(f"{v:.3g}" for v in sv) + "); the largest:")
        for s, v in list(zip(sv, idf["directions"]))[:4]:
            k = np.argsort(-np.abs(np.asarray(v)))[:3]
            out.append(f"  sigma {s:8.3g}: " + ", ".join(f"{idf['names'][i]} {v[i]:+.2f}" for i in k))
    out.append("parameters at a bound (with their conditional profiles in the JSON): "
               + (", ".join(p["name"] for p in res["parameters"] if p["at_bound"]) or "none"))
    out.append("physical consistency: " + ("ok" if not res["consistency"] else "; ".join(res["consistency"])))
    tm = res["timing"]
    out.append(f"time: stage 1a {tm['stage1a_s']:.1f} s, 1b {tm['stage1b_s']:.1f} s, "
               f"1c {tm.get('stage1c_s', 0.0):.1f} s, 2 {tm['stage2_s']:.1f} s, "
               f"total {tm['total_s']:.1f} s")
    return "\n".join(out)


def provenance_table(res: dict[str, Any]) -> str:
    """Markdown table of every parameter (prior, identified, interval, bounds, source), for the robot folder's
    ``README.md``."""
    tm = res["timing"]
    lines = [PROVENANCE_BEGIN,
             f"Generated by `testbed identify --write` ({tm['total_s']:.0f} s on 2 cores) from `prior.json`. "
             "Interval: 90 %. *bound*: within 1 % of a bound (its range in log scale for positive quantities): a "
             "finding about the model, with its profile in `testbed identify --json`.",
             "",
             "| parameter | unit | prior | identified | 90 % interval | bounds | source |",
             "|---|---|---|---|---|---|---|"]
    for p in res["parameters"]:
        flag = " *bound*" if p["at_bound"] else ""
        iv = p["interval"]
        lines.append(f"| `{p['name']}`{flag} | {p['unit']} | {_g(p['prior'])} | {_g(p['value'])} | "
                     f"[{_g(iv[0])}, {_g(iv[1])}] | [{_g(p['bounds'][0])}, {_g(p['bounds'][1])}] | {p['source']} |")
    d = res["damping_ratio"]
    lines += ["", f"Spring damping: `D_k = 2 zeta sqrt(K I_link)` with zeta = {d['value']:.4g} (range "
              f"{d['lo']:.4g}..{d['hi']:.4g}, `models/m16ib/prior.json`). " + delta_line(res) + " (stage 2, "
              "fitted with the stiffness to PID's whole row of Table 5.1; the default plant applies each as it is, a "
              "seed k >= 1 draws each uniformly in its interval).",
              PROVENANCE_END]
    return "\n".join(lines)


def delta_line(res: dict[str, Any]) -> str:
    """Delta's factors with their 90 % intervals and prior scales, in words."""
    dl = res["delta"]
    scales = dl.get("prior_scale", [None] * len(dl["names"]))
    parts = [f"{nm} {100 * v:+.3g} % [{100 * a:+.3g}, {100 * b:+.3g}]" + (f" (prior {100 * s:.0f} %)" if s else "")
             for nm, v, (a, b), s in zip(dl["names"], dl["value"], dl["interval"], scales)]
    bound = dl.get("at_bound") or []
    return ("Model error Delta (signed relative factor, 90 % interval): " + ", ".join(parts)
            + ("; at a bound: " + ", ".join(bound) if bound else ""))


def ki_line(res: dict[str, Any]) -> str:
    """K_I's identified scale over the rule (a nuisance unknown of stage 2), in words."""
    k = res["K_I"]
    lo, hi = k["interval"]
    spread = max(k["starts"]) / min(k["starts"])
    return (f"K_I (nuisance, not printed in the thesis): the rule 2 K_P x {k['scale']:.3g} [{lo:.3g}, {hi:.3g}] "
            f"(prior: a factor of {np.exp(k['prior_log_scale']):.3g} in log about the rule; fit bounds "
            f"{k['bounds'][0]:.3g}..{k['bounds'][1]:.3g}{', at a bound' if k['at_bound'] else ''}; the starts' "
            f"answers span a factor of {spread:.3g})")


def jsonable_result(res: dict[str, Any]) -> dict[str, Any]:
    """The identification result without the model text (the JSON of ``testbed identify``)."""
    out = {k: v for k, v in res.items() if k not in ("xml", "posterior")}
    out["targets"] = {k: {kk: vv for kk, vv in v.items() if kk != "prediction"} for k, v in res["targets"].items()}
    return out


__all__ = ["delta_line", "human", "jsonable_result", "ki_line", "provenance_table"]
