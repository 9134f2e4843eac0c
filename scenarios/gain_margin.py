"""The gain margin of the thesis's PID on the default plant, per joint: the factor on K_P, and separately on
K_V, of one joint (the others at their values) at which the loop loses stability, measured by bisection.

A run counts as unstable when it diverges (testbed.sim raises), saturates the joint's motor on more than
:data:`SAT_SHARE` of the trajectory's ticks, or its RMS error on the joint exceeds :data:`RMS_FACTOR` times the
nominal run's. ``python -m scenarios.gain_margin`` prints the table that models/m16ib/README.md shows.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed.defaults import default_plant
from testbed.errors import SimulationDiverged
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on

SAT_SHARE = 0.05  # of the trajectory ticks
RMS_FACTOR = 10.0  # times the nominal run's RMS on the joint
F_MAX = 64.0  # the largest factor tried; a joint stable there is reported as "> F_MAX"
STEPS = 7  # bisection steps in log(factor): the margin to within (F_MAX)^(2^-STEPS), about 3 %


def _stable(st: Any, gain: str, j: int, factor: float, nominal: np.ndarray) -> bool:
    d = st.robot.defaults
    K = {"K_P": d.K_P.copy(), "K_V": d.K_V.copy()}
    K[gain][j] *= factor
    ctl = synthesize_on("pid", st.robot, st.reference, K_P=tuple(K["K_P"]), K_V=tuple(K["K_V"]))
    try:
        run = simulate_on(default_plant(st.robot, 0), ctl, st.reference)
    except SimulationDiverged:
        return False
    H = run.H
    e = st.reference.theta_d[:H, j] - run.theta[:H, j]
    return bool(run.sat[:H, j].mean() <= SAT_SHARE and math.sqrt(np.mean(e**2)) <= RMS_FACTOR * nominal[j])


def margin(st: Any, gain: str, j: int, nominal: np.ndarray) -> float:
    """The smallest factor (within the bisection) at which joint ``j``'s loop is unstable; inf if none to F_MAX."""
    if _stable(st, gain, j, F_MAX, nominal):
        return math.inf
    lo, hi = 0.0, math.log(F_MAX)  # stable at factor 1 (the nominal run), unstable at F_MAX
    for _ in range(STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _stable(st, gain, j, math.exp(mid), nominal) else (lo, mid)
    return math.exp(hi)


def main() -> None:
    args = parser(__doc__).parse_args()
    st = realize(Experiment())
    ctl = synthesize_on("pid", st.robot, st.reference)
    run = simulate_on(default_plant(st.robot, 0), ctl, st.reference)
    H = run.H
    nominal = np.sqrt(np.mean((st.reference.theta_d[:H] - run.theta[:H]) ** 2, axis=0))
    rows = {g: [margin(st, g, j, nominal) for j in range(st.robot.n)] for g in ("K_P", "K_V")}
    data = {"criterion": {"sat_share": SAT_SHARE, "rms_factor": RMS_FACTOR, "f_max": F_MAX, "steps": STEPS},
            "nominal_rms": nominal.tolist(), "margin": rows}

    def cell(v: float) -> str:
        return f"> {F_MAX:g}" if math.isinf(v) else f"{v:.2f}"

    lines = ["| gain | " + " | ".join(f"joint {j + 1}" for j in range(st.robot.n)) + " |",
             "|---|" + "---|" * st.robot.n]
    lines += [f"| {g} factor | " + " | ".join(cell(v) for v in rows[g]) + " |" for g in rows]
    emit(data, "\n".join(lines), args.json)


if __name__ == "__main__":
    main()
