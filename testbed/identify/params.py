"""The identified parameters on a compiled plant: reading, writing, consistency.

Names (see :class:`~testbed.identify.prior.PriorParam`): per link ``linkI.mass`` (kg), ``linkI.com_x|y|z``
(m, inertial frame = body axes), ``linkI.sigma_x|y|z`` (principal second moments, kg m^2, which keep
every inertia positive definite and inside the triangle inequalities); ``payload.yaw`` (rad, the L's
turn on the flange relative to the prior's orientation, mass and shape kept); per joint
``thetaI.J_m`` (rotor inertia, kg m^2), ``qI.viscous`` (``D_v``, Nm s/rad) and ``qI.coulomb`` (``F_C``,
Nm) reflected to the link side and split between rotor and link by the prior's fixed shares, and
``springI.K`` (Nm/rad). The spring damping follows the damping ratio: ``D_k = 2 zeta sqrt(K I_link)``.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import mujoco
import numpy as np

from testbed.errors import ModelError
from testbed.identify.prior import Prior
from testbed.model.mjutil import full_inertia, names_of, rotate_payload
from testbed.model.robot import Robot

YAW_NUMERIC = "payload_yaw"  # the payload's turn (rad) relative to the prior's orientation, in the model file
# the payload's mass frame and geometry in the prior's orientation (ipos 3, iquat 4, then pos 3 + quat 4 per
# geom), kept in the model file so that every write starts from the same structure to the last digit
BASE_NUMERIC = "payload_base"


def link_box(m: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounding box (body axes) of a body's geoms, m."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body]
    if not geoms:
        raise ModelError(f"body {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)!r} has no geometry "
                         "to bound its centre of mass")
    for g in geoms:
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.geom_quat[g])
        R = R.reshape(3, 3)
        size = m.geom_size[g]
        kind = int(m.geom_type[g])  # an enum member never equals a numpy int inside ``in``
        if kind == int(mujoco.mjtGeom.mjGEOM_BOX):
            half = np.abs(R) @ size
        elif kind in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
            cap = size[1] + (size[0] if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE) else 0.0)
            half = np.abs(R) @ np.array([size[0], size[0], cap])
        else:
            half = np.full(3, size[0])
        lo = np.minimum(lo, m.geom_pos[g] - half)
        hi = np.maximum(hi, m.geom_pos[g] + half)
    return lo, hi


def principal_inertia(sigma: np.ndarray) -> np.ndarray:
    """Principal inertias ``(Sy+Sz, Sx+Sz, Sx+Sy)`` from second moments (3,), kg m^2."""
    return sigma.sum() - sigma


def payload_base(m: mujoco.MjModel, body: int) -> np.ndarray:
    """The payload's frame and geometry in the prior's orientation: the model file's ``payload_base``, or
    (a file written before it existed) its current geometry turned back by ``payload_yaw``."""
    geoms = np.flatnonzero(m.geom_bodyid == body)
    size = 7 + 7 * len(geoms)
    try:
        base = np.array(m.numeric(BASE_NUMERIC).data, dtype=float)
        if base.shape == (size,):
            return base
    except KeyError:
        pass
    c = copy.deepcopy(m)
    rotate_payload(c, body, -numeric(c, YAW_NUMERIC, 0.0))
    return np.concatenate([c.body_ipos[body], c.body_iquat[body]]
                          + [np.r_[c.geom_pos[g], c.geom_quat[g]] for g in geoms])


def set_payload_base(m: mujoco.MjModel, body: int, base: np.ndarray) -> None:
    """Write a :func:`payload_base` vector into the model (in place)."""
    m.body_ipos[body], m.body_iquat[body] = base[:3], base[3:7]
    for k, g in enumerate(np.flatnonzero(m.geom_bodyid == body)):
        m.geom_pos[g], m.geom_quat[g] = base[7 + 7 * k:10 + 7 * k], base[10 + 7 * k:14 + 7 * k]


def numeric(m: mujoco.MjModel, name: str, default: float) -> float:
    """The first value of a ``<numeric>`` of the model, or ``default``."""
    try:
        return float(m.numeric(name).data[0])
    except KeyError:
        return default


class ModelParams:
    """The prior's parameters on the model file's structure (kinematics, geometry, gears, limits).

    The payload is first turned back to the prior's orientation (the model file records the turn
    it carries in the numeric ``payload_yaw``), so every model built here is the prior's structure
    with the given values, whatever the model file's current values are.

    Parameters
    ----------
    robot : Robot
        The model file (its structure is used, its identified values are not).
    prior : Prior
    """

    def __init__(self, robot: Robot, prior: Prior) -> None:
        m = copy.deepcopy(robot.mj_model)
        self.robot, self.prior = robot, prior
        self.n = n = robot.n
        self.bodies = [m.body(f"link{i + 1}").id for i in range(n)]
        self.payload = m.body("payload").id if "payload" in names_of(m, "body") else None
        self.payload_base = None if self.payload is None else payload_base(m, self.payload)
        if self.payload_base is not None:
            set_payload_base(m, self.payload, self.payload_base)
        self.base = m
        self.names = prior.names
        self.index = {nm: k for k, nm in enumerate(self.names)}
        missing = [f"link{i + 1}.mass" for i in range(n) if f"link{i + 1}.mass" not in self.index]
        if missing:
            raise ModelError(f"prior {prior.path} lacks parameters for this model: {', '.join(missing)}")

    def apply(self, values: np.ndarray, zeta: float | None = None) -> mujoco.MjModel:
        """A copy of the structure with ``values`` (P,) written in; the spring damping from the
        damping ratio ``zeta`` (default the prior's) and each link's inertia at home."""
        m = copy.deepcopy(self.base)
        r, n = self.robot, self.n
        v = dict(zip(self.names, np.asarray(values, dtype=float)))
        for i, b in enumerate(self.bodies):
            L = f"link{i + 1}"
            m.body_mass[b] = v[f"{L}.mass"]
            m.body_ipos[b] = [v[f"{L}.com_{a}"] for a in "xyz"]
            m.body_iquat[b] = [1.0, 0.0, 0.0, 0.0]
            m.body_inertia[b] = principal_inertia(np.array([v[f"{L}.sigma_{a}"] for a in "xyz"]))
        if self.payload is not None and "payload.yaw" in v:
            rotate_payload(m, self.payload, v["payload.yaw"])
        G = r.G
        sv, sc = self.prior.link_share_viscous, self.prior.link_share_coulomb
        for i in range(n):
            m.dof_armature[r.theta_dof[i]] = v[f"theta{i + 1}.J_m"]
            Dv, Fc = v[f"q{i + 1}.viscous"], v[f"q{i + 1}.coulomb"]
            m.dof_damping[r.q_dof[i]], m.dof_damping[r.theta_dof[i]] = sv[i] * Dv, (1 - sv[i]) * Dv / G[i] ** 2
            m.dof_frictionloss[r.q_dof[i]], m.dof_frictionloss[r.theta_dof[i]] = sc[i] * Fc, (1 - sc[i]) * Fc / G[i]
            m.tendon_stiffness[i] = v[f"spring{i + 1}.K"]
        m.tendon_damping[:n] = spring_damping(m, r, m.tendon_stiffness[:n], self.prior.damping_ratio.value
                                              if zeta is None else zeta)
        # MuJoCo keeps a "simple" body's mass-matrix diagonal from compile time (dof_M0: rotor1, on the world, whose
        # armature is J_m1): without this, the MuJoCo dynamics of the copy ignore the new J_m1 (measured: qacc of
        # theta1 unchanged for J_m1 x3, MuJoCo 4.2)
        mujoco.mj_setConst(m, mujoco.MjData(m))
        return m

    def robot_of(self, values: np.ndarray, zeta: float | None = None) -> Robot:
        """The :class:`Robot` (plant and rigid twin) of ``values``."""
        return Robot(self.apply(values, zeta), self.robot.path)

    def positions(self, names: Sequence[str]) -> np.ndarray:
        """Indices of ``names`` in the full parameter vector."""
        return np.array([self.index[nm] for nm in names], dtype=int)


def link_inertia_of(m: mujoco.MjModel, robot: Robot) -> np.ndarray:
    """Link-side inertia matrix (no armature) of a compiled plant at the home pose, (n, n), kg m^2."""
    d = mujoco.MjData(m)
    d.qpos[robot.q_adr] = robot.home_q
    d.qpos[robot.theta_adr] = robot.G * robot.home_q
    mujoco.mj_forward(m, d)
    return full_inertia(m, d)[np.ix_(robot.q_dof, robot.q_dof)]


def spring_damping(m: mujoco.MjModel, robot: Robot, K: np.ndarray, zeta: float) -> np.ndarray:
    """``D_k = 2 zeta sqrt(K I_link)`` per joint, Nm s/rad, with ``I_link`` the diagonal at home."""
    return 2.0 * zeta * np.sqrt(np.asarray(K) * np.diag(link_inertia_of(m, robot)))


def consistency(robot: Robot, prior: Prior) -> list[str]:
    """Violations of the physical-consistency rules by a model (empty list: consistent).

    Rules: positive masses; principal inertias positive and inside the triangle inequalities; each
    link's CoM inside its geometry's bounding box; friction, stiffness and damping >= 0; the moving
    arm's mass in the prior's range; rotor inertias within the prior's bounds.
    """
    m = robot.mj_model
    bad = []
    for i in range(robot.n):
        b = m.body(f"link{i + 1}").id
        mass, I, c = m.body_mass[b], m.body_inertia[b], m.body_ipos[b]
        if not mass > 0:
            bad.append(f"link{i + 1}: mass {mass:g} kg is not positive")
        if np.any(I <= 0):
            bad.append(f"link{i + 1}: principal inertia {I} not positive")
        for a in range(3):
            if I[a] > I[(a + 1) % 3] + I[(a + 2) % 3] + 1e-12:
                bad.append(f"link{i + 1}: principal inertia {I} violates the triangle inequality")
                break
        lo, hi = link_box(m, b)
        if np.any(c < lo - 1e-9) or np.any(c > hi + 1e-9):
            bad.append(f"link{i + 1}: CoM {c} outside its bounding box {lo}..{hi}")
    dr = robot.drive
    for name in ("D_m", "F_m", "D_l", "F_l", "K", "D_k"):
        v = getattr(dr, name)
        if np.any(v < 0):
            bad.append(f"{name} negative: {v}")
    r = prior.arm_mass
    if not r.lo <= robot.arm_mass <= r.hi:
        bad.append(f"arm mass {robot.arm_mass:.1f} kg outside {r.lo:g}..{r.hi:g} kg")
    for i in range(robot.n):
        p = prior[f"theta{i + 1}.J_m"]
        if not p.lo * (1 - 1e-9) <= dr.J_m[i] <= p.hi * (1 + 1e-9):
            bad.append(f"rotor {i + 1} inertia {dr.J_m[i]:g} outside {p.lo:g}..{p.hi:g} kg m^2")
    return bad
