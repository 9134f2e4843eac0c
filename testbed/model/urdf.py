"""Derive the link-side URDF (the rigid twin) from the compiled MJCF plant.

Pinocchio's MJCF reader drops tendons and visual-only masses and reads only the
first body tree, so the rigid model is built from a URDF that is
generated here from the compiled :class:`mujoco.MjModel`: link bodies, their
explicit inertials, the payload (fixed), and the flange / TCP / IMU frames.
Rotor bodies (mass 1e-9 kg) are left out; their inertia is the joint armature,
which the rigid model reflects through the gear as ``G**2 J_m``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

if TYPE_CHECKING:
    from testbed.model.drive import DriveData

UNLIMITED = 1e4  # rad: URDF range written for a joint without limits
GIMBAL_TOL = 1e-7  # rad: a pitch this near +-pi/2 leaves roll and yaw one angle (yaw set to 0)


def rpy_of_quat(quat_wxyz: np.ndarray) -> tuple[float, float, float]:
    """URDF ``rpy`` (fixed axes x, y, z, rad) of a rotation quaternion ``(w, x, y, z)`` (any norm > 0).

    The quaternion method of Bernardes and Viollet (2022, PLoS ONE 17(11): e0276302), written here in floats so
    that loading a robot imports no scipy (0.3 s): the same operations, in the same order, as
    ``scipy.spatial.transform.Rotation.from_quat(xyzw).as_euler("xyz")``, which tests hold it to. At gimbal lock
    (pitch within 1e-7 of +-pi/2) the yaw is set to zero, as there.
    """
    w, x, y, z = (float(v) for v in quat_wxyz)
    n = float(np.linalg.norm([x, y, z, w]))
    x, y, z, w = x / n, y / n, z / n, w / n
    a, b, c, d = w - y, x + z, y + w, z - x  # the quaternion permuted for the sequence x, y, z (an even one)
    tilt = 2.0 * math.atan2(float(np.hypot(c, d)), float(np.hypot(a, b)))  # libm's hypot, as scipy's
    plus, minus = math.atan2(b, a), math.atan2(d, c)
    if abs(tilt) <= GIMBAL_TOL:
        roll, yaw = 2.0 * plus, 0.0
    elif abs(tilt - math.pi) <= GIMBAL_TOL:
        roll, yaw = -2.0 * minus, 0.0
    else:
        roll, yaw = plus - minus, plus + minus
    out = [roll, tilt - math.pi / 2, yaw]
    return tuple(v + 2 * math.pi if v < -math.pi else v - 2 * math.pi if v > math.pi else v  # type: ignore[return-value]
                 for v in out)


def _origin(pos: np.ndarray, quat_wxyz: np.ndarray) -> str:
    xyz = " ".join(repr(float(v)) for v in pos)
    return f'<origin xyz="{xyz}" rpy="{" ".join(repr(float(v)) for v in rpy_of_quat(quat_wxyz))}"/>'


def _inertial(m: mujoco.MjModel, body: int) -> str:
    I = m.body_inertia[body]
    return (
        "<inertial>"
        + _origin(m.body_ipos[body], m.body_iquat[body])
        + f'<mass value="{float(m.body_mass[body])!r}"/>'
        + f'<inertia ixx="{float(I[0])!r}" ixy="0" ixz="0" iyy="{float(I[1])!r}" iyz="0" '
        f'izz="{float(I[2])!r}"/></inertial>'
    )


def _visuals(m: mujoco.MjModel, body: int) -> str:
    out = []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != body:
            continue
        size = m.geom_size[g]
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            shape = '<box size="' + " ".join(repr(2 * float(v)) for v in size) + '"/>'
        elif m.geom_type[g] in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
            shape = f'<cylinder radius="{float(size[0])!r}" length="{2 * float(size[1])!r}"/>'
        else:
            continue
        out.append(f"<visual>{_origin(m.geom_pos[g], m.geom_quat[g])}<geometry>{shape}</geometry></visual>")
    return "".join(out)


def urdf_from_mjcf(
    m: mujoco.MjModel, tau_max: np.ndarray, max_speed: np.ndarray, name: str = "m16ib",
    drive: DriveData | None = None,
) -> str:
    """Return the link-side URDF of the plant as a string.

    Parameters
    ----------
    m : mujoco.MjModel
        The compiled flexible-joint plant.
    tau_max : ndarray, shape (n,)
        Link-side torque limits, Nm (URDF ``effort``).
    max_speed : ndarray, shape (n,)
        Link-side speed limits, rad/s (URDF ``velocity``).
    drive : DriveData, optional
        With it, each joint carries the controllers' friction reflected to the link side
        (``<dynamics damping="D_v" friction="F_C"/>``) and a ``<transmission>`` with the gear ratio
        and the rotor inertia (``mechanicalReduction``, ``motorInertia``, kg m^2, motor side). URDF
        has no armature: tools that need the rotor inertia in the mass matrix read it from there or
        from the SRDF of :func:`srdf_of` (pinocchio's ``loadRotorParameters``).
    """
    parts = [f"<?xml version='1.0'?>\n<robot name={quoteattr(name)}>", '<link name="base_link"/>']
    parent = "base_link"
    n = len(tau_max)
    for i in range(n):
        b = m.body(f"link{i + 1}").id
        j = m.joint(f"q{i + 1}").id
        lo, hi = m.jnt_range[j]
        link = f"link{i + 1}"
        parts.append(f'<link name="{link}">{_inertial(m, b)}{_visuals(m, b)}</link>')
        axis = " ".join(repr(float(v)) for v in m.jnt_axis[j])
        limited = bool(m.jnt_limited[j])
        if not limited:  # a "continuous" joint would take two coordinates in pinocchio
            lo, hi = -UNLIMITED, UNLIMITED
        parts.append(
            f'<joint name="q{i + 1}" type="revolute">'
            f'<parent link="{parent}"/><child link="{link}"/>'
            + _origin(m.body_pos[b], m.body_quat[b])
            + f'<axis xyz="{axis}"/>'
            + f'<limit lower="{float(lo)!r}" upper="{float(hi)!r}" effort="{float(tau_max[i])!r}" '
            f'velocity="{float(max_speed[i])!r}"/>'
            + (f'<dynamics damping="{float(drive.D_v[i])!r}" friction="{float(drive.F_C[i])!r}"/>' if drive else "")
            + "</joint>"
        )
        parent = link
    last = f"link{n}"
    bodies = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(m.nbody)}
    if "payload" in bodies:
        pb = m.body("payload").id
        parts.append(f'<link name="payload">{_inertial(m, pb)}{_visuals(m, pb)}</link>')
        parts.append(
            f'<joint name="payload_mount" type="fixed"><parent link="{last}"/><child link="payload"/>'
            + _origin(m.body_pos[pb], m.body_quat[pb])
            + "</joint>"
        )
    sites = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in range(m.nsite)}
    for site in [s for s in ("flange", "tcp", "imu") if s in sites]:
        s = m.site(site).id
        owner = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.site_bodyid[s])
        parts.append(f'<link name="{site}"/>')
        parts.append(
            f'<joint name="{site}_frame" type="fixed"><parent link="{owner}"/><child link="{site}"/>'
            + _origin(m.site_pos[s], m.site_quat[s])
            + "</joint>"
        )
    if drive is not None:
        for i in range(n):
            parts.append(
                f'<transmission name="q{i + 1}_transmission"><type>transmission_interface/SimpleTransmission</type>'
                f'<joint name="q{i + 1}"><hardwareInterface>hardware_interface/EffortJointInterface'
                f'</hardwareInterface></joint><actuator name="u{i + 1}"><mechanicalReduction>{float(drive.G[i])!r}'
                f'</mechanicalReduction><motorInertia>{float(drive.J_m[i])!r}</motorInertia></actuator>'
                "</transmission>")
    parts.append("</robot>\n")
    return "\n".join(parts)


def srdf_of(drive: DriveData, n: int, name: str = "m16ib") -> str:
    """An SRDF with each joint's rotor inertia (motor side, kg m^2; pinocchio calls it ``mass``) and gear
    ratio, as pinocchio's
    ``loadRotorParameters`` reads them (it sets ``armature = G^2 J_m``, the controllers' reflected
    rotor inertia)."""
    rows = "".join(f'\n    <joint name="q{i + 1}" mass="{float(drive.J_m[i])!r}" gear_ratio="{float(drive.G[i])!r}"/>'
                   for i in range(n))
    return (f"<?xml version='1.0'?>\n<robot name={quoteattr(name)}>\n  <rotor_params>{rows}\n  </rotor_params>\n"
            "</robot>\n")
