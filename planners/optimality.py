"""Is a torque-limited plan time-optimal at every sample? Its active limits, interval by interval (issue 51).

Under torque limits alone a time-optimal motion keeps one limit active at every instant (it accelerates or
brakes as hard as one actuator allows), or rides the maximum-velocity curve (MVC), apart from isolated switching
points. On a grid each interval ``[s_j, s_j+1]`` is **active** when a torque sits within ``tol`` of its limit
there, or when ``b`` at one of its ends lies within ``tol`` of the MVC. What "a torque there" means is the
discretization's:

- ``"points"``: the thesis's problem (2.23): the torque at each grid point with that point's ``(a_k, b_k)``,
  an interval active when either end is;
- ``"segments"``: the reachability method's (:mod:`planners.reach`): ``a`` constant on a segment, its rows at
  both ends of the segment with that segment's ``a_j``.

The MVC here is the torque rows' alone at each point (:func:`mvc`, bisection on ``b``): the largest ``b`` for
which some ``a`` meets every joint's torque row at that point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from planners.grid import path_coefficients
from testbed.config import Bound, require
from testbed.errors import ConfigError

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.reference import Plan

READINGS = ("points", "segments")
B_TOP = 1e6  # the bisection's upper bracket on b, (1/s)^2 (planners' B_CAP: the whole path in one servo tick)
BISECT_STEPS = 60  # halvings of [0, B_TOP]: b to 1e-12 relative of the bracket


def mvc(A: tuple[np.ndarray, ...], tm: np.ndarray) -> np.ndarray:
    """The maximum-velocity curve of the torque rows ``-tm <= a1 a + a2 b + a3 sqrt(b) + a4 <= tm``.

    Parameters
    ----------
    A : tuple of 4 ndarray, each (N, n)
        ``a1..a4`` of eq. (2.9) at the grid, Nm.
    tm : ndarray, shape (n,)
        Torque limits, Nm.

    Returns
    -------
    ndarray, shape (N,)
        The largest ``b`` (1/s^2) at each point for which some ``a`` meets every row (0 where none does at rest).
    """
    A1, A2, A3, A4 = A
    small = np.abs(A1) < 1e-12

    def feasible(b: np.ndarray) -> np.ndarray:
        r = A2 * b[:, None] + A3 * np.sqrt(b)[:, None] + A4
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = np.where(A1 > 0, (-tm - r) / A1, (tm - r) / A1)
            hi = np.where(A1 > 0, (tm - r) / A1, (-tm - r) / A1)
        inside = np.abs(r) <= tm
        lo = np.where(small, np.where(inside, -np.inf, np.inf), lo)
        hi = np.where(small, np.where(inside, np.inf, -np.inf), hi)
        return lo.max(axis=1) <= hi.min(axis=1)

    lo, hi = np.zeros(A1.shape[0]), np.full(A1.shape[0], B_TOP)
    for _ in range(BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        ok = feasible(mid)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo


@dataclass(frozen=True)
class Activity:
    """Which limit is active on each interval of a plan (module doc).

    Attributes
    ----------
    torque : ndarray, shape (N - 1, n)
        Joint ``i``'s torque within ``tol`` of its limit on interval ``j``.
    on_mvc : ndarray, shape (N - 1,)
        ``b`` within ``tol`` of the MVC at one of the interval's ends.
    tol : float
        Relative tolerance.
    reading : str
        One of :data:`READINGS`.
    """

    torque: np.ndarray
    on_mvc: np.ndarray
    tol: float
    reading: str

    @property
    def active(self) -> np.ndarray:
        """(N - 1,) bool: some torque at its limit, or on the MVC."""
        return self.torque.any(axis=1) | self.on_mvc

    def inactive_share(self) -> float:
        """Share of the inner intervals (the two end intervals left out: the plan starts and stops at rest)
        with no active limit."""
        return float(np.mean(~self.active[1:-1]))

    def longest_inactive_run(self) -> int:
        """The longest run of consecutive inner intervals with no active limit (a switching point is one or two)."""
        run = best = 0
        for a in self.active[1:-1]:
            run = 0 if a else run + 1
            best = max(best, run)
        return best


def activity(plan: Plan, robot: Robot, tol: float, reading: str = "points") -> Activity:
    """The active limits of ``plan`` per interval, read as ``reading`` (module doc); the plan's own friction
    switches (its config's ``viscous`` and ``coulomb``)."""
    if reading not in READINGS:
        raise ConfigError(f"reading must be one of {READINGS}, got {reading!r}")
    require(tol, "tol", Bound(0.0, 1.0, lo_open=True, hi_open=True))
    cfg = plan.config
    A = path_coefficients(plan.path, robot, plan.s, cfg.viscous, cfg.coulomb)
    A1, A2, A3, A4 = A
    tm = np.asarray(robot.tau_max, float)
    a, b = np.asarray(plan.a, float), np.maximum(np.asarray(plan.b, float), 0.0)
    rb = np.sqrt(b)

    def torque(k: slice, a_k: np.ndarray) -> np.ndarray:
        return np.abs(A1[k] * a_k[:, None] + A2[k] * b[k, None] + A3[k] * rb[k, None] + A4[k]) / tm

    if reading == "points":
        at = torque(slice(None), a) >= 1.0 - tol
        sat = at[:-1] | at[1:]
    else:
        sat = (torque(slice(0, -1), a[:-1]) >= 1.0 - tol) | (torque(slice(1, None), a[:-1]) >= 1.0 - tol)
    on = b >= (1.0 - tol) * mvc(A, tm)
    return Activity(sat, on[:-1] | on[1:], tol, reading)
