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
    lines = ["| N | variant | method | wall (solver, repairs) | t_f (s) | max \\|u\\|/u_max at 1 kHz | status |",
             "|---|---|---|---|---|---|---|"]
    by = {(r["variant"], r["method"], r["n"]): r for r in d["rows"]}
    sizes = sorted({r["n"] for r in d["rows"]})
    cases = [(r["variant"], r["method"]) for r in d["rows"] if r["n"] == sizes[0]]
    for n in sizes:
        for v, m in cases:
            r = by[(v, m, n)]
            lines.append(f"| {n} | {v} | {m} | {r['wall_s']:.3f} s ({r['solve_s']:.3f} s, {r['repairs']}) | "
                         f"{r['t_f']:.4f} | {r['servo_ratio']:.7f} | {r['status']} |")
    if 1200 in sizes and 4800 in sizes:
        growth = ", ".join(f"{v} ({m}) {by[(v, m, 4800)]['wall_s'] / by[(v, m, 1200)]['wall_s']:.1f}x"
                           for v, m in cases)
        lines.append(f"\nGrowth of the wall time from N = 1200 to 4800: {growth}.")
    fails = sum(r["failures"] for r in d["rows"])
    lines.append(f"Solver failures over all sizes and repeats: {fails}. Peer on the same path, viscous friction off "
                 "in both (toppra cannot model it), same run; ours grid-only (`servo_period=None`, limits at the "
                 "grid points as toppra) and ours feasible at 1 kHz (the default):\n")
    lines += ["| N | toppra t_f, wall | reach grid-only / 1 kHz: t_f, wall, ratio | SOCP grid-only / 1 kHz: t_f, "
              "wall, ratio |", "|---|---|---|---|"]
    for r in d["peer"]:
        cells = []
        for m in ("reach", "socp"):
            cells.append(f"{r[m + '_grid_t_f']:.4f} / {r[m + '_servo_t_f']:.4f} s, {r[m + '_grid_wall_s']:.3f} / "
                         f"{r[m + '_servo_wall_s']:.3f} s, {r['ratio_' + m + '_grid']:.1f}x / "
                         f"{r['ratio_' + m + '_servo']:.1f}x")
        lines.append(f"| {r['n']} | {r['toppra_t_f']:.4f} s, {r['toppra_wall_s']:.4f} s | {cells[0]} | {cells[1]} |")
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
