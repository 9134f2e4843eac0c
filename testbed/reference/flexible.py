"""Flexible-joint-aware motor-side references (thesis Ch. 6, future work), Spong's model.

The plant's joint i is a rotor ``theta_i`` and a link ``q_i`` coupled by a spring-damper,
``tau_spring = K (theta/G - q) + D_k (dtheta/G - dq)``. A rigid reference commands
``theta_d = G q_d``, so the links lag by the springs' deflection. Here the deflection is
planned: from the link-side plan ``(q, dq, ddq)`` the link dynamics without the rotors give
the spring torque the links need,

.. math:: \\phi = M_l(q)\\ddot q + C(q,\\dot q)\\dot q + g(q) + D_l \\dot q + F_l\\,\\mathrm{sign}

The plan's jerk is discontinuous at its grid points, so ``phi`` has kinks and its derivatives
impulses; the spring is asked for a smoothed torque ``y`` instead (:func:`smoothed`):
``phi`` convolved with a compact polynomial kernel (:data:`SMOOTH_S`), then blended into the rest
values over :data:`END_S` at both ends, so that ``y`` and its derivatives up to the fourth are
exactly constant before the start and after ``t_f``. Every derivative is the exact derivative of
that same smoothed signal (kernel derivatives, Leibniz's rule for the blend), so the reference is
self-consistent: ``dtheta_d`` is the derivative of ``theta_d`` and ``ddtheta_d`` that of
``dtheta_d``, and ``theta_d`` is constant during the hold.

The deflection ``delta = K^{-1} (y - c y' + c^2 y'')``, ``c = D_k / K``, makes the spring deliver
``K delta + D_k delta' = y + c^3 y'''`` (the remainder is reported by :func:`spring_remainder`).
The motor torque is ``u_d = J_m ddtheta_d + D_m dtheta_d + F_m sign(dtheta_d) + (K delta + D_k
delta') / G``.
"""

from __future__ import annotations

from collections.abc import Callable
from math import comb

import numpy as np
from numpy.polynomial import Polynomial

from testbed.config import POSITIVE, require
from testbed.errors import TrajectoryError
from testbed.model.dynamics import inverse_dynamics
from testbed.model.robot import Robot
from testbed.reference.ticks import HOLD_S, TS_DEFAULT, Reference, check_sampling

# Half-width of the smoothing kernel (1 - (t/w)^2)^KERNEL_POWER, s. Measured on the identified model
# (PID, flexible plant without mismatch, TCP RMS norm): 0.066 mm at 10 ms, 0.091 at 20 ms, 0.41 at 50 ms,
# 1.6 at 100 ms (the spring is asked for a torque the link does not need), against 0.31 mm on the rigid
# reference; the peak feedforward stays at 0.990 u_max (planned with FLEX_MARGIN) for every width.
SMOOTH_S = 0.01
KERNEL_POWER = 6  # C^5 at its ends: y is smooth to its fourth derivative, which ddtheta_d needs
END_S = 0.05  # blend of the smoothed torque into its rest value at each end, s (at most a quarter of t_f)
# Torque margin the default study plans with for a flexible reference: on arcs where the rigid plan
# saturates, the rotor's share of the deflection's acceleration pushes the feedforward past u_max
# by a fraction of a percent (tests/test_testbed/test_flexible.py); planning at (1 - FLEX_MARGIN) tau_max keeps
# the 1 kHz feedforward within the limits.
FLEX_MARGIN = 0.01
ORDER = 4  # derivatives of y the reference needs


def link_torque(robot: Robot, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, sgn: np.ndarray) -> np.ndarray:
    """The torque the springs must deliver to the links, (m, n), Nm: link inertia only (no rotor
    armature), link-side viscous and Coulomb friction (``sgn``: the plan's Coulomb direction)."""
    return inverse_dynamics(robot, q, dq, ddq, sgn, friction="link", rotors=False)


def check_springs(robot: Robot) -> None:
    """Raise :class:`TrajectoryError` unless every joint has a spring (``K > 0``)."""
    K = robot.drive.K
    bad = [i + 1 for i in range(robot.n) if not POSITIVE.holds(K[i])]
    if bad:
        raise TrajectoryError(f"a flexible reference needs joint springs; joint(s) {bad} of {robot.path} have "
                              f"stiffness {K[[b - 1 for b in bad]].tolist()} Nm/rad")


def _kernel(h: float, w: float) -> list[np.ndarray]:
    """Samples ``h k^(j)(t)`` of the smoothing kernel and its derivatives ``j = 0..ORDER`` at
    ``t = h (-m..m)``, ``m = floor(w / h)``; normalized so that the samples of ``k`` sum to 1
    (a constant passes unchanged)."""
    m = int(np.floor(w / h))
    x = h * np.arange(-m, m + 1) / w
    p = Polynomial([1.0, 0.0, -1.0]) ** KERNEL_POWER
    norm = float(np.sum(p(x)))
    return [p.deriv(j)(x) / norm / w**j if j else p(x) / norm for j in range(ORDER + 1)]


def _smoothstep(x: np.ndarray) -> list[np.ndarray]:
    """The step ``B(x)`` from 0 (x <= 0) to 1 (x >= 1) with zero derivatives up to the fourth at
    both ends (degree 9), and its derivatives ``j = 0..ORDER`` with respect to ``x``."""
    N = ORDER
    coef = np.zeros(2 * N + 2)
    for k in range(N + 1):
        coef[N + 1 + k] = comb(N + k, k) * comb(2 * N + 1, N - k) * (-1) ** k
    p = Polynomial(coef)
    xc = np.clip(x, 0.0, 1.0)
    inside = (x > 0) & (x < 1)
    out = []
    for j in range(ORDER + 1):
        v = p.deriv(j)(xc) if j else p(xc)
        out.append(np.where(inside, v, (x >= 1).astype(float) if j == 0 else 0.0))
    return out


def smoothed(phi: np.ndarray, h: float, i0: int, i1: int, w: float | None = None, end: float | None = None
             ) -> list[np.ndarray]:
    """The smoothed spring torque ``y`` and its derivatives ``j = 0..ORDER`` on a uniform grid.

    Parameters
    ----------
    phi : ndarray, shape (m, n)
        Raw spring torque at times ``h * arange(m)``, Nm; constant before sample ``i0`` (the start)
        and from sample ``i1`` (``t_f``) on.
    h : float
        Grid step, s.
    i0, i1 : int
        Samples of the start and of ``t_f``.

    Returns
    -------
    list of ndarray, each (m, n)
        ``y, y', ..., y''''`` (Nm, Nm/s, ...): exactly ``phi[i0]`` with zero derivatives up to sample
        ``i0`` and exactly ``phi[i1]`` from sample ``i1`` on.
    """
    w = SMOOTH_S if w is None else w
    end = END_S if end is None else end
    ks = _kernel(h, w)
    m = (len(ks[0]) - 1) // 2
    pad = np.vstack([np.repeat(phi[:1], m, 0), phi, np.repeat(phi[-1:], m, 0)])
    from scipy.signal import oaconvolve  # here: scipy.signal costs most of a second to import, for this only

    ys = [oaconvolve(pad, k[:, None], mode="valid", axes=0) for k in ks]
    t = h * np.arange(len(phi))
    T = min(end, 0.25 * h * (i1 - i0))
    for i_end, sign in ((i0, 1.0), (i1, -1.0)):
        rest = phi[i_end]
        B = _smoothstep(sign * (t - t[i_end]) / T)
        # y_c = rest + (y - rest) B: Leibniz's rule, with d/dt B(sign (t - t_e) / T) = (sign / T)^j B^(j)
        dev = [ys[0] - rest] + ys[1:]
        new = []
        for j in range(ORDER + 1):
            acc = np.zeros_like(ys[0])
            for i in range(j + 1):
                acc += comb(j, i) * dev[j - i] * ((sign / T) ** i * B[i])[:, None]
            new.append(acc + (rest if j == 0 else 0.0))
        ys = new
    return ys


def flexible_reference(robot: Robot, motion: Callable[[np.ndarray], tuple[np.ndarray, ...]], t_f: float,
                       Ts: float = TS_DEFAULT, hold: float = HOLD_S) -> Reference:
    """Sample a link-side motion at ``Ts`` into a flexible-joint-aware motor-side :class:`Reference`.

    Parameters
    ----------
    motion : callable
        ``motion(t) -> (q, dq, ddq, coulomb_sign)``, each (m, n), for ``t`` in ``[0, t_f]``; the
        motion is at rest at both ends.
    t_f : float
        Duration of the motion, s; the final pose is then held for ``hold`` s.

    Returns
    -------
    Reference
        ``q_d`` is the link-side plan (the TCP reference); ``theta_d`` leads it by the
        deflection; ``u_d`` / ``u_hold`` are the motor torques at the ticks / mid-ticks.
        ``theta_d`` is constant from the first hold tick on and equal to its start value
        before the first tick; its speed and acceleration are its exact derivatives.
    """
    check_springs(robot)
    check_sampling(Ts, hold)
    require(t_f, "duration t_f (s)", POSITIVE, error=TrajectoryError)
    dr = robot.drive
    G, K, Dk = dr.G, dr.K, dr.D_k
    H = int(np.floor(t_f / Ts + 1e-9)) + 1
    n_hold = int(round(hold / Ts))
    # half-tick grid over motion and hold: ticks are the even samples, mid-ticks the odd ones
    h = 0.5 * Ts
    t2 = h * np.arange(2 * (H + n_hold))
    q, dq, ddq, sgn = motion(np.minimum(t2, t_f))
    moving = t2 < t_f
    dq[~moving], ddq[~moving] = 0.0, 0.0
    # the link's Coulomb direction at the ends is kept while at rest: stiction holds that torque
    phi = link_torque(robot, q, dq, ddq, sgn)
    i1 = int(np.searchsorted(t2, t_f))  # first sample at or after t_f
    y = smoothed(phi, h, 0, min(i1, len(t2) - 1))
    c = Dk / K
    delta = [(y[j] - c * y[j + 1] + c**2 * y[j + 2]) / K for j in range(ORDER - 1)]
    theta, dtheta, ddtheta = G * (q + delta[0]), G * (dq + delta[1]), G * (ddq + delta[2])
    spring = K * delta[0] + Dk * delta[1]
    # motor side: rotor inertia, motor friction against the rotor's own motion, the spring's load
    u = dr.J_m * ddtheta + dr.D_m * dtheta + dr.F_m * np.sign(dtheta) + spring / G
    tick, mid = slice(0, None, 2), slice(1, None, 2)
    return Reference(Ts=Ts, t=Ts * np.arange(H + n_hold), theta_d=theta[tick], dtheta_d=dtheta[tick],
                     ddtheta_d=ddtheta[tick], u_d=u[tick], u_hold=u[mid], q_d=q[tick], H=H)


def spring_remainder(robot: Robot, ref: Reference) -> np.ndarray:
    """Largest ``|c^3 y'''|`` per joint over the reference, relative to the largest ``|y|``, (n,).

    The part of the smoothed spring torque the deflection's second-order damping correction leaves
    out; computed from the reference's own arrays (third differences of ``K delta``)."""
    dr = robot.drive
    c = dr.D_k / dr.K
    spring = dr.K * deflection(robot, ref)
    d3 = np.diff(spring, 3, axis=0) / ref.Ts**3
    return np.max(np.abs(c**3 * d3), axis=0) / np.maximum(np.max(np.abs(spring), axis=0), 1e-300)


def deflection(robot: Robot, ref: Reference) -> np.ndarray:
    """Planned spring deflection ``theta_d / G - q_d``, (n_ticks, n), rad (zero for a rigid reference)."""
    return robot.to_link(ref.theta_d) - ref.q_d
