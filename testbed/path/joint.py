"""Joint paths ``q = h(s)``: a C2 cubic spline through joint samples, with its derivatives in s."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from testbed.config import POSITIVE, require_array
from testbed.errors import PathError

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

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


class JointPath:
    """A joint-space path ``q = h(s)``, ``s`` in [0, 1], as a C2 cubic spline.

    Held as the spline's breakpoints and coefficients; the scipy spline is built from them when the path is first
    evaluated, so that a path read back from a cache (unpickled) imports no scipy (0.3 s of a cached comparison's
    start-up) until it is used. The spline built is ``CubicSpline.construct_fast`` of the same arrays: the same
    values, to the last digit.

    Parameters
    ----------
    spline : scipy.interpolate.CubicSpline
        ``h`` with values of shape (n,).
    """

    __slots__ = ("_x", "_c", "_spline")

    def __init__(self, spline: CubicSpline) -> None:
        object.__setattr__(self, "_x", spline.x)
        object.__setattr__(self, "_c", spline.c)
        object.__setattr__(self, "_spline", spline)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"JointPath is immutable: cannot set {name!r}")

    def __reduce__(self) -> tuple:
        return _from_coefficients, (self._x, self._c)

    @property
    def spline(self) -> CubicSpline:
        """``h`` as a scipy ``CubicSpline`` (values of shape (n,)), built on first use."""
        if self._spline is None:
            from scipy.interpolate import CubicSpline

            object.__setattr__(self, "_spline", CubicSpline.construct_fast(self._c, self._x, axis=0))
        return self._spline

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
        from scipy.interpolate import CubicSpline  # here, not at import: a cached comparison builds no path

        return cls(CubicSpline(s, q, axis=0))

    @property
    def n_joints(self) -> int:
        """Number of joints."""
        return int(self._c.shape[-1])

    def h(self, s: np.ndarray) -> np.ndarray:
        """``h(s)``, shape (..., n), rad."""
        return self.spline(s)

    def dh(self, s: np.ndarray) -> np.ndarray:
        """``h'(s)``, shape (..., n), rad."""
        return self.spline(s, 1)

    def ddh(self, s: np.ndarray) -> np.ndarray:
        """``h''(s)``, shape (..., n), rad."""
        return self.spline(s, 2)



def _from_coefficients(x: np.ndarray, c: np.ndarray) -> JointPath:
    """A :class:`JointPath` unpickled: its breakpoints ``x`` (m,) and coefficients ``c`` (4, m - 1, n), the spline
    built when first evaluated."""
    path = JointPath.__new__(JointPath)
    for name, value in (("_x", x), ("_c", c), ("_spline", None)):
        object.__setattr__(path, name, value)
    return path
