"""Which unit are the joint entries of Tables 4.1 and 5.1 in? Both readings, tested against the tables' own TCP rows.

The thesis prints RMS tracking errors per joint, "theta_1 .. theta_6", and per Cartesian axis (CompuGauge 3D, m),
for each controller of one experiment. Sec. 2.5 names theta the motor angles (``theta = G q``), which earlier
rounds read as motor radians. The experiment here decides it from the thesis's own numbers, for each row and
each reading:

1. **The TCP error the joint entries predict**: joint errors ``e`` (rad at the joints: the entry itself, or the
   entry over the gear ratio ``G`` under the motor reading) go through the TCP Jacobian ``J(q_d)`` of the default
   reference, taken as uncorrelated joints: ``sqrt(mean_t sum_j J_ij(q_d(t))^2 e_j^2)`` per axis, against the
   row's own Cartesian entries (the table's second measurement of the same runs).
2. **The feedback torque the row implies** at the printed PD gains, ``K_P theta~`` on the motor side, as a
   share of ``u_max``: the size of torque error a PD loop answers with that position error.
3. **The feedforward accuracy that torque implies**: in steady tracking the feedback torque is what the
   feedforward got wrong, so the row says the feedforward was right to that torque (link side, Nm, and as a
   share of the feedforward's own RMS along the reference).

The joints are taken as uncorrelated and the path is this testbed's (the thesis prints no control points), so a
reading is judged by orders of magnitude: the one whose predicted TCP error is within a factor of 2 of the table
on every axis of every row is the adopted one (each table's ``joint_unit`` in ``models/m16ib/comparison.json``).

Run: python -m scenarios.table_units [--json]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed.experiment import Experiment, realize
from testbed.metrics.tcp_error import predicted_tcp, tcp_jacobians
from testbed.model.published import comparison_of

READINGS = ("motor rad", "joint rad")  # the two readings of the joint entries
STRIDE = 10  # ticks between the Jacobian's samples along the reference (every 10 ms)
AGREE = 2.0  # a reading agrees with a row when its predicted TCP error is within this factor on every axis


def joint_errors(row: np.ndarray, reading: str, G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A row's six joint entries under ``reading``: (joint-side rad, motor-side rad), each (n,)."""
    if reading == "motor rad":
        return row / G, row
    if reading == "joint rad":
        return row, row * G
    raise ValueError(f"unknown reading {reading!r}; the readings: {READINGS}")


def study() -> dict[str, Any]:
    """Both readings of every row of Tables 4.1 and 5.1 (module doc)."""
    st = realize(Experiment())
    robot, ref = st.robot, st.reference
    G = robot.G
    H = ref.H
    J = tcp_jacobians(robot, ref.q_d[:H:STRIDE])
    K_P = np.asarray(robot.defaults.K_P, float)
    tau_ff_rms = np.sqrt(np.mean((G * ref.u_d[:H]) ** 2, axis=0))  # link side, Nm
    out: dict[str, Any] = {"tables": {}, "agree_factor": AGREE, "path": "the default path", "t_f": float(ref.t[H - 1])}
    published = comparison_of(robot)
    for caption, table in published.tables.items():
        tname = caption.removeprefix("Table ")
        rows = {}
        for name, values in table.rows.items():
            v = np.asarray(values, float)
            tcp_table = v[-3:]
            per = {}
            for reading in READINGS:
                e_joint, e_motor = joint_errors(v[:-3], reading, G)
                tcp = predicted_tcp(J, e_joint)
                u_fb = K_P * e_motor  # motor side, Nm
                per[reading] = {
                    "tcp_predicted_mm": (1e3 * tcp).tolist(),
                    "tcp_ratio": (tcp / tcp_table).tolist(),
                    "u_fb_share": (u_fb / robot.u_max).tolist(),
                    "ff_accuracy_nm": (G * u_fb).tolist(),
                    "ff_accuracy_share": (G * u_fb / tau_ff_rms).tolist(),
                    "agrees": bool(np.all((tcp / tcp_table <= AGREE) & (tcp / tcp_table >= 1 / AGREE))),
                }
            rows[name] = {"tcp_table_mm": (1e3 * tcp_table).tolist(), "readings": per}
        out["tables"][tname] = rows
    agree = {r: all(row["readings"][r]["agrees"] for t in out["tables"].values() for row in t.values())
             for r in READINGS}
    out["agrees"] = agree
    out["adopted"] = published.table.joint_unit
    return out


def report(d: dict[str, Any]) -> str:
    """The human table of :func:`study`'s result."""
    f3 = lambda v: " / ".join(f"{x:.3g}" for x in v)  # noqa: E731
    lines = [f"Joint entries of Tables 4.1 and 5.1 read two ways, along the default reference ({d['path']}, "
             f"t_f = {d['t_f']:.3f} s); joints taken as uncorrelated:"]
    for tname, rows in d["tables"].items():
        for name, row in rows.items():
            lines.append(f"Table {tname} {name.upper()}: CompuGauge x / y / z {f3(row['tcp_table_mm'])} mm")
            for reading, r in row["readings"].items():
                ju = int(np.argmax(r["u_fb_share"]))
                jf = int(np.argmax(r["ff_accuracy_share"]))
                lines.append(
                    f"  {reading:9s}  J x joints {f3(r['tcp_predicted_mm'])} mm (x{f3(r['tcp_ratio'])} of the table)"
                    f"; K_P theta~ up to {100 * r['u_fb_share'][ju]:.2g} % of u_max (joint {ju + 1}); feedforward "
                    f"right to {r['ff_accuracy_nm'][jf]:.3g} Nm, {100 * r['ff_accuracy_share'][jf]:.2g} % of its RMS "
                    f"(joint {jf + 1}, the largest share)")
    for reading, ok in d["agrees"].items():
        lines.append(f"{reading}: predicted TCP error within {d['agree_factor']:g}x of the table on every axis of "
                     f"every row: {'yes' if ok else 'no'}")
    lines.append(f"adopted (joint_unit in comparison.json): {d['adopted']}")
    return "\n".join(lines)


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    d = study()
    emit(d, report(d), args.json)


if __name__ == "__main__":
    main()
