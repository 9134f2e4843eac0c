"""The main job: PID vs ATV vs PWA on the flexible-joint plant (thesis Table 5.1).

Every controller is synthesized and run on the same plan, reference and plant; on ``jobs`` > 1 the
controllers run in worker processes forked after the plan (results identical to the serial run:
every step is deterministic), and the parent writes the one recording.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import controllers
from testbed import metrics, sim
from testbed.cache import Cache, code_digest, controller_from, controller_state, digest, robot_digest
from testbed.config import require_array
from testbed.defaults import (
    DEFAULT_DURATION,
    DEFAULT_LAM,
    DEFAULT_N,
    DEFAULT_VARIANT,
    Setup,
    default_plant,
    log,
    path_name,
    path_of,
    robot_of,
    setup,
)
from testbed.metrics import record
from testbed.model.published import PublishedTable
from testbed.model.robot import Robot
from testbed.procs import pool


def run_controller(st: Setup, name: str, seed: int, options: dict[str, Any] | None = None,
                   plant: dict[str, Any] | None = None, progress: bool = False,
                   cache: Cache | None = None) -> tuple[Any, sim.Run]:
    """Synthesize controller ``name`` on ``st`` and run it on the default plant of ``seed`` (``plant``:
    PlantConfig fields over the default). Returns the controller and its run. With ``cache`` (whose
    ``setup_key`` names ``st``), a built-in controller's synthesis is taken from it when its inputs are the
    same, and stored there otherwise; ``cache.said[name]`` records which."""
    ctl = None
    key = None
    if cache is not None and name in controllers.BUILTIN and cache.setup_key is not None:
        key = digest("synthesis", cache.setup_key, name, options or {})
        state = cache.get("synthesis", key)
        if state is not None:
            ctl = controller_from(state, st.robot, st.reference)
            cache.said[name] = "reused"
            log(f"cache: {name}'s synthesis reused ({cache.folder})")
    if ctl is None:
        ctl = controllers.make(name, st.robot, st.reference, **(options or {}))
        if key is not None:
            cache.put("synthesis", key, controller_state(ctl))
            cache.said[name] = "computed"
        elif cache is not None:
            cache.said[name] = "not cached (a user's controller: its code is not in the key)"
    return ctl, sim.run(default_plant(st.robot, seed, **(plant or {})), ctl, st.reference, progress=progress)


def cached_setup(cache: Cache | None, robot: Robot, reference: str, path: str | None,
                 duration: float | str | None, plan_file: str | None) -> Setup:
    """:func:`testbed.defaults.setup` of the comparison (the default plan), through ``cache``: the path, the
    plan and its 1 kHz reference are reused when the robot, the path (or the saved plan's file), the reference kind,
    the travel time and the code are the same. Sets ``cache.setup_key``."""
    def made() -> Setup:
        if plan_file is None:
            log(f"planning the near time-optimal trajectory (jerk, lam = {DEFAULT_LAM}; {reference} reference) ...")
        return setup(robot, reference=reference, path=path, duration=duration, plan_file=plan_file)

    if cache is None or (plan_file is not None and not Path(plan_file).is_file()):
        return made()  # (no plan file: refused there, in one line)
    # the path by its source (the IK of the thesis's path is a good part of a second): the file's bytes, or the
    # robot's default, which the robot's digest holds (its defaults) with the path file's bytes where it has one
    default = robot.defaults.path
    source: object = (Path(plan_file).read_bytes() if plan_file is not None else Path(path).read_bytes()
                      if path is not None else default if default in (None, "thesis") else Path(default).read_bytes())
    cache.setup_key = digest("setup", code_digest(), robot_digest(robot), source, plan_file is not None,
                             path is not None, DEFAULT_VARIANT, DEFAULT_LAM, DEFAULT_N, reference, duration)
    hit = cache.get("setup", cache.setup_key)
    if hit is not None:
        cache.said["setup"] = "reused"
        log(f"cache: the path, the plan and its reference reused ({cache.folder})")
        return Setup(robot, *hit)
    st = made()
    cache.put("setup", cache.setup_key, (st.path, st.plan, st.reference))
    cache.said["setup"] = "computed"
    return st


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


def gain_info(ctl: Any) -> dict[str, Any]:
    """Gain storage, sigma_max ranges and per-joint diagonal ratios to PID's K_P, K_V (eq. 5.27
    comparability, and the diagonal comparison it hides), from the controller's ``gains()``; empty
    for a controller that reports none."""
    from testbed.errors import ConfigError, TestbedError, user_code_error

    robot = getattr(ctl, "robot", None)
    K_P, K_V = (robot.defaults.K_P, robot.defaults.K_V) if robot is not None else ((), ())
    name = getattr(ctl, "name", type(ctl).__name__)
    try:
        pos, vel = ctl.gains()
    except NotImplementedError:  # the base class's: a controller without gain matrices
        return {}
    except TestbedError:
        raise
    except Exception as exc:  # a user's gains() that raises: one line naming it, as its __call__'s
        raise user_code_error(f"controller {name!r}", "gains()", exc) from exc
    pos, vel = np.asarray(pos, dtype=float), np.asarray(vel, dtype=float)
    n_j = len(K_P) if robot is None else robot.n
    for what, g in (("position", pos), ("speed", vel)):
        require_array(g, f"controller {name!r}: gains() returned {what} gains that", shape=(None, n_j, n_j))
        if len(g) < 1:
            raise ConfigError(f"controller {name!r}: gains() returned no {what} gains")
    sp = np.linalg.svd(pos, compute_uv=False)[:, 0]
    sv = np.linalg.svd(vel, compute_uv=False)[:, 0]
    n = pos.shape[-1]
    out: dict[str, Any] = {
        "gain_matrices": 2 * len(pos),
        "sigma_max_pos": [float(sp.min()), float(sp.max())], "sigma_max_vel": [float(sv.min()), float(sv.max())],
    }
    if n == len(K_P):
        out["diag_ratio_pos"] = (np.median(np.diagonal(pos, axis1=1, axis2=2), axis=0) / np.array(K_P)).tolist()
        out["diag_ratio_vel"] = (np.median(np.diagonal(vel, axis1=1, axis2=2), axis=0) / np.array(K_V)).tolist()
    rep = getattr(ctl, "report", None)
    if rep is not None and rep.regions is not None:
        out["L"] = int(rep.regions)
    if hasattr(ctl, "H"):
        out["H"] = int(ctl.H)
    return out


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


DEGRADED_SHARE = 0.05  # a scheduled controller on its PD fallback for more than this share of the ticks is not itself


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


_JOB: dict[str, Any] = {}  # the set-up a forked worker inherits


def _worker(name: str) -> tuple[dict[str, Any], sim.Run, str, list[tuple[str, str, bytes]]]:
    st, seed, options, plant, cache = _JOB["setup"], _JOB["seed"], _JOB["options"], _JOB["plant"], _JOB["cache"]
    kept = 0 if cache is None else len(cache.pending)  # the entries the parent kept before the fork are its own
    ctl, run = run_controller(st, name, seed, options.get(name, {}), plant, cache=cache)
    if cache is None:
        return _result(st, ctl, run), run, "", []
    new, cache.pending = cache.pending[kept:], cache.pending[:kept]
    return _result(st, ctl, run), run, cache.said[name], new  # the parent writes the entries when the study is done


def _result(st: Setup, ctl: Any, run: sim.Run) -> dict[str, Any]:
    res = metrics.summary(st.robot, run)
    res.update(gain_info(ctl))
    if "fallback" in run.diagnostics:  # a scheduled controller: how the regions were used
        H = run.H
        res["fallback_fraction"] = float(run.diagnostics["fallback"][:H].mean())
        res["degraded"] = bool(res["fallback_fraction"] > DEGRADED_SHARE)
        region = run.diagnostics["region"][:H]
        res["regions_visited"] = int(len(np.unique(region[region >= 0])))
    return res


def run_all(st: Setup, names: list[str], seed: int, options: dict[str, dict[str, Any]], plant: dict[str, Any],
            jobs: int = 1, cache: Cache | None = None) -> tuple[dict[str, dict], list[sim.Run]]:
    """Results and runs of every controller on the same set-up, in ``names``' order (``cache``: see
    :func:`run_controller`)."""
    import multiprocessing as mp

    results: dict[str, dict] = {}
    runs: list[sim.Run] = []
    if jobs > 1 and len(names) > 1 and "fork" in mp.get_all_start_methods():
        _JOB.update(setup=st, seed=seed, options=options, plant=plant, cache=cache)
        log(f"synthesizing and running {', '.join(names)} on {min(jobs, len(names))} processes ...")
        with pool(min(jobs, len(names)), mp_context=mp.get_context("fork")) as ex:
            for name, (res, run, said, new) in zip(names, ex.map(_worker, names)):
                if cache is not None:
                    cache.said[name] = said
                    cache.pending += new
                results[name] = res
                run.controller = name
                runs.append(run)
        _JOB.clear()
        return results, runs
    for name in names:
        log(f"synthesizing {name} ...")
        ctl, run = run_controller(st, name, seed, options.get(name, {}), plant, progress=True, cache=cache)
        results[name] = _result(st, ctl, run)
        runs.append(run)
    return results, runs


def compare(model: str | None, seed: int, rrd: str | None, names: list[str], spawn: bool = False,
            options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid",
            plant: dict[str, Any] | None = None, path: str | None = None, jobs: int = 1,
            duration: float | str | None = DEFAULT_DURATION, plan_file: str | None = None,
            cache: str | Path | None = None) -> tuple[dict, str]:
    """Plan (jerk, lam = 0.02) at ``duration`` (:func:`testbed.defaults.duration_of`), synthesize and run each
    controller on the same plant.

    ``options``: controller config fields per controller name (``-o CTL.FIELD=VALUE``); ``plant``:
    PlantConfig fields over the default plant; ``path``: a waypoint file; ``jobs``: processes; ``cache``: a
    folder of plans and syntheses (:mod:`testbed.cache`; None: none), reused where their inputs are the same.
    """
    options = options or {}
    plant = plant or {}
    if rrd:
        record.check_writable(rrd)
    robot = robot_of(None if model is None else str(model))  # the robot, once: passed on from here
    if plan_file is None and (path is not None or robot.defaults.path is None):
        path_of(robot, None if path is None else str(path))  # a bad path file, or none: one line before any work
    store = None if cache is None else Cache(cache)
    st = cached_setup(store, robot, reference, path, duration, plan_file)
    results, runs = run_all(st, names, seed, options, plant, jobs, store)
    for run in runs:
        for w in metrics.run_warnings(run):
            log(f"testbed: warning: {w}")
    lam = st.plan.config.lam if hasattr(st.plan.config, "lam") else None
    data: dict[str, Any] = {"seed": seed, "t_f": st.plan.t_f, "variant": st.plan.variant, "lam": lam,
                            "t_f_planned": st.plan.t_f / st.plan.time_scale, "reference": reference,
                            "path": path_name(st.robot, path) if plan_file is None else f"saved plan {plan_file}",
                            "plant": plant, "options": options, "H": st.reference.H,
                            "controllers": results}
    if store is not None:
        data["cache"] = {"folder": str(store.folder), **store.said}
    run_at = (f"t_f = {st.plan.t_f:.3f} s" if st.plan.time_scale == 1.0 else
              f"run at t_f = {st.plan.t_f:.3f} s, planned {st.plan.t_f / st.plan.time_scale:.3f} s")
    comparison = st.robot.defaults.comparison
    published = None if comparison is None else comparison.table
    what = f"{st.plan.variant} plan" if plan_file is None else f"saved {st.plan.variant} plan {plan_file}"
    lines = [table(results, f"RMS tracking errors, {what} ({run_at}), plant seed {seed}", published,
                   None if published is None or published.joint_unit != "joint rad" else st.robot.G)]
    ratios = ratios_to_pid(results, published)
    if ratios:
        data["ratios_to_pid"] = ratios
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
    if rrd:
        out = record.record(runs, st.robot.mj_model, rrd, labels=names, spawn=spawn)
        data["rrd"] = str(out)
        shown = shown_path(out)
        lines.append(f"recording: {shown}  (replay: rerun {shown})")
    if store is not None:
        store.flush()  # the study has finished: its new plan and syntheses go to the cache
    if ratios:
        data["verdict"] = verdict(ratios)
        lines += ["", *verdict_lines(data["verdict"], f"on this plant (seed {seed})"),
                  "(one plant: testbed compare --ensemble N says how sure this is)"]
    return data, "\n".join(lines)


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
