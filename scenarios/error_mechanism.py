"""Where each controller's errors come from on the default plant: the mechanism checked, not assumed (issue 39).

The thesis's CompuGauge rows agree with its joint rows through the TCP Jacobian (``scenarios.table_units``), so
its errors are low-frequency motions of the joints that reach the TCP, and for joints 4-6 it names model error
as their cause (Sec. 3.3.1). For PID, ATV and PWA on the default plant this prints

- each joint's error (rad at the joint, ``q_d - theta / G``) mean square below and above :data:`SPLIT_HZ`
  (a periodogram of the trajectory's ticks);
- the TCP RMS per axis that ``J(q_d)`` times the joint errors predicts, the joints taken as uncorrelated (as the
  Table 5.1 check takes them), against the simulated TCP RMS;
- the springs' share of the simulated TCP error's mean square (``tcp - FK(theta / G)`` against ``tcp -
  tcp_d``, :func:`testbed.metrics.tcp_error.split`).

Run: python -m scenarios.error_mechanism [--json]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed import metrics
from testbed.defaults import default_plant
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.metrics.tcp_error import predicted_tcp, split, tcp_jacobians

SPLIT_HZ = 5.0  # the trajectory band's edge: the plan's torques change on 0.2-1 s scales
STRIDE = 5  # ticks between the Jacobian samples (every 5 ms)
NAMES = ("pid", "atv", "pwa")


def band_share(e: np.ndarray, Ts: float, f_split: float = SPLIT_HZ) -> np.ndarray:
    """Share of each column's mean square (of ``e``, (H, n), sampled every ``Ts`` s) at or below ``f_split`` Hz:
    a one-sided periodogram of the signal, its mean included (an offset is trajectory-band)."""
    spec = np.abs(np.fft.rfft(e, axis=0)) ** 2
    f = np.fft.rfftfreq(len(e), Ts)
    spec[1:len(e) - len(f) + 1] *= 2.0  # the negative frequencies' half of every bin but 0 (and Nyquist)
    total = spec.sum(axis=0)
    return np.where(total > 0, spec[f <= f_split].sum(axis=0) / np.where(total > 0, total, 1.0), 1.0)


def study(seed: int = 0) -> dict[str, Any]:
    """The three measures for each controller of :data:`NAMES` (module doc)."""
    st = realize(Experiment())
    robot, ref = st.robot, st.reference
    H, Ts = ref.H, float(ref.t[1] - ref.t[0])
    J = tcp_jacobians(robot, ref.q_d[:H:STRIDE])
    out: dict[str, Any] = {"split_hz": SPLIT_HZ, "t_f": float(ref.t[H - 1]), "controllers": {}}
    for name in NAMES:
        run = simulate_on(default_plant(robot, seed), synthesize_on(name, robot, ref), ref)
        e = ref.q_d[:H] - run.theta[:H] / robot.G
        rms_joint = np.sqrt(np.mean(e**2, axis=0))
        low = band_share(e, Ts)
        pred = predicted_tcp(J, rms_joint)
        parts = split(robot, run)
        sim_tcp = np.asarray(metrics.rms(run)["rms_xyz"])
        out["controllers"][name] = {
            "rms_joint": rms_joint, "share_below": low, "tcp_predicted": pred, "tcp_simulated": sim_tcp,
            "predicted_over_simulated": pred / sim_tcp,
            "spring_share": (parts["spring"] ** 2) / np.maximum(parts["total"] ** 2, 1e-300)}
    return out


def report(d: dict[str, Any]) -> str:
    """The human table."""
    lines = [f"Error mechanism on the default plant (t_f = {d['t_f']:.3f} s): per joint, the error's mean-square "
             f"share at or below {d['split_hz']:g} Hz; per axis, J x joint errors (uncorrelated) against the "
             "simulated TCP RMS, and the springs' share of its mean square",
             "            " + " ".join(f"{a:>6s}" for a in ("th1", "th2", "th3", "th4", "th5", "th6"))
             + "   |      x      y      z"]
    for name, c in d["controllers"].items():
        lines.append(f"{name:5s} <5Hz " + " ".join(f"{100 * v:5.0f}%" for v in c["share_below"])
                     + "   | J e / sim " + " ".join(f"{v:6.2f}" for v in c["predicted_over_simulated"]))
        lines.append(f"{'':5s} rms  " + " ".join(f"{v:6.1e}" for v in c["rms_joint"])
                     + "   | springs   " + " ".join(f"{100 * v:5.0f}%" for v in c["spring_share"]))
    return "\n".join(lines)


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    args = ap.parse_args()
    d = study()
    emit(d, report(d), args.json)


if __name__ == "__main__":
    main()
