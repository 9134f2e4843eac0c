"""What holds the TCP error: the floor of PID's Cartesian RMS on the plant, and what would lift it.

The thesis's PID row has 2.2 / 3.8 / 1.9 mm of TCP error (Table 5.1, CompuGauge 3D, accuracy 0.15 mm);
the default plant's PID run, fitted to the row's joint entries, has a tenth or less of it. This experiment
splits the simulated TCP error ``tcp - FK(q_d)`` into its two sources,

- the motors' tracking error, ``FK(theta / G) - FK(q_d)`` (the TCP if the joints were rigid at the motor
  angles): motor-side RMS errors of about 1e-3 rad through gears of 23-192 are microradians at the links;
- the springs' deflection, ``tcp - FK(theta / G)`` (what the links do that the motors do not),

and measures what the joint stiffness can do to the Cartesian row: each group of springs at the lower end of its
cited range (``models/m16ib/prior.json``), one group of joints at a time and all together, the RMS per axis and
what it does to the joint entries. (A CompuGauge time lag is no candidate: one lag applies to all three
controllers' runs, and PWA's x entry, 0.7 mm at the path's TCP speeds, caps it near 1 ms.)

Run: python -m scenarios.cartesian_floor [--json] [--out DIR]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios._common import emit, out_dir, parser
from testbed import metrics
from testbed.defaults import default_plant
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.identify import load_prior
from testbed.metrics.plots import pyplot, save_png
from testbed.metrics.tcp_error import split
from testbed.model.published import comparison_of


def study(seed: int = 0) -> dict[str, Any]:
    """PID on the default plant and on softer springs (see the module doc)."""
    st = realize(Experiment())
    robot, ref = st.robot, st.reference
    prior = load_prior()
    K_lo = np.array([prior[f"spring{i + 1}.K"].lo for i in range(robot.n)])
    K0 = robot.drive.K.copy()
    T = comparison_of(robot).table.motor_side("pid", robot.G)  # joints in rad at the joint, on the motor side
    D0 = robot.drive.D_k.copy()
    cases: dict[str, np.ndarray | None] = {"identified springs": None}
    groups = {"joints 1-3": [0, 1, 2], "joints 4-6": [3, 4, 5], "all joints": list(range(robot.n))}
    for name, js in groups.items():
        K = K0.copy()
        K[js] = K_lo[js]
        cases[f"{name} at the cited lower bound"] = K
    out: dict[str, Any] = {"cases": {}, "thesis_xyz_mm": (1e3 * T[-3:]).tolist()}
    for name, K in cases.items():
        kw = {} if K is None else {"joint_stiffness": tuple(K), "joint_damping": tuple(D0 * np.sqrt(K / K0))}
        run = simulate_on(default_plant(robot, seed, **kw), synthesize_on("pid", robot, ref), ref)
        r = metrics.rms(run)
        e = np.concatenate([r["rms_theta"], r["rms_xyz"]])
        parts = split(robot, run)
        case = {"ratio": (e / T).tolist(), "split_mm": {k: (1e3 * v).tolist() for k, v in parts.items()},
                "saturated_any_ticks": int(np.any(run.sat[: run.H], axis=1).sum())}
        if K is None:
            tcp_speed = np.linalg.norm(np.diff(run.tcp_ref[: run.H], axis=0), axis=1) / ref.Ts
            out["tcp_speed_rms"] = float(np.sqrt(np.mean(tcp_speed**2)))
            out["tcp_speed_max"] = float(tcp_speed.max())
            out["run"] = run
        out["cases"][name] = case
    return out


def main(argv: list[str] | None = None) -> int:
    p = parser("what holds PID's TCP error on the plant (motors against springs, and softer springs)")
    args = p.parse_args(argv)
    out = out_dir(args.out)
    res = study(args.seed)
    run = res.pop("run")
    plt = pyplot()
    fig, ax = plt.subplots(1, 1, figsize=(7, 4.2))
    names = list(res["cases"])
    x = np.arange(3)
    for j, nm in enumerate(names):
        ax.bar(x + 0.2 * j, res["cases"][nm]["ratio"][-3:], width=0.2, label=nm)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(x + 0.3, ["x", "y", "z"])
    ax.set_yscale("log")
    ax.set_ylabel("PID TCP RMS / thesis Table 5.1")
    ax.set_title("stiffness at its cited lower bound")
    ax.legend(fontsize=7)
    fig.tight_layout()
    png = save_png(fig, out / "cartesian_floor.png")
    del run
    res["png"] = str(png)
    emit(res, report(res), args.json)
    return 0


def report(res: dict[str, Any]) -> str:
    """The study's text, a view of its data alone (``--json``'s object renders the same text)."""
    lines = [f"PID on the default plant; thesis TCP row (mm): {' '.join(f'{v:.1f}' for v in res['thesis_xyz_mm'])}; "
             f"TCP speed RMS {res['tcp_speed_rms']:.2f} m/s, peak {res['tcp_speed_max']:.2f} m/s"]
    for nm, c in res["cases"].items():
        sp = c["split_mm"]
        lines.append(f"{nm:38s} ratio joints " + " ".join(f"{v:5.2f}" for v in c["ratio"][:-3])
                     + " | x y z " + " ".join(f"{v:5.3f}" for v in c["ratio"][-3:])
                     + f" | TCP mm: motors {np.linalg.norm(sp['motor']):.3f}, "
                     f"springs {np.linalg.norm(sp['spring']):.3f}, saturated ticks {c['saturated_any_ticks']}")
    lines.append(f"wrote {res['png']}")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
