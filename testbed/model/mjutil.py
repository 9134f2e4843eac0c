"""Small MuJoCo helpers (4.x API) used by the robot, the plant and the tests."""

from __future__ import annotations

import mujoco
import numpy as np


def _warn(message: str) -> None:
    import warnings

    warnings.warn(f"MuJoCo: {message.strip()}", RuntimeWarning, stacklevel=2)


# MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working folder; the runs report MuJoCo's
# warnings themselves (warning_names, the run's warnings), so they go through Python's warnings instead.
mujoco.set_mju_user_warning(_warn)


def full_inertia(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Dense joint-space inertia matrix, shape (nv, nv); call after ``mj_forward``."""
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


def warning_count(d: mujoco.MjData) -> int:
    """Total number of MuJoCo warnings raised on ``d`` so far."""
    return int(d.warning.number.sum())


def warning_names(d: mujoco.MjData) -> list[str]:
    """Names of the MuJoCo warnings raised on ``d``."""
    return [mujoco.mjtWarning(i).name for i, n in enumerate(d.warning.number) if n > 0]


def names_of(m: mujoco.MjModel, kind: str) -> set[str]:
    """Names of the elements of one kind (joint, tendon, actuator, sensor, site, body, key) of a model."""
    count = {
        "joint": m.njnt,
        "tendon": m.ntendon,
        "actuator": m.nu,
        "sensor": m.nsensor,
        "site": m.nsite,
        "body": m.nbody,
        "key": m.nkey,
    }[kind]
    obj = mujoco.mju_str2Type(kind)
    return {mujoco.mj_id2name(m, obj, i) for i in range(count)}


def rotate_payload(m: mujoco.MjModel, body: int, yaw: float) -> None:
    """Turn the payload's mass and geometry (not the TCP and IMU sites) by ``yaw`` about its z axis."""
    qz = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, qz)
    R = R.reshape(3, 3)
    out = np.zeros(4)
    m.body_ipos[body] = R @ m.body_ipos[body]
    mujoco.mju_mulQuat(out, qz, m.body_iquat[body])
    m.body_iquat[body] = out
    for g in np.flatnonzero(m.geom_bodyid == body):
        m.geom_pos[g] = R @ m.geom_pos[g]
        mujoco.mju_mulQuat(out, qz, m.geom_quat[g])
        m.geom_quat[g] = out
