"""Beyond the thesis (Ch. 6): PID on the rigid and on the flexible-joint-aware reference.

Runs PID on the flexible plant without the model error and on the default plant, once with the
rigid reference (``theta_d = G q_d``) and once with the flexible one (the planned spring
deflection, :mod:`testbed.reference.flexible`); plots the TCP error of each and the planned deflection.

Run: python -m scenarios.flexible_reference [--json] [--out DIR]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios._common import emit, out_dir, parser
from testbed import metrics
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.metrics.plots import pyplot, save_png
from testbed.model.plant import Plant, PlantConfig
from testbed.reference.flexible import deflection

MIMO = ("atv", "pwa", "tvlqr")


def study(seed: int = 0) -> dict[str, Any]:
    """TCP RMS (m) and runs of PID per reference kind and plant (no model error / default)."""
    out: dict[str, Any] = {"runs": {}, "rms_xyz": {}, "rms_theta": {}, "deflection_max": None, "mimo_tcp_mm": {}}
    for kind in ("rigid", "flexible"):
        st = realize(Experiment(reference=kind))
        if kind == "flexible":
            out["deflection_max"] = np.abs(deflection(st.robot, st.reference)).max(0).tolist()
            out["u_peak_ff"] = (np.abs(st.reference.u_d).max(0) / st.robot.u_max).tolist()
            out["t_f_flexible"] = st.plan.t_f
        else:
            out["t_f_rigid"] = st.plan.t_f
        for plant in ("no model error", "default"):
            cfg = PlantConfig(perturb=False) if plant == "no model error" else PlantConfig(seed=seed)
            run = simulate_on(Plant(st.robot, cfg), synthesize_on("pid", st.robot, st.reference), st.reference)
            r = metrics.rms(run)
            key = f"{kind}, {plant}"
            out["runs"][key] = run
            out["rms_xyz"][key] = r["rms_xyz"].tolist()
            out["rms_theta"][key] = r["rms_theta"].tolist()
        # the MIMO trackers take the flexible reference unchanged (they linearize the rigid model)
        for name in MIMO:
            run = simulate_on(Plant(st.robot, PlantConfig(perturb=False)), synthesize_on(name, st.robot, st.reference),
                          st.reference)
            out["mimo_tcp_mm"][f"{name}, {kind}"] = 1e3 * float(np.linalg.norm(metrics.rms(run)["rms_xyz"]))
        if kind == "flexible":  # how far the flexible torque is from the rigid model's along the same motion
            ref, rm = st.reference, st.robot.rigid
            H = ref.H
            x = ref.x_d[:H]
            acc = np.array([rm.f(x[k], ref.u_d[k], None)[st.robot.n:] for k in range(0, H, 10)])
            out["rigid_model_accel_residual"] = float(np.max(np.abs(acc - ref.ddtheta_d[:H:10])))
            out["rigid_model_accel_scale"] = float(np.max(np.abs(ref.ddtheta_d[:H])))
    out["st"] = st
    return out


def main(argv: list[str] | None = None) -> int:
    p = parser("PID on the rigid vs the flexible-joint-aware reference")
    args = p.parse_args(argv)
    out = out_dir(args.out)
    res = study(args.seed)
    plt = pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.2))
    for key, run in res["runs"].items():
        H = run.H
        e = 1e3 * np.linalg.norm(run.tcp[:H] - run.tcp_ref[:H], axis=1)
        a = ax[0] if key.endswith("no model error") else ax[1]
        a.plot(run.t[:H], e, lw=0.8, label=key.split(",")[0] + " reference")
    for a, title in zip(ax[:2], ("flexible plant, no model error", "default plant (model error)")):
        a.set_title(f"PID TCP error, {title}")
        a.set_xlabel("t (s)")
        a.set_ylabel("|TCP - reference| (mm)")
        a.legend()
    st = res["st"]
    ax[2].plot(st.reference.t, 1e3 * deflection(st.robot, st.reference))
    ax[2].set_title("planned spring deflection theta_d/G - q_d")
    ax[2].set_xlabel("t (s)")
    ax[2].set_ylabel("mrad")
    ax[2].legend([f"joint {i}" for i in range(1, st.robot.n + 1)], fontsize=7)
    fig.tight_layout()
    png = save_png(fig, out / "flexible_reference.png")
    norms = {k: 1e3 * float(np.linalg.norm(v)) for k, v in res["rms_xyz"].items()}
    data = {k: res[k] for k in ("rms_xyz", "rms_theta", "deflection_max", "u_peak_ff", "t_f_rigid", "t_f_flexible",
                                "mimo_tcp_mm", "rigid_model_accel_residual", "rigid_model_accel_scale")}
    data.update(tcp_rms_norm_mm=norms, png=str(png))
    emit(data, report(data), args.json)
    return 0


def report(res: dict[str, Any]) -> str:
    """The study's text, a view of its data alone (``--json``'s object renders the same text)."""
    norms = res["tcp_rms_norm_mm"]
    lines = ["PID TCP RMS norm (mm): " + ", ".join(f"{k} {v:.3f}" for k, v in norms.items()),
             "ratio flexible / rigid: no model error "
             f"{norms['flexible, no model error'] / norms['rigid, no model error']:.3f}, "
             f"default plant {norms['flexible, default'] / norms['rigid, default']:.3f}",
             "max planned deflection (mrad): " + " ".join(f"{1e3 * v:.3f}" for v in res["deflection_max"]),
             f"flexible feedforward peak / u_max: {max(res['u_peak_ff']):.4f} (planned with a 1 % torque margin: "
             f"t_f {res['t_f_flexible']:.3f} s against {res['t_f_rigid']:.3f} s)",
             "TCP RMS norm (mm), no model error, MIMO trackers: " + ", ".join(
                 f"{k} {v:.3f}" for k, v in res["mimo_tcp_mm"].items()),
             f"inconsistency the MIMO trackers see: the rigid model driven by the flexible torque accelerates "
             f"the rotors by up to {res['rigid_model_accel_residual']:.3g} rad/s^2 off the reference's "
             f"(reference peak {res['rigid_model_accel_scale']:.3g} rad/s^2)",
             f"wrote {res['png']}"]
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
