"""The servo ticks of the built-in controllers, compiled (numba).

A tick of a 6-joint controller is a dozen operations on 6-vectors. In numpy each is a ufunc call of about
1 us, whatever its size, so the tick costs 20-60 us in calls alone; preallocated buffers (``out=``) save
allocations, not calls (18.6 against 19.9 us for PID, measured). One compiled function per tick does the
same arithmetic in 1-4 us (benchmarks/tick.py). The element-wise sums keep numpy's order (left to right,
no fused multiply-add), so PID's torques are bit for bit numpy's; the gain products sum in index order,
where numpy's BLAS may not (the last bit of ATV's and PWA's torques can differ, a test bounds it).

Every kernel takes its arrays as the controller holds them (float64; joints n, ticks K) and writes its
state and diagnostics in place. ``cache=True``: compiled once per machine, into ``__pycache__``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def pid(k: int, theta: np.ndarray, dtheta: np.ndarray, theta_d: np.ndarray, dtheta_ref: np.ndarray,
        u_ff: np.ndarray, K_P: np.ndarray, K_V: np.ndarray, K_I: np.ndarray, integral: np.ndarray,
        integral_log: np.ndarray, u_max: np.ndarray, Ts: float, anti_windup: bool) -> np.ndarray:
    """PID tick ``u = u_d + K_P e + K_V de + K_I int(e)`` (n,), Nm; advances ``integral`` (n,), rad s, and
    logs it in row ``k`` of ``integral_log`` (n_ticks, n). Anti-windup: a joint's integrator holds while its
    command is saturated in the direction its error pushes it."""
    n = theta.shape[0]
    u = np.empty(n)
    for j in range(n):
        e = theta_d[k, j] - theta[j]
        u[j] = u_ff[k, j] + K_P[j] * e + K_V[j] * (dtheta_ref[k, j] - dtheta[j]) + K_I[j] * integral[j]
        step = e * Ts
        if anti_windup:
            push = K_I[j] * e
            if (u[j] > u_max[j] and push > 0.0) or (u[j] < -u_max[j] and push < 0.0):
                step = 0.0
        integral[j] += step
        integral_log[k, j] = integral[j]
    return u


@njit(cache=True)
def _gain_feedback(u: np.ndarray, K_pos: np.ndarray, K_vel: np.ndarray, i: int, e: np.ndarray,
                   de: np.ndarray) -> None:
    """``u = (u + K_pos[i] e) + K_vel[i] de`` in place (n,): numpy's association of the same sum."""
    n = u.shape[0]
    for r in range(n):
        a = 0.0
        b = 0.0
        for c in range(n):
            a += K_pos[i, r, c] * e[c]
            b += K_vel[i, r, c] * de[c]
        u[r] = (u[r] + a) + b


@njit(cache=True)
def _errors(k: int, theta: np.ndarray, dtheta: np.ndarray, theta_d: np.ndarray,
            dtheta_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tracking errors ``e = theta_d[k] - theta``, ``de = dtheta_ref[k] - dtheta`` (n,) each."""
    n = theta.shape[0]
    e = np.empty(n)
    de = np.empty(n)
    for j in range(n):
        e[j] = theta_d[k, j] - theta[j]
        de[j] = dtheta_ref[k, j] - dtheta[j]
    return e, de


@njit(cache=True)
def _pd(k: int, u_ff: np.ndarray, K_P: np.ndarray, K_V: np.ndarray, e: np.ndarray,
        de: np.ndarray) -> np.ndarray:
    """The fallback and hold law ``u_d + K_P e + K_V de`` (n,)."""
    n = e.shape[0]
    u = np.empty(n)
    for j in range(n):
        u[j] = u_ff[k, j] + K_P[j] * e[j] + K_V[j] * de[j]
    return u


@njit(cache=True)
def scheduled(k: int, theta: np.ndarray, dtheta: np.ndarray, theta_d: np.ndarray, dtheta_ref: np.ndarray,
              u_ff: np.ndarray, offset: np.ndarray, K_pos: np.ndarray, K_vel: np.ndarray, H: int,
              K_P: np.ndarray, K_V: np.ndarray) -> np.ndarray:
    """Time-varying gains (ATV, TV-LQR): ``u_ff[k] - offset[k] + K_pos[k] e + K_vel[k] de`` for ``k < H``
    (``offset`` (H, n): ATV's applied alpha, zeros for TV-LQR), the PD law after (n,), Nm."""
    e, de = _errors(k, theta, dtheta, theta_d, dtheta_ref)
    if k >= H:
        return _pd(k, u_ff, K_P, K_V, e, de)
    n = e.shape[0]
    u = np.empty(n)
    for j in range(n):
        u[j] = u_ff[k, j] - offset[k, j]
    _gain_feedback(u, K_pos, K_vel, k, e, de)
    return u


@njit(cache=True)
def find_region(x: np.ndarray, S: np.ndarray, s: np.ndarray, region: int, window: int) -> int:
    """Highest region index ``i`` in ``region +- window`` with ``||S_i x + s_i|| <= 1``; -1 if none.
    ``x`` (2n,), ``S`` (L, 2n, 2n), ``s`` (L, 2n)."""
    L, m = s.shape
    lo = max(0, region - window)
    hi = min(L, region + window + 1)
    for i in range(hi - 1, lo - 1, -1):
        q = 0.0
        for r in range(m):
            v = s[i, r]
            for c in range(m):
                v += S[i, r, c] * x[c]
            q += v * v
        if q <= 1.0:
            return i
    return -1


@njit(cache=True)
def pwa(k: int, theta: np.ndarray, dtheta: np.ndarray, region: int, theta_d: np.ndarray, dtheta_ref: np.ndarray,
        u_ff: np.ndarray, S: np.ndarray, s: np.ndarray, K_pos: np.ndarray, K_vel: np.ndarray, H: int,
        K_P: np.ndarray, K_V: np.ndarray, window: int, region_log: np.ndarray,
        fallback_log: np.ndarray) -> tuple[np.ndarray, int]:
    """PWA tick: the region's LQR about the reference where the state lies in one of the window's
    ellipsoids (logged in ``region_log[k]``), else the PD law (``fallback_log[k]``); after the trajectory
    (``k >= H``) the PD law. Returns the torque (n,), Nm, and the region the scheduler now stands in."""
    e, de = _errors(k, theta, dtheta, theta_d, dtheta_ref)
    if k < H:
        n = theta.shape[0]
        x = np.empty(2 * n)
        x[:n] = theta
        x[n:] = dtheta
        i = find_region(x, S, s, region, window)
        if i >= 0:
            region_log[k] = i
            u = u_ff[k].copy()
            _gain_feedback(u, K_pos, K_vel, i, e, de)
            return u, i
        fallback_log[k] = True
    return _pd(k, u_ff, K_P, K_V, e, de), region
