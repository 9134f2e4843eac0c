"""The closed loop: servo ticks at ``Ts`` with the motor torque held, physics substeps inside."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from testbed.errors import ConfigError, SimulationDiverged, TestbedError, TrajectoryError, user_call, user_code_error
from testbed.model.mjutil import warning_count, warning_names
from testbed.progress import end_line
from testbed.progress import progress as progress_line

if TYPE_CHECKING:
    from controllers.base import Controller
    from testbed.model.plant import Plant
    from testbed.reference import Reference

SPEED_LIMIT = 2000.0  # rad/s on any motor: a run past this has diverged


@dataclass
class Run:
    """Everything recorded in one closed-loop run, one row per servo tick.

    Attributes
    ----------
    t : (n_ticks,) s
    theta, dtheta : (n_ticks, n) true motor angle (rad) and speed (rad/s)
    theta_meas, dtheta_meas : (n_ticks, n) what the servo saw (encoder)
    q, dq : (n_ticks, n) link angle (rad) and speed (rad/s)
    u : (n_ticks, n) applied motor torque, Nm (saturated)
    u_cmd : (n_ticks, n) commanded torque, Nm
    u_ff : (n_ticks, n) the controller's feedforward (``u_hold`` or ``u_d``), Nm
    u_fb : (n_ticks, n) ``u_cmd - u_ff``, Nm
    sat : (n_ticks, n) bool, torque saturated
    acc : (n_ticks, 3) accelerometer, m/s^2, sensor frame
    tcp, tcp_ref : (n_ticks, 3) TCP actual and reference, m
    controller_s : (n_ticks,) controller wall time per tick, s
    diagnostics : dict of per-tick arrays from the controller
    """

    controller: str
    reference: Reference
    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    theta_meas: np.ndarray
    dtheta_meas: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    u: np.ndarray
    u_cmd: np.ndarray
    u_ff: np.ndarray
    u_fb: np.ndarray
    sat: np.ndarray
    acc: np.ndarray
    tcp: np.ndarray
    tcp_ref: np.ndarray
    controller_s: np.ndarray
    u_max: np.ndarray
    wall_s: float = 0.0
    diagnostics: dict = field(default_factory=dict)

    @property
    def H(self) -> int:
        """Number of trajectory ticks (before the hold)."""
        return min(self.reference.H, len(self.t))


def reference_tcp(plant: Plant, reference: Reference) -> np.ndarray:
    """TCP positions of the reference (rigid model forward kinematics), (n_ticks, 3), m.

    Computed once per reference and kinematic model (kept on the reference, whose arrays never change)."""
    rm = plant.robot.rigid
    cache = reference.__dict__.setdefault("_tcp_cache", {})
    key = id(rm)
    if key not in cache or cache[key][0] is not rm:
        cache[key] = (rm, np.array([rm.tcp(q) for q in reference.q_d]))
    return cache[key][1]


def run(plant: Plant, controller: Controller, reference: Reference, progress: bool = False) -> Run:
    """Simulate the closed loop over the whole reference (trajectory plus hold).

    Raises
    ------
    ConfigError
        The servo period is not an integer multiple of the physics step.
    SimulationDiverged
        NaN, runaway speed or a MuJoCo warning; ``err.run`` keeps the ticks so far.
    """
    from testbed.model.plant import Plant
    from testbed.reference import Reference

    if not isinstance(plant, Plant):
        raise ConfigError(f"sim.run needs a Plant (testbed.Plant(robot)), got {type(plant).__name__}")
    if not isinstance(reference, Reference):
        hint = " (a Plan: sample it first, plan.sample(robot))" if hasattr(reference, "sample") else ""
        raise TrajectoryError(f"sim.run needs a Reference{hint}, got {type(reference).__name__}")
    reset = getattr(controller, "reset", None)
    if not callable(reset) or not callable(controller):
        raise ConfigError(f"controller {type(controller).__name__} does not implement the Controller protocol "
                          "(reset() and __call__(k, theta, dtheta)); see controllers.Controller")
    n = plant.n
    if reference.theta_d.shape[1] != n:
        raise TrajectoryError(f"reference has {reference.theta_d.shape[1]} joints, the plant {n}")
    plant.set_period(reference.Ts)
    expects = getattr(controller, "velocity", None)
    if expects is not None and expects != plant.config.velocity:
        raise ConfigError(
            f"controller {getattr(controller, 'name', '?')!r} expects {expects!r} speed but the plant "
            f"measures {plant.config.velocity!r} speed; set the controller's velocity option to match"
        )
    n_ticks = len(reference)
    m, d = plant.model, plant.data
    nq, nv, ns = m.nq, m.nv, m.nsensor and len(d.sensordata)
    # per tick only plain row copies into preallocated buffers; the named columns are sliced from them after
    # the loop (the state is recorded at the start of each tick, the sensors as the tick's first physics step
    # computes them: MuJoCo evaluates them there with the applied torque, so no extra mj_forward is needed)
    qpos, qvel, sens = np.zeros((n_ticks, nq)), np.zeros((n_ticks, nv)), np.zeros((n_ticks, ns))
    th_meas, dth_meas, u_cmd_all, u_all = (np.zeros((n_ticks, n)) for _ in range(4))
    ctl_s = np.zeros(n_ticks)
    name = getattr(controller, "name", type(controller).__name__)
    u_ff = np.array(getattr(controller, "u_ff", None) if getattr(controller, "u_ff", None) is not None
                    else reference.u_d, dtype=float)
    # a reused controller starts like a fresh one (integrators, regions, diagnostics); a user's reset() that raises
    # is reported in one line, as its __call__ is
    user_call(f"controller {name!r}", "reset()", controller.reset)
    plant.reset(reference.theta_d[0])
    u_max = plant.robot.u_max
    u_prev = np.minimum(np.maximum(reference.u_d[0], -u_max), u_max)
    delay = bool(plant.config.delay)
    from testbed.aot_kernels import kernel  # compiled: loaded by the runs only, not by every command

    w0 = warning_count(d)
    # per tick: views of MuJoCo's buffers fetched once, the bookkeeping in compiled calls (testbed.sim.loop_kernels)
    warn_number, qpos_now, qvel_now = d.warning.number, d.qpos, d.qvel
    measure, advance, command, peak_speed = plant.measure, plant.advance, kernel("command"), kernel("peak_speed")
    speed_dofs = np.ascontiguousarray(plant.speed_dofs, dtype=np.int32)
    speed_scale = np.ascontiguousarray(plant.speed_scale, dtype=float)
    u_max_c = np.ascontiguousarray(u_max, dtype=float)
    shape = (n,)
    perf = time.perf_counter
    t_start = perf()
    step = max(1, n_ticks // 20)
    for k in range(n_ticks):
        qpos[k] = qpos_now
        qvel[k] = qvel_now
        th_m, dth_m = measure()
        t0 = perf()
        try:
            u_cmd = np.asarray(controller(k, th_m, dth_m), dtype=float)
        except TestbedError:
            raise
        except Exception as exc:  # a user's controller: one line naming it and the tick (--debug: traceback)
            raise user_code_error(f"controller {name!r}", f"tick {k} (t = {reference.t[k]:.3f} s)", exc) from exc
        ctl_s[k] = perf() - t0
        if u_cmd.shape != shape:
            raise ConfigError(f"controller {name!r} returned a torque of shape {u_cmd.shape} at tick {k}; "
                              f"the plant has {n} motors: expected shape ({n},)")
        u_prev, u_apply, finite = command(k, u_cmd, u_max_c, u_prev, delay, th_m, dth_m, th_meas, dth_meas,
                                          u_cmd_all, u_all)
        advance(u_apply, sens, k)
        speed, warned = peak_speed(qvel_now, speed_dofs, speed_scale, warn_number)
        if not (speed <= SPEED_LIMIT) or warned > w0 or not finite:
            rec = _record(plant, controller, reference, name, u_ff, qpos, qvel, sens, th_meas, dth_meas,
                          u_cmd_all, u_all, ctl_s, k + 1)
            if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))) or not np.isfinite(u_cmd).all():
                what = "NaN in the state or torque"
            elif speed > SPEED_LIMIT:
                dth = plant.dtheta_true()
                j = int(np.argmax(np.abs(dth)))
                what = f"motor {j + 1} speed {dth[j]:.1f} rad/s above {SPEED_LIMIT:.0f}"
            else:
                what = "MuJoCo warning " + ", ".join(warning_names(d))
            raise SimulationDiverged(f"{name} run diverged at tick {k} (t = {reference.t[k]:.3f} s): {what}", rec)
        if progress and k % step == 0:
            progress_line(f"  {name}: {100 * k // n_ticks:3d} %")
    if progress:
        end_line(f"  {name}: 100 %")
    wall = perf() - t_start
    rec = _record(plant, controller, reference, name, u_ff, qpos, qvel, sens, th_meas, dth_meas, u_cmd_all, u_all,
                  ctl_s, n_ticks)
    rec.wall_s = wall
    return rec


def _record(plant: Plant, controller: Controller, reference: Reference, name: str, u_ff: np.ndarray,
            qpos: np.ndarray, qvel: np.ndarray, sens: np.ndarray, th_meas: np.ndarray, dth_meas: np.ndarray,
            u_cmd: np.ndarray, u: np.ndarray, ctl_s: np.ndarray, n_ticks: int) -> Run:
    """The :class:`Run` of the first ``n_ticks`` ticks from the loop's buffers (columns sliced in bulk)."""
    qpos, qvel, sens = qpos[:n_ticks], qvel[:n_ticks], sens[:n_ticks]
    theta, dtheta = plant.motor_state(qpos, qvel)
    acc = sens[:, plant.acc_adr:plant.acc_adr + 3] if plant.acc_adr is not None else np.zeros((n_ticks, 3))
    ref_tcp = reference_tcp(plant, reference)[:n_ticks]
    rec = Run(controller=name, reference=reference, t=reference.t[:n_ticks].copy(), theta=theta, dtheta=dtheta,
              theta_meas=th_meas[:n_ticks].copy(), dtheta_meas=dth_meas[:n_ticks].copy(),
              q=qpos[:, plant.q_adr].copy(),
              dq=qvel[:, plant.q_dof].copy(), u=u[:n_ticks].copy(), u_cmd=u_cmd[:n_ticks].copy(), u_ff=u_ff,
              u_fb=u_cmd[:n_ticks] - u_ff[:n_ticks], sat=np.abs(u_cmd[:n_ticks]) > plant.robot.u_max,
              acc=acc.copy(), tcp=sens[:, plant.tcp_adr:plant.tcp_adr + 3].copy(), tcp_ref=ref_tcp,
              controller_s=ctl_s[:n_ticks].copy(),
              u_max=plant.robot.u_max.copy())
    rec.diagnostics = {k: np.asarray(v) for k, v in getattr(controller, "diagnostics", {}).items()}
    if n_ticks < len(reference):
        rec.diagnostics = {k: v[:n_ticks] for k, v in rec.diagnostics.items()}
    return rec
