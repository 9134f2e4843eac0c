"""Thesis Ch. 4: ATV against PID on the jerk plan, flexible plant; the eta = 25 versus 5 effect.

Run: python -m scenarios.ch4_atv [--json] [--out out]
Figures as in the thesis: v_k, w_k (Fig. 4.2), alpha_k (Fig. 4.3), sigma_max of K1(k), K2(k)
against K_P, K_V for eta = 25 (Fig. 4.4) and eta = 5 (Fig. 4.5).
"""

from __future__ import annotations

import numpy as np

from scenarios._common import emit, out_dir, parser
from testbed import metrics
from testbed.defaults import default_plant
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.metrics import record
from testbed.metrics.plots import pyplot, save_png


def main(argv: list[str] | None = None) -> int:
    args = parser("ATV vs PID on the jerk plan (thesis Ch. 4)").parse_args(argv)
    out = out_dir(args.out)
    st = realize(Experiment())
    atv5 = synthesize_on("atv", st.robot, st.reference, eta=5.0)
    atv25 = synthesize_on("atv", st.robot, st.reference, eta=25.0)
    pid = synthesize_on("pid", st.robot, st.reference)
    runs = [simulate_on(default_plant(st.robot, args.seed), c, st.reference, progress=True) for c in (pid, atv5)]
    rrd = record.record(runs, st.robot.mj_model, out / "ch4_atv.rrd", labels=["pid", "atv"])

    plt = pyplot()

    t = st.reference.t[: atv5.H]
    fig, ax = plt.subplots(2, 3, figsize=(16, 8), sharex=True)
    ax[0, 0].plot(t, atv5.report.extra["v"])
    ax[0, 0].set_title("v_k (rad), Fig. 4.2")
    ax[1, 0].plot(t, atv5.report.extra["w"])
    ax[1, 0].set_title("w_k (rad/s), Fig. 4.2")
    ax[0, 1].plot(t, atv5.alpha)
    ax[0, 1].set_title("alpha_k (Nm), Fig. 4.3")
    ax[1, 1].plot(runs[0].t, runs[0].reference.theta_d - runs[0].theta, lw=0.6)
    ax[1, 1].set_title("PID motor-side error (rad)")
    for row, (ctl, eta) in enumerate(((atv25, 25), (atv5, 5))):
        a = ax[row, 2]
        a.plot(t, ctl.report.sigma_max_pos, label="sigma_max K1(k)")
        a.plot(t, ctl.report.sigma_max_vel, label="sigma_max K2(k)")
        a.axhline(max(ctl.K_P), color="C0", ls="--", lw=0.8, label="sigma_max K_P")
        a.axhline(max(ctl.K_V), color="C1", ls="--", lw=0.8, label="sigma_max K_V")
        a.set_title(f"eta = {eta} (Fig. 4.{4 if eta == 25 else 5})")
        a.legend(fontsize=7)
    for a in ax.ravel():
        a.grid(alpha=0.3)
    fig.tight_layout()
    png = save_png(fig, out / "ch4_atv.png")
    res = {n: metrics.summary(st.robot, r) for n, r in zip(("pid", "atv"), runs)}
    data = {"t_f": st.plan.t_f, "H": atv5.H, "K1_0": atv5.K_pos[0], "K2_0": atv5.K_vel[0],
            "sigma_max_K1_eta5": [float(atv5.report.sigma_max_pos.max())],
            "sigma_max_K2_eta5": float(atv5.report.sigma_max_vel.max()),
            "sigma_max_K2_eta25": float(atv25.report.sigma_max_vel.max()),
            "alpha_max": np.abs(atv5.alpha).max(0), "controllers": res, "rrd": str(rrd), "png": str(png)}
    np.set_printoptions(precision=4, suppress=True)
    human = "\n".join([
        f"ATV on the jerk plan: H = {atv5.H} gain steps, t_f = {st.plan.t_f:.3f} s",
        f"K1(0) =\n{atv5.K_pos[0]}", f"K2(0) =\n{atv5.K_vel[0]}",
        f"max sigma_max(K2): eta = 5: {data['sigma_max_K2_eta5']:.3f}, eta = 25: {data['sigma_max_K2_eta25']:.3f}"
        f"  (sigma_max K_V = {max(atv5.K_V):.4f})",
        f"max |alpha| per joint (Nm): {data['alpha_max']}",
        "RMS theta (rad):  PID " + " ".join(f"{v:.4f}" for v in res["pid"]["rms_theta"])
        + "\n                  ATV " + " ".join(f"{v:.4f}" for v in res["atv"]["rms_theta"]),
        "RMS x y z (mm):   PID " + " ".join(f"{1e3 * v:.3f}" for v in res["pid"]["rms_xyz"])
        + "   ATV " + " ".join(f"{1e3 * v:.3f}" for v in res["atv"]["rms_xyz"]),
        f"wrote {rrd} and {png}"])
    emit(data, human, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
