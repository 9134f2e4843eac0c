"""PID plus feedforward on the flexible plant for one plan variant (thesis Figs. 2.5, 3.3, 3.6)."""

from __future__ import annotations

import sys

from scenarios._common import emit, out_dir, parser, run_figure
from testbed import metrics
from testbed.errors import TestbedError
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.metrics import record

FIGURE = {"time-optimal": "Fig. 2.5", "accel": "Fig. 3.3", "jerk": "Fig. 3.6"}


def main(variant: str, argv: list[str] | None = None) -> int:
    """Plan ``variant``, run PID + FF on the default plant, write ``.rrd`` and PNG, print numbers."""
    args = parser(f"PID + feedforward on the {variant} plan ({FIGURE[variant]})").parse_args(argv)
    out = out_dir(args.out)
    try:
        from testbed.defaults import default_plant

        st = realize(Experiment(variant=variant))
        ctl = synthesize_on("pid", st.robot, st.reference)
        run = simulate_on(default_plant(st.robot, args.seed), ctl, st.reference, progress=True)
    except TestbedError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    stem = f"pid_{variant}"
    rrd = record.record(run, st.robot.mj_model, out / f"{stem}.rrd")
    png = run_figure(run, f"PID + FF, {variant} plan (t_f = {st.plan.t_f:.3f} s), cf. thesis {FIGURE[variant]}",
                     out / f"{stem}.png")
    data = {"variant": variant, "t_f": st.plan.t_f, **metrics.summary(st.robot, run), "rrd": str(rrd), "png": str(png)}
    human = (f"{variant}: t_f = {st.plan.t_f:.3f} s\n"
             f"  RMS theta (rad) {[round(v, 5) for v in data['rms_theta']]}\n"
             f"  RMS xyz (mm)    {[round(1e3 * v, 3) for v in data['rms_xyz']]}\n"
             f"  peak |u|/u_max  {[round(v, 3) for v in data['u_peak_ratio']]}\n"
             f"  saturated ticks {data['saturated_ticks']}\n"
             f"  acc overshoot   {data['acc_overshoot']:.3f} m/s^2, peak jerk {data['peak_jerk']:.0f} m/s^3\n"
             f"  wrote {rrd} and {png}")
    emit(data, human, args.json)
    return 0
