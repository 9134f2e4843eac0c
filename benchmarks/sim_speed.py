"""Closed-loop speed: whole runs against real time, controller cost per tick, synthesis times.

Run: python -m benchmarks.sim_speed
"""

from __future__ import annotations

import statistics
import tempfile
import time
import warnings

import mujoco
import numpy as np

import controllers
from benchmarks._util import median_time, save
from testbed import sim
from testbed.defaults import default_plant, setup

FIRST_RUN = """
import json, sys, warnings
warnings.simplefilter("ignore")
from testbed.experiment import Experiment, realize, simulate_on, synthesize_on
from testbed.defaults import default_plant
st = realize(Experiment())
ctl = synthesize_on("pid", st.robot, st.reference)
walls = [simulate_on(default_plant(st.robot, 0), ctl, st.reference).wall_s for _ in range(2)]
ref = st.reference
print(json.dumps({"first_s": walls[0], "second_s": walls[1], "sim_time_s": float(ref.t[-1] + ref.Ts)}))
"""


def first_run(processes: int = 3, kernels: str = "aot") -> dict:
    """PID's first and second run in each of ``processes`` fresh processes (the loop's own wall time): what a
    user's ``testbed simulate`` pays on its one run, against a warm process. ``kernels``: ``$TESTBED_KERNELS``
    (``aot``: the extension module, ``jit``: numba's JIT kernels; :mod:`testbed.aot_kernels`)."""
    import json
    import os
    import subprocess
    import sys

    from testbed.aot_kernels import ENV

    env = dict(os.environ, **{ENV: kernels})
    runs = [json.loads(subprocess.run([sys.executable, "-c", FIRST_RUN], capture_output=True, text=True, env=env,
                                      check=True).stdout) for _ in range(processes)]
    sim_time = runs[0]["sim_time_s"]
    first, second = statistics.median(r["first_s"] for r in runs), statistics.median(r["second_s"] for r in runs)
    return {"processes": processes, "kernels": kernels, "first_s": first, "second_s": second,
            "first_rtf": sim_time / first, "second_rtf": sim_time / second, "runs": runs}


def main() -> None:
    import argparse
    import json

    from benchmarks._util import RESULTS, machine

    ap = argparse.ArgumentParser()
    ap.add_argument("--first-run", action="store_true", help="only PID's first run in fresh processes (issue 54), "
                    "the committed rest of sim.json kept")
    args = ap.parse_args()
    if args.first_run:
        old = json.loads((RESULTS / "sim.json").read_text())
        old["first_run"] = first_run() | {"machine": machine(), "jit": first_run(kernels="jit")}
        print("wrote", save("sim", old))
        return
    warnings.simplefilter("ignore")
    st = setup()
    ref, robot = st.reference, st.robot
    sim_time = float(ref.t[-1] + ref.Ts)
    out: dict = {"sim_time_s": sim_time, "ticks": len(ref), "H": ref.H}
    for name in controllers.names():
        syn_t, ctl = median_time(lambda n=name: controllers.make(n, robot, ref), 3)
        walls, per_tick = [], []
        for _ in range(3):
            ctl.reset()
            run = sim.run(default_plant(robot), ctl, ref)
            walls.append(run.wall_s)
            per_tick.append(float(np.median(run.controller_s)))
        wall = statistics.median(walls)
        out[name] = {"synthesis_s": syn_t, "run_wall_s": wall, "real_time_factor": sim_time / wall,
                     "controller_us_per_tick_median": 1e6 * statistics.median(per_tick)}
        print(f"{name}: synthesis {syn_t:.3f} s, run {wall:.2f} s for {sim_time:.2f} s simulated "
              f"({sim_time / wall:.1f}x real time), controller {1e6 * statistics.median(per_tick):.1f} us/tick",
              flush=True)
    # the peer: MuJoCo's own step on the same plant, the run's number of physics steps, no controller
    plant = default_plant(robot)
    plant.set_period(ref.Ts)
    steps = len(ref) * plant.substeps
    walls = []
    for _ in range(5):
        plant.reset(ref.theta_d[0])
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(plant.model, plant.data)
        walls.append(time.perf_counter() - t0)
    out["mj_step_run_s"] = statistics.median(walls)
    for name in controllers.names():
        out[name]["ratio_to_mj_step"] = out[name]["run_wall_s"] / out["mj_step_run_s"]
    print(f"mj_step alone, {steps} steps: {out['mj_step_run_s']:.3f} s (median of 5)", flush=True)
    syn_t, _ = median_time(lambda: controllers.make("pwa", robot, ref, synthesis="hinf"), 3)
    out["pwa_hinf_synthesis_s"] = syn_t
    print(f"pwa, synthesis=hinf: synthesis {syn_t:.2f} s (median of 3)", flush=True)
    from testbed.studies import budget

    walls = []
    for _ in range(3):  # a fresh campaign folder each time: nothing reused
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            budget.budget(["pid", "atv", "pwa"], d, progress=False)
            walls.append(time.perf_counter() - t0)
    out["budget_3_controllers_s"] = statistics.median(walls)
    out["budget_runs"] = 3 * len(budget.STEPS)  # three controllers on every step of the ladder
    print(f"budget (pid, atv, pwa): {out['budget_3_controllers_s']:.1f} s (median of 3)", flush=True)
    out["first_run"] = first_run() | {"jit": first_run(kernels="jit")}
    print("wrote", save("sim", out))


if __name__ == "__main__":
    main()
