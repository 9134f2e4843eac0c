"""Thesis Ch. 5: PWA on the jerk plan, flexible M-16iB, against PID and ATV.

Run: python -m scenarios.ch5_pwa [--json] [--out out]
Figures: projections of the reference and the operating points on the (theta_j, dtheta_j)
planes (Fig. 5.9), sigma_max / sigma_min of K_i^pos, K_i^vel against K_P, K_V (Fig. 5.10),
region index against time with the fallback ticks (Fig. 5.12).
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
    args = parser("PWA on the jerk plan (thesis Ch. 5)").parse_args(argv)
    out = out_dir(args.out)
    st = realize(Experiment())
    ctls = {n: synthesize_on(n, st.robot, st.reference) for n in ("pid", "atv", "pwa")}
    runs = {n: simulate_on(default_plant(st.robot, args.seed), c, st.reference, progress=True) for n, c in ctls.items()}
    rrd = record.record(list(runs.values()), st.robot.mj_model, out / "ch5_pwa.rrd", labels=list(runs))
    pwa, run = ctls["pwa"], runs["pwa"]
    ref, H = st.reference, st.reference.H

    plt = pyplot()

    fig, ax = plt.subplots(3, 3, figsize=(16, 12))
    n = st.robot.n
    for j in range(n):
        a = ax.ravel()[j]
        a.plot(ref.theta_d[:H, j], ref.dtheta_d[:H, j], lw=0.8)
        a.plot(pwa.xc[:, j], pwa.xc[:, n + j], "k.", ms=3)
        a.set_title(f"(theta_{j + 1}, dtheta_{j + 1}), Fig. 5.9")
        a.grid(alpha=0.3)
    syn = pwa.report
    a = ax[2, 0]
    i = np.arange(1, pwa.L + 1)
    for key in ("sigma_max_pos", "sigma_min_pos", "sigma_max_vel", "sigma_min_vel"):
        a.semilogy(i, getattr(syn, key), label=key.replace("_pos", " K_pos").replace("_vel", " K_vel"))
    a.axhline(max(pwa.K_P), ls="--", color="k", lw=0.7)
    a.axhline(max(pwa.K_V), ls=":", color="k", lw=0.7)
    a.set_title("gain singular values, Fig. 5.10")
    a.legend(fontsize=7)
    a = ax[2, 1]
    a.step(ref.t[:H], run.diagnostics["region"][:H] + 1, where="post")
    fb = run.diagnostics["fallback"][:H]
    a.plot(ref.t[:H][fb], np.zeros(fb.sum()), "r|", label="PD fallback")
    a.set_title("region index, Fig. 5.12")
    a.set_xlabel("t (s)")
    a = ax[2, 2]
    names = list(runs)
    rms = np.array([metrics.rms(runs[n])["rms_theta"] for n in names])
    for k, n in enumerate(names):
        a.bar(np.arange(n) + 0.25 * (k - 1), rms[k], width=0.25, label=n.upper())
    a.set_yscale("log")
    a.set_xticks(range(n), [f"th{j}" for j in range(1, n + 1)])
    a.set_title("RMS motor-side error (rad)")
    a.legend()
    fig.tight_layout()
    png = save_png(fig, out / "ch5_pwa.png")
    res = {n: metrics.summary(st.robot, r) for n, r in runs.items()}
    region = run.diagnostics["region"][:H]
    data = {"L": pwa.L, "H": ctls["atv"].H, "gain_matrices": {"pwa": 2 * pwa.L, "atv": 2 * ctls["atv"].H},
            "fallback_fraction": float(fb.mean()), "nondecreasing": bool(np.all(np.diff(region[region >= 0]) >= 0)),
            "regions_visited": int(len(np.unique(region[region >= 0]))), "controllers": res,
            "K_pos_1": pwa.K_pos[0], "K_vel_1": pwa.K_vel[0], "rrd": str(rrd), "png": str(png)}
    np.set_printoptions(precision=4, suppress=True)
    human = "\n".join(
        [f"PWA: L = {pwa.L} operating points ({2 * pwa.L} gain matrices; ATV stores {2 * ctls['atv'].H})",
         f"fallback to PD on {100 * fb.mean():.2f} % of the ticks; region index nondecreasing: "
         f"{data['nondecreasing']}; regions visited {data['regions_visited']}",
         f"K_1^pos =\n{pwa.K_pos[0]}", f"K_1^vel =\n{pwa.K_vel[0]}"]
        + [f"{n.upper():4s} RMS theta " + " ".join(f"{v:.4f}" for v in res[n]["rms_theta"])
           + "  xyz mm " + " ".join(f"{1e3 * v:.3f}" for v in res[n]["rms_xyz"]) for n in names]
        + [f"wrote {rrd} and {png}"])
    emit(data, human, args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
