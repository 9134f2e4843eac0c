"""The thesis's PWA case studies on the 1-DOF and 2-DOF arms (Sec. 5.3, 5.4.4).

The toy arms are MJCF models in ``models/`` with the same structure as the M-16iB
(rotor, spring, motor), run through the same Robot / Plant / PWA machinery; the plant
is the rigid variant (G = 1, no compliance) with a seeded 5 % perturbation of the
masses, inertias and damping.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scenarios._common import emit, out_dir, parser
from testbed.experiment import simulate_on, synthesize_on
from testbed.metrics import record
from testbed.metrics.plots import pyplot, save_png
from testbed.model import robots
from testbed.model.plant import Plant, PlantConfig
from testbed.reference import reference_from_trajectory
from testbed.reference.primitives import primitive

TOYS: dict[str, dict[str, Any]] = {
    "1dof": {"robot": "toy_1dof", "b": [np.pi / 4], "c": [np.pi / 9], "omega": [2.0]},
    "2dof": {"robot": "toy_2dof", "b": [np.pi / 4, np.pi / 3], "c": [np.pi / 9, np.pi / 6], "omega": [2.0, 1.0]},
}
T_END = 3.0  # s
UNCERTAINTY = 0.05


def plant_config(seed: int = 0) -> PlantConfig:
    """The toys' plant: the rigid arm with a 5 % error in every parameter (Sec. 5.4.4): link masses, inertias
    and friction 5 % above the model for seed 0, a random sign per group for a seed k >= 1."""
    return PlantConfig(rigid=True, perturb=True, seed=seed, links_rel=UNCERTAINTY, friction_rel=UNCERTAINTY,
                       encoder_bits=None, velocity="exact")


def toy_pwa(name: str, gamma: float = 8.0) -> tuple[Any, Any, Any]:
    """The toy ``name``'s robot, reference (the primitive of Sec. 5.4.4 over ``T_END``) and PWA controller."""
    toy = TOYS[name]
    robot = robots.load(toy["robot"])
    ref = reference_from_trajectory(robot, primitive(toy["b"], toy["c"], toy["omega"]), T_END, hold=0.0)
    # Sec. 5.4.4: Q = 500 I, V = 1 (the robot folder's R_pwa); the PD fallback is never reached in the thesis
    # and is not given for the toys: the folder's K_P = 50, K_V = 5.
    ctl = synthesize_on("pwa", robot, ref, gamma=gamma, Q_pos=(500.0,), Q_vel=(500.0,), velocity="exact")
    return robot, ref, ctl


def study(name: str, seed: int = 0, gamma: float = 8.0) -> dict[str, Any]:
    """Synthesize PWA for the toy ``name`` and simulate it under 5 % parameter uncertainty."""
    robot, ref, ctl = toy_pwa(name, gamma)
    plant = Plant(robot, plant_config(seed))
    run = simulate_on(plant, ctl, ref)
    H = ref.H
    region = run.diagnostics["region"][:H]
    e = ref.theta_d[:H] - run.theta[:H]
    return {
        "robot": robot, "reference": ref, "controller": ctl, "run": run,
        "L": ctl.L,
        "rms": np.sqrt(np.mean(e**2, axis=0)).tolist(),
        "left_regions": bool(run.diagnostics["fallback"][:H].any()),
        "fallback_ticks": int(run.diagnostics["fallback"][:H].sum()),
        "nondecreasing": bool(np.all(np.diff(region[region >= 0]) >= 0)),
        "max_du": float(np.max(np.abs(np.diff(run.u[:H], axis=0)))),
        "hurwitz": bool(all(np.max(np.linalg.eigvals(A - B @ K).real) < 0
                            for A, B, K in zip(ctl.A, ctl.B, ctl.K))),
    }


def figure(res: dict[str, Any], title: str, path: Path) -> Path:
    """Figs. 5.3 / 5.6 / 5.7: phase planes with operating points (and ellipses in 1-DOF), regions."""
    plt = pyplot()

    ref, ctl, run = res["reference"], res["controller"], res["run"]
    n, H = ref.theta_d.shape[1], ref.H
    fig, ax = plt.subplots(1, n + 1, figsize=(5 * (n + 1), 4.2))
    for j in range(n):
        a = ax[j]
        a.plot(ref.theta_d[:H, j], ref.dtheta_d[:H, j], "b-", lw=1, label="reference")
        a.plot(run.theta[:H, j], run.dtheta[:H, j], "r--", lw=0.8, label="robot")
        a.plot(ctl.xc[:, j], ctl.xc[:, n + j], "k.", ms=3, label=f"operating points (L = {ctl.L})")
        if n == 1:
            th = np.linspace(0, 2 * np.pi, 60)
            for i in range(ctl.L):
                w, V = np.linalg.eigh(ctl.E[i])
                pts = ctl.xc[i][:, None] + V @ (np.sqrt(w)[:, None] * np.vstack([np.cos(th), np.sin(th)]))
                a.plot(pts[0], pts[1], "g-", lw=0.3)
        a.set_xlabel(f"q{j + 1} (rad)")
        a.set_ylabel(f"dq{j + 1} (rad/s)")
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    ax[n].step(ref.t[:H], run.diagnostics["region"][:H] + 1, where="post", label="region index")
    ax2 = ax[n].twinx()
    ax2.plot(ref.t[:H], run.u[:H], lw=0.8)
    ax2.plot(ref.t[:H], ref.u_d[:H], "k:", lw=0.8)
    ax[n].set_xlabel("t (s)")
    ax[n].set_ylabel("region (0 = fallback)")
    ax2.set_ylabel("applied (solid) and feedforward (dotted) torque, Nm")
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def main(name: str, argv: list[str] | None = None) -> int:
    """CLI of a toy study: prints ``L``, ``rms``, ``left_regions``, ``nondecreasing``."""
    p = parser(f"PWA case study, {name} arm (thesis Sec. 5.3-5.4)")
    p.add_argument("--gamma", type=float, default=8.0, help="ellipsoid ratio (thesis: 8)")
    args = p.parse_args(argv)
    if not args.gamma > 0:
        p.error(f"gamma must be positive, got {args.gamma}")
    out = out_dir(args.out)
    res = study(name, args.seed, args.gamma)
    png = figure(res, f"PWA on the {name} arm, 5 % parameter uncertainty", out / f"toy_{name}.png")
    rrd = record.record(res["run"], res["robot"].mj_model, out / f"toy_{name}.rrd")
    data = {k: res[k] for k in ("L", "rms", "left_regions", "nondecreasing", "max_du", "fallback_ticks", "hurwitz")}
    data.update(png=str(png), rrd=str(rrd))
    human = "\n".join([f"{name}: L = {res['L']} operating points",
                       f"  RMS tracking error (rad)   {np.round(res['rms'], 6).tolist()}",
                       f"  left every region          {res['left_regions']} ({res['fallback_ticks']} ticks)",
                       f"  region index nondecreasing {res['nondecreasing']}",
                       f"  largest torque step        {res['max_du']:.4f} Nm per tick",
                       f"  wrote {png} and {rrd}"])
    emit(data, human, args.json)
    return 0
