"""What a run's TCP error is made of: the motors' part against the springs' (forward kinematics of the motor
angles), and the TCP error that joint errors predict through the path's Jacobians. Shared by the error studies
(``scenarios.cartesian_floor``, ``scenarios.error_mechanism``, ``scenarios.table_units``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

SPLIT_STRIDE = 5  # ticks between the forward-kinematics samples of the split (every 5 ms at 1 kHz)


def split(robot: Any, run: Any, stride: int = SPLIT_STRIDE) -> dict[str, np.ndarray]:
    """RMS per axis (3,) m of the TCP error ``tcp - tcp_ref`` and of its two parts: the motors'
    (``FK(theta / G) - tcp_ref``: where rigid joints at the motor angles put the TCP) and the springs'
    (``tcp - FK(theta / G)``), sampled every ``stride`` ticks of the trajectory."""
    ks = np.arange(0, run.H, stride)
    rm = robot.rigid
    motor = np.array([rm.tcp(run.theta[k] / robot.G) for k in ks])
    rms = lambda e: np.sqrt(np.mean(e**2, axis=0))  # noqa: E731
    return {"total": rms(run.tcp[ks] - run.tcp_ref[ks]), "motor": rms(motor - run.tcp_ref[ks]),
            "spring": rms(run.tcp[ks] - motor)}


def tcp_jacobians(robot: Any, q_d: np.ndarray) -> np.ndarray:
    """Translational TCP Jacobians ``J(q)`` at the joint angles ``q_d`` (n_ticks, n): (n_ticks, 3, n), m/rad."""
    rm = robot.rigid
    data = rm.new_data()
    out = np.empty((len(q_d), 3, rm.n))
    for k, q in enumerate(q_d):
        out[k] = pin.computeFrameJacobian(rm.model, data, q, rm.tcp_frame, pin.LOCAL_WORLD_ALIGNED)[:3]
    return out


def predicted_tcp(J: np.ndarray, e_joint: np.ndarray) -> np.ndarray:
    """TCP RMS per axis (3,) m of uncorrelated joint errors of RMS ``e_joint`` (n,) rad through ``J`` (m, 3, n),
    m samples along the path."""
    return np.sqrt(np.mean(np.sum(J**2 * (e_joint**2)[None, None, :], axis=2), axis=0))
