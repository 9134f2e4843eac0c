"""What the convex planner does where a servo-rate repair or a restoration leaves no motion, and what it says.

"Infeasible" is said only of the problem as posed (:func:`diagnose_infeasible` names the limit, the joint and the
grid interval); a repair or restoration that empties the set is a signal (:class:`RepairEmptied`,
:class:`RestorationEmptied`) on which :meth:`planners.convex.ConvexTopp._plan_socp` plans again another way:

- the first way (``careful=False``, every plan's): a restoration and a repair share a solve, and a sample over
  its limit tightens the points around it as :func:`planners.servo.tighten` does;
- the careful repair (``careful=True``, after the first way emptied the set): samples beside a slack point
  (:func:`away_from`) wait for its restoration, each repair tightens from the limits before it
  (:func:`planners.servo.tighten`'s ``compound=False``), and a repair that still empties the set is halved (in
  the log of the limit) up to :data:`MAX_BACKOFFS` times, then undone;
- the restoration about a feasible motion (``anchor``: ``b`` of the reachability passes' plan, exact in viscous
  friction): every inner point starts restored, ``sqrt(b)`` bounded by its tangent there, a convex-concave step
  from a feasible point where the relaxation's own answer, which drops part of the viscous friction, may lie
  outside the set; the passes finding no motion is the infeasibility.

Where the repairs do not converge (:data:`MAX_REPAIRS`: a sample over a limit that the points around it cannot
lower, e.g. where holding the path needs more than the limit and only the motion's own torque keeps the grid
points inside it) or the back-offs run out, the plan keeps its limits on the grid and reports its overrun at the
servo rate (status and a :class:`TestbedWarning`) instead of failing; a plan too long to sample
(:class:`planners.servo.ServoUnchecked`) is returned unchecked, and says so.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import numpy as np

from planners.servo import ServoUnchecked, servo_violations
from testbed.errors import TestbedWarning

if TYPE_CHECKING:
    from planners.constraints import Overrun
    from planners.grid import Grid
    from testbed.model.robot import Robot
    from testbed.path import JointPath

MAX_BACKOFFS = 4  # halvings of a careful repair that emptied the set (planners.convex.ConvexTopp._socp_loop)
MAX_REPAIRS = 8  # servo-rate repairs before an overrun is reported instead (the shipped studies need at most 5)


def diagnose_infeasible(s: np.ndarray, A1: np.ndarray, A4: np.ndarray, tm: np.ndarray, at_rest_a_zero: bool) -> str:
    """Name the joint and s where even the slowest motion breaks a torque limit."""
    ratio = np.abs(A4) / tm  # gravity and Coulomb friction: what creeping along the path needs
    bad = np.argwhere(ratio > 1)
    if bad.size:
        k = int(bad[0][0])
        i = int(np.argmax(ratio[k]))
        over = ratio[:, i] > 1  # the run of grid points around k where joint i cannot hold the path
        lo = k - int(np.argmin(over[k::-1])) + 1 if not over[:k + 1].all() else 0
        hi = k + int(np.argmin(over[k:])) - 1 if not over[k:].all() else len(s) - 1
        worst = lo + int(np.argmax(ratio[lo:hi + 1, i]))
        return (f"joint {i + 1} needs |tau| up to {abs(A4[worst, i]):.1f} Nm at s = {s[worst]:.4f} to hold the path "
                f"against gravity and Coulomb friction, above its torque limit tau_max = {tm[i]:.1f} Nm, on s in "
                f"[{s[lo]:.4f}, {s[hi]:.4f}] (grid points {lo}-{hi} of {len(s)})")
    for k in (0, len(s) - 1):
        lo, hi = -np.inf, np.inf
        for i in range(A1.shape[1]):
            if at_rest_a_zero or abs(A1[k, i]) < 1e-12:
                continue
            r = sorted(((-tm[i] - A4[k, i]) / A1[k, i], (tm[i] - A4[k, i]) / A1[k, i]))
            lo, hi = max(lo, r[0]), min(hi, r[1])
        if lo > hi:
            return f"no pseudo-acceleration leaves rest within the torque limits at s = {s[k]:.4f}"
    return "the torque (and acceleration) limits admit no motion along this path"




class RepairEmptied(Exception):  # noqa: N818 (a signal between ConvexTopp's loops, never seen by a caller)
    """A repaired or restored SOCP admits no motion: :meth:`ConvexTopp._plan_socp` plans again, carefully."""


class RestorationEmptied(Exception):  # noqa: N818 (the same)
    """The careful loop's restorations admit no motion: :meth:`ConvexTopp._plan_socp` restores about a feasible one."""


def numerical_failure(variant: str, status: str, N: int, careful: bool, anchored: bool) -> None:
    """A solve that fails numerically even with iterative refinement: the next way of :meth:`ConvexTopp._plan_socp`
    (the careful repair, then the restoration about the reachability plan), and only after those the error."""
    if not careful:
        raise RepairEmptied
    if not anchored:
        raise RestorationEmptied
    from testbed.errors import PlanningError

    raise PlanningError(f"{variant} plan failed: Clarabel status {status} (N={N}), also about the reachability plan")


def binding(over: list[Overrun], s: np.ndarray) -> str:
    """The limit, joint and grid interval of the worst overrun in ``over``, in words."""
    if not over:
        return "limits"
    kind, seg, joint, ratio = max(over, key=lambda o: float(np.max(o[3])))
    w = int(np.argmax(ratio))
    j = int(joint[w])
    segs = seg[joint == j]
    lo, hi = int(segs.min()), int(segs.max()) + 1
    what = "torque limit" if kind == "torque" else f"{kind} limit"
    return (f"{what} of joint {j + 1} (sampled {100 * (float(ratio[w]) - 1):.2g} % over it, on s in "
            f"[{s[lo]:.4f}, {s[hi]:.4f}], grid points {lo}-{hi})")


def servo_check(path: JointPath, robot: Robot, g: Grid, period: float | None, a: np.ndarray, b: np.ndarray,
                 linear: bool = False) -> tuple[list[Overrun] | None, ServoUnchecked | None]:
    """:func:`planners.servo.servo_violations` (None without a servo period), and the reason a plan was too long to
    check (it all but stops inside), warned about."""
    if period is None:
        return None, None
    try:
        return servo_violations(path, robot, g, period, a, b, linear), None
    except ServoUnchecked as exc:
        warnings.warn(str(exc), TestbedWarning, stacklevel=5)
        return None, exc


def unchecked_note(unchecked: ServoUnchecked | None) -> str:
    """The status's note of a plan too long to check at the servo rate ("" where it was checked)."""
    return "" if unchecked is None else f"; not checked at the servo rate (t_f = {unchecked.t_f:.4g} s)"


def away_from(over: list[Overrun], slack: np.ndarray) -> list[Overrun] | None:
    """The overruns of ``over`` whose segment has no slack point (``sqrt(b) - c > GAP_TOL``) at either end.

    The servo check reads the torque with ``s_dot = sqrt(b)``; next to a slack point the solve's own rows
    used ``c < sqrt(b)``, so the overrun there is the relaxation's gap, which the restoration closes. Tightening
    the limit as well would count it twice. Returns None where none is left.
    """
    out = []
    for kind, seg, joint, ratio in over:
        ok = ~(slack[seg] | slack[seg + 1])
        if ok.any():
            out.append((kind, seg[ok], joint[ok], ratio[ok]))
    return out or None
