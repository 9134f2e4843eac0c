"""The comparison with its uncertainty: ``testbed compare --ensemble N``.

Two uncertainties, each in its place (``models/m16ib/README.md``):

- **the robot**: member ``k >= 1`` is a synthesis model drawn from stage 1's fit (the model's posterior file,
  :mod:`testbed.identify.posterior`), written as a model file of its own under ``<out>/members/``; it moves
  the plant and the controllers' model together: the plan, the reference's feedforward and every
  controller (PID, ATV, PWA, TV-LQR, H-infinity, a user's) are synthesized on member ``k``'s rigid model;
- **the controllers' error on it**: the plant of member ``k`` applies the model error ``Delta`` and the
  stiffness of seed ``k`` (drawn in stage 2's intervals, :class:`testbed.model.plant.Delta`) with a spring
  damping ratio drawn uniformly in its cited range.

Member 0 is the default plant on the identified model itself. Every controller runs on every member (one
campaign, local or on Ray); a rerun into the same folder reuses the finished runs (the member files are
deterministic, so their hashes and the runs' keys repeat). Per axis the ratio of each controller's RMS to
PID's on the same member gives a median and a 90 % interval (5th and 95th percentiles), and the share of
members on which the thesis's direction (better or worse than PID, Table 5.1) holds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

import controllers
from testbed.defaults import log, robot_of
from testbed.errors import ConfigError, TestbedError
from testbed.model.published import PublishedTable

ENSEMBLE_SEED = 20261215  # the members' robots and damping ratios (Delta and the stiffness use each member's seed)
HELD = 0.8  # a direction holds on an axis when the 95 % interval of its members' share clears this fraction
Z95 = 1.959963984540054  # two-sided 95 % standard normal quantile (Wilson's score interval)
EQUAL = 0.1  # a thesis ratio of exactly 1 (no direction): held when the member's ratio is within 1 +- this


def axis_names(n: int) -> list[str]:
    """The axes' names in tables of an ``n``-joint robot: th1..thn, x, y, z."""
    return [f"th{i}" for i in range(1, n + 1)] + ["x", "y", "z"]



def members(model: str | None, n: int, out: str | Path) -> list[dict[str, Any]]:
    """The ``n`` ensemble members: per member its ``seed``, its model file (``model``: None for member 0 on the
    shipped model) and, for ``k >= 1``, the spring damping of a drawn damping ratio (``joint_damping``)."""
    from testbed.identify import posterior
    from testbed.model.robot import DEFAULT_MODEL, Robot

    r = robot_of(model)
    path = Path(model) if model is not None else DEFAULT_MODEL
    m = r.mj_model

    def numeric(name: str) -> float:
        try:
            return float(m.numeric(name).data[0])
        except KeyError:
            raise ConfigError(f"model {r.path} has no numeric {name!r}: run testbed identify --write first (the "
                              "ensemble samples the identified uncertainty)") from None

    z0, z_lo, z_hi = numeric("damping_ratio"), numeric("damping_ratio_lo"), numeric("damping_ratio_hi")
    out_: list[dict[str, Any]] = [{"seed": 0, "model": model}]
    if n == 1:
        return out_
    post = posterior.load(path)
    floor = posterior.rotor_floor(r)
    folder = Path(out) / "members"
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(1, n):
        rng = np.random.default_rng([ENSEMBLE_SEED, k])  # member k is the same whatever n
        target = posterior.write_member(path, post, posterior.draw(post, rng, floor), folder / f"member{k:04d}.xml")
        zeta = rng.uniform(z_lo, z_hi)
        D_k = Robot.load(target).drive.D_k
        out_.append({"seed": k, "model": str(target), "joint_damping": tuple(float(v) for v in D_k * zeta / z0)})
    return out_


def member_plans(model: str | None, fields: list[dict[str, Any]], plan_file: str | Path,
                 out: str | Path) -> dict[int, tuple[str, float]]:
    """Per member seed: the saved plan it runs and that plan's largest ``|tau| / tau_max``. The plan is the
    nominal robot's (:func:`ensemble` checks it first, by :func:`testbed.defaults.setup.saved_setup`); member 0
    runs the file itself, every other member the same motion with its own torques (:meth:`Plan.on_robot`: a
    drawn robot's inverse dynamics differ from the nominal's), written beside its model in ``out/members/``."""
    from testbed.model.robot import Robot
    from testbed.reference import Plan

    nominal = Plan.load(plan_file)
    plans: dict[int, tuple[str, float]] = {}
    for f in fields:
        if f["model"] == model:
            plans[f["seed"]] = (str(plan_file), float(nominal.torque_ratio))
            continue
        p = nominal.on_robot(Robot.load(f["model"]))
        target = Path(out) / "members" / f"plan{f['seed']:04d}.npz"
        p.save(target)
        plans[f["seed"]] = (str(target), float(p.torque_ratio))
    return plans


def thesis_ratio(name: str, published: PublishedTable | None) -> np.ndarray | None:
    """The published table's ratio to PID per axis (n + 3,) for controller ``name`` (None: the robot has no
    published rows, or the table no such row)."""
    row = controllers.thesis_row(name)
    if published is None or row is None or row == "pid":
        return None
    return np.array(published[row]) / np.array(published["pid"])


def wilson(k: int | np.ndarray, n: int, z: float = Z95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson's score interval of a binomial share: ``k`` of ``n`` members, at the normal quantile ``z``.

    Returns
    -------
    lo, hi : ndarray, shape of ``k``
        The interval's bounds, in [0, 1].
    """
    if n < 1:
        raise ConfigError(f"a share needs at least one member, got n = {n}")
    k = np.asarray(k, float)
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)


def members_needed(n: int) -> int | None:
    """The fewest of ``n`` members whose share's Wilson interval clears :data:`HELD` (None: no count does)."""
    k = np.arange(n + 1)
    ok = np.flatnonzero(wilson(k, n)[0] >= HELD)
    return int(ok[0]) if len(ok) else None


def decide(k_better: np.ndarray, k_worse: np.ndarray, n: int) -> list[str]:
    """Per axis ``better`` / ``worse`` where the Wilson interval of that side's count (of ``n``) lies wholly
    at or above :data:`HELD`, else ``undecided``."""
    lo_b, lo_w = wilson(k_better, n)[0], wilson(k_worse, n)[0]
    return ["better" if b >= HELD else "worse" if w >= HELD else "undecided" for b, w in zip(lo_b, lo_w)]


def verdict(ratios: np.ndarray, th: np.ndarray | None) -> dict[str, Any]:
    """Per axis of members' ratios to PID ``ratios`` (N, 9): ``better`` or ``worse`` than PID where the 95 %
    Wilson interval of the members' share on that side clears :data:`HELD` (:func:`decide`), ``undecided``
    otherwise; the shares with their intervals, the counts, and the thesis's side per axis."""
    N = len(ratios)
    k_b, k_w = (ratios < 1).sum(0), (ratios > 1).sum(0)
    words = decide(k_b, k_w, N)
    lo, hi = wilson(k_b, N)
    out: dict[str, Any] = {"axes": words, "share_better": k_b / N, "share_better_ci95": np.stack([lo, hi], 1),
                           "members_needed": members_needed(N),
                           **{w: words.count(w) for w in ("better", "worse", "undecided")}}
    if th is not None:
        out["thesis"] = ["better" if t < 1 else "worse" if t > 1 else "equal" for t in th]
        out["agrees_with_thesis"] = sum(a == b for a, b in zip(words, out["thesis"]))
    return out


def verdict_lines(v: dict[str, dict[str, Any]], members: int) -> list[str]:
    """The ensemble's verdict in words, one line per controller."""
    lines = []
    for name, r in v.items():
        names = axis_names(len(r["axes"]) - 3)
        parts = [f"{w} on {', '.join(a for a, x in zip(names, r['axes']) if x == w)}"
                 for w in ("better", "worse", "undecided") if r[w]]
        of = len(r["axes"])
        th = "" if "thesis" not in r else (f" (thesis: better on {r['thesis'].count('better')} of {of}; this agrees "
                                           f"with the thesis on {r['agrees_with_thesis']} of {of})")
        lines.append(f"Verdict over {members} members: {name} vs PID: {'; '.join(parts)}{th}.")
    need = members_needed(members)
    lines.append(f"(a verdict is decided where the 95 % Wilson interval of the members' share clears {HELD:.0%}: "
                 + (f"at least {need} of {members} members on one side)" if need is not None else
                    f"no count of {members} members does; more members are needed)"))
    return lines


def held(ratios: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per axis: the fraction of members (rows of ``ratios``, (N, 9)) on the thesis's side of 1, whether its
    95 % Wilson interval clears :data:`HELD`, and that interval (9, 2)."""
    side = np.where(th < 1, ratios < 1, np.where(th > 1, ratios > 1, np.abs(ratios - 1) <= EQUAL))
    k = side.sum(0)
    lo, hi = wilson(k, len(ratios))
    return k / len(ratios), lo >= HELD, np.stack([lo, hi], 1)


def ensemble(model: str | None, n: int, names: list[str], out: str, backend: str = "local", jobs: int = 2,
             address: str | None = None, options: dict[str, dict[str, Any]] | None = None,
             reference: str = "rigid", time_budget: float | None = None,
             allow_failures: bool = False, plant: dict[str, Any] | None = None,
             study: dict[str, Any] | None = None) -> tuple[dict[str, Any], str]:
    """Run the ensemble (see the module doc); JSON ``{"ensemble": {...}}`` and the table. Refused before any
    run when its estimated time is over ``time_budget`` s (:func:`testbed.campaign.check_budget`). ``plant``:
    PlantConfig fields every member's plant takes (for example ``{"friction_rel": 0.0}``: no friction error; an
    explicit factor is its own interval, so no member draws it). ``study``: the path and travel time every
    member's plan takes (:data:`testbed.campaign.STUDY_FIELDS`; each member plans it on its own robot, so a saved
    plan, one robot's, is refused)."""
    from testbed import campaign

    if "pid" not in names:
        raise ConfigError("the ensemble gives ratios to PID: --controllers must include pid")
    campaign.check_budget(n * len(names), jobs, "the ensemble", time_budget)
    log(f"ensemble: drawing {n} robots from the identified uncertainty ...")
    comparison = robot_of(model).defaults.comparison
    published = None if comparison is None else comparison.table
    saved = (study or {}).get("plan")
    if saved is not None:  # the nominal robot's plan, or one line before any member is drawn or written
        from testbed.defaults.setup import saved_setup

        saved_setup(robot_of(model), saved, duration="planned")
    fields = members(model, n, out)
    plans = None if saved is None else member_plans(model, fields, saved, out)
    log(f"ensemble: {n} robots x {len(names)} controllers, each synthesized on its member's model ({backend}, "
        f"{jobs} jobs)")
    specs = []
    for f in fields:
        own = {k: v for k, v in f.items() if k not in ("seed", "model")} | dict(plant or {})
        grid = {k: [v] for k, v in own.items()}
        own_study = study if plans is None else {**study, "plan": plans[f["seed"]][0]}
        specs += campaign.expand([f["seed"]], names, grid, options=options, reference=reference, model=f["model"],
                                 study=own_study)
    # one batch per member (its controllers in a row): the member's plan and reference are then made once, in
    # the worker that runs all of its controllers (a batch across two members plans one of them twice)
    res = campaign.run_campaign(specs, out, backend=backend, jobs=jobs, address=address, batch=len(names))
    rms: dict[str, dict[int, np.ndarray]] = {nm: {} for nm in names}
    cols = campaign.axes_of([r for r in res.rows if not r["error"]])
    for r in res.rows:
        if not r["error"]:
            rms[r["controller"]][r["seed"]] = np.array([r[a] for a in cols])
    seeds = sorted(set.intersection(*(set(v) for v in rms.values())))
    if not seeds:
        raise ConfigError(f"no ensemble member finished for every controller ({res.failed} runs failed)")
    if res.failed and not allow_failures:
        first = next(r for r in res.rows if r["error"])
        raise TestbedError(f"{res.failed} of {len(res.rows)} ensemble runs failed (first: seed {first['seed']}, "
                           f"{first['controller']}: {first['error']}); rows in {res.table}; --allow-failures "
                           "summarizes the members that finished")
    data: dict[str, Any] = {"n": n, "members": len(seeds), "failed": res.failed, "ratio_to_pid": {},
                            "thesis_direction_held": {}, "thesis_direction_fraction": {}, "thesis_side_share": {},
                            "thesis_side_share_ci95": {}, "thesis_ratio": {}, "verdict": {}}
    for nm in names:
        if nm == "pid":
            continue
        R = np.array([rms[nm][s] / rms["pid"][s] for s in seeds])
        med, lo, hi = np.median(R, 0), np.percentile(R, 5, axis=0), np.percentile(R, 95, axis=0)
        data["ratio_to_pid"][nm] = {"median": med, "lo": lo, "hi": hi}
        data["verdict"][nm] = verdict(R, th := thesis_ratio(nm, published))
        if th is not None:
            frac, ok, ci = held(R, th)
            data["thesis_direction_held"][nm] = ok
            data["thesis_direction_fraction"][nm] = frac
            data["thesis_side_share"][nm] = frac
            data["thesis_side_share_ci95"][nm] = ci
            data["thesis_ratio"][nm] = th
    if plans is not None:
        data["saved_plan"] = {"file": str(study["plan"]), "torque_ratio_max": max(r for _, r in plans.values())}
    out = {"ensemble": data, **{k: v for k, v in res.json().items() if k != "rows"}}
    return out, render(out)


def render(result: dict[str, Any]) -> str:
    """The ensemble's table and verdict, a view of :func:`ensemble`'s data alone (as ``testbed compare
    --ensemble N --json`` wrote it: a committed result renders the same text)."""
    data = result["ensemble"]
    lines = [f"Ensemble: {data['members']} of {data['n']} members: robots drawn from stage 1's fit, each with its "
             "own plan and syntheses, on plants with the model error, stiffness and damping ratio drawn from stage "
             "2's intervals; ratio to PID per axis, median [5 %, 95 %]:",
             "            " + " ".join(f"{a:>19s}" for a in ("th1", "th2", "th3", "th4", "th5", "th6", "x", "y", "z"))]
    for nm, r in data["ratio_to_pid"].items():
        lines.append(f"{nm:11s} " + " ".join(f"{m:5.2f} [{a:4.2f}, {b:4.2f}]"
                                             for m, a, b in zip(r["median"], r["lo"], r["hi"])))
        if nm in data["thesis_ratio"]:
            th, ok, frac = (data[k][nm] for k in ("thesis_ratio", "thesis_direction_held",
                                                  "thesis_direction_fraction"))
            lines.append(f"{'  thesis':11s} " + " ".join(f"{t:5.2f} {'held' if o else 'not ':>4s} {f:4.0%}    "
                                                           for t, o, f in zip(th, ok, frac)))
            lines.append(f"{'  95 % CI':11s} " + " ".join(f"{'':7s}[{a:3.0%}, {b:3.0%}]"
                                                          for a, b in data["thesis_side_share_ci95"][nm]))
    lines.append(f"(held: the 95 % Wilson interval of the members' share on the thesis's side of 1 clears {HELD:.0%}; "
                 f"campaign table {result['table']})")
    if "saved_plan" in data:
        sp = data["saved_plan"]
        lines.append(f"(saved plan {sp['file']}: every member runs its motion with its own feedforward, the rigid "
                     f"inverse dynamics of its drawn inertias; largest |tau|/tau_max over the members "
                     f"{sp['torque_ratio_max']:.3f})")
    lines += ["", *verdict_lines(data["verdict"], data["members"])]
    return "\n".join(lines)

