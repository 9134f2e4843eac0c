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
4. a payload error of 0.1 % (``payload_rel = 0.001``): the size of model error the row leaves room for;
5. joint 1's friction factor at zero and at half its identified value (the identified one is at the fit's upper
   bound, and joint 1 is the entry the fit misses): joint 1's entry against the factor, and the factor a line
   through the three would need for the entry to reach the fit's tolerance (1 / 1.5 of the row);
6. the path family's ``swing`` (joint 1's swing about the base, :mod:`testbed.path.shape`) at 1 and 1.2 times the
   fitted one (a member out of reach is reported so), the study's plan re-planned on each: whether a family member
   that moves joint 1 more raises its entry.

Run: python -m scenarios.pid_row_floor [--json]
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from scenarios._common import emit, parser
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on

STIFFER = np.array([1.0, 10.0, 10.0, 1.0, 1.0, 1.0])
STIFF_STEP = 2.5e-4  # s: the physics step of the stiffer plant
TOLERANCE = 1.5  # the fit's tolerance on each entry of the row (issue 39)
SWINGS = (1.0, 1.2)  # item 6: the family's swing, these times the fitted one (the robot folder's path.json)
JOINT_1_FRICTION = ("joint 1 friction error 0", "joint 1 friction error half")  # item 5's cases, factor x0 and x0.5


def _case(case: tuple[str, dict[str, Any], dict[str, Any], str]) -> tuple[str, list[float] | str, float]:
    """One case: its name, PID / thesis per axis (or why its path is out of reach), and the peak |u| / u_max."""
    from testbed import metrics
    from testbed.defaults import default_plant
    from testbed.errors import PathError
    from testbed.model.published import comparison_of

    name, plant, options, reference = case
    kw = dict(plant)
    swing = kw.pop("swing", None)
    try:
        st = realize(Experiment(reference=reference)) if swing is None else _swung(swing)
    except PathError as exc:
        return name, f"out of reach: {exc}", float("nan")
    robot, ref = st.robot, st.reference
    stiffer = kw.pop("stiffer", False)
    if stiffer:
        K0, D0 = robot.drive.K, robot.drive.D_k
        K = K0 * STIFFER
        kw.update(joint_stiffness=tuple(K), joint_damping=tuple(D0 * np.sqrt(K / K0)))
    p = default_plant(robot, 0, **kw)
    if stiffer:  # 10x stiffer springs ring 3x faster: RK4 at the model's 1 ms diverges (the step rule's caveat)
        p.model.opt.timestep = STIFF_STEP
    run = simulate_on(p, synthesize_on("pid", robot, ref, **options), ref)
    r = metrics.rms(run)
    e = np.concatenate([r["rms_theta"], r["rms_xyz"]])
    row = comparison_of(robot).table.motor_side("pid", robot.G)
    return name, (e / row).tolist(), float(metrics.u_peak_ratio(run).max())


def _swung(swing: float) -> Any:
    """The default study's set-up on the robot's path with its shape's ``swing`` replaced, re-planned."""
    import dataclasses

    import planners
    from testbed.defaults.setup import Setup, robot_of, robot_plan_options
    from testbed.path import thesis_path
    from testbed.path.shape import load_shape
    from testbed.study_defaults import DEFAULT_LAM, DEFAULT_N, DEFAULT_VARIANT

    robot = robot_of(None)
    shape = load_shape(robot.defaults.path_shape)
    path = thesis_path(robot, shape=dataclasses.replace(shape, swing=swing * shape.swing))
    plan = planners.make(DEFAULT_VARIANT, N=DEFAULT_N, lam=DEFAULT_LAM,
                         **robot_plan_options(robot, DEFAULT_VARIANT)).plan(path, robot)
    return Setup(robot, path, plan, plan.sample(robot, robot.defaults.servo_period))


def cases() -> list[tuple[str, dict[str, Any], dict[str, Any], str]]:
    """The module doc's cases: (name, plant fields, PID options, reference)."""
    from testbed.defaults import default_plant, robot_of

    robot = robot_of(None)
    KI = np.asarray(robot.defaults.K_I, float)  # the study's K_I (robot.json: the rule at stage 2's scale)
    fr = np.asarray(default_plant(robot, 0).delta.friction, float)  # seed 0: the identified factors
    return [("default plant", {}, {}, "rigid"),
            ("joints 2, 3 x10 stiffer", {"stiffer": True}, {}, "rigid"),
            ("flexible reference", {}, {}, "flexible"),
            ("K_I halved", {}, {"K_I": tuple(KI / 2)}, "rigid"),
            ("K_I doubled", {}, {"K_I": tuple(2 * KI)}, "rigid"),
            ("payload error 0.1 %", {"payload_rel": 0.001}, {}, "rigid"),
            (JOINT_1_FRICTION[0], {"friction_rel": tuple(np.r_[0.0, fr[1:]])}, {}, "rigid"),
            (JOINT_1_FRICTION[1], {"friction_rel": tuple(np.r_[0.5 * fr[0], fr[1:]])}, {}, "rigid"),
            *((f"path swing x{w:g}", {"swing": w}, {}, "rigid") for w in SWINGS)]


def joint_1_line(res: dict[str, Any], f1: float) -> dict[str, float]:
    """Joint 1's entry against its friction factor (0, ``f1`` / 2, ``f1``: item 5's cases and the default plant):
    the least-squares line's intercept and slope, its largest residual, the factor where it reaches
    1 / :data:`TOLERANCE` of the row, and the TCP's y entry's slope against the same factor."""
    f = np.array([0.0, 0.5 * f1, f1])
    rows = np.array([res["cases"][n]["ratio"] for n in (*JOINT_1_FRICTION, "default plant")])
    y = rows[:, 0]
    slope, icept = np.polyfit(f, y, 1)
    return {"factor": f1, "intercept": float(icept), "slope": float(slope),
            "residual": float(np.max(np.abs(icept + slope * f - y))),
            "needed": float((1.0 / TOLERANCE - icept) / slope), "y_slope": float(np.polyfit(f, rows[:, -2], 1)[0])}


def study(jobs: int = 2) -> dict[str, Any]:
    """PID / thesis per axis for each case of the module doc."""
    with ProcessPoolExecutor(max_workers=jobs) as ex:
        res = list(ex.map(_case, cases()))
    out: dict[str, Any] = {"cases": {n: {"ratio": r, "u_peak": u} for n, r, u in res}}
    from testbed.defaults import default_plant, robot_of

    out["joint_1"] = joint_1_line(out, float(default_plant(robot_of(None), 0).delta.friction[0]))
    return out


def main(argv: list[str] | None = None) -> int:
    args = parser("what holds PID's joint errors on the identified plant").parse_args(argv)
    res = study()
    emit(res, report(res), args.json)
    return 0


def report(res: dict[str, Any]) -> str:
    """The study's text, a view of :func:`study`'s data alone (its JSON renders the same text)."""
    lines = ["PID RMS / thesis Table 5.1 per axis (th1..th6, x, y, z), default plant, one change at a time:"]
    for name, c in res["cases"].items():
        if isinstance(c["ratio"], str):
            lines.append(f"  {name:28s} {c['ratio']}")
            continue
        lines.append(f"  {name:28s} " + " ".join(f"{v:5.2f}" for v in c["ratio"][:-3]) + " | "
                     + " ".join(f"{v:5.3f}" for v in c["ratio"][-3:]) + f" | peak |u|/u_max {c['u_peak']:.3f}")
    j1 = res["joint_1"]
    lines.append(f"joint 1's entry against its friction factor (0, {j1['factor'] / 2:+.0%}, {j1['factor']:+.0%}): "
                 f"{j1['intercept']:.3f} {j1['slope']:+.3f} x factor (largest residual {j1['residual']:.3f}); it "
                 f"reaches 1/{TOLERANCE:g} of the row at a factor of {j1['needed']:+.0%} (the joint's friction x "
                 f"{1 + j1['needed']:.2f}); the TCP's y entry moves by {j1['y_slope']:+.3f} x factor")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
