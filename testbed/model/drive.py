"""The drive data of a plant: gear ratios, torque and speed limits, rotor inertia, friction, springs."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from testbed.config import NEGATIVE
from testbed.errors import ModelError
from testbed.model.mjutil import names_of


def joint_count(m: mujoco.MjModel) -> int:
    """Number of link joints ``q1..qn`` in a model (0 if ``q1`` is missing)."""
    names = names_of(m, "joint")
    n = 0
    while f"q{n + 1}" in names:
        n += 1
    return n


@dataclass(frozen=True)
class DriveData:
    """Per-joint drive parameters read from the MJCF, each shape (n,).

    Attributes
    ----------
    G : gear ratios (theta = G q, tau = G u), dimensionless
    u_max : motor-side torque limits, Nm
    J_m : rotor inertia, kg m^2 (motor side)
    D_m, F_m : motor viscous (Nm s/rad) and Coulomb (Nm) friction, motor side
    D_l, F_l : link viscous (Nm s/rad) and Coulomb (Nm) friction, link side
    K, D_k : joint stiffness (Nm/rad) and damping (Nm s/rad), link side
    max_speed : link speed limits, rad/s
    """

    G: np.ndarray
    u_max: np.ndarray
    J_m: np.ndarray
    D_m: np.ndarray
    F_m: np.ndarray
    D_l: np.ndarray
    F_l: np.ndarray
    K: np.ndarray
    D_k: np.ndarray
    max_speed: np.ndarray

    @property
    def tau_max(self) -> np.ndarray:
        """Link-side torque limits ``G u_max``, Nm."""
        return self.G * self.u_max

    @property
    def D_v(self) -> np.ndarray:
        """Viscous friction reflected to the link side, ``D_l + G^2 D_m``."""
        return self.D_l + self.G**2 * self.D_m

    @property
    def F_C(self) -> np.ndarray:
        """Coulomb friction reflected to the link side, ``F_l + G F_m``."""
        return self.F_l + self.G * self.F_m


def drive_data(m: mujoco.MjModel) -> DriveData:
    """Read the drive parameters of joints 1..n from a compiled flexible plant."""
    n = joint_count(m)
    G, K, D_k = np.zeros(n), np.zeros(n), np.zeros(n)
    for i in range(n):
        t = m.tendon(f"spring{i + 1}").id
        adr, num = m.tendon_adr[t], m.tendon_num[t]
        coef = {}
        for w in range(adr, adr + num):
            coef[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, m.wrap_objid[w])] = m.wrap_prm[w]
        cq, ct = coef.get(f"q{i + 1}"), coef.get(f"theta{i + 1}")
        if cq is None or ct is None or cq != 1.0 or not NEGATIVE.holds(ct):
            raise ModelError(
                f"tendon 'spring{i + 1}' must couple q{i + 1} (coef 1) and theta{i + 1} (coef -1/G < 0)"
            )
        G[i] = -1.0 / ct
        K[i] = m.tendon_stiffness[t]
        D_k[i] = m.tendon_damping[t]
    dof_t = np.array([m.jnt_dofadr[m.joint(f"theta{i + 1}").id] for i in range(n)])
    dof_q = np.array([m.jnt_dofadr[m.joint(f"q{i + 1}").id] for i in range(n)])
    u_max = np.array([m.actuator_ctrlrange[m.actuator(f"u{i + 1}").id][1] for i in range(n)])
    try:
        speed = np.array(m.numeric("max_speed").data, dtype=float)
    except KeyError:
        speed = np.full(n, 10.0)
    return DriveData(
        G=G,
        u_max=u_max,
        J_m=m.dof_armature[dof_t].copy(),
        D_m=m.dof_damping[dof_t].copy(),
        F_m=m.dof_frictionloss[dof_t].copy(),
        D_l=m.dof_damping[dof_q].copy(),
        F_l=m.dof_frictionloss[dof_q].copy(),
        K=K,
        D_k=D_k,
        max_speed=speed,
    )
