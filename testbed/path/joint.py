"""Joint paths ``q = h(s)``: a C2 cubic spline through joint samples, with its derivatives in s."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from testbed.config import POSITIVE, require_array
from testbed.errors import PathError

MIN_SAMPLES = 4


def check_s(s: np.ndarray) -> np.ndarray:
    """``s`` as floats, shape (m,): at least MIN_SAMPLES finite values rising strictly from 0 to 1."""
    try:
        s = np.asarray(s, dtype=float)
    except (TypeError, ValueError):
        raise PathError(f"s must be numbers, got {np.asarray(s).dtype} values") from None
    if s.ndim != 1 or s.size < MIN_SAMPLES:
        raise PathError(f"a path needs at least {MIN_SAMPLES} samples of s, got shape {s.shape}")
    require_array(s, "s", error=PathError, axes=("sample",))
    rising = [POSITIVE.holds(x) for x in np.diff(s)]
    if not all(rising):
        j = rising.index(False)
        raise PathError(f"s must increase strictly: s[{j}] = {float(s[j])!r} >= s[{j + 1}] = {float(s[j + 1])!r}")
    if abs(s[0]) > 1e-12 or abs(s[-1] - 1.0) > 1e-12:
        raise PathError(f"s must run from 0 to 1, got [{s[0]!r}, {s[-1]!r}]")
    return s


@dataclass(frozen=True)
class JointPath:
    """A joint-space path ``q = h(s)``, ``s`` in [0, 1], as a C2 cubic spline.

    Attributes
    ----------
    spline : scipy.interpolate.CubicSpline
        ``h`` with values of shape (n,).
    """

    spline: CubicSpline

    @classmethod
    def from_samples(cls, s: np.ndarray, q: np.ndarray) -> JointPath:
        """Cubic spline through joint samples.

        Parameters
        ----------
        s : ndarray, shape (m,)
            Strictly increasing, from 0 to 1.
        q : ndarray, shape (m, n)
            Link-side joint angles, rad.
        """
        s = check_s(s)
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[0] != s.size:
            raise PathError(f"q must have shape ({s.size}, n), got {q.shape}")
        require_array(q, "q", error=PathError, axes=("sample", "joint"))
        return cls(CubicSpline(s, q, axis=0))

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return int(self.spline.c.shape[-1])

    def h(self, s: np.ndarray) -> np.ndarray:
        """``h(s)``, shape (..., n), rad."""
        return self.spline(s)

    def dh(self, s: np.ndarray) -> np.ndarray:
        """``h'(s)``, shape (..., n), rad."""
        return self.spline(s, 1)

    def ddh(self, s: np.ndarray) -> np.ndarray:
        """``h''(s)``, shape (..., n), rad."""
        return self.spline(s, 2)

