"""Summaries of a campaign's rows: mean and std per controller and per setting, and win counts.

Rows are grouped by every input that varies among them (plant fields, controller options, the
reference kind, the model file's hash, the package version), so that runs of different settings
are never pooled into one mean; wins compare the controllers on the same seed and setting.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from typing import Any

import numpy as np

from testbed.campaign.worker import joints_of


def axes(n: int) -> list[str]:
    """The RMS columns of an ``n``-joint robot's runs: theta_1..n, then x, y, z."""
    return [f"rms_theta_{i}" for i in range(1, n + 1)] + ["rms_x", "rms_y", "rms_z"]


def axes_of(rows: list[dict[str, Any]]) -> list[str]:
    """The RMS columns of a campaign's rows."""
    return axes(joints_of(rows))

GLOBAL_INPUTS = ("reference", "model_hash", "version")
METRICS = ("wrist", "cartesian", "all_joints")


def _plant(r: dict[str, Any]) -> dict[str, Any]:
    return json.loads(r["plant"]) if r.get("plant") else {}


def _study(r: dict[str, Any]) -> dict[str, Any]:
    """The row's study fields (:data:`testbed.campaign.spec.STUDY_FIELDS`; files by name, their hashes left out)."""
    from testbed.campaign.spec import STUDY_FIELDS

    d = json.loads(r["study"]) if r.get("study") else {}
    return {k: v for k, v in d.items() if k in STUDY_FIELDS}


def _options(r: dict[str, Any]) -> dict[str, Any]:
    return json.loads(r["options"]) if r.get("options") else {}


def varying_inputs(rows: list[dict[str, Any]]) -> tuple[list[str], list[str], dict[str, list[str]]]:
    """Inputs that take more than one value among ``rows``: global ones, plant and study fields, and each
    controller's option fields."""
    glob = [k for k in GLOBAL_INPUTS if len({r.get(k) for r in rows}) > 1]
    fields = sorted({f for r in rows for f in _plant(r)})
    plant = [f for f in fields if len({json.dumps(_plant(r).get(f, UNSET)) for r in rows}) > 1]
    studied = sorted({f for r in rows for f in _study(r)})
    plant += [f for f in studied if len({json.dumps(_study(r).get(f, UNSET)) for r in rows}) > 1]
    opts: dict[str, list[str]] = {}
    for c in dict.fromkeys(r["controller"] for r in rows):
        mine = [r for r in rows if r["controller"] == c]
        names = sorted({f for r in mine for f in _options(r)})
        opts[c] = [f for f in names if len({json.dumps(_options(r).get(f, UNSET)) for r in mine}) > 1]
    return glob, plant, opts


UNSET = "default"  # an input a run left unset (the robot's default plant, the controller's own value)


def setting_text(inputs: dict[str, Any]) -> str:
    """A setting as the tables print it, `` [payload_rel=0.05, delay=default]``."""
    if not inputs:
        return ""
    return " [" + ", ".join(f"{k}={v}" for k, v in inputs.items()) + "]"


def _label(controller: str, opts: dict[str, Any]) -> str:
    return controller if not opts else controller + " " + " ".join(f"{k}={v}" for k, v in opts.items())


def summarize(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Mean and std per (controller, setting) over the successful rows, and wins per setting.

    Returns
    -------
    dict
        ``controllers`` (in the campaign's order), ``axes``, ``varying`` (the inputs that vary),
        ``by_inputs``: one entry per controller and setting, ``{"controller", "inputs": {field: value
        for every input that varies}, "runs", "mean": [9], "std": [9]}`` (rad, m); ``stats``: the same
        keyed by a label (the controller's name where nothing varies); ``wins``: one entry per setting,
        ``{"inputs", "seeds", "wins": {"wrist" | "cartesian" | "all_joints": {label: count}}}``: per
        seed where every controller of the setting finished, the lowest mean of the last three joints (a
        six-axis arm's wrist), norm of x y z, mean of every joint; ``failed``: rows with an error.
    """
    rows = list(rows)
    ok = [r for r in rows if not r["error"]]
    AX = axes_of(ok)
    nj = len(AX) - 3
    wrist = range(max(1, nj - 2), nj + 1)
    names = list(dict.fromkeys(r["controller"] for r in rows))
    glob, plant_vary, opt_vary = varying_inputs(rows)

    def setting(r: dict[str, Any]) -> dict[str, Any]:
        p = {**_plant(r), **_study(r)}  # plant and study fields share no name
        return {**{k: r.get(k) for k in glob}, **{f: p.get(f, UNSET) for f in plant_vary}}  # unset: not None

    def contestant(r: dict[str, Any]) -> tuple[str, dict[str, Any]]:
        o = _options(r)
        own = {f"{r['controller']}.{f}": o.get(f, UNSET) for f in opt_vary.get(r["controller"], [])}
        return _label(r["controller"], {k.split(".", 1)[1]: v for k, v in own.items()}), own

    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    meta: dict[tuple[str, str], dict[str, Any]] = {}
    for r in ok:
        lab, own = contestant(r)
        st = setting(r)
        key = (lab, json.dumps(st, sort_keys=True))
        groups.setdefault(key, []).append(r)
        meta[key] = {"controller": r["controller"], "inputs": {**st, **own}, "label": lab}
    by_inputs, stats = [], {}
    for key, rs in groups.items():
        a = np.array([[r[k] for k in AX] for r in rs], dtype=float)
        entry = {"controller": meta[key]["controller"], "inputs": meta[key]["inputs"], "runs": len(rs),
                 "mean": a.mean(0).tolist(), "std": a.std(0).tolist()}
        by_inputs.append(entry)
        st = json.loads(key[1])
        label = meta[key]["label"] + setting_text(st)
        stats[label] = {"runs": len(rs), "mean": entry["mean"], "std": entry["std"]}
    wins = []
    settings = list(dict.fromkeys(json.dumps(setting(r), sort_keys=True) for r in rows))
    for st_key in settings:
        mine = [r for r in ok if json.dumps(setting(r), sort_keys=True) == st_key]
        labels = list(dict.fromkeys(contestant(r)[0] for r in rows if json.dumps(setting(r), sort_keys=True)
                                    == st_key))
        per_seed: dict[int, dict[str, dict[str, Any]]] = {}
        for r in mine:
            per_seed.setdefault(r["seed"], {})[contestant(r)[0]] = r
        count = {m: dict.fromkeys(labels, 0) for m in METRICS}
        seeds = 0
        for g in per_seed.values():
            if len(g) != len(labels) or len(labels) < 2:
                continue
            seeds += 1
            score = {
                "wrist": {n: np.mean([g[n][f"rms_theta_{i}"] for i in wrist]) for n in labels},
                "cartesian": {n: np.linalg.norm([g[n][k] for k in ("rms_x", "rms_y", "rms_z")]) for n in labels},
                "all_joints": {n: np.mean([g[n][f"rms_theta_{i}"] for i in range(1, nj + 1)]) for n in labels},
            }
            for m, d in score.items():
                count[m][min(d, key=d.get)] += 1
        wins.append({"inputs": json.loads(st_key), "seeds": seeds, "wins": count})
    return {"controllers": names, "axes": AX, "units": {"mean": f"rad (theta_1..{nj}), m (x, y, z)"},
            "varying": glob + plant_vary + [f"{c}.{f}" for c, fs in opt_vary.items() for f in fs],
            "by_inputs": by_inputs, "stats": stats, "wins": wins, "failed": len(rows) - len(ok)}


def summary_table(s: dict[str, Any]) -> str:
    """:func:`summarize` as text: mean +- std (theta rad, x y z mm) per controller and setting, and wins."""
    lines = ["mean +- std over the runs (theta rad, x y z mm)"
             + (f"; settings differ in {', '.join(s['varying'])}" if s["varying"] else "")]
    for label, st in s["stats"].items():
        nj = len(st["mean"]) - 3
        th = " ".join(f"{m:.4f}+-{d:.4f}" for m, d in zip(st["mean"][:nj], st["std"][:nj]))
        xyz = " ".join(f"{1e3 * m:.3f}+-{1e3 * d:.3f}" for m, d in zip(st["mean"][nj:], st["std"][nj:]))
        lines.append(f"{label:6s} ({st['runs']} runs) theta {th}  xyz {xyz}")
    for w in s["wins"]:
        where = setting_text(w["inputs"])
        for m, d in w["wins"].items():
            lines.append(f"wins on {m:10s}{where}: " + ", ".join(f"{n} {c}" for n, c in d.items())
                         + f" (of {w['seeds']} seeds)")
    if s["failed"]:
        lines.append(f"{s['failed']} run(s) failed (their error is in the table's 'error' column)")
    return "\n".join(lines)
