"""Flexible-joint-aware motor-side references (thesis Ch. 6, future work), Spong's model.

The plant's joint i is a rotor ``theta_i`` and a link ``q_i`` coupled by a spring-damper,
``tau_spring = K (theta/G - q) + D_k (dtheta/G - dq)``. A rigid reference commands
``theta_d = G q_d``, so the links lag by the springs' deflection. Here the deflection is
planned: from the link-side plan ``(q, dq, ddq)`` the link dynamics without the rotors give
the spring torque the links need,

.. math:: \\tau_s = M_l(q)\\ddot q + C(q,\\dot q)\\dot q + g(q) + D_l \\dot q + F_l\\,\\mathrm{sign}

and the motor-side reference is ``theta_d = G (q + delta)`` with the deflection
``delta = K^{-1} (tau_s - D_k K^{-1} dtau_s)``: the spring then delivers
``K delta + D_k d(delta) = tau_s - D_k^2 K^{-2} ddtau_s`` (the issue's ``K^{-1} tau_s``
plus the first-order correction for the spring damping, whose remainder is below 1e-6 of
``tau_s`` here). The motor torque is ``u_d = J_m ddtheta_d + D_m dtheta_d + F_m sign + tau_s / G``.

``tau_s`` is computed at every tick and mid-tick; its time derivatives come from a cubic
Savitzky-Golay filter over :data:`SMOOTH_TICKS` ticks, because the plan's jerk (and so
``dtau_s``) is discontinuous at the s-grid points, and at the ends of the rest segments its
acceleration too: the filter is the smoothing, slow enough not to excite the springs.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.signal import savgol_filter

from testbed.errors import ReferenceError_
from testbed.model.robot import Robot
from testbed.reference.trajectory import HOLD_S, TS_DEFAULT, Reference

# Savitzky-Golay window (odd) of the derivatives of tau_s, ticks: 201 ms at 1 kHz, cubic. Its
# cutoff (about 4.5 Hz) lies below the first locked-rotor mode (13 Hz): the deflection's
# derivatives then do not excite the springs. Measured on the identified model (PID, no
# mismatch): 11 ticks let the soft wrist spring (joint 4) demand 60x u_max and gave 10 mm TCP
# error; 51, 101, 201 ticks gave 0.47, 0.24, 0.10 mm and 1.45, 1.01, 1.00 u_max.
SMOOTH_TICKS = 201
# Torque margin the default study plans with for a flexible reference: on arcs where the rigid plan
# saturates, the rotor's share of the deflection's acceleration pushes the feedforward past u_max
# by a fraction of a percent (tests/test_flexible.py); planning at (1 - FLEX_MARGIN) tau_max keeps
# the 1 kHz feedforward within the limits.
FLEX_MARGIN = 0.01


def link_torque(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, sgn: np.ndarray) -> np.ndarray:
    """The torque the springs must deliver to the links, (m, n), Nm: link inertia only (no rotor
    armature), link-side viscous and Coulomb friction (``sgn``: the plan's Coulomb direction)."""
    rm, dr = robot.rigid, robot.drive
    tau = np.array([rm.rnea(q[k], dq[k], ddq[k], friction=False) for k in range(len(q))])
    return tau - (dr.G**2 * dr.J_m) * ddq + dr.D_l * dq + dr.F_l * sgn


def check_springs(robot: Robot) -> None:
    """Raise :class:`ReferenceError_` unless every joint has a spring (``K > 0``)."""
    K = robot.drive.K
    bad = [i + 1 for i in range(robot.n) if not (np.isfinite(K[i]) and K[i] > 0)]
    if bad:
        raise ReferenceError_(f"a flexible reference needs joint springs; joint(s) {bad} of {robot.path} have "
                              f"stiffness {K[[b - 1 for b in bad]].tolist()} Nm/rad")


def flexible_reference(robot: Robot, motion: Callable[[np.ndarray], tuple[np.ndarray, ...]], t_f: float,
                       Ts: float = TS_DEFAULT, hold: float = HOLD_S) -> Reference:
    """Sample a link-side motion at ``Ts`` into a flexible-joint-aware motor-side :class:`Reference`.

    Parameters
    ----------
    motion : callable
        ``motion(t) -> (q, dq, ddq, coulomb_sign)``, each (m, n), for ``t`` in ``[0, t_f]``.
    t_f : float
        Duration of the motion, s; the final pose is then held for ``hold`` s.

    Returns
    -------
    Reference
        ``q_d`` is the link-side plan (the TCP reference); ``theta_d`` leads it by the
        deflection. ``u_d`` / ``u_hold`` are the motor torques at the ticks / mid-ticks.
    """
    check_springs(robot)
    if not (np.isfinite(Ts) and Ts > 0 and np.isfinite(t_f) and t_f > 0):
        raise ReferenceError_(f"servo period and duration must be positive, got {Ts!r}, {t_f!r}")
    dr = robot.drive
    G, K, Dk = dr.G, dr.K, dr.D_k
    H = int(np.floor(t_f / Ts + 1e-9)) + 1
    n_hold = int(round(hold / Ts))
    # half-tick grid over motion and hold: ticks are the even samples, mid-ticks the odd ones
    t2 = 0.5 * Ts * np.arange(2 * (H + n_hold))
    q, dq, ddq, sgn = motion(np.minimum(t2, t_f))
    moving = t2 < t_f
    dq[~moving], ddq[~moving] = 0.0, 0.0
    tau = link_torque(robot, q, dq, ddq, np.where(moving[:, None], sgn, 0.0))
    h = 0.5 * Ts
    win = 2 * SMOOTH_TICKS + 1  # the same span in half-ticks
    dtau = savgol_filter(tau, win, 3, deriv=1, delta=h, axis=0, mode="interp")
    ddtau = savgol_filter(tau, win, 3, deriv=2, delta=h, axis=0, mode="interp")
    dddtau = savgol_filter(tau, win, 3, deriv=3, delta=h, axis=0, mode="interp")
    c = Dk / K
    delta = (tau - c * dtau) / K
    ddelta = (dtau - c * ddtau) / K
    dddelta = (ddtau - c * dddtau) / K
    theta, dtheta, ddtheta = G * (q + delta), G * (dq + ddelta), G * (ddq + dddelta)
    # motor side: rotor inertia, motor friction (the plan's direction while moving), the spring's load
    msgn = np.where(moving[:, None], sgn, 0.0)
    u = dr.J_m * ddtheta + dr.D_m * dtheta + dr.F_m * msgn + tau / G
    tick, mid = slice(0, None, 2), slice(1, None, 2)
    u_hold = u[mid]
    return Reference(Ts=Ts, t=Ts * np.arange(H + n_hold), theta_d=theta[tick], dtheta_d=dtheta[tick],
                     ddtheta_d=ddtheta[tick], u_d=u[tick], u_hold=u_hold, q_d=q[tick], H=H)


def deflection(robot: Robot, ref: Reference) -> np.ndarray:
    """Planned spring deflection ``theta_d / G - q_d``, (K, n), rad (zero for a rigid reference)."""
    return robot.to_link(ref.theta_d) - ref.q_d
