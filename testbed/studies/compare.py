"""The main job: PID vs ATV vs PWA on the flexible-joint plant (thesis Table 5.1).

Every controller is synthesized and run on the same plan, reference and plant; on ``jobs`` > 1 the
controllers run in worker processes forked after the plan (results identical to the serial run:
every step is deterministic), and the parent writes the one recording.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import Any

import numpy as np

import controllers
from testbed import metrics
from testbed.cache import Cache
from testbed.defaults import log, path_name
from testbed.experiment import Experiment, RunResult, check, realize, run_all
from testbed.experiment.runner import DEGRADED_SHARE, gain_info  # noqa: F401 - the tables' numbers, re-exported
from testbed.metrics import record_checks
from testbed.model.published import PublishedTable

NO_ERROR = 1e-12  # rad or m: an axis whose PID RMS is below this has no error to compare (no ratio)


def ratios_to_pid(results: dict[str, dict],
                  published: PublishedTable | None) -> dict[str, dict[str, list[float] | None]]:
    """Per axis (theta_1..n, x, y, z): each controller's RMS over PID's, ours and the published table's (None
    for a controller the table does not have, and for every controller where ``published`` is None: a robot
    without published rows)."""
    if "pid" not in results:
        return {}
    ours_pid = np.r_[results["pid"]["rms_theta"], results["pid"]["rms_xyz"]]
    still = ours_pid <= NO_ERROR  # an axis without error (a planar arm's y): no ratio (None, JSON null)
    out: dict[str, dict[str, list[float] | None]] = {}
    for name, r in results.items():
        if name == "pid":
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            ours = np.where(still, np.nan, np.r_[r["rms_theta"], r["rms_xyz"]] / np.where(still, 1.0, ours_pid))
        row = controllers.thesis_row(name) if published is not None else None
        th = None if row is None else (np.array(published[row]) / np.array(published["pid"])).tolist()
        out[name] = {"ours": [None if not np.isfinite(x) else x for x in ours.tolist()], "thesis": th}
    return out


def ratio_table(ratios: dict[str, dict[str, list[float] | None]]) -> str:
    """The ratio rows of :func:`ratios_to_pid` as text (below 1: better than PID); each thesis row once, after
    the first controller that has it."""
    has_thesis = any(r["thesis"] is not None for r in ratios.values())
    lines = ["Ratio to PID per axis (< 1: better than PID)" + (", ours vs thesis Table 5.1:" if has_thesis else ":")]
    shown: set[str] = set()
    for name, r in ratios.items():
        lines.append(f"{name + '/PID ours':22s}" + _row(r["ours"]))
        row = controllers.thesis_row(name)
        if r["thesis"] is not None and row not in shown:
            shown.add(row)
            lines.append(f"{row + '/PID thesis':22s}" + _row(r["thesis"]))
    if any(x is None for r in ratios.values() for x in r["ours"]):
        lines.append(f"(-: PID's error on that axis is below {NO_ERROR:g}, the robot does not move it: no ratio)")
    return "\n".join(lines)


def _row(v: list[float]) -> str:
    n = len(v) - 3  # joints, then x, y, z
    cell = lambda x: "      -" if x is None or not np.isfinite(x) else f"{x:7.2f}"  # noqa: E731 - no ratio: '-'
    return " ".join(map(cell, v[:n])) + "   " + " ".join(map(cell, v[n:]))


def verdict(ratios: dict[str, dict[str, list[float] | None]]) -> dict[str, dict[str, Any]]:
    """Per controller: the axes (of the n + 3) on which it beats PID on this plant (ratio < 1), and the thesis's
    count for the same controller (None where the thesis has no such row)."""
    out: dict[str, dict[str, Any]] = {}
    for name, r in ratios.items():
        ours = np.asarray(r["ours"], float)
        has = np.isfinite(ours)  # axes without error have no ratio and no side
        th = None if r["thesis"] is None else np.asarray(r["thesis"])
        out[name] = {"better_axes": int(np.sum(ours[has] < 1)), "of": int(np.sum(has)),
                     "better": [bool(x < 1) if h else None for x, h in zip(ours, has)],
                     "thesis_better_axes": None if th is None else int(np.sum(th[has] < 1)),
                     "agrees_with_thesis_axes": None if th is None else int(np.sum((ours < 1)[has] == (th < 1)[has]))}
    return out


def shown_path(path: str | Path) -> str:
    """``path`` as a table prints it: under the home folder as ``~/...`` (the same line on every machine)."""
    p, home = Path(path).expanduser(), Path.home()
    if not p.is_absolute():
        return str(path)
    try:
        return "~/" + str(p.resolve().relative_to(home.resolve()))
    except ValueError:
        return str(path)


def verdict_lines(v: dict[str, dict[str, Any]], where: str) -> list[str]:
    """The verdict in words, one line per controller."""
    lines = []
    for name, r in v.items():
        th = ("" if r["thesis_better_axes"] is None else
              f" (thesis: {r['thesis_better_axes']} of {r['of']}; same side as the thesis on "
              f"{r['agrees_with_thesis_axes']} of {r['of']})")
        lines.append(f"Verdict {where}: {name} beats PID on {r['better_axes']} of {r['of']} axes{th}.")
    return lines


def comparability_table(results: dict[str, dict]) -> str:
    """Per controller: median diagonal gains over PID's (position, speed) and the sigma_max ranges."""
    n = len(next(iter(results.values()))["rms_theta"]) if results else 0
    joints = range(1, n + 1)
    lines = ["Comparability: median diag(K_pos)/K_P and diag(K_vel)/K_V per joint; sigma_max ranges",
             "                pos: " + " ".join(f"{'j' + str(i):>5s}" for i in joints) + "   vel: "
             + " ".join(f"{'j' + str(i):>5s}" for i in joints) + "   sigma_max pos / vel"]
    for name, r in results.items():
        if "diag_ratio_pos" not in r:
            lines.append(f"{name:15s} n/a (no gain matrices reported)")
            continue
        sp, sv = r["sigma_max_pos"], r["sigma_max_vel"]
        lines.append(f"{name:15s} " + " ".join(f"{v:5.2f}" for v in r["diag_ratio_pos"]) + "        "
                     + " ".join(f"{v:5.2f}" for v in r["diag_ratio_vel"])
                     + f"   [{sp[0]:.3g}, {sp[1]:.3g}] / [{sv[0]:.3g}, {sv[1]:.3g}]")
    return "\n".join(lines)


def table(results: dict[str, dict], title: str, published: PublishedTable | None = None,
          G: np.ndarray | None = None) -> str:
    """Thesis Table 5.1 layout: rows controllers, columns theta_1..n, x y z (mm); the ``published`` table's rows
    under them where given. With the gear ratios ``G`` (n,), the joint columns are our motor-side RMS over ``G``,
    radians at the joints (a table whose ``joint_unit`` is ``"joint rad"``, as the thesis's: our runs are
    converted to the published unit, never the reverse); without, motor-side rad."""
    n = len(next(iter(results.values()))["rms_theta"]) if results else 0
    w = 7 if G is None else 8
    head = "            " + " ".join(f"{'th' + str(i):>{w}s}" for i in range(1, n + 1)) + "   " + " ".join(
        f"{c + ' mm':>7s}" for c in "xyz")
    lines = [title, head]
    per = np.ones(n) if G is None else np.asarray(G, float)
    for name, r in results.items():
        th = " ".join(f"{v:8.2e}" if G is not None else f"{v:7.4f}" for v in np.asarray(r["rms_theta"]) / per)
        xyz = " ".join(f"{1e3 * v:7.3f}" for v in r["rms_xyz"])
        mark = (f"   degraded: PD on {100 * r['fallback_fraction']:.0f} % of the ticks" if r.get("degraded") else "")
        lines.append(f"{name:10s}  {th}   {xyz}{mark}")
    rows = [controllers.thesis_row(c) for c in results] if published is not None else []
    shown = list(dict.fromkeys(r for r in rows if r is not None))
    for name in shown:
        t = published[name] if G is not None else published.motor_side(name, np.ones(n))
        lines.append(f"{'thesis ' + name:10s}  " + " ".join(f"{v:8.2e}" if G is not None else f"{v:7.4f}"
                                                           for v in t[:-3]) + "   "
                     + " ".join(f"{1e3 * v:7.3f}" for v in t[-3:]))
    if G is not None:
        lines.append("(joint columns: rad at the joints, ours = motor-side RMS / G; the thesis's entries are in that "
                     "unit: python -m scenarios.table_units)")
    return "\n".join(lines)


def compare(exp: Experiment, rrd: str | None, spawn: bool = False, jobs: int = 1,
            cache: str | Path | None = None) -> tuple[dict, str]:
    """The experiment ``exp`` (:class:`testbed.experiment.Experiment`): its plan at its travel time, each of its
    controllers synthesized and run on the same plant; the results as data (JSON) and the Table 5.1 layout.

    ``rrd``: the recording of every run (None: none); ``jobs``: processes; ``cache``: a folder of plans and
    syntheses (:mod:`testbed.cache`; None: none), reused where their inputs are the same.
    """
    from testbed.progress import phase

    if rrd:
        record_checks.check_writable(rrd)
    with phase("the experiment's checks"):
        check(exp)  # a bad path file, or none: one line before any work
    store = None if cache is None else Cache(cache)
    with phase("plan and reference, or their cache read"):
        st = realize(exp, store, say=True)
    data_rrd = None
    with ExitStack() as keep:
        recording = None
        if rrd:  # each run is recorded as it arrives, while the workers run the next; rerun (0.4 s of imports) is
            # imported once the workers are forked (they need none of it), beside their first runs

            def on_start() -> None:
                nonlocal recording
                from testbed.metrics.record import Recording

                recording = keep.enter_context(Recording(st.robot.mj_model, rrd, list(exp.controllers)))

            def on_result(name: str, res: RunResult) -> None:
                recording.add(res.run, name)

        with phase(f"syntheses and runs, {jobs} process(es)"):
            results: dict[str, RunResult] = run_all(st, exp, jobs, store, on_result=on_result if rrd else None,
                                                    on_start=on_start if rrd else None)
        if recording is not None:
            with phase("recording"):  # what is left of it: the file flushed and put in place
                keep.close()
            data_rrd = str(recording.out)
    runs = [r.run for r in results.values()]
    with phase("metrics and report"):
        for run in runs:
            for w in metrics.run_warnings(run):
                log(f"testbed: warning: {w}")
        data = report(exp, st, {n: r.to_json() for n, r in results.items()})
    if store is not None:
        data["cache"] = {"folder": str(store.folder), **store.said}
    if rrd:
        data["rrd"] = data_rrd
        if spawn:
            from testbed.metrics.record import spawn_viewer

            spawn_viewer(data_rrd)
    if store is not None:
        with phase("cache write"):
            store.flush()  # the study has finished: its new plan and syntheses go to the cache
    with phase("render"):
        return data, render(data, st.robot)


def report(exp: Experiment, st: Any, results: dict[str, dict]) -> dict[str, Any]:
    """The comparison's results as data: the experiment's plan and plant, each controller's result
    (:meth:`RunResult.to_json`), the ratios to PID and the verdict where PID ran."""
    plan = st.plan
    lam = plan.config.lam if hasattr(plan.config, "lam") else None
    data: dict[str, Any] = {"robot": exp.robot, "seed": exp.seed, "t_f": plan.t_f, "variant": plan.variant, "lam": lam,
                            "t_f_planned": plan.t_f / plan.time_scale, "reference": exp.reference,
                            "path": path_name(st.robot, exp.path) if exp.plan is None else f"saved plan {exp.plan}",
                            "plant": exp.plant_fields, "options": exp.options_dict, "H": st.reference.H,
                            "controllers": results}
    comparison = st.robot.defaults.comparison
    ratios = ratios_to_pid(results, None if comparison is None else comparison.table)
    if ratios:
        data["ratios_to_pid"] = ratios
        data["verdict"] = verdict(ratios)
    return data


def render(data: dict[str, Any], robot: Any) -> str:
    """The comparison's text, a view of :func:`report`'s data alone (as ``testbed compare --json`` wrote it, so
    a committed result renders the same text) and of ``robot`` (:class:`~testbed.model.robot.Robot`: its
    published rows and gear ratios): the Table 5.1 layout with the published rows, the ratios to PID, the
    comparability table, the peaks, the regions, the recording's line and the verdict."""
    results, t_f, t_f_planned = data["controllers"], data["t_f"], data["t_f_planned"]
    run_at = (f"t_f = {t_f:.3f} s" if t_f == t_f_planned else
              f"run at t_f = {t_f:.3f} s, planned {t_f_planned:.3f} s")
    comparison = robot.defaults.comparison
    published = None if comparison is None else comparison.table
    saved = data["path"].startswith("saved plan ")
    what = f"{data['variant']} plan" if not saved else f"saved {data['variant']} plan {data['path'][11:]}"
    lines = [table(results, f"RMS tracking errors, {what} ({run_at}), plant seed {data['seed']}", published,
                   None if published is None or published.joint_unit != "joint rad" else robot.G)]
    ratios = data.get("ratios_to_pid")
    if ratios:
        lines += ["", ratio_table(ratios)]
    lines += ["", comparability_table(results), ""]
    lines.append("             peak|u|/u_max (max joint)  acc overshoot m/s^2  gains stored")
    for name, r in results.items():
        lines.append(f"{name:11s}  {max(r['u_peak_ratio']):10.3f}                {r['acc_overshoot']:10.3f}"
                     f"          {r.get('gain_matrices', 0):6d}")
    for name, r in results.items():
        if "fallback_fraction" in r:
            lines.append(f"{name}: L = {r['L']} regions, fallback to PD on "
                         f"{100 * r['fallback_fraction']:.1f} % of the trajectory ticks")
    if "rrd" in data:
        shown = shown_path(data["rrd"])
        lines.append(f"recording: {shown}  (replay: rerun {shown})")
    if ratios:
        lines += ["", *verdict_lines(data["verdict"], f"on this plant (seed {data['seed']})"),
                  "(one plant: testbed compare --ensemble N says how sure this is)"]
    return "\n".join(lines)


def robustness(model: str | None, seeds: list[int], jobs: int, names: list[str], out: str = "out/compare-seeds",
               backend: str = "local", address: str | None = None,
               options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid",
               plant: dict[str, Any] | None = None, time_budget: float | None = None,
               study: dict[str, Any] | None = None) -> tuple[dict, str]:
    """The comparison over the plants of ``seeds`` (model error and stiffness drawn per seed): a campaign into
    ``out``, refused before any run when its estimate is over ``time_budget`` s. ``study``: the path, plan file
    and travel time of every run (:data:`testbed.campaign.STUDY_FIELDS`; default: the single-plant study's)."""
    from testbed import campaign

    campaign.check_budget(len(seeds) * len(names), jobs, "the robustness study", time_budget)
    log(f"robustness study: {len(seeds)} perturbed plants x {len(names)} controllers ({backend}, {jobs} jobs)")
    grid = {k: [v] for k, v in (plant or {}).items()}
    specs = campaign.expand(seeds, names, grid, options=options, reference=reference, model=model, study=study)
    res = campaign.run_campaign(specs, out, backend=backend, jobs=jobs, address=address)
    summ = campaign.summarize(res.rows)
    stats: dict[str, dict] = {}
    for entry in summ["by_inputs"]:
        stats[entry["controller"]] = {"rms_theta_mean": entry["mean"][:-3], "rms_theta_std": entry["std"][:-3],
                                      "rms_xyz_mean": entry["mean"][-3:], "rms_xyz_std": entry["std"][-3:],
                                      "runs": entry["runs"]}
    per_seed: dict[str, dict] = {}
    nj = campaign.joints_of([r for r in res.rows if not r["error"]])
    for r in res.rows:
        if r["error"]:
            continue
        per_seed.setdefault(str(r["seed"]), {})[r["controller"]] = {
            "rms_theta": [r[f"rms_theta_{i}"] for i in range(1, nj + 1)], "rms_xyz": [r[f"rms_{a}"] for a in "xyz"],
            "u_peak_ratio": [r[f"u_peak_ratio_{i}"] for i in range(1, nj + 1)]}
    data = {"seeds": seeds, "stats": stats, "wins": summ["wins"][0]["wins"] if summ["wins"] else {},
            "per_seed": per_seed, **res.json()}
    human = f"robustness over {len(seeds)} perturbed plants (table {res.table})\n" + campaign.summary_table(summ)
    return data, human
