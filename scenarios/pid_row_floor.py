"""What holds PID's joint errors on the identified plant: the springs, the reference, and K_I.

Stage 2 fits the stiffness and the model error ``Delta`` to the PID row's joint entries and ends with joints
2 and 3 at about 1.4-1.5x the row, their springs at the cited upper bound (5e6 Nm/rad) and ``Delta`` at zero.
This experiment isolates why, one change at a time on the default plant (seed 0):

1. joints 2 and 3 ten times stiffer than the cited bound allows (what the row would need), at a 0.25 ms
   physics step (RK4 at the model's 1 ms diverges on springs that stiff: the step rule holds for the
   identified stiffness and is rerun after any change of it);
2. the flexible-joint-aware reference (``--reference flexible``: the motors lead the links by the planned
   spring deflection), which the thesis's PID did not have;
3. ``K_I`` (the thesis does not print it; the study runs the rule ``2 K_P`` at stage 2's fitted scale) halved
   and doubled: how much of the row the assumption carries;
4. a payload error of 0.1 % (``payload_rel = 0.001``): the size of model error the row leaves room for.

Run: python -m scenarios.pid_row_floor [--json]
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from scenarios._common import emit, parser

STIFFER = np.array([1.0, 10.0, 10.0, 1.0, 1.0, 1.0])
STIFF_STEP = 2.5e-4  # s: the physics step of the stiffer plant


def _case(case: tuple[str, dict[str, Any], dict[str, Any], str]) -> tuple[str, list[float], float]:
    import controllers
    from testbed import metrics, sim
    from testbed.defaults import default_plant, setup
    from testbed.model.published import comparison_of

    name, plant, options, reference = case
    st = setup(reference=reference)
    robot, ref = st.robot, st.reference
    kw = dict(plant)
    stiffer = kw.pop("stiffer", False)
    if stiffer:
        K0, D0 = robot.drive.K, robot.drive.D_k
        K = K0 * STIFFER
        kw.update(joint_stiffness=tuple(K), joint_damping=tuple(D0 * np.sqrt(K / K0)))
    p = default_plant(robot, 0, **kw)
    if stiffer:  # 10x stiffer springs ring 3x faster: RK4 at the model's 1 ms diverges (the step rule's caveat)
        p.model.opt.timestep = STIFF_STEP
    run = sim.run(p, controllers.make("pid", robot, ref, **options), ref)
    r = metrics.rms(run)
    e = np.concatenate([r["rms_theta"], r["rms_xyz"]])
    row = comparison_of(robot).table.motor_side("pid", robot.G)
    return name, (e / row).tolist(), float(metrics.u_peak_ratio(run).max())


def cases() -> list[tuple[str, dict[str, Any], dict[str, Any], str]]:
    """The module doc's cases: (name, plant fields, PID options, reference)."""
    from testbed.defaults import setup

    KI = np.asarray(setup().robot.defaults.K_I, float)  # the study's K_I (robot.json: the rule at stage 2's scale)
    return [("default plant", {}, {}, "rigid"),
            ("joints 2, 3 x10 stiffer", {"stiffer": True}, {}, "rigid"),
            ("flexible reference", {}, {}, "flexible"),
            ("K_I halved", {}, {"K_I": tuple(KI / 2)}, "rigid"),
            ("K_I doubled", {}, {"K_I": tuple(2 * KI)}, "rigid"),
            ("payload error 0.1 %", {"payload_rel": 0.001}, {}, "rigid")]


def study(jobs: int = 2) -> dict[str, Any]:
    """PID / thesis per axis for each case of the module doc."""
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        res = list(ex.map(_case, cases()))
    return {"cases": {n: {"ratio": r, "u_peak": u} for n, r, u in res}}


def main(argv: list[str] | None = None) -> int:
    args = parser("what holds PID's joint errors on the identified plant").parse_args(argv)
    res = study()
    lines = ["PID RMS / thesis Table 5.1 per axis (th1..th6, x, y, z), default plant, one change at a time:"]
    for name, c in res["cases"].items():
        lines.append(f"  {name:26s} " + " ".join(f"{v:5.2f}" for v in c["ratio"][:-3]) + " | "
                     + " ".join(f"{v:5.3f}" for v in c["ratio"][-3:]) + f" | peak |u|/u_max {c['u_peak']:.3f}")
    emit(res, "\n".join(lines), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
