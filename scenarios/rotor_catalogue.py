"""The M-16iB identified with its rotors' lower bounds from a servomotor catalogue (issue 52 item 4), beside the
shipped identification, and how far each identified plant's PID runs are from diverging.

1. **The catalogue's bounds.** Per joint, the lightest rotor of the catalogue's motors whose peak torque reaches the
   joint's motor torque limit (``models/m16ib/rotor_catalogue.json``, Yaskawa Sigma-II ratings); the
   upper bounds and every other parameter as the prior has them.
2. **The identification** (``testbed identify``, every stage) from that prior on a copy of the robot folder:
   stage 1's cost, where the rotors land, stage 1c's and stage 2's status and starts, the rows.
3. **The margin.** On each identified plant (the shipped one, the catalogue's), PID's run of the default study (stage
   2's smooth plant) with each joint's stiffness moved by :data:`STEPS` in log: a run that diverges says the plant
   sits that close to losing PID's stability (the thesis ran its PID at the printed gains on its robot).

Run: python -m scenarios.rotor_catalogue [--json] [--save]   (--save: benchmarks/results/rotor_catalogue.json, which
docs/identification.md's block renders; about 8 minutes on 2 cores)
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

RESULTS = Path(__file__).resolve().parent.parent / "benchmarks" / "results"
RESULT = RESULTS / "rotor_catalogue.json"
SHIPPED = RESULTS / "identify.json"
CATALOGUE = Path(__file__).resolve().parent.parent / "models" / "m16ib" / "rotor_catalogue.json"
STEPS = (-0.05, 0.02, 0.05)  # changes of log K per joint in the margin probe (stage 2's finite-difference step 0.05)
ROWS = ("row_pid", "row_atv", "row_pwa")
FINER = (5e-4, 2.5e-4)  # s: the physics steps a diverged probe run is repeated at (the model's: 1 ms, RK4)


def catalogue_bounds(motors: Sequence[dict[str, float]], u_max: Sequence[float]) -> np.ndarray:
    """Per joint, the lightest ``J_m`` (kg m^2) of the ``motors`` whose ``peak_Nm`` reaches the joint's ``u_max`` (Nm).

    Raises
    ------
    ValueError
        No motor of the catalogue reaches a joint's torque limit."""
    out = []
    for i, u in enumerate(u_max):
        reach = [m["J_m"] for m in motors if m["peak_Nm"] >= u]
        if not reach:
            raise ValueError(f"no catalogue motor reaches joint {i + 1}'s torque limit of {u:g} Nm")
        out.append(min(reach))
    return np.array(out)


def motors(catalogue: Path = CATALOGUE) -> list[dict[str, Any]]:
    """The catalogue's motors: model, ``peak_Nm`` (instantaneous peak torque, Nm), ``J_m`` (rotor, kg m^2)."""
    return json.loads(catalogue.read_text())["motors"]


def catalogue_prior(prior_file: Path, u_max: Sequence[float], catalogue: Path = CATALOGUE) -> dict[str, Any]:
    """The prior file's data with each rotor's lower bound from the catalogue (:func:`catalogue_bounds`)."""
    data = json.loads(prior_file.read_text())
    lo = catalogue_bounds(motors(catalogue), u_max)
    for e in data["parameters"]:
        if e["name"].endswith(".J_m"):
            e["lo"] = float(lo[int(e["name"][len("theta"):-len(".J_m")]) - 1])
    return data


def margin(robot: Any, steps: Sequence[float] = STEPS) -> list[dict[str, Any]]:
    """PID's entries (ours / thesis, n + 3) at the identified plant and with each joint's stiffness moved by ``steps``
    in log; a run that diverges is reported with its error."""
    from testbed.errors import TestbedError
    from testbed.identify import sessions as S
    from testbed.identify.prior import load_prior

    K0 = robot.mj_model.tendon_stiffness[: robot.n].copy()
    sp = S.space(robot, "H0", load_prior(None))
    x0 = S.identified(robot, K0, sp)
    _, thesis = S.targets(robot)
    runs = S.Runs(robot, 2)
    out = []
    try:
        cases = [(None, 0.0)] + [(j, h) for j in range(robot.n) for h in steps]
        for j, h in cases:
            x = x0.copy()
            if j is not None:
                x[j] += h
            try:
                y = runs([(x, sp, "pid")])[0]
                out.append({"joint": j, "dlogK": h, "ratio": np.exp(y - thesis["pid"]).tolist(), "error": ""})
            except TestbedError as exc:
                out.append({"joint": j, "dlogK": h, "ratio": None, "error": str(exc), "x": x})
    finally:
        runs.close()
    for m in out:  # a run that diverged, again at finer physics steps: the integrator's or the loop's
        if m["error"]:
            x = m.pop("x")
            m["finer"] = [at_step(robot, x, step) for step in FINER]
    return out


def at_step(robot: Any, x: np.ndarray, step: float) -> dict[str, Any]:
    """PID's entries (ours / thesis) of the margin probe's run at unknowns ``x`` (H0's space) with the physics step
    ``step`` (s; RK4, as the model's) in place of the model's, in this process: a divergence that a finer step
    removes is the integrator's, not the closed loop's."""
    from testbed.campaign.worker import _controller, _setup
    from testbed.defaults import default_plant
    from testbed.errors import TestbedError
    from testbed.experiment import simulate_on
    from testbed.identify import sessions as S
    from testbed.identify.prior import load_prior

    sp = S.space(robot, "H0", load_prior(None))
    runs = S.Runs(robot, 1)
    try:
        spec = runs.spec(x, sp, "pid")
    finally:
        runs.close()
    st = _setup(spec)
    plant = default_plant(st.robot, spec.seed, **dict(spec.plant))
    plant.model.opt.timestep = step
    _, thesis = S.targets(robot)
    try:
        run = simulate_on(plant, _controller(spec), st.reference)
    except TestbedError as exc:
        return {"step": step, "ratio": None, "error": str(exc)}
    from testbed.campaign import axes
    from testbed.experiment import row_of

    row = row_of(st.robot, run)
    return {"step": step, "ratio": (np.array([row[a] for a in axes(robot.n)]) / np.exp(thesis["pid"])).tolist(),
            "error": ""}


def summary(res: dict[str, Any]) -> dict[str, Any]:
    """What the study reports of an identification's JSON (``testbed identify --json``)."""
    s1, s1c, s2 = res["stage1"], res["stage1c"], res["stage2"]
    rotors = {p["name"]: {"value": p["value"], "bounds": p["bounds"], "at_bound": p["at_bound"]}
              for p in res["parameters"] if p["name"].endswith(".J_m")}
    return {"stage1": {"cost": s1["cost"], "data_cost": s1["data_cost"], "status": s1["status"],
                       "at_bound": s1["at_bound"]},
            "rotors": rotors,
            "stage1c": {"status": s1c["status"], "nfev": s1c["nfev"], "alpha": s1c["alpha"]},
            "stage2": {"status": s2["status"], "starts": [{"cost": s["cost"], "converged": s["converged"]}
                                                          for s in s2["starts"]],
                       "K": s2["K"], "singular_values": s2["identifiability"]["singular_values"],
                       "interval": s2["interval"]},
            "rows": {r: res["targets"][r]["ratio_seed0" if r == "row_pid" else "ratio"] for r in ROWS}}


def study(progress: Callable[[str], None] = print) -> dict[str, Any]:
    """Parts 1-3 of the module doc."""
    from testbed import identify
    from testbed.identify.prior import DEFAULT_PRIOR
    from testbed.identify.report import jsonable_result
    from testbed.model.robot import DEFAULT_MODEL, Robot
    from testbed.util import jsonable

    t0 = time.perf_counter()
    shipped = Robot.load()
    u_max = shipped.mj_model.actuator_ctrlrange[:, 1]
    data = catalogue_prior(DEFAULT_PRIOR, u_max)
    committed = json.loads(SHIPPED.read_text())
    committed = committed.get("data", committed)
    with tempfile.TemporaryDirectory(prefix="testbed-rotors-") as tmp:
        folder = Path(tmp) / DEFAULT_MODEL.parent.name
        shutil.copytree(DEFAULT_MODEL.parent, folder)
        prior_file = folder / DEFAULT_PRIOR.name
        prior_file.write_text(json.dumps(data, indent=1) + "\n")
        model = folder / DEFAULT_MODEL.name
        progress("rotor catalogue: identifying with the catalogue's rotor bounds ...")
        res = identify.identify(model, prior_file, progress=progress)
        identify.write_identified(model, res, "python -m scenarios.rotor_catalogue")
        cat = jsonable(summary(jsonable_result(res)))
        progress("rotor catalogue: the margin of the catalogue's plant ...")
        cat["margin"] = jsonable(margin(Robot.load(model)))
    progress("rotor catalogue: the margin of the shipped plant ...")
    ship = summary(committed)
    ship["margin"] = jsonable(margin(shipped))
    bounds = dict(zip([f"theta{i + 1}.J_m" for i in range(len(u_max))], catalogue_bounds(motors(), u_max).tolist()))
    return {"catalogue_bounds": bounds, "u_max": u_max.tolist(), "steps": list(STEPS),
            "shipped": ship, "catalogue": cat, "wall_s": time.perf_counter() - t0}


def render(d: dict[str, Any]) -> str:
    """Both identifications side by side, then the margin probe's diverged runs."""
    sh, ca = d["shipped"], d["catalogue"]
    cell = lambda v: " ".join(f"{x:5.2f}" for x in v)  # noqa: E731
    lines = ["rotor lower bounds from the catalogue (kg m^2): " + ", ".join(
        f"{k} {v:.3g} (u_max {u:g} Nm)" for (k, v), u in zip(d["catalogue_bounds"].items(), d["u_max"])),
        f"{'':28s}{'shipped prior (1e-4 each)':>34s}   {'catalogue bounds':>30s}"]
    for tag, f in (("stage 1 cost (data)", lambda s: f"{s['stage1']['cost']:.1f} ({s['stage1']['data_cost']:.1f})"),
                   ("stage 1c status, steps", lambda s: f"{s['stage1c']['status']}, {s['stage1c']['nfev']}"),
                   ("stage 2", lambda s: s["stage2"]["status"]),
                   ("stage 2 largest sing. value", lambda s: f"{s['stage2']['singular_values'][0]:.3g}")):
        lines.append(f"{tag:28s}{f(sh):>34s}   {f(ca):>30s}")
    for name in sh["rotors"]:
        a, b = sh["rotors"][name], ca["rotors"][name]
        star = lambda r: " (bound)" if r["at_bound"] else ""  # noqa: E731
        lines.append(f"{name:28s}{a['value']:>26.3g}{star(a):>8s}   {b['value']:>22.3g}{star(b):>8s}")
    starts = lambda s: "; ".join(f"{q['cost']:.1f} {'y' if q['converged'] else 'n'}"  # noqa: E731
                                 for q in s["stage2"]["starts"])
    lines.append(f"stage 2 starts (cost, converged): shipped {starts(sh)} | catalogue {starts(ca)}")
    lines.append("rows, ours / thesis (th1..th6 | x y z):")
    for r in ROWS:
        lines.append(f"  {r[4:]:4s} shipped   {cell(sh['rows'][r])}")
        lines.append(f"  {r[4:]:4s} catalogue {cell(ca['rows'][r])}")
    change = lambda r, b: float(np.max(np.abs(np.log(np.array(r) / np.array(b["ratio"])))))  # noqa: E731
    lines.append(f"margin: PID on each identified plant, one joint's stiffness moved by {d['steps']} in log:")
    for tag, s in (("shipped", sh), ("catalogue", ca)):
        bad = [m for m in s["margin"] if m["error"]]
        base = next(m for m in s["margin"] if m["joint"] is None)
        moved = max((m for m in s["margin"] if m["joint"] is not None and not m["error"]),
                    key=lambda m: np.max(np.abs(np.log(np.array(m["ratio"]) / np.array(base["ratio"])))))
        lines.append(f"  {tag}: {len(bad)} of {len(s['margin']) - 1} runs diverge"
                     + "".join(f"; joint {m['joint'] + 1} {m['dlogK']:+g}: {m['error'].split('a run failed: ')[-1]}"
                               + "".join(f"; at a {f['step'] * 1e3:g} ms step "
                                         + (f"it diverges too ({f['error']})" if f["error"] else
                                            f"it holds, largest entry change {change(f['ratio'], base):.4f} in log")
                                         for f in m.get("finer", []))
                               for m in bad)
                     + f"; largest entry change of a run that holds: joint {moved['joint'] + 1} {moved['dlogK']:+g}, "
                     f"{np.max(np.abs(np.log(np.array(moved['ratio']) / np.array(base['ratio'])))):.3f} in log")
    lines.append(f"{d['wall_s']:.0f} s")
    return "\n".join(lines)


def main() -> None:
    from scenarios._common import result_main
    from testbed.progress import log

    result_main(__doc__, RESULT, lambda _: study(progress=log), render)


if __name__ == "__main__":
    main()
