"""Regenerate the generated sections of README.md from the code's own output.

Run: python -m benchmarks.readme   (after the benchmarks; it runs ``testbed compare`` itself)
Sections between ``<!-- BEGIN name -->`` and ``<!-- END name -->`` are replaced.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from benchmarks._util import RESULTS

ROOT = Path(__file__).resolve().parent.parent


def _replace(text: str, name: str, body: str) -> str:
    pat = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"README has no section {name}")
    return pat.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def compare_section() -> str:
    out = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--rrd", "compare.rrd"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return "```\n$ testbed compare\n" + out.rstrip() + "\n```"


def _run(args: list[str]) -> str:
    return subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout


def budget_section() -> str:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        out = _run(["-m", "testbed.cli", "budget", "--controllers", "pid,atv,pwa,tvlqr", "--png", "docs/budget.png",
                    "--out", d])
    return "```\n$ testbed budget --controllers pid,atv,pwa,tvlqr --png docs/budget.png\n" + out.rstrip() + "\n```"


def ablation_section() -> str:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        out = _run(["-m", "scenarios.coupling_ablation", "--out", d])
    return "```\n$ python -m scenarios.coupling_ablation\n" + out.rstrip() + "\n```"


def flexible_section() -> str:
    out = _run(["-m", "scenarios.flexible_reference", "--out", "docs"])
    return "```\n$ python -m scenarios.flexible_reference --out docs\n" + out.rstrip() + "\n```"


def planner_section() -> str:
    d = json.loads((RESULTS / "planner.json").read_text())
    lines = ["| N | time-optimal wall (Clarabel, repairs) | accel wall | jerk wall | t_f pure / accel / jerk (s) | "
             "max \\|u\\|/u_max at 1 kHz |", "|---|---|---|---|---|---|"]
    by = {(r["variant"], r["n"]): r for r in d["rows"]}
    sizes = sorted({r["n"] for r in d["rows"]})
    for n in sizes:
        p, a, j = by[("time-optimal", n)], by[("accel", n)], by[("jerk", n)]
        worst = max(r["servo_ratio"] for r in (p, a, j))
        lines.append(f"| {n} | {p['wall_s']:.3f} s ({p['solve_s']:.3f} s, {p['repairs']}) | "
                     f"{a['wall_s']:.3f} s | {j['wall_s']:.3f} s | {p['t_f']:.4f} / {a['t_f']:.4f} / {j['t_f']:.4f} | "
                     f"{worst:.7f} |")
    if 1200 in sizes and 4800 in sizes:
        growth = ", ".join(f"{v} {by[(v, 4800)]['wall_s'] / by[(v, 1200)]['wall_s']:.1f}x"
                           for v in ("time-optimal", "accel", "jerk"))
        lines.append(f"\nGrowth of the wall time from N = 1200 to 4800: {growth}.")
    fails = sum(r["failures"] for r in d["rows"])
    lines.append(f"Solver failures over all sizes and repeats: {fails}. Peer on the same path, viscous friction off "
                 "in both (toppra cannot model it), same run; ours grid-only (`servo_period=None`, limits at the "
                 "grid points as toppra) and ours feasible at 1 kHz (the default):\n")
    lines += ["| N | ours t_f grid-only / 1 kHz | toppra t_f | difference (grid-only) | ours wall grid-only / 1 kHz | "
              "toppra wall | ratio grid-only / 1 kHz |", "|---|---|---|---|---|---|---|"]
    for r in d["peer"]:
        lines.append(f"| {r['n']} | {r['grid_t_f']:.4f} / {r['servo_t_f']:.4f} s | {r['toppra_t_f']:.4f} s | "
                     f"{100 * r['t_f_rel_diff']:.2f} % | {r['grid_wall_s']:.3f} / {r['servo_wall_s']:.3f} s | "
                     f"{r['toppra_wall_s']:.3f} s | {r['ratio_grid']:.1f}x / {r['ratio_servo']:.1f}x |")
    return "\n".join(lines)


def sim_section() -> str:
    d = json.loads((RESULTS / "sim.json").read_text())
    c = json.loads((RESULTS / "compare.json").read_text()) if (RESULTS / "compare.json").exists() else None
    lines = ["| controller | synthesis | whole run | real-time factor | controller per tick (median) |",
             "|---|---|---|---|---|"]
    for n in [k for k in d if isinstance(d[k], dict) and "synthesis_s" in d[k]]:
        r = d[n]
        lines.append(f"| {n.upper()} | {r['synthesis_s']:.3f} s | {r['run_wall_s']:.2f} s for {d['sim_time_s']:.2f} s "
                     f"simulated | {r['real_time_factor']:.1f}x | {r['controller_us_per_tick_median']:.1f} us |")
    if "budget_3_controllers_s" in d:
        lines.append(f"\n`testbed budget` (PID, ATV, PWA; 15 runs, fresh folder): {d['budget_3_controllers_s']:.1f} s "
                     "(median of 3).")
    if c:
        lines.append(f"\n`testbed compare --json` in a fresh process: {c['compare_wall_s_median']:.1f} s "
                     f"(median of 3); `testbed compare --seeds 20`: {c['robustness_20_wall_s']:.1f} s on "
                     f"{d['machine']['cpu_count']} cores.")
    return "\n".join(lines)


def robustness_section() -> str:
    c = json.loads((RESULTS / "compare.json").read_text())
    rob = c["robustness"]
    lines = ["| controller | mean RMS theta_1..6 (rad) | mean RMS x, y, z (mm) | "
             "wins: wrist / Cartesian / all joints |", "|---|---|---|---|"]
    for n, s in rob["stats"].items():
        th = " ".join(f"{m:.4f}±{sd:.4f}" for m, sd in zip(s["rms_theta_mean"], s["rms_theta_std"]))
        xyz = " ".join(f"{1e3 * m:.2f}±{1e3 * sd:.2f}" for m, sd in zip(s["rms_xyz_mean"], s["rms_xyz_std"]))
        w = rob["wins"]
        lines.append(f"| {n.upper()} | {th} | {xyz} | {w['wrist'][n]} / {w['cartesian'][n]} / {w['all_joints'][n]} |")
    return f"Over {rob['seeds']} perturbed plants (seeds 1..{rob['seeds']}), mean ± std:\n\n" + "\n".join(lines)


def identify_section() -> str:
    d = json.loads((RESULTS / "identify.json").read_text())
    lab = ["th1", "th2", "th3", "th4", "th5", "th6", "x", "y", "z"]
    lines = ["| target | role | before | after | signs (entries >= 5 % of the row's diagonal) |",
             "|---|---|---|---|---|"]
    for key, after in d["fit"]["atv_gains"]["after"].items():
        before = d["fit"]["atv_gains"]["before"][key]
        for K in ("K1", "K2"):
            bad = after[K]["sign_mismatches"]
            lines.append(f"| ATV {K}(0), {key.replace('atv_', '').replace('eta', 'eta = ')} | fit | "
                         f"{before[K]['rel_fro']:.3f} | {after[K]['rel_fro']:.3f} | "
                         f"{'all agree' if not bad else 'differ at ' + ', '.join(str(tuple(e)) for e in bad)} |")
    for K, lab_k in (("K_pos", "K_1^pos"), ("K_vel", "K_1^vel")):
        a, b = d["validation"]["pwa_gains"]["after"][K], d["validation"]["pwa_gains"]["before"][K]
        bad = a["sign_mismatches"]
        lines.append(f"| PWA {lab_k} | validation | {b['rel_fro']:.3f} | {a['rel_fro']:.3f} | "
                     f"{'all agree' if not bad else 'differ at ' + ', '.join(str(tuple(e)) for e in bad)} |")
    pr = d["fit"]["pid_row"]
    lines += ["", "Closed-loop rows on the default plant (seed 0), ratio ours / thesis (PID: fit target; ATV, PWA: "
              "validation):", "", "| row | " + " | ".join(lab) + " |", "|---" * 10 + "|"]
    lines.append("| PID, before (mean of seeds " + ", ".join(map(str, pr["seeds"])) + ") | "
                 + " | ".join(f"{v:.2f}" for v in pr["before_ratio_mean"]) + " |")
    lines.append("| PID, after (mean of seeds) | " + " | ".join(f"{v:.2f}" for v in pr["after_ratio_mean"]) + " |")
    lines.append("| PID, after (seed 0) | " + " | ".join(f"{v:.2f}" for v in pr["after_ratio_seed0"]) + " |")
    for n in ("atv", "pwa"):
        row = d["validation"][f"{n}_row_ratio"]
        lines.append(f"| {n.upper()}, after (seed 0) | " + " | ".join(f"{v:.2f}" for v in row) + " |")
    t = d["timing"]
    lines.append(f"\nTime on {d['machine']['cpu_count']} cores: gain stage {t['stage1_s']:.0f} s "
                 f"({t['stage1_evaluations']} evaluations), PID stage {t['stage2_s']:.0f} s, whole identification "
                 f"{t['total_s']:.0f} s (`python -m benchmarks.identify`).")
    return "\n".join(lines)


def campaign_section() -> str:
    d = json.loads((RESULTS / "campaign.json").read_text())
    return (f"Throughput ({d['machine']['cpu_count']} cores, `python -m benchmarks.campaign`): {d['runs']} PID runs "
            f"in {d['campaign_s']:.1f} s on {d['jobs']} processes against {d['serial_s']:.1f} s for the serial loop "
            f"in the same run ({d['speedup']:.2f}x); results identical: {d['identical_results']}.")


def main() -> None:
    readme = ROOT / "README.md"
    text = readme.read_text()
    text = _replace(text, "compare", compare_section())
    text = _replace(text, "budget", budget_section())
    text = _replace(text, "ablation", ablation_section())
    text = _replace(text, "flexible", flexible_section())
    text = _replace(text, "planner", planner_section())
    text = _replace(text, "sim", sim_section())
    if (RESULTS / "compare.json").exists():
        text = _replace(text, "robustness", robustness_section())
    if (RESULTS / "campaign.json").exists():
        text = _replace(text, "campaign", campaign_section())
    if (RESULTS / "identify.json").exists():
        text = _replace(text, "identify", identify_section())
    readme.write_text(text)
    print("README.md updated")


if __name__ == "__main__":
    main()
