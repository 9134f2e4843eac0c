"""The main job: PID vs ATV vs PWA on the flexible-joint plant (thesis Table 5.1)."""

from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

import controllers
from testbed import metrics, record, sim, thesis
from testbed.scenario import default_plant, log, setup

THESIS_TABLE_5_1 = thesis.TABLE_5_1  # motor side rad (theta_1..6), Cartesian m (x, y, z)


def ratios_to_pid(results: dict[str, dict]) -> dict[str, dict[str, list[float]]]:
    """Per axis (theta_1..6, x, y, z): each MIMO controller's RMS over PID's, ours and the thesis's."""
    if "pid" not in results:
        return {}
    ours_pid = np.r_[results["pid"]["rms_theta"], results["pid"]["rms_xyz"]]
    out = {}
    for name, r in results.items():
        if name == "pid" or name not in THESIS_TABLE_5_1:
            continue
        ours = np.r_[r["rms_theta"], r["rms_xyz"]] / ours_pid
        th = np.array(THESIS_TABLE_5_1[name]) / np.array(THESIS_TABLE_5_1["pid"])
        out[name] = {"ours": ours.tolist(), "thesis": th.tolist()}
    return out


def ratio_table(ratios: dict[str, dict[str, list[float]]]) -> str:
    """The ratio rows of :func:`ratios_to_pid` as text (below 1: better than PID)."""
    lines = ["Ratio to PID per axis (< 1: better than PID), ours vs thesis Table 5.1:"]
    for name, r in ratios.items():
        for who in ("ours", "thesis"):
            lines.append(f"{name.upper() + '/PID ' + who:16s}" + " ".join(f"{v:7.2f}" for v in r[who][:6]) + "   "
                         + " ".join(f"{v:7.2f}" for v in r[who][6:]))
    return "\n".join(lines)


def gain_info(ctl: Any) -> dict[str, Any]:
    """Gain storage and singular-value ranges of a controller (eq. 5.27 comparability)."""
    if ctl.name == "pid":
        return {"gain_matrices": 2, "sigma_max_pos": [float(ctl.K_P.max())] * 2,
                "sigma_max_vel": [float(ctl.K_V.max())] * 2}
    syn = ctl.synthesis
    pos, vel = ("sigma_max_K1", "sigma_max_K2") if ctl.name == "atv" else ("sigma_max_Kpos", "sigma_max_Kvel")
    out = {"gain_matrices": int(syn["gain_matrices"]),
           "sigma_max_pos": [float(np.min(syn[pos])), float(np.max(syn[pos]))],
           "sigma_max_vel": [float(np.min(syn[vel])), float(np.max(syn[vel]))]}
    if ctl.name == "pwa":
        out["L"] = int(syn["L"])
    else:
        out["H"] = int(ctl.H)
    return out


def table(results: dict[str, dict], title: str) -> str:
    """Thesis Table 5.1 layout: rows controllers, columns theta_1..6 (rad), x y z (mm)."""
    head = "            " + " ".join(f"{'th' + str(i):>7s}" for i in range(1, 7)) + "   " + " ".join(
        f"{c + ' mm':>7s}" for c in "xyz")
    lines = [title, head]
    for name, r in results.items():
        th = " ".join(f"{v:7.4f}" for v in r["rms_theta"])
        xyz = " ".join(f"{1e3 * v:7.3f}" for v in r["rms_xyz"])
        lines.append(f"{name.upper():10s}  {th}   {xyz}")
    for name in results:
        if name in THESIS_TABLE_5_1:
            t = THESIS_TABLE_5_1[name]
            lines.append(f"{'thesis ' + name.upper():10s}  " + " ".join(f"{v:7.4f}" for v in t[:6]) + "   "
                         + " ".join(f"{1e3 * v:7.3f}" for v in t[6:]))
    return "\n".join(lines)


def compare(model: str | None, seed: int, rrd: str | None, names: list[str], spawn: bool = False
            ) -> tuple[dict, str]:
    """Plan (jerk, lam = 0.02), synthesize and run each controller on the same plant."""
    if rrd:
        record.check_writable(rrd)
    log("planning the near time-optimal trajectory (jerk, lam = 0.02) ...")
    st = setup(model)
    results: dict[str, dict] = {}
    runs = []
    for name in names:
        log(f"synthesizing {name} ...")
        ctl = controllers.make(name, st.robot, st.reference)
        run = sim.run(default_plant(st.robot, seed), ctl, st.reference, progress=True)
        res = metrics.summary(st.robot, run)
        res.update(gain_info(ctl))
        if name == "pwa":
            H = run.H
            res["fallback_fraction"] = float(run.diagnostics["fallback"][:H].mean())
            region = run.diagnostics["region"][:H]
            res["regions_visited"] = int(len(np.unique(region[region >= 0])))
        results[name] = res
        runs.append(run)
    data: dict[str, Any] = {"seed": seed, "t_f": st.plan.t_f, "variant": "jerk", "lam": 0.02,
                            "H": st.reference.H, "controllers": results}
    lines = [table(results, f"RMS tracking errors, jerk plan (t_f = {st.plan.t_f:.3f} s), plant seed {seed}")]
    ratios = ratios_to_pid(results)
    if ratios:
        data["ratios_to_pid"] = ratios
        lines += ["", ratio_table(ratios)]
    lines.append("")
    lines.append("          peak|u|/u_max (max joint)  acc overshoot m/s^2  gains stored  sigma_max pos / vel")
    for name, r in results.items():
        sp, sv = r["sigma_max_pos"], r["sigma_max_vel"]
        lines.append(f"{name.upper():8s}  {max(r['u_peak_ratio']):10.3f}                {r['acc_overshoot']:10.3f}"
                     f"          {r['gain_matrices']:6d}      [{sp[0]:.3g}, {sp[1]:.3g}] / [{sv[0]:.3g}, {sv[1]:.3g}]")
    if "pwa" in results:
        lines.append(f"PWA: L = {results['pwa']['L']} regions, fallback to PD on "
                     f"{100 * results['pwa']['fallback_fraction']:.1f} % of the trajectory ticks")
    if rrd:
        path = record.record(runs, st.robot.mj_model, rrd, labels=names, spawn=spawn)
        data["rrd"] = str(path)
        lines.append(f"recording: {path}  (replay: rerun {path})")
    return data, "\n".join(lines)


_CACHE: dict[tuple, Any] = {}  # per worker process: plan and synthesis once


def _one_seed(model: str | None, seed: int, names: list[str]) -> tuple[int, dict]:
    key = (model, tuple(names))
    if key not in _CACHE:
        st = setup(model)
        _CACHE[key] = (st, {n: controllers.make(n, st.robot, st.reference) for n in names})
    st, ctls = _CACHE[key]
    out = {}
    for name in names:
        ctl = ctls[name]
        if hasattr(ctl, "reset"):
            ctl.reset()
        run = sim.run(default_plant(st.robot, seed), ctl, st.reference)
        r = metrics.rms(run)
        out[name] = {"rms_theta": r["rms_theta"].tolist(), "rms_xyz": r["rms_xyz"].tolist(),
                     "u_peak_ratio": metrics.u_peak_ratio(run).tolist()}
    return seed, out


def robustness(model: str | None, seeds: int, jobs: int, names: list[str]) -> tuple[dict, str]:
    """The comparison over ``seeds`` perturbed plants (seeds 1..N), in parallel processes."""
    jobs = max(1, min(jobs, os.cpu_count() or 1, seeds))
    log(f"robustness study: {seeds} perturbed plants x {len(names)} controllers on {jobs} processes")
    per_seed: dict[int, dict] = {}
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        futs = [ex.submit(_one_seed, model, s, names) for s in range(1, seeds + 1)]
        for i, f in enumerate(as_completed(futs), 1):
            seed, res = f.result()
            per_seed[seed] = res
            bar = "#" * (30 * i // seeds)
            print(f"\r  [{bar:30s}] {i}/{seeds} plants", end="", file=sys.stderr, flush=True)
    print("", file=sys.stderr)
    stats: dict[str, dict] = {}
    for name in names:
        th = np.array([per_seed[s][name]["rms_theta"] for s in sorted(per_seed)])
        xyz = np.array([per_seed[s][name]["rms_xyz"] for s in sorted(per_seed)])
        stats[name] = {"rms_theta_mean": th.mean(0).tolist(), "rms_theta_std": th.std(0).tolist(),
                       "rms_xyz_mean": xyz.mean(0).tolist(), "rms_xyz_std": xyz.std(0).tolist()}
    wins: dict[str, dict[str, int]] = {"wrist": {n: 0 for n in names}, "cartesian": {n: 0 for n in names},
                                       "all_joints": {n: 0 for n in names}}
    for s in per_seed.values():
        wrist = {n: float(np.mean(s[n]["rms_theta"][3:])) for n in names}
        cart = {n: float(np.linalg.norm(s[n]["rms_xyz"])) for n in names}
        allj = {n: float(np.mean(s[n]["rms_theta"])) for n in names}
        for key, d in (("wrist", wrist), ("cartesian", cart), ("all_joints", allj)):
            wins[key][min(d, key=d.get)] += 1
    data = {"seeds": seeds, "stats": stats, "wins": wins,
            "per_seed": {str(k): v for k, v in sorted(per_seed.items())}}
    lines = [f"robustness over {seeds} perturbed plants: mean (std) of the RMS errors"]
    for name in names:
        m, sd = stats[name]["rms_theta_mean"], stats[name]["rms_theta_std"]
        mx, sx = stats[name]["rms_xyz_mean"], stats[name]["rms_xyz_std"]
        lines.append(f"{name.upper():5s} theta " + " ".join(f"{a:.4f}({b:.4f})" for a, b in zip(m, sd))
                     + "  xyz mm " + " ".join(f"{1e3 * a:.3f}({1e3 * b:.3f})" for a, b in zip(mx, sx)))
    for key, d in wins.items():
        lines.append(f"wins on {key:10s}: " + ", ".join(f"{n.upper()} {c}" for n, c in d.items()))
    return data, "\n".join(lines)
