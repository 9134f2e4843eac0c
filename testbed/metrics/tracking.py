"""Tracking metrics (thesis Tables 4.1 / 5.1) and accelerometer measures."""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.sim import Run

GRAVITY = np.array([0.0, 0.0, -9.81])


def errors(run: Run) -> np.ndarray:
    """The tracking errors per trajectory tick ``0..H-1``, (H, n + 3): motor side ``theta_d - theta`` (rad), then
    the TCP minus the reference TCP (m): the compare table's axes."""
    H = run.H
    return np.hstack([run.reference.theta_d[:H] - run.theta[:H], run.tcp[:H] - run.tcp_ref[:H]])


def rms(run: Run) -> dict[str, np.ndarray]:
    """RMS tracking errors over the trajectory ticks ``0..H-1`` (:func:`errors`).

    Returns
    -------
    dict
        ``rms_theta`` (n,): motor side ``theta_d - theta``, rad;
        ``rms_xyz`` (3,): TCP minus reference TCP, m.
    """
    r = np.sqrt(np.mean(errors(run) ** 2, axis=0))
    n = r.shape[0] - 3
    return {"rms_theta": r[:n], "rms_xyz": r[n:]}


def u_peak_ratio(run: Run) -> np.ndarray:
    """Peak commanded motor torque over the whole run as a ratio of the limit, (n,)."""
    return np.max(np.abs(run.u_cmd), axis=0) / run.u_max


def reference_accelerometer(robot: Robot, run: Run) -> np.ndarray:
    """What the IMU would read on the reference motion (rigid model), (n_ticks, 3), m/s^2.

    Zeros for a robot without an ``imu`` frame. A property of the reference and the robot, not of the run: the
    last few are kept (read-only, by weak reference to both), so that a campaign's runs on one reference compute
    it once.
    """
    ref = run.reference
    key = (id(robot), id(ref))
    hit = _IMU_READINGS.get(key)
    if hit is not None and hit[0]() is robot and hit[1]() is ref:
        return hit[2]
    out = _imu_reading(robot, ref)
    out.setflags(write=False)
    while len(_IMU_READINGS) >= IMU_KEPT:
        _IMU_READINGS.pop(next(iter(_IMU_READINGS)))
    _IMU_READINGS[key] = (weakref.ref(robot), weakref.ref(ref), out)
    return out


IMU_KEPT = 4  # references whose IMU reading is kept (a worker serves one set-up at a time)
_IMU_READINGS: dict[tuple[int, int], tuple[Any, Any, np.ndarray]] = {}


def _imu_reading(robot: Robot, ref: Any) -> np.ndarray:
    rm = robot.rigid
    if rm.imu_frame is None:
        return np.zeros((len(ref), 3))
    model, data = rm.model, rm.new_data()
    q, dq, ddq = ref.q_d, robot.to_link(ref.dtheta_d), robot.to_link(ref.ddtheta_d)
    out = np.empty((len(q), 3))
    for k in range(len(q)):
        pin.forwardKinematics(model, data, q[k], dq[k], ddq[k])
        pin.updateFramePlacements(model, data)
        a = pin.getFrameClassicalAcceleration(model, data, rm.imu_frame, pin.LOCAL).linear
        out[k] = a - data.oMf[rm.imu_frame].rotation.T @ GRAVITY
    return out


def accelerometer_metrics(robot: Robot, run: Run) -> dict[str, float]:
    """Accelerometer overshoot and peak jerk over the run.

    ``acc_overshoot``: largest deviation of the measured acceleration from what the
    reference motion would produce, m/s^2 (the thesis's "peaks (overshoots)").
    ``acc_overshoot_ratio``: the same over the reference's peak magnitude.
    ``peak_jerk``: largest rate of change of the measured acceleration, m/s^3.
    """
    a_ref = reference_accelerometer(robot, run)
    dev = np.linalg.norm(run.acc - a_ref, axis=1)
    jerk = np.linalg.norm(np.diff(run.acc, axis=0), axis=1) / run.reference.Ts
    peak_ref = float(np.max(np.linalg.norm(a_ref - a_ref[0], axis=1))) or 1.0
    return {
        "acc_overshoot": float(dev.max()),
        "acc_overshoot_ratio": float(dev.max() / peak_ref),
        "peak_jerk": float(jerk.max()),
    }


SATURATION_WARN = 0.5  # fraction of the trajectory ticks with a saturated motor that earns a warning


def run_warnings(run: Run) -> list[str]:
    """What makes a run's numbers suspect, in words: a motor saturated on most ticks, or a tracking
    error larger than the motion itself (empty list: none)."""
    H = run.H
    out = []
    sat = np.any(run.sat[:H], axis=1).mean() if H else 0.0
    if sat > SATURATION_WARN:
        peak = u_peak_ratio(run)
        j = int(np.argmax(peak))
        out.append(f"{run.controller}: a motor torque is saturated on {100 * sat:.0f} % of the trajectory ticks "
                   f"(joint {j + 1} commanded up to {peak[j]:.3g} x u_max)")
    motion = np.ptp(run.reference.theta_d[:H], axis=0) if H else np.zeros(0)
    err = np.max(np.abs(run.reference.theta_d[:H] - run.theta[:H]), axis=0) if H else np.zeros(0)
    big = np.flatnonzero(err > np.maximum(motion, 1e-9))
    if big.size:
        j = int(big[0])
        out.append(f"{run.controller}: joint {j + 1}'s tracking error reaches {err[j]:.3g} rad, more than the "
                   f"motion itself ({motion[j]:.3g} rad, motor side)")
    return out


def summary(robot: Robot, run: Run) -> dict[str, object]:
    """The per-run numbers the CLI reports (JSON-ready lists and floats)."""
    r = rms(run)
    out: dict[str, object] = {
        "rms_theta": r["rms_theta"].tolist(),
        "rms_xyz": r["rms_xyz"].tolist(),
        "u_peak_ratio": u_peak_ratio(run).tolist(),
        "saturated_ticks": run.sat.sum(axis=0).astype(int).tolist(),
        "wall_s": run.wall_s,
        "realtime_factor": float(run.t[-1] + run.reference.Ts) / max(run.wall_s, 1e-12),
        "controller_us_median": float(np.median(run.controller_s) * 1e6),
        "units": {"rms_theta": "rad (motor side)", "rms_xyz": "m (TCP)", "u_peak_ratio": "1 (of u_max)",
                  "acc_overshoot": "m/s^2", "peak_jerk": "m/s^3"},
    }
    out.update(accelerometer_metrics(robot, run))
    return out
