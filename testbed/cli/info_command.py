"""``testbed info``: the model's facts."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from testbed.cli.common import common, emit, fmt, model_of
from testbed.study_defaults import DEFAULT_RAMP


def add(sub: argparse._SubParsersAction) -> None:
    sp = sub.add_parser("info", help="model facts",
                        description="Prints the model's facts: DOF, gear ratios, torque and speed limits, the joint "
                        "ranges, masses, home TCP, the natural modes (rotors locked), the springs' damping ratios, the "
                        "model error's factors and the physics step. --check-step also measures the step's accuracy "
                        "rule (every RMS axis of every built-in controller within 1 % of RK4 at 0.1 ms). Writes "
                        "nothing.")
    common(sp)
    sp.add_argument("--check-step", action="store_true",
                    help="measure the physics step's accuracy rule on this model (12 closed-loop runs; default off)")
    sp.set_defaults(func=run, parser=sp)


def _clean(v: Any) -> Any:
    """Round-off zeros as zeros: entries below 1e-12 of the vector's largest (their digits are the platform's)."""
    import numpy as np

    v = np.asarray(v, float)
    return np.where(np.abs(v) < 1e-12 * max(float(np.max(np.abs(v))), 1e-300), 0.0, v)


def _src(source: str) -> str:
    """A default's source in a few words: the rule or the robot folder."""
    return source if source == "rule" or source.startswith("identified") else "robot.json"


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:

    from testbed.model.robot import Robot

    r = Robot.load(model_of(args))
    r.require_arm()
    flange = _clean(r.rigid.frame_pose(r.home_q, "flange")[0])
    tcp = _clean(r.rigid.tcp(r.home_q))
    gravity = _clean(r.rigid.g(r.home_q))
    modes = r.locked_rotor_modes()
    zeta = r.damping_ratios()
    from testbed.studies.step_rule import INTEGRATORS

    integrator = next(k for k, v in INTEGRATORS.items() if v == int(r.mj_model.opt.integrator))
    data = {
        "model": str(r.path), "dof": len(r.G), "G": r.G, "u_max": r.u_max, "tau_max": r.tau_max,
        "max_speed": r.drive.max_speed, "J_m": r.J_m, "K": r.drive.K, "D_k": r.drive.D_k, "damping_ratio": zeta,
        "payload_mass": r.payload_mass, "arm_mass": r.arm_mass, "home_q": r.home_q, "flange_home": flange,
        "tcp_home": tcp, "modes_hz": modes,
        "modes_definition": "links on the joint springs with rotors locked, at home, undamped",
        "gravity_home": gravity, "q_range": r.q_range, "delta": r.plant_defaults,
        "delta_interval": r.delta_intervals, "integrator": integrator,
        "timestep": float(r.mj_model.opt.timestep),
    }
    from testbed.model.plant import check_plant_defaults

    d = r.defaults  # a robot folder's malformed robot.json: one line here
    check_plant_defaults(r)
    data["defaults"] = {"servo_period": d.servo_period, "K_P": d.K_P, "K_V": d.K_V, "K_I": d.K_I, "R_atv": d.R_atv,
                        "R_pwa": d.R_pwa, "qdd_max": d.qdd_max, "path": d.path,
                        "comparison": None if d.comparison is None else d.comparison.file,
                        "printed_gains": d.printed_gains, "arm_joints": d.arm_joints, "plant": d.plant,
                        "source": d.source, "path_shape": d.path_shape, "speed_limits": d.speed_limits,
                        "ramp": d.ramp}
    if args.check_step:
        from testbed.studies.step_rule import check_step

        res = check_step(model_of(args))
        data["check_step"] = res
    emit(args, data, render(data))


def render(data: dict[str, Any]) -> str:
    """``testbed info``'s text, a view of its data alone (as ``--json`` wrote it: a committed result renders the
    same text)."""
    import numpy as np

    d = data["defaults"]
    n = data["dof"]
    lines = [
        f"model            {data['model']}",
        f"DOF              {n} (plus {n} rotors in the plant)",
        f"gear ratios G    {fmt(data['G'], 5)}",
        f"u_max (Nm)       {fmt(data['u_max'])}",
        f"tau_max (Nm)     {fmt(data['tau_max'], 5)}",
        f"max speed (rad/s) {fmt(data['max_speed'])}",
        f"joint range (rad) {' '.join(f'[{a:.4g}, {b:.4g}]' for a, b in data['q_range'])}",
        f"arm / payload    {data['arm_mass']:.2f} kg / {data['payload_mass']:.2f} kg",
        f"home q (rad)     {fmt(data['home_q'])}",
        f"flange at home   {fmt(data['flange_home'])} m",
        f"TCP at home      {fmt(data['tcp_home'])} m",
        f"gravity at home  {fmt(data['gravity_home'])} Nm",
        f"stiffness K      {fmt(data['K'])} Nm/rad",
        f"damping ratio    {fmt(data['damping_ratio'], 3)} (D_k / (2 sqrt(K I_link)))",
        f"modes (Hz)       {fmt(data['modes_hz'])}  (rotors locked)",
        "model error      " + "; ".join(f"{k} {fmt(_clean(np.atleast_1d(v)), 3)}" for k, v in data["delta"].items())
        + " (signed factors; intervals in testbed identify --json)",
        f"loop delay       {d['plant'].get('delay', 0)} tick(s) (robot.json plant)",
        f"physics step     {data['timestep']:g} s, integrator {data['integrator']}",
        f"defaults         servo {d['servo_period'] * 1e3:g} ms; path {d['path'] or 'none (give --path)'}"
        + (f" (shape {Path(d['path_shape']).name})" if d["path_shape"] else "")
        + ("" if d["speed_limits"] else ", planned without the rated speeds")
        + (f", {d['ramp']} acceleration ramps" if d["ramp"] != DEFAULT_RAMP else "") + "; comparison "
        f"rows {'none' if d['comparison'] is None else Path(d['comparison']).name}; arm joints {d['arm_joints']}"
        + (f"; plant {d['plant']}" if d["plant"] else ""),
        f"  K_P (Nm/rad)   {fmt(d['K_P'])}  ({_src(d['source']['K_P'])})",
        f"  K_V (Nm s/rad) {fmt(d['K_V'])}  ({_src(d['source']['K_V'])})",
        f"  K_I (Nm/rad/s) {fmt(d['K_I'])}  ({_src(d['source']['K_I'])})",
        f"  R ATV / PWA    {fmt(d['R_atv'])} / {fmt(d['R_pwa'])} 1/Nm^2  ({_src(d['source']['R_atv'])} / "
        f"{_src(d['source']['R_pwa'])})",
        f"  qdd_max        {fmt(d['qdd_max'])} rad/s^2  ({_src(d['source']['qdd_max'])})",
    ]
    res = data.get("check_step")
    if res:
        lines.append("accuracy rule    largest RMS change " + f"{res['largest']:.2e} against RK4 at "
                     f"{res['reference']['timestep']:g} s (rule {res['rule']:g}): "
                     + ("passes" if res["passes"] else "FAILS (the model still loads: it is your plant)")
                     + "; " + ", ".join(f"{k} {v:.2e}" for k, v in res["change"].items()))
    return "\n".join(lines)
