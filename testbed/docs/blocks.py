"""Every generated block of README.md and docs/*.md: the file that holds it, the result it renders and the
command that makes that result.

Three kinds of block (:class:`Block`):

- ``study``: its result is ``docs/results/<name>.json`` (:mod:`testbed.docs.result_files`), the JSON its command
  prints with ``--json``; the block is the study's own text view of that data (the function the study prints with).
- ``file``: its result is a file a benchmark or a study writes itself (``benchmarks/results/*.json``,
  ``models/m16ib/comparison.json``'s siblings); the block renders it.
- ``code``: made from the code itself (the registry of experiments).

Rendering reads files only (no study runs), so a test renders every block and compares it with the docs.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from testbed.docs.result_files import OUT, ROOT, load, machine_line, path_of

BENCH = ROOT / "benchmarks" / "results"
AXES9 = ["th1", "th2", "th3", "th4", "th5", "th6", "x", "y", "z"]


@dataclass(frozen=True)
class Block:
    """One generated block.

    Attributes
    ----------
    name : str
        The block's name (``<!-- BEGIN name -->``).
    file : str
        The file that holds it, relative to the repository.
    kind : str
        ``study``, ``file`` or ``code`` (module doc).
    render : callable
        The loaded result (``study``: its envelope; ``file``: the file's JSON; ``code``: None) -> the block's body.
    command : tuple of str
        What makes the result (arguments after ``python``; ``{out}``: a temporary folder); empty for ``code``.
    result : str or None
        ``file`` blocks: their result file, relative to the repository; ``study``: None (``docs/results/<name>.json``);
        ``from_block``: a study block whose result this one renders (the README's conclusion, the ensemble's).
    env_drop : tuple of str
        Environment variables the command runs without (the compare block: the user's cache folder as a user has
        it).
    """

    name: str
    file: str
    kind: str
    render: Callable[[Any], str]
    command: tuple[str, ...] = ()
    result: str | None = None
    env_drop: tuple[str, ...] = field(default=())

    def result_path(self) -> Path | None:
        """The result file this block renders (None: a ``code`` block)."""
        if self.kind == "code":
            return None
        if self.kind == "study":
            return path_of(self.result or self.name)
        return ROOT / str(self.result)

    def body(self) -> str:
        """The block's text now, rendered from its committed result."""
        p = self.result_path()
        return self.render(None if p is None else load(p)).rstrip()


def fenced(shown: str, text: str) -> str:
    """A command's text as the docs show it: the command as typed, its output, in a fence."""
    return f"```\n$ {shown}\n{text.rstrip()}\n```"


def robot_at(model: str | None) -> Any:
    """The robot of a result's model field (relative to the repository, or None: the shipped M-16iB)."""
    from testbed.model.robot import Robot

    return Robot.load(None if model is None else str(ROOT / model) if not Path(model).is_absolute() else model)


# ---- study blocks -----------------------------------------------------------------------------------------------
def _compare(shown: str) -> Callable[[dict], str]:
    def render(env: dict) -> str:
        from testbed.studies.compare import render as text

        d = env["data"]
        return fenced(shown, text(d, robot_at(d["robot"])))

    return render


def _script(module: str, shown_args: str = "") -> Callable[[dict], str]:
    """A scenario script's block: its ``report`` of the committed data, under ``python -m scenarios.MODULE``."""

    def render(env: dict) -> str:
        import importlib

        text = importlib.import_module(f"scenarios.{module}").report(env["data"])
        return fenced(f"python -m scenarios.{module}{shown_args}", text)

    return render


def budget(env: dict) -> str:
    """The budget block: ``testbed budget``'s ladder and plot line, from its committed result."""
    from testbed.studies.budget import render

    return fenced("testbed budget --controllers pid,atv,pwa,tvlqr --png docs/budget.png", render(env["data"]))


def ensemble(env: dict) -> str:
    """The ensemble block: the table and verdict of ``testbed compare --ensemble 32``, with its wall time."""
    from testbed.studies.ensemble import render

    return (fenced("testbed compare --ensemble 32", render(env["data"])) + "\n\n"
            f"({env['wall_s']:.0f} s on {env['machine']['cpu_count']} cores, fresh folder.)")


def info(env: dict) -> str:
    """The plant block: ``testbed info``'s facts, from its committed result."""
    from testbed.cli.info_command import render

    return fenced("testbed info", render(env["data"]))


def certify(env: dict) -> str:
    """The certificate table (``scenarios.certificates``), from its committed result."""
    from scenarios.certificates import report

    return report(env["data"])


def hinf(env: dict) -> str:
    """The H-infinity block (``scenarios.hinf_ensemble``): one plant, then the ensemble, from its committed result."""
    from scenarios.hinf_ensemble import report

    return report(env["data"])


def conclusion(env: dict) -> str:
    """The README's conclusion in words, from the ensemble's verdict (its committed result): what each MIMO
    tracker does against PID over the members, beside the thesis's count."""
    from testbed.studies.ensemble import HELD

    e = env["data"]["ensemble"]
    parts = []
    for name, label in (("pwa", "PWA"), ("atv", "ATV")):
        v = e["verdict"].get(name)
        if v is None:
            continue
        axes = [a.replace("th", "joint ") for a in AXES9[:len(v["axes"]) - 3]] + AXES9[-3:]
        said = ", ".join(f"{w} {'than PID ' if w != 'undecided' else ''}on "
                         + ", ".join(a for a, x in zip(axes, v["axes"]) if x == w)
                         for w in ("better", "worse", "undecided") if v[w])
        of = len(v["axes"])
        thesis = f"; the thesis: {v['thesis'].count('better')} of {of}, Table 5.1" if "thesis" in v else ""
        parts.append(f"{label} is {said} ({v['better']} of {of} axes better{thesis})")
    return (f"**The conclusion, from the ensemble's verdict** (not from one seed): over {e['members']} robots drawn "
            "from the identification's uncertainty, each with its own plan and syntheses, decided where the 95 % "
            f"interval of the members' share clears {HELD:.0%}: " + "; ".join(parts) + ".")


# ---- file blocks (benchmarks and studies that write their own results) --------------------------------------------
def _median(xs: Any) -> float:
    import statistics

    return statistics.median(list(xs))


def _generator_rows(gens: dict, parts: bool) -> list[str]:
    """The planner's table per random-path generator (``benchmarks/results/planner.json``'s ``generators``): its
    ratio to toppra, median and worst; with ``parts``, also the grid-only ratio and the parts of our time."""
    head = "| generator | paths (toppra failed) | knots | ratio median | worst |"
    if parts:
        head += " grid-only median | solve share | 1 kHz checks | repairs |"
    out = [head, "|" + "---|" * (head.count("|") - 1)]
    for style, g in gens.items():
        P = g["paths"]
        row = (f"| `{style}` | {len(P)} ({len(g.get('toppra_failed', []))}) | "
               f"{min(r['knots'] for r in P)}-{max(r['knots'] for r in P)} | {g['median_ratio']:.2f}x | "
               f"{g['max_ratio']:.2f}x |")
        if parts:
            row += (f" {g['median_ratio_grid']:.2f}x | {100 * _median(r['solve_s'] / r['ours_s'] for r in P):.0f} % | "
                    f"{_median(r['servo_checks'] for r in P):g} | {_median(r['repairs'] for r in P):g} |")
        out.append(row)
    return out


def planner_generators(d: dict) -> str:
    """The README's planner block: plan() against toppra per random-path generator, median and worst
    (``python -m benchmarks.planner --generators``; docs/benchmarks.md has the parts of the time)."""
    gens = d["generators"]
    meds = [g["median_ratio"] for g in gens.values()]
    worst = max(gens.items(), key=lambda kv: kv[1]["max_ratio"])
    lines = [f"The planner against toppra on random paths of every generator of `testbed.path.random` (held-out "
             f"seeds, up to {max(len(g['paths']) for g in gens.values())} paths each; pure time-optimal, no friction, "
             "no rated speeds, N = 1200, both on the same physics, ours feasible at 1 kHz; each path the median of "
             "5 after a warm-up, the ratio ours / toppra measured in one process; `python -m benchmarks.planner "
             "--generators`):", "", *_generator_rows(gens, parts=False), "",
             f"Medians {min(meds):.2f}-{max(meds):.2f}x; the worst path {worst[1]['max_ratio']:.2f}x (`{worst[0]}`). "
             "What makes a path slow, and the parts of the time: [docs/benchmarks.md](docs/benchmarks.md).",
             "", machine_line(d.get("generators_machine", d["machine"]))]
    return "\n".join(lines)


def planner(d: dict) -> str:
    """The planner table (``python -m benchmarks.planner``): sizes, variants, methods, and the peer toppra."""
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
    gens = d.get("generators")
    if gens:
        lines += ["", "Every generator of `testbed.path.random` (issue 54: `python -m benchmarks.planner "
                  f"--generators`), held-out seeds no test draws, up to {max(len(g['paths']) for g in gens.values())} "
                  "paths each: "
                  "`time-optimal`, no friction, no rated speeds, N = 1200, plan() end to end against toppra's "
                  "constant-acceleration parametrizer on the same physics, each path the median of 5, after a "
                  "warm-up; the parts of our time: the reachability passes (`solve_s`), the 1 kHz torque checks and "
                  "the repairs they ask for:", "", *_generator_rows(gens, parts=True)]
        every = [r for g in gens.values() for r in g["paths"]]
        rounds = sorted({r["servo_checks"] for r in every})
        med = _median  # the paragraph's many medians
        by = ", ".join(f"{k} rounds {med(r['ratio'] for r in every if r['servo_checks'] == k):.2f}x "
                       f"({sum(r['servo_checks'] == k for r in every)} paths)" for k in rounds)
        lines.append(f"\nWhat makes a path slow: the rounds of the 1 kHz torque check (each a check of the plan at the "
                     f"servo rate and, where a sample is over its limit, a repair and a new solve). Over all "
                     f"{len(every)} paths, the ratio by rounds: {by}; the grid-only solve takes a median of "
                     f"{1e3 * med(r['ours_grid_s'] for r in every):.1f} ms, each check round a median of "
                     f"{1e3 * med((r['ours_s'] - r['ours_grid_s']) / max(r['servo_checks'], 1) for r in every):.1f} "
                     "ms. The generators differ in how many rounds their paths need, not in the solve.")
        if "generators_machine" in d:
            lines.append("\nThe generators' table: " + machine_line(d["generators_machine"]))
    for key, what in (("held_out", "random paths of the `sines` generator"),
                      ("held_out_wrist", "random paths of the `wrist` generator (another character: Gaussian "
                                         "bumps, light arm, wide wrist swings)")):
        h = None if gens else d.get(key)
        if not h:
            continue
        exact = max(r["exact_fraction"] for r in h["paths"])
        lines.append(f"\nHeld-out {what} ({len(h['paths'])} paths no test draws, `time-optimal`, no friction, no "
                     f"rated speeds, N = 1200, end to end against toppra on the same physics, medians of "
                     f"{'3' if len(h['paths']) < 10 else '5'} per path): {h['median_ratio']:.2f}x toppra's time "
                     f"(largest {h['max_ratio']:.2f}x) feasible at 1 kHz, {h['median_ratio_grid']:.2f}x grid-only; "
                     f"the 1 kHz torque check ran RNEA on at most {100 * exact:.0f} % of the samples.")
    lines.append("\n" + machine_line(d["machine"]))
    return "\n".join(lines)


def sim(d: dict) -> str:
    """The simulation speed table (``python -m benchmarks.sim_speed``) with the tick, BLAS and compare timings."""
    c = json.loads((BENCH / "compare.json").read_text()) if (BENCH / "compare.json").exists() else None
    lines = ["| controller | synthesis | whole run | real-time factor | run / mj_step alone | controller per tick "
             "(median) |", "|---|---|---|---|---|---|"]
    for n in [k for k in d if isinstance(d[k], dict) and "synthesis_s" in d[k]]:
        r = d[n]
        lines.append(f"| {n} | {r['synthesis_s']:.3f} s | {r['run_wall_s']:.2f} s for {d['sim_time_s']:.2f} s "
                     f"simulated | {r['real_time_factor']:.1f}x | {r['ratio_to_mj_step']:.2f}x | "
                     f"{r['controller_us_per_tick_median']:.1f} us |")
    lines.append(f"\nMuJoCo's `mj_step` alone for the same {d['ticks']} ticks ({d['mj_step_run_s']:.3f} s, median "
                 f"of 5: {1e6 * d['mj_step_run_s'] / d['ticks']:.1f} us per RK4 step, "
                 f"{d['sim_time_s'] / d['mj_step_run_s']:.1f}x real time) is the peer of the ratio column. PWA with "
                 f"`synthesis=hinf`: synthesis {d['pwa_hinf_synthesis_s']:.2f} s (median of 3).")
    if (BENCH / "tick.json").exists():
        k = json.loads((BENCH / "tick.json").read_text())
        ticks = ", ".join(f"{n.upper()} {k[n]['compiled_us']:.1f} us compiled against {k[n]['numpy_us']:.1f} us in "
                          "numpy" for n in ("pid", "atv", "pwa", "tvlqr") if n in k)
        lines.append(f"\nThe tick alone (`python -m benchmarks.tick`: per call, median of 5 over every tick): {ticks}.")
    if (BENCH / "blas.json").exists():
        b = json.loads((BENCH / "blas.json").read_text())
        own = f"threads_{b['cores']}"
        two, one = b["2_at_once"], b["1_at_once"]
        lines.append(f"\nOne BLAS thread per process (`python -m benchmarks.blas`: fresh processes, median of "
                     f"{b['repeats']}): two syntheses at once, as a 2-job campaign or the suite's two workers run "
                     f"them, take ATV {two['threads_1']['atv']:.2f} s and PWA {two['threads_1']['pwa']:.2f} s with "
                     f"one thread against {two[own]['atv']:.2f} s and {two[own]['pwa']:.2f} s with OpenBLAS's "
                     f"{b['cores']}; alone, ATV {one['threads_1']['atv']:.2f} s against {one[own]['atv']:.2f} s.")
    if "first_run" in d:
        f = d["first_run"]
        jit = f.get("jit")
        lines.append(f"\nThe first run in a fresh process (PID, the loop's own wall time, median of {f['processes']} "
                     f"processes): {f['first_rtf']:.1f}x real time ({f['first_s']:.3f} s) against "
                     f"{f['second_rtf']:.1f}x ({f['second_s']:.3f} s) for the second run in the same process"
                     + (f", with the kernels built ahead of time (testbed/aot_kernels.py; numba never imported). "
                        f"With numba's JIT kernels (`TESTBED_KERNELS=jit`) the first run is {jit['first_rtf']:.1f}x "
                        f"({jit['first_s']:.3f} s) against {jit['second_rtf']:.1f}x ({jit['second_s']:.3f} s): its "
                        "first compiled call sets up numba's target context (its registries, imported once per "
                        "process)." if jit else ": the first compiled call sets up numba's target context (its "
                        "registries, imported once per process).")
                     + (f" {machine_line(f['machine'])}" if "machine" in f else ""))
    if "budget_3_controllers_s" in d:
        lines.append(f"\n`testbed budget` (PID, ATV, PWA; {d['budget_runs']} runs, fresh folder): "
                     f"{d['budget_3_controllers_s']:.1f} s (median of 3).")
    if c:
        rerun = (f"; rerun with its cache (the plan and every synthesis reused): "
                 f"{c['compare_cached_wall_s_median']:.1f} s (median of 3)" if "compare_cached_wall_s_median" in c
                 else "")
        lines.append(f"\n`testbed compare --json` in a fresh process, `--no-cache`: {c['compare_wall_s_median']:.1f} s "
                     f"(median of 3){rerun}; `testbed compare --seeds {c['robustness_seeds']}`: "
                     f"{c['robustness_20_wall_s']:.1f} s on "
                     f"{d['machine']['cpu_count']} cores.")
    lines.append("\n" + machine_line(d["machine"]))
    if c and c.get("machine") != d["machine"]:  # benchmarks.compare_speed ran in another session
        lines.append("\n`testbed compare` timings: " + machine_line(c["machine"]))
    return "\n".join(lines)


def _stage1c_lines(c: dict | None) -> list[str]:
    """Stage 1c's lines of the identify block (:mod:`testbed.identify.travel`), none where it did not run."""
    if not c:
        return []
    moved = "; ".join(f"{k} {a:.4g} -> {b:.4g} ({m:+.2f} sd)" for k, (a, b, m) in c["moved"].items())
    return [f"Stage 1c (the thesis's travel times on the folder's path, stage 1b's posterior as the prior, "
            f"`testbed.identify.travel`): status {c['status']} ({c['message']}), {c['nfev']} evaluations, cost "
            f"{c['cost0']:.4g} -> {c['cost']:.4g}; alpha " + ", ".join(f"{a:.3f}" for a in c["alpha"])
            + " standard deviations along the directions the times see; travel time / thesis "
            + " ".join(f"{t:.3f}" for t in c["time_ratio"]) + f" (the twelve targets); speed wall "
            f"{max(c['speed_wall']):.3g}; stage 1b's data cost {c['stage1b_at_answer']['data_cost']:.4g} at its "
            f"answer, {c['stage1b_at_moved']['data_cost']:.4g} at the moved parameters; parameters clipped at a "
            f"bound: {', '.join(c['clipped_at_bound']) or 'none'}.",
            f"Moved by more than a tenth of stage 1b's standard deviation: {moved}."]


def identify(d: dict) -> str:
    """From ``benchmarks/results/identify.json`` (``python -m benchmarks.identify_run``, or ``testbed identify
    --json`` saved there)."""
    from testbed.identify.report import delta_line, ki_line

    lines = ["| target | role | error at the nominal start | band over the starts | best start | sign mismatches |",
             "|---|---|---|---|---|---|"]
    for name, t in d["targets"].items():
        if name.startswith("row"):
            continue
        signs = ", ".join(str(tuple(e)) for e in t["sign_mismatches"]) or "none"
        lines.append(f"| `{name}` | {t['role']} | {t['error']:.3f} | [{t['band'][0]:.3f}, {t['band'][1]:.3f}] | "
                     f"{t['best_start']} | {signs} |")
    tg = d["targets"]
    lines += ["", "Closed-loop rows, ratio ours / thesis Table 5.1, its joint entries in rad at the joint (the "
              "thesis's unit, `scenarios.table_units`):", "",
              "| row | role | " + " | ".join(AXES9) + " |", "|---|---" + "|---" * 9 + "|"]
    lines.append("| PID, stage 2's answer (exact encoders) | fit | "
                 + " | ".join(f"{v:.2f}" for v in tg["row_pid"]["ratio_seeds_mean"]) + " |")
    lines.append("| PID, default plant (seed 0) | fit, on the full plant | "
                 + " | ".join(f"{v:.2f}" for v in tg["row_pid"]["ratio_seed0"]) + " |")
    for n in ("atv", "pwa"):
        lines.append(f"| {n.upper()}, default plant (seed 0) | validation | "
                     + " | ".join(f"{v:.2f}" for v in tg[f"row_{n}"]["ratio"]) + " |")
    s1, s2 = d["stage1"], d["stage2"]
    starts = ", ".join(f"{f['start']}: status {f['status']}, {f['nfev']} evaluations" for f in d["home"]["fits"])
    lines += ["", f"Stage 1a (home quantities) fits: {starts}.",
              f"Stage 1b (physical parameters): status {s1['status']} ({s1['message']}), {s1['nfev']} evaluations, "
              f"cost {s1['cost0']:.4g} -> {s1['cost']:.4g}; the data fix {s1['fixed']} of {s1['of']} parameter "
              "combinations (singular value of the weighted data Jacobian above the prior's weight).",
              *_stage1c_lines(d.get("stage1c")),
              f"Stage 2 (joint stiffness and model error): {s2['status']}, {s2['iterations']} evaluations over "
              f"{len(s2['starts'])} "
              "starts; per start (converged, evaluations, cost, K in Nm/rad; *held*: within the 90 % cost threshold "
              "of the least, `testbed.identify.stage2.COST_90`, so its answer is held in the intervals; the others "
              "end in local minima the data reject):"]
    for k, st in enumerate(s2["starts"]):
        lines.append(f"- start {k + 1}: {'converged' if st['converged'] else 'not converged'} after "
                     f"{st['iterations']} evaluations ({st['status']}), "
                     f"cost {st['cost']:.4g}{', *held*' if st['consistent'] else ''}, K = "
                     + ", ".join(f"{v:.3g}" for v in st["K"])
                     + ", Delta factors " + ", ".join(f"{v:+.3g}" for v in st["delta"])
                     + (f"; pressing on a bound: joint(s) {[i + 1 for i in st['at_bound']]}" if st["at_bound"] else ""))
    idf = s2.get("identifiability")
    if idf:
        lines += ["", f"Stage 2's identifiability: the nine entries fix {idf['fixed']} of {len(idf['names'])} "
                  "combinations better than their priors (singular values of the prior-scaled data Jacobian: "
                  + ", ".join(f"{v:.3g}" for v in idf["singular_values"]) + "); the largest, by their three heaviest "
                  "parameters:"]
        for sv, vec in list(zip(idf["singular_values"], idf["directions"]))[:idf["fixed"]]:
            top = sorted(range(len(vec)), key=lambda i: -abs(vec[i]))[:3]
            lines.append(f"- {sv:.3g}: " + ", ".join(f"`{idf['names'][i]}` {vec[i]:+.2f}" for i in top))
    at = [p["name"] + (" (rotor floor)" if p.get("floor") else "") for p in d["parameters"] if p["at_bound"]]
    tm = d["timing"]
    lines += ["", "At a bound (within 1 % of its range, log range for positive quantities; each with its conditional "
              "profile in `testbed identify --json`): " + (", ".join(f"`{a}`" for a in at) or "none") + ".",
              delta_line(d) + (f". {ki_line(d)}" if "K_I" in d else "")
              + f". Spring damping ratio {d['damping_ratio']['value']:.4g} on every "
              f"joint (cited range {d['damping_ratio']['lo']:.4g}..{d['damping_ratio']['hi']:.4g}).",
              f"Time on {d['machine']['cpu_count']} cores: stage 1a {tm['stage1a_s']:.0f} s, "
              f"1b {tm['stage1b_s']:.0f} s, 2 {tm['stage2_s']:.0f} s, whole identification {tm['total_s']:.0f} s."]
    return "\n".join(lines)


def campaign(d: dict) -> str:
    """The campaign throughput block (``python -m benchmarks.campaign_throughput``): the time per 1000 runs and
    where it goes."""
    if "per_1000_s" not in d:  # the older result: one campaign against the serial loop
        return (f"Throughput ({d['machine']['cpu_count']} cores, `python -m benchmarks.campaign_throughput`): "
                f"{d['runs']} PID runs in {d['campaign_s']:.1f} s on {d['jobs']} processes against "
                f"{d['serial_s']:.1f} s for the serial loop in the same run ({d['speedup']:.2f}x); results "
                f"identical: {d['identical_results']}. " + machine_line(d["machine"]))
    each = ", ".join(f"{t:.1f}" for t in d["campaign_s"])
    return (f"Throughput (`python -m benchmarks.campaign_throughput`): {d['runs']} PID runs of the default "
            f"experiment with `--jobs {d['jobs']}` in {d['campaign_s_median']:.1f} s (median of {d['repeats']} fresh "
            f"campaigns: {each} s), {d['per_1000_s']:.0f} s per 1000 runs. Where it goes (medians): the closed "
            f"loops {d['loop_s_median']:.1f} s of the workers' time ({1e3 * d['loop_per_run_s']:.0f} ms per run); "
            f"the parent's Parquet merges {d['merge_s_median']:.1f} s ({d['merges']} merges, one per batch); a "
            f"fresh pool's start {d['worker_start_s']:.2f} s (its processes and their imports); each worker's plan, "
            f"reference and synthesis before its first run {d['first_batch_extra_s']:.2f} s. The serial loop in "
            f"the same process: {1e3 * d['serial_per_run_s']:.0f} ms per run ({d['serial_runs']} runs); rows "
            f"identical: {d['identical_results']}. " + machine_line(d["machine"]))


def rebaseline(d: dict) -> str:
    """From ``benchmarks/results/rebaseline.json`` (``python -m benchmarks.rebaseline --save``; its view is the
    benchmark's own, which the docs build runs from the repository)."""
    from benchmarks.rebaseline import section

    return section(d) + "\n" + machine_line(d["machine"])


def mutation(d: dict) -> str:
    """From ``benchmarks/results/mutation.json`` (``python -m benchmarks.mutation``)."""
    from benchmarks.mutation import section

    return section(d) + "\n" + machine_line(d["machine"])


def suite(d: dict) -> str:
    """The README's test command's time (``python -m benchmarks.suite_time``: one run, a TMPDIR of 60 characters)."""
    c = d["counts"]
    counts = ", ".join(f"{c[k]} {k}" for k in ("passed", "failed", "xfailed", "skipped") if c.get(k))
    return (f"`{d['command']}`: {d['wall_s']:.0f} s ({counts}; exit {d['returncode']}), with a TMPDIR of "
            f"{d['tmpdir_chars']} characters (`python -m benchmarks.suite_time`, one run). "
            + machine_line(d["machine"]))


def phases(d: dict) -> str:
    """``python -m benchmarks.compare_phases``: where ``testbed compare --json`` spends its time, cached and
    uncached (medians; the workers' phases summed over the controllers), beside the result it was measured against
    where one is kept (``--before LABEL``)."""
    cols = dict(d["modes"])
    before = d.get("before")
    if before:
        cols = {f"{m} ({before['label']})": v for m, v in before["modes"].items()} | {f"{m} (now)": v for m, v
                                                                                       in cols.items()}
    names = list(dict.fromkeys(k for m in cols.values() for k in m["median_s"] if k != "wall"))
    lines = [f"| phase (median of {d['repeats']} runs, s) | " + " | ".join(cols) + " |",
             "|---|" + "---|" * len(cols)]
    for k in names:
        lines.append(f"| {k.strip()} | " + " | ".join(f"{m['median_s'].get(k, 0.0):.3f}" for m in cols.values())
                     + " |")
    lines.append("| **wall time** | " + " | ".join(f"**{m['median_s']['wall']:.2f}**" for m in cols.values()) + " |")
    out = "\n".join(lines)
    if "startup" in d:  # issue 54's start-up item, measured beside the phases
        ups = ({before["label"]: before["startup"]} if before and "startup" in before else {}) | {"now": d["startup"]}
        out += ("\n\nStart-up, fresh processes, median of 5 (s): " + "; ".join(
            f"{what}: " + ", ".join(f"{v[what]:.2f} ({label})" for label, v in ups.items()) for what in d["startup"])
            + ".")
    out += "\n\n" + machine_line(d["machine"])
    if before and before.get("same_run"):
        out += (f"\n\nThe {before['label']} columns: that commit's tree measured in the same run, its runs "
                "alternating with the working tree's.")
    elif before and before["machine"] != d["machine"]:
        out += f"\n\nThe {before['label']} columns: " + machine_line(before["machine"])
    return out


def bound(d: dict) -> str:
    """The bound study (issue 52) from its committed result: the text the command prints, from the same data."""
    from testbed.studies.bound import render

    return fenced("testbed bound --check 6", render(d))


def sessions(d: dict) -> str:
    """The sessions study (issue 52) from its committed result (``python -m scenarios.table_sessions --save``)."""
    from testbed.identify.sessions import render

    return fenced("python -m scenarios.table_sessions", render(d))


def rotor_catalogue(d: dict) -> str:
    """The identification with the catalogue's rotor bounds (issue 52 item 4) from its committed result."""
    from scenarios.rotor_catalogue import render

    return fenced("python -m scenarios.rotor_catalogue", render(d))


def scenarios(_: None) -> str:
    """The registered experiments (``testbed run --list``: ``scenarios.registry``, read from the sources), each
    with the docs block that renders its committed result, where one does."""
    from scenarios.registry import registry

    shown = {b.command[1].removeprefix("scenarios."): b for b in BLOCKS
             if len(b.command) > 1 and b.command[0] == "-m" and b.command[1].startswith("scenarios.")}
    lines = ["| `testbed run NAME` | what it runs | its result, rendered in |", "|---|---|---|"]
    for name, doc in registry().items():
        b = shown.get(name)
        where = "-" if b is None else f"block `{b.name}` of {b.file}"
        lines.append(f"| `{name}` | {doc.replace('|', '/')} | {where} |")
    return "\n".join(lines)


# ---- the registry ------------------------------------------------------------------------------------------------
CLI = ("-m", "testbed.cli")
PUMA = "testbed compare --robot puma560 --controllers pid,atv,pwa"


def _study(name: str, file: str, render: Callable[[Any], str], *command: str, **kw: Any) -> Block:
    return Block(name, file, "study", render, command, **kw)


def _scenario(name: str, file: str, module: str, *args: str, shown: str = "") -> Block:
    return _study(name, file, _script(module, shown), "-m", f"scenarios.{module}", *args, "--json")


def _file(name: str, file: str, render: Callable[[Any], str], result: str, *command: str) -> Block:
    return Block(name, file, "file", render, command, result)


BLOCKS: tuple[Block, ...] = (
    _study("compare", "README.md", _compare("testbed compare"), *CLI, "compare", "--json",
           env_drop=("XDG_CACHE_HOME",)),
    Block("conclusion", "README.md", "study", conclusion, result="ensemble"),
    _file("suite", "README.md", suite, "benchmarks/results/suite.json", "-m", "benchmarks.suite_time"),
    Block("scenarios", "docs/scenarios.md", "code", scenarios),
    _scenario("table_units", "docs/study.md", "table_units"),
    _study("ensemble", "docs/study.md", ensemble, *CLI, "compare", "--ensemble", "32", "--out", "{out}", "--json"),
    _scenario("path_fit", "docs/study.md", "path_fit"),
    _scenario("ensemble_saturation", "docs/study.md", "ensemble_saturation"),
    _file("bound", "docs/study.md", bound, "benchmarks/results/bound.json", *CLI, "bound", "--check", "6", "--json"),
    _file("identify", "docs/identification.md", identify, "benchmarks/results/identify.json",
          "-m", "benchmarks.identify_run", "--write"),
    _scenario("error_mechanism", "docs/identification.md", "error_mechanism"),
    _scenario("pid_floor", "docs/identification.md", "pid_row_floor"),
    _scenario("cartesian_floor", "docs/identification.md", "cartesian_floor", "--out", "docs", shown=" --out docs"),
    _scenario("error_types", "docs/identification.md", "error_types"),
    _scenario("k0_floor", "docs/identification.md", "identify_k0_floor"),
    _scenario("rounding", "docs/identification.md", "identify_rounding"),
    _file("sessions", "docs/identification.md", sessions, "benchmarks/results/sessions.json",
          "-m", "scenarios.table_sessions", "--save"),
    _file("rotor_catalogue", "docs/identification.md", rotor_catalogue, "benchmarks/results/rotor_catalogue.json",
          "-m", "scenarios.rotor_catalogue", "--save"),
    _study("info", "docs/plant.md", info, *CLI, "info", "--json"),
    _study("certify", "docs/certificates.md", certify, "-m", "scenarios.certificates", "--json"),
    _study("hinf", "docs/certificates.md", hinf, "-m", "scenarios.hinf_ensemble", "--json"),
    _study("budget", "docs/budget.md", budget, *CLI, "budget", "--controllers", "pid,atv,pwa,tvlqr", "--png",
           "docs/budget.png", "--out", "{out}", "--json"),
    _scenario("ablation", "docs/budget.md", "coupling_ablation", "--out", "{out}"),
    _scenario("flexible", "docs/budget.md", "flexible_reference", "--out", "docs", shown=" --out docs"),
    _study("puma", "docs/robots.md", _compare(PUMA), *CLI, *PUMA.split()[1:], "--json"),
    _file("campaign", "docs/campaigns.md", campaign, "benchmarks/results/campaign.json",
          "-m", "benchmarks.campaign_throughput"),
    _file("planner", "docs/benchmarks.md", planner, "benchmarks/results/planner.json", "-m", "benchmarks.planner"),
    _file("planner_generators", "README.md", planner_generators, "benchmarks/results/planner.json",
          "-m", "benchmarks.planner", "--generators"),
    _file("sim", "docs/benchmarks.md", sim, "benchmarks/results/sim.json", "-m", "benchmarks.sim_speed"),
    _file("phases", "docs/benchmarks.md", phases, "benchmarks/results/compare_phases.json",
          "-m", "benchmarks.compare_phases"),
    _file("rebaseline", "docs/planner.md", rebaseline, "benchmarks/results/rebaseline.json",
          "-m", "benchmarks.rebaseline"),
    _file("mutation", "docs/planner.md", mutation, "benchmarks/results/mutation.json", "-m", "benchmarks.mutation"),
)
BY_NAME: dict[str, Block] = {b.name: b for b in BLOCKS}
# Blocks that hold example code the tests run as written (their text is the docs', not generated).
EXAMPLES: dict[str, str] = {"example-controller": "docs/extending.md", "example-planner": "docs/extending.md",
                            "example-constraint": "docs/extending.md", "example-robot": "docs/robots.md",
                            "example-experiment": "docs/extending.md"}
__all__ = ["BLOCKS", "BY_NAME", "EXAMPLES", "OUT", "Block", "fenced", "robot_at"]
