"""The Cartesian TCP path and its inverse kinematics to a joint path h(s).

Thesis Sec. 2.5 / Fig. 2.1: 33 control points (positions and Euler angles of the
end effector) interpolated with cubic splines, then inverse kinematics at the grid
points gives the joint path ``h(s)``, with ``h'(s)`` and ``h''(s)`` from a cubic
spline through the joint samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from testbed.config import require_array
from testbed.errors import PathError
from testbed.path.joint import MIN_SAMPLES, JointPath, check_s
from testbed.path.shape import FAMILY_EULER, FAMILY_POSITION, WIGGLE_TERM, parameter_of

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path.shape import PathShape

N_CONTROL = 33  # control points of the default path (thesis Fig. 2.1)
IK_SAMPLES = 1200  # IK points of the default joint path (its cubic spline's knots)


@dataclass(frozen=True)
class CartesianPath:
    """A TCP path: positions and ZYX Euler angles (relative to a base orientation).

    The orientation at ``s`` is ``R_base @ Rz(psi) @ Ry(theta) @ Rx(phi)``.

    Attributes
    ----------
    s_ctrl : ndarray, shape (m,)
    p_ctrl : ndarray, shape (m, 3)
        Control positions, m (world frame).
    euler_ctrl : ndarray, shape (m, 3)
        Control angles (psi, theta, phi), rad.
    R_base : ndarray, shape (3, 3)
    """

    s_ctrl: np.ndarray
    p_ctrl: np.ndarray
    euler_ctrl: np.ndarray
    R_base: np.ndarray

    def __post_init__(self) -> None:
        check_s(self.s_ctrl)
        for name in ("p_ctrl", "euler_ctrl"):
            require_array(getattr(self, name), name, shape=(len(self.s_ctrl), 3), error=PathError)

    def pose(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (m, 3) and rotations (m, 3, 3) at ``s``, cubic splines through the controls."""
        from scipy.interpolate import CubicSpline  # here, not at import: the cached comparison never calls it
        from scipy.spatial.transform import Rotation

        s = np.atleast_1d(np.asarray(s, float))
        p = CubicSpline(self.s_ctrl, self.p_ctrl, axis=0)(s)
        e = CubicSpline(self.s_ctrl, self.euler_ctrl, axis=0)(s)
        R = self.R_base[None] @ Rotation.from_euler("ZYX", e).as_matrix()
        return p, R


def _wave(s: np.ndarray, env: np.ndarray, a: float, b: float, k: int, windowed: bool) -> np.ndarray:
    w = b * np.sin(k * np.pi * s) * np.sin(np.pi * s) if windowed else b * np.sin(k * np.pi * s)
    return w if a == 0.0 else a * env + w


def default_cartesian_path(robot: Robot, shape: PathShape | None = None) -> CartesianPath:
    """The study's Cartesian path (thesis Sec. 2.5), :data:`N_CONTROL` control points starting and ending at
    home; the family's base terms (:data:`testbed.path.shape.FAMILY_POSITION`, ``FAMILY_EULER``), each group of
    terms scaled by ``shape`` (:class:`testbed.path.shape.PathShape`; None: all ones, the base as typed)."""
    from testbed.path.shape import PathShape

    sh = PathShape() if shape is None else shape
    scale_p = (sh.reach, sh.swing, sh.lift)  # x, y, z
    u = np.linspace(0.0, 1.0, N_CONTROL)
    s = parameter_of(u, sh.ends)  # the terms' parameter; the controls stay at u
    p0, R0 = robot.rigid.frame_pose(robot.home_q, "tcp")
    env = np.sin(np.pi * s) ** 2  # zero with zero slope at both ends
    dp = np.stack([_wave(s, env, f * a, f * b, w, win) for f, (a, b, w, win) in zip(scale_p, FAMILY_POSITION,
                                                                                    strict=True)], axis=1)
    if sh.out or sh.height or sh.wiggle:  # the offsets (testbed.path.shape): zero leaves the earlier family's path
        a, b, w, win = WIGGLE_TERM
        dp = dp + np.stack([sh.out * env, _wave(s, env, a, sh.wiggle * b, w, win), sh.height * env], axis=1)
    euler = np.stack([_wave(s, env, sh.turn * a, sh.turn * b, w, win) for a, b, w, win in FAMILY_EULER], axis=1)
    return CartesianPath(u, p0 + dp, euler, R0)


class Unreachable(PathError):
    """A pose of an IK sequence the IK cannot reach; ``k`` is its index in the sequence, ``why`` the IK's reason."""

    def __init__(self, message: str, k: int, why: str) -> None:
        super().__init__(f"{message}: {why}")
        self.message, self.k, self.why = message, k, why

    def __reduce__(self) -> tuple[type, tuple[str, int, str]]:
        """Pickled with its three fields (a worker process raises it to the parent)."""
        return type(self), (self.message, self.k, self.why)


def solve_ik(
    robot: Robot,
    p: np.ndarray,
    R: np.ndarray,
    q_start: np.ndarray,
    s: np.ndarray | None = None,
    tol: float = 1e-11,
    max_iter: int = 100,
) -> np.ndarray:
    """Damped least-squares IK of the TCP frame along a sequence of poses.

    Each solution warm-starts the next, which keeps one IK branch (continuity).

    Parameters
    ----------
    p : ndarray, shape (m, 3)
    R : ndarray, shape (m, 3, 3)
    q_start : ndarray, shape (n,)
        Initial guess for the first pose (sets the branch).
    s : ndarray, shape (m,), optional
        Path parameters, for error messages.

    Returns
    -------
    ndarray, shape (m, n)

    Raises
    ------
    PathError
        A pose that cannot be reached (no convergence, or outside the joint ranges).
    """
    rm = robot.rigid
    model, data = rm.model, rm.new_data()
    fid = rm.tcp_frame
    q = np.array(q_start, float)
    out = np.empty((len(p), model.nq))
    lo, hi = robot.q_range[:, 0], robot.q_range[:, 1]
    for k in range(len(p)):
        target = pin.SE3(R[k], p[k])
        ok = False
        for _ in range(max_iter):
            pin.framesForwardKinematics(model, data, q)
            err = pin.log6(data.oMf[fid].actInv(target)).vector  # local frame error
            if np.linalg.norm(err) < tol:
                ok = True
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            Jl = pin.Jlog6(data.oMf[fid].actInv(target)) @ J
            lam = 1e-10 + 1e-3 * float(np.linalg.norm(err))
            q = q + np.linalg.solve(Jl.T @ Jl + lam * np.eye(len(q)), Jl.T @ err)
        where = f"s = {s[k]:.4f}, " if s is not None else ""
        if not ok:
            raise Unreachable(
                f"unreachable Cartesian point at {where}TCP ({p[k][0]:.3f}, {p[k][1]:.3f}, {p[k][2]:.3f}) m", k,
                "IK did not converge"
            )
        if np.any(q < lo) or np.any(q > hi):
            j = int(np.argmax((q < lo) | (q > hi)))
            raise Unreachable(
                f"unreachable Cartesian point at {where}TCP ({p[k][0]:.3f}, {p[k][1]:.3f}, {p[k][2]:.3f}) m", k,
                f"joint {j + 1} = {q[j]:.3f} rad outside [{lo[j]:.3f}, {hi[j]:.3f}]"
            )
        out[k] = q
    return out


def joint_path_from_cartesian(robot: Robot, path: CartesianPath, n: int = IK_SAMPLES) -> JointPath:
    """IK of ``path`` at ``n`` uniform values of s, then a cubic joint spline."""
    if n < MIN_SAMPLES:
        raise PathError(f"need at least {MIN_SAMPLES} IK samples, got n = {n}")
    s = np.linspace(0.0, 1.0, n)
    p, R = path.pose(s)
    return JointPath.from_samples(s, solve_ik(robot, p, R, robot.home_q, s))


def thesis_path(robot: Robot, n: int = IK_SAMPLES, shape: PathShape | None = None) -> JointPath:
    """The default joint path: :func:`default_cartesian_path` (of ``shape``) through IK at ``n`` points, kept
    :data:`~testbed.path.shape.Q5_MARGIN` away from the wrist singularity.

    Raises
    ------
    PathError
        A pose out of reach or out of the joint ranges (:func:`solve_ik`), or within the singularity margin.
    """
    path = joint_path_from_cartesian(robot, default_cartesian_path(robot, shape), n)
    if shape is not None:
        check_wrist(robot, path)
    return path


def check_wrist(robot: Robot, path: JointPath, n: int = IK_SAMPLES) -> None:
    """Refuse a 6-joint path that comes within :data:`~testbed.path.shape.Q5_MARGIN` of ``q5 = 0`` (PathError)."""
    from testbed.path.shape import Q5_MARGIN

    if robot.n != 6:
        return
    s = np.linspace(0.0, 1.0, n)
    q5 = path.h(s)[:, 4]
    k = int(np.argmin(np.abs(q5)))
    if abs(q5[k]) < Q5_MARGIN:
        raise PathError(f"the path comes within {Q5_MARGIN} rad of the wrist singularity q5 = 0: q5 = {q5[k]:.4f} rad "
                        f"at s = {s[k]:.4f}")
