"""The time law of a plan: ``t(s)`` and its inverse ``s(t)`` on the s-grid, the servo samples.

The grid solution ``(s, a, b)`` gives ``s_dot = sqrt(b(s))``, ``s_ddot = a(s)``; between grid points
``b`` runs quadratically (eq. 2.21; ``a`` linear) or linearly (constant pseudo-acceleration). The
fraction of a segment is ``frac`` in ``[0, 1]``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

NEWTON_STEPS = 6  # Newton steps of the in-segment time (each doubles the digits of the constant-acceleration guess)


@lru_cache(maxsize=4)
def _gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1], (n,) each (an eigenvalue problem: made once per n)."""
    return np.polynomial.legendre.leggauss(n)


def _b_quad(s: np.ndarray, a: np.ndarray, b: np.ndarray, j: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """``b`` on segment j at ``frac`` in [0, 1]: quadratic, eqs. (2.19)-(2.21)."""
    ds = s[j + 1] - s[j]
    return b[j] + 2 * ds * a[j] * frac + ds * (a[j + 1] - a[j]) * frac**2


def linear_segments(s: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Segments read with linear ``b`` (constant pseudo-acceleration), shape (N-1,) bool.

    Where a segment touches rest (``b = 0`` at one end), as every plan does at s = 0
    and 1, the quadratic ``b`` may vanish like ``frac^2`` (``a = 0`` at rest, as the
    acceleration-limited variants force) and take infinite time to leave rest; such a
    segment is read with constant pseudo-acceleration ``(b_{j+1} - b_j) / (2 ds_j)``,
    the mean of ``a_j`` and ``a_{j+1}`` by eq. (2.21). The planner constrains the torque
    of this reading inside the end segments (planners.socp). Segments whose quadratic
    ``b`` dips below zero are read the same way.
    """
    N = len(s)
    b0, b1 = b[:-1], b[1:]
    small = np.minimum(b0, b1) <= 1e-9 * max(1.0, float(b.max()))
    frac = np.linspace(0.0, 1.0, 9)
    j = np.arange(N - 1)
    neg = (_b_quad(s, a, b, j[:, None], frac[None, :]) <= 0.0).any(axis=1)
    return small | neg


def _t_within(s: np.ndarray, a: np.ndarray, b: np.ndarray, j: np.ndarray, frac: np.ndarray,
              lin: np.ndarray) -> np.ndarray:
    """Time from the start of segment j to ``frac`` (fraction), s."""
    ds = s[j + 1] - s[j]
    # linear b: exact for constant pseudo-acceleration
    b0, b1 = np.maximum(b[j], 0.0), np.maximum(b[j + 1], 0.0)
    bt = b0 + (b1 - b0) * frac
    t_lin = 2 * ds * frac / np.maximum(np.sqrt(b0) + np.sqrt(np.maximum(bt, 0.0)), 1e-300)
    if np.all(lin):  # every segment linear (a reachability plan): no quadratic reading to integrate
        return t_lin
    # quadratic b: 8-point Gauss-Legendre of 1/sqrt(b) on [0, frac]
    xg, wg = _gauss(8)
    x = 0.5 * frac[..., None] * (xg + 1.0)
    bq = np.maximum(_b_quad(s, a, b, j[..., None], x), 1e-300)
    t_q = ds * 0.5 * frac * np.sum(wg / np.sqrt(bq), axis=-1)
    return np.where(lin, t_lin, t_q)


def _reading(s: np.ndarray, a: np.ndarray, b: np.ndarray, linear: bool) -> np.ndarray:
    """Segments read with linear ``b``: all of them (``linear``), else :func:`linear_segments`."""
    return np.ones(len(s) - 1, bool) if linear else linear_segments(s, a, b)


def grid_times(s: np.ndarray, a: np.ndarray, b: np.ndarray, linear: bool = False) -> np.ndarray:
    """Grid times ``t_k``, shape (N,), s, integrating ``dt = ds / sqrt(b(s))`` per segment.

    ``linear``: every segment has constant pseudo-acceleration (a plan of reading ``"linear"``).
    """
    j = np.arange(len(s) - 1)
    dt = _t_within(s, a, b, j, np.ones(len(s) - 1), _reading(s, a, b, linear))
    return np.concatenate([[0.0], np.cumsum(dt)])


def time_law(s: np.ndarray, a: np.ndarray, b: np.ndarray, t: np.ndarray,
             tg: np.ndarray | None = None, linear: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Path parameter, pseudo-speed and pseudo-acceleration at times ``t``, each (m,).

    Inverts the per-segment time map by Newton's method (``dt/dfrac = ds / sqrt(b)``),
    so ``s_dot = sqrt(b(s))`` and ``s_ddot = a(s)``: the s-grid solution itself
    (linear ``a``, quadratic ``b``), except on the segments of :func:`linear_segments`.

    Parameters
    ----------
    s, a, b : ndarray, shape (N,)
        The grid solution.
    t : ndarray, shape (m,)
        Times, s (clipped to ``[0, t_f]``).
    tg : ndarray, shape (N,), optional
        :func:`grid_times`, if already known.
    linear : bool
        Every segment with constant pseudo-acceleration ``(b_{j+1} - b_j) / (2 ds_j)``.
    """
    t = np.asarray(t, float)
    tg = grid_times(s, a, b, linear) if tg is None else tg
    lin_all = _reading(s, a, b, linear)
    N = len(s)
    j = np.clip(np.searchsorted(tg, t, side="right") - 1, 0, N - 2)
    lin = lin_all[j]
    T = tg[j + 1] - tg[j]
    target = np.clip(t - tg[j], 0.0, T)
    ds = s[j + 1] - s[j]
    b0, b1 = np.maximum(b[j], 0.0), np.maximum(b[j + 1], 0.0)
    abar = (b1 - b0) / (2 * ds)
    # constant-acceleration guess, exact on linear segments
    sig = np.sqrt(b0) * target + 0.5 * abar * target**2
    frac = np.clip(sig / ds, 0.0, 1.0)
    for _ in range(NEWTON_STEPS):
        q = ~lin
        if not q.any():
            break
        f = _t_within(s, a, b, j[q], frac[q], lin[q]) - target[q]
        bq = np.maximum(_b_quad(s, a, b, j[q], frac[q]), 1e-300)
        frac[q] = np.clip(frac[q] - f * np.sqrt(bq) / ds[q], 0.0, 1.0)
    s_t = s[j] + ds * frac
    b_lin = b0 + (b1 - b0) * frac
    sd = np.sqrt(np.maximum(np.where(lin, b_lin, _b_quad(s, a, b, j, frac)), 0.0))
    sdd = np.where(lin, abar, a[j] + (a[j + 1] - a[j]) * frac)
    return s_t, sd, sdd



def servo_samples(t_f: float, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """The moving samples of a reference: ticks ``k Ts`` (``k < H``, ``t < t_f`` up to round-off)
    and mid-ticks ``min((k + 1/2) Ts, t_f)``, s."""
    H = int(np.floor(t_f / Ts + 1e-9)) + 1
    k = np.arange(H)
    return Ts * k, np.minimum(Ts * (k + 0.5), t_f)


