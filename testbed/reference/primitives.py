"""The reference primitive of the thesis's toy studies (Sec. 5.3).

.. math:: q_d(t) = b (1 - e^{-2t^3}) + c (1 - e^{-2t^3}) \\sin(\\omega t)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def primitive(b: np.ndarray, c: np.ndarray, omega: np.ndarray) -> Callable[[np.ndarray], tuple[np.ndarray, ...]]:
    """Motion ``t -> (q, dq, ddq, sign(dq))`` with analytic derivatives, one column per joint.

    Parameters
    ----------
    b, c : array_like, shape (n,)
        Offset and oscillation amplitude, rad.
    omega : array_like, shape (n,)
        Oscillation frequency, rad/s.
    """
    b, c, w = (np.asarray(v, float)[None, :] for v in (b, c, omega))

    def motion(t: np.ndarray) -> tuple[np.ndarray, ...]:
        t = np.asarray(t, float)[:, None]
        ex = np.exp(-2 * t**3)
        E, dE, ddE = 1 - ex, 6 * t**2 * ex, (12 * t - 36 * t**4) * ex
        A, dA, ddA = b + c * np.sin(w * t), c * w * np.cos(w * t), -c * w**2 * np.sin(w * t)
        dq = dA * E + A * dE
        return A * E, dq, ddA * E + 2 * dA * dE + A * ddE, np.sign(dq)

    return motion
