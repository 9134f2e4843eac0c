"""Error budget: each controller on a ladder of plants, from its own model to the default plant.

``exact -> +delay -> +stiction -> +encoders -> +flexibility -> +model error``: every step adds one effect
the controllers' rigid model does not have, so the growth of the RMS error from one step to
the next is that effect's share. The runs go through the campaign engine (one row each in
``DIR/runs.parquet``, resumable).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from testbed import campaign

# plant fields of each step (the rest are the robot's default plant: PlantConfig's defaults and its robot.json's
# plant fields, the M-16iB's one-tick delay among them)
_EXACT = {"rigid": True, "perturb": False, "encoder_bits": None, "velocity": "exact", "coulomb": "sign"}
STEPS: list[tuple[str, dict[str, Any]]] = [
    ("exact", {**_EXACT, "delay": 0}),
    ("+delay", _EXACT),
    ("+stiction", {"rigid": True, "perturb": False, "encoder_bits": None, "velocity": "exact"}),
    ("+encoders", {"rigid": True, "perturb": False}),
    ("+flexibility", {"perturb": False}),
    ("+model error", {}),
]


def specs(names: list[str], seed: int = 0, options: dict[str, dict[str, Any]] | None = None,
          reference: str = "rigid", model: str | None = None) -> list[tuple[str, campaign.RunSpec]]:
    """(step, run) pairs of the ladder; the controllers' speed signal follows each plant's."""
    options = options or {}
    out = []
    for step, fields in STEPS:
        for name in names:
            opt = dict(options.get(name, {}))
            opt["velocity"] = fields.get("velocity", "difference")
            out.append((step, campaign.RunSpec(int(seed), name, tuple(sorted(fields.items())),
                                               tuple(sorted(opt.items())), reference, model)))
    return out


def budget(names: list[str], out: str | Path, seed: int = 0, options: dict[str, dict[str, Any]] | None = None,
           reference: str = "rigid", model: str | None = None, jobs: int = 2,
           progress: bool = True) -> dict[str, Any]:
    """Run the ladder; JSON ``{"steps", "controllers": {name: {"rms_theta", "rms_xyz"}}}`` plus run counts."""
    pairs = specs(names, seed, options, reference, model)
    res = campaign.run_campaign([s for _, s in pairs], out, jobs=jobs, progress=progress)
    rows = dict(zip([id(s) for _, s in pairs], res.rows))
    ctl: dict[str, dict[str, list]] = {n: {"rms_theta": [], "rms_xyz": [], "error": []} for n in names}
    for (_, s) in pairs:
        r = rows[id(s)]
        nj = campaign.joints_of([r])
        ctl[s.controller]["rms_theta"].append([r[f"rms_theta_{i}"] for i in range(1, nj + 1)])
        ctl[s.controller]["rms_xyz"].append([r[f"rms_{a}"] for a in "xyz"])
        ctl[s.controller]["error"].append(r["error"])
    from testbed.defaults import robot_of

    robot = robot_of(model)
    return {"steps": [s for s, _ in STEPS], "seed": seed, "controllers": ctl, "G": robot.G.tolist(),
            "comparison": None if (c := robot.defaults.comparison) is None else c.file,
            "published_pid": None if c is None or c.table.joint_unit != "joint rad" else c.table["pid"],
            **res.json()}


def table(data: dict[str, Any]) -> str:
    """The ladder as text: per controller, RMS per axis per step (theta rad, x y z mm)."""

    nj = max((len(th) for d in data["controllers"].values() for th in d["rms_theta"]), default=0)
    lines = [f"error budget, seed {data['seed']}: RMS per step (theta rad, x y z mm)",
             "                    " + " ".join(f"{'th' + str(i):>7s}" for i in range(1, nj + 1)) + "   "
             + " ".join(f"{c + ' mm':>7s}" for c in "xyz")]
    for name, d in data["controllers"].items():
        for step, th, xyz, err in zip(data["steps"], d["rms_theta"], d["rms_xyz"], d["error"]):
            row = f"{name:6s} {step:13s}" + " ".join(f"{v:7.4f}" for v in th) + "   " + " ".join(
                f"{1e3 * v:7.3f}" for v in xyz)
            lines.append(row + (f"  ({err})" if err else ""))
    if data.get("published_pid") is not None:
        t = data["published_pid"]  # joint entries in rad at the joints: ours there are motor-side / G
        G = np.asarray(data["G"], float)
        ours = np.asarray(data["controllers"].get("pid", {}).get("rms_theta", [[np.nan] * len(G)])[-1]) / G
        lines.append(f"{'thesis PID (joint)':20s}" + " ".join(f"{v:7.4f}" for v in t[:-3]) + "   "
                     + " ".join(f"{1e3 * v:7.3f}" for v in t[-3:]))
        lines.append(f"{'pid, last step / G':20s}" + " ".join(f"{v:7.1e}" for v in ours)
                     + "   (rad at the joints: the thesis's unit, python -m scenarios.table_units)")
    return "\n".join(lines)


def render(data: dict[str, Any]) -> str:
    """``testbed budget``'s text, a view of its data alone (as ``--json`` wrote it): the ladder's
    :func:`table` and, where the study drew one, the plot's file."""
    return table(data) + (f"\nplot: {data['png']}" if data.get("png") else "")


def plot(data: dict[str, Any], path: str | Path) -> Path:
    """Stacked bars: per controller and joint, the error of ``exact`` and what each step adds."""
    from testbed.metrics.plots import pyplot, save_png

    plt = pyplot()
    names = list(data["controllers"])
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 4.0), sharey=True, squeeze=False)
    colors = plt.get_cmap("viridis")(np.linspace(0.1, 0.9, len(data["steps"])))
    for ax, name in zip(axes[0], names):
        e = np.array(data["controllers"][name]["rms_theta"], dtype=float)  # (steps, n)
        nj = e.shape[1]
        labels = [f"th{i}" for i in range(1, nj + 1)]
        inc = np.diff(np.vstack([np.zeros(nj), np.fmax.accumulate(np.nan_to_num(e), axis=0)]), axis=0)
        bottom = np.zeros(nj)
        for step, d, c in zip(data["steps"], inc, colors):
            ax.bar(labels, d, bottom=bottom, color=c, label=step)
            bottom += d
        ax.set_title(name)
        ax.set_yscale("symlog", linthresh=1e-4)
    axes[0][0].set_ylabel("motor-side RMS error (rad), cumulative")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle(f"error budget (seed {data['seed']}): what each effect adds")
    fig.tight_layout()
    return save_png(fig, path)
