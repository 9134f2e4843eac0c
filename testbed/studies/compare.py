"""The main job: PID vs ATV vs PWA on the flexible-joint plant (thesis Table 5.1)."""

from __future__ import annotations

from typing import Any

import numpy as np

import controllers
from testbed import metrics, sim
from testbed.metrics import record
from testbed.studies import thesis
from testbed.studies.study import default_plant, log, setup

THESIS_TABLE_5_1 = thesis.TABLE_5_1  # motor side rad (theta_1..6), Cartesian m (x, y, z)


def ratios_to_pid(results: dict[str, dict]) -> dict[str, dict[str, list[float]]]:
    """Per axis (theta_1..6, x, y, z): each MIMO controller's RMS over PID's, ours and the thesis's."""
    if "pid" not in results:
        return {}
    from controllers import THESIS_ROW

    ours_pid = np.r_[results["pid"]["rms_theta"], results["pid"]["rms_xyz"]]
    out = {}
    for name, r in results.items():
        if name == "pid":
            continue
        ours = np.r_[r["rms_theta"], r["rms_xyz"]] / ours_pid
        th = np.array(THESIS_TABLE_5_1[THESIS_ROW[name]]) / np.array(THESIS_TABLE_5_1["pid"])
        out[name] = {"ours": ours.tolist(), "thesis": th.tolist()}
    return out


def ratio_table(ratios: dict[str, dict[str, list[float]]]) -> str:
    """The ratio rows of :func:`ratios_to_pid` as text (below 1: better than PID)."""
    lines = ["Ratio to PID per axis (< 1: better than PID), ours vs thesis Table 5.1:"]
    for name, r in ratios.items():
        for who in ("ours", "thesis"):
            lines.append(f"{name.upper() + '/PID ' + who:22s}" + " ".join(f"{v:7.2f}" for v in r[who][:6]) + "   "
                         + " ".join(f"{v:7.2f}" for v in r[who][6:]))
    return "\n".join(lines)


def gain_info(ctl: Any) -> dict[str, Any]:
    """Gain storage, sigma_max ranges and per-joint diagonal ratios to PID's K_P, K_V (eq. 5.27
    comparability, and the diagonal comparison it hides), from the controller's ``gains()``."""
    from controllers.base import K_P, K_V

    pos, vel = ctl.gains()
    sp = np.linalg.svd(pos, compute_uv=False)[:, 0]
    sv = np.linalg.svd(vel, compute_uv=False)[:, 0]
    out: dict[str, Any] = {
        "gain_matrices": 2 * len(pos),
        "sigma_max_pos": [float(sp.min()), float(sp.max())], "sigma_max_vel": [float(sv.min()), float(sv.max())],
        "diag_ratio_pos": (np.median(np.diagonal(pos, axis1=1, axis2=2), axis=0) / np.array(K_P)).tolist(),
        "diag_ratio_vel": (np.median(np.diagonal(vel, axis1=1, axis2=2), axis=0) / np.array(K_V)).tolist(),
    }
    syn = getattr(ctl, "synthesis", {})
    if "L" in syn:
        out["L"] = int(syn["L"])
    if hasattr(ctl, "H"):
        out["H"] = int(ctl.H)
    return out


def comparability_table(results: dict[str, dict]) -> str:
    """Per controller: median diagonal gains over PID's (position, speed) and the sigma_max ranges."""
    lines = ["Comparability: median diag(K_pos)/K_P and diag(K_vel)/K_V per joint; sigma_max ranges",
             "                pos: " + " ".join(f"{'j' + str(i):>5s}" for i in range(1, 7)) + "   vel: "
             + " ".join(f"{'j' + str(i):>5s}" for i in range(1, 7)) + "   sigma_max pos / vel"]
    for name, r in results.items():
        sp, sv = r["sigma_max_pos"], r["sigma_max_vel"]
        lines.append(f"{name.upper():15s} " + " ".join(f"{v:5.2f}" for v in r["diag_ratio_pos"]) + "        "
                     + " ".join(f"{v:5.2f}" for v in r["diag_ratio_vel"])
                     + f"   [{sp[0]:.3g}, {sp[1]:.3g}] / [{sv[0]:.3g}, {sv[1]:.3g}]")
    return "\n".join(lines)


def table(results: dict[str, dict], title: str) -> str:
    """Thesis Table 5.1 layout: rows controllers, columns theta_1..6 (rad), x y z (mm)."""
    head = "            " + " ".join(f"{'th' + str(i):>7s}" for i in range(1, 7)) + "   " + " ".join(
        f"{c + ' mm':>7s}" for c in "xyz")
    lines = [title, head]
    for name, r in results.items():
        th = " ".join(f"{v:7.4f}" for v in r["rms_theta"])
        xyz = " ".join(f"{1e3 * v:7.3f}" for v in r["rms_xyz"])
        lines.append(f"{name.upper():10s}  {th}   {xyz}")
    from controllers import THESIS_ROW

    for name in dict.fromkeys(THESIS_ROW[n] for n in results):
        if name in THESIS_TABLE_5_1:
            t = THESIS_TABLE_5_1[name]
            lines.append(f"{'thesis ' + name.upper():10s}  " + " ".join(f"{v:7.4f}" for v in t[:6]) + "   "
                         + " ".join(f"{1e3 * v:7.3f}" for v in t[6:]))
    return "\n".join(lines)


def compare(model: str | None, seed: int, rrd: str | None, names: list[str], spawn: bool = False,
            options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid") -> tuple[dict, str]:
    """Plan (jerk, lam = 0.02), synthesize and run each controller on the same plant.

    ``options``: controller config fields per controller name (``-o CTL.FIELD=VALUE``).
    """
    options = options or {}
    if rrd:
        record.check_writable(rrd)
    log(f"planning the near time-optimal trajectory (jerk, lam = 0.02; {reference} reference) ...")
    st = setup(model, reference=reference)
    results: dict[str, dict] = {}
    runs = []
    for name in names:
        log(f"synthesizing {name} ...")
        ctl = controllers.make(name, st.robot, st.reference, **options.get(name, {}))
        run = sim.run(default_plant(st.robot, seed), ctl, st.reference, progress=True)
        res = metrics.summary(st.robot, run)
        res.update(gain_info(ctl))
        if "fallback" in run.diagnostics:  # a scheduled controller: how the regions were used
            H = run.H
            res["fallback_fraction"] = float(run.diagnostics["fallback"][:H].mean())
            region = run.diagnostics["region"][:H]
            res["regions_visited"] = int(len(np.unique(region[region >= 0])))
        results[name] = res
        runs.append(run)
    data: dict[str, Any] = {"seed": seed, "t_f": st.plan.t_f, "variant": "jerk", "lam": 0.02, "reference": reference,
                            "H": st.reference.H, "controllers": results}
    lines = [table(results, f"RMS tracking errors, jerk plan (t_f = {st.plan.t_f:.3f} s), plant seed {seed}")]
    ratios = ratios_to_pid(results)
    if ratios:
        data["ratios_to_pid"] = ratios
        lines += ["", ratio_table(ratios)]
    lines += ["", comparability_table(results), ""]
    lines.append("             peak|u|/u_max (max joint)  acc overshoot m/s^2  gains stored")
    for name, r in results.items():
        lines.append(f"{name.upper():11s}  {max(r['u_peak_ratio']):10.3f}                {r['acc_overshoot']:10.3f}"
                     f"          {r['gain_matrices']:6d}")
    for name, r in results.items():
        if "fallback_fraction" in r:
            lines.append(f"{name.upper()}: L = {r['L']} regions, fallback to PD on "
                         f"{100 * r['fallback_fraction']:.1f} % of the trajectory ticks")
    if rrd:
        path = record.record(runs, st.robot.mj_model, rrd, labels=names, spawn=spawn)
        data["rrd"] = str(path)
        lines.append(f"recording: {path}  (replay: rerun {path})")
    return data, "\n".join(lines)


def robustness(model: str | None, seeds: int, jobs: int, names: list[str], out: str = "out/compare-seeds",
               backend: str = "local", address: str | None = None,
               options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid") -> tuple[dict, str]:
    """The comparison over ``seeds`` perturbed plants (seeds 1..N): a campaign into ``out``."""
    from testbed.studies import campaign

    log(f"robustness study: {seeds} perturbed plants x {len(names)} controllers ({backend}, {jobs} jobs)")
    specs = campaign.expand(list(range(1, seeds + 1)), names, options=options, reference=reference, model=model)
    res = campaign.run_campaign(specs, out, backend=backend, jobs=jobs, address=address)
    summ = campaign.summarize(res.rows)
    stats: dict[str, dict] = {}
    for name in names:
        st = summ["stats"].get(name)
        if st is None:
            continue
        stats[name] = {"rms_theta_mean": st["mean"][:6], "rms_theta_std": st["std"][:6],
                       "rms_xyz_mean": st["mean"][6:], "rms_xyz_std": st["std"][6:]}
    per_seed: dict[str, dict] = {}
    for r in res.rows:
        if r["error"]:
            continue
        per_seed.setdefault(str(r["seed"]), {})[r["controller"]] = {
            "rms_theta": [r[f"rms_theta_{i}"] for i in range(1, 7)], "rms_xyz": [r[f"rms_{a}"] for a in "xyz"],
            "u_peak_ratio": [r[f"u_peak_ratio_{i}"] for i in range(1, 7)]}
    data = {"seeds": seeds, "stats": stats, "wins": summ["wins"], "per_seed": per_seed, **res.json()}
    human = f"robustness over {seeds} perturbed plants (table {res.table})\n" + campaign.summary_table(summ)
    return data, human
