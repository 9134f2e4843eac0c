"""The README picture: the three runs of ``testbed compare`` side by side."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import controllers
from testbed import sim
from testbed.defaults import default_plant, setup
from testbed.metrics.plots import pyplot, save_png

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    plt = pyplot()

    st = setup()
    runs = {n: sim.run(default_plant(st.robot), controllers.make(n, st.robot, st.reference), st.reference)
            for n in ("pid", "atv", "pwa")}
    fig, ax = plt.subplots(3, 3, figsize=(15, 9), sharex=True)
    for c, (name, run) in enumerate(runs.items()):
        t = run.t
        ax[0, c].plot(t, run.reference.theta_d - run.theta)
        ax[0, c].set_title(f"{name.upper()}: motor-side error (rad)")
        ax[1, c].plot(t, 1e3 * (run.tcp - run.tcp_ref))
        ax[1, c].set_title(f"{name.upper()}: TCP error (mm)")
        ax[2, c].plot(t, run.u / run.u_max)
        ax[2, c].set_title(f"{name.upper()}: applied torque / limit")
        ax[2, c].set_xlabel("t (s)")
        for a in ax[:, c]:
            a.axvline(st.reference.t[st.reference.H - 1], color="gray", lw=0.6)
            a.grid(alpha=0.3)
    ax[0, 0].legend([f"j{i}" for i in range(1, st.robot.n + 1)], ncol=3, fontsize=7)
    ax[1, 0].legend(["x", "y", "z"], fontsize=7)
    lim = max(np.abs(r.reference.theta_d - r.theta).max() for r in runs.values())
    for a in ax[0]:
        a.set_ylim(-lim, lim)
    fig.suptitle(f"testbed compare: jerk plan (t_f = {st.plan.t_f:.3f} s) on the flexible plant, seed 0")
    fig.tight_layout()
    print("wrote", save_png(fig, ROOT / "docs" / "compare.png"))


if __name__ == "__main__":
    main()
