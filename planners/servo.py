"""The plan at the servo rate: its samples, the limits they break, and the repair that tightens them.

A plan keeps its limits at the grid points; its reference, sampled at the servo period as
:meth:`~testbed.reference.Plan.sample` does, may break them between the points. Each constraint
names the samples that break it (:meth:`~planners.constraints.Constraint.servo_overrun`);
:func:`tighten` lowers the limits of the grid points around them, and the plan is solved again.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planners.constraints import Overrun
from planners.samples import ServoSamples
from testbed.errors import PlanningError
from testbed.reference import grid_times, servo_samples, time_law

if TYPE_CHECKING:
    from planners.grid import Grid
    from testbed.model.robot import Robot
    from testbed.path import JointPath

REPAIR_GAIN = 2.0  # a sample over its limit by r - 1 tightens the points around it by 2 (r - 1) ...
REPAIR_MARGIN = 1e-4  # ... plus this fraction, so that a repair is not chased down in tiny steps
REPAIR_REACH = 2  # points tightened on each side of a violating segment (the binding limit moves)
REPAIR_KEEP = 0.1  # least fraction of a limit's room above the rest torque that one repair keeps
MAX_SERVO_TICKS = 2e6  # ticks a servo-rate check samples at most (2000 s at 1 kHz: about 1 GB of samples)


class ServoUnchecked(PlanningError):
    """A plan too long to sample at the servo rate (it all but stops inside: ``b ~ 0``): the planner returns it
    unchecked, and says so."""

    def __init__(self, t_f: float, period: float) -> None:
        super().__init__(f"the plan takes {t_f:.4g} s ({t_f / period:.3g} servo ticks of {period:g} s, over the "
                         f"{MAX_SERVO_TICKS:.0e} the servo-rate check samples): not checked at the servo rate")
        self.t_f = t_f


def sample(path: JointPath, robot: Robot, s: np.ndarray, a: np.ndarray, b: np.ndarray, period: float,
           linear: bool = False) -> ServoSamples:
    """The plan ``(s, a, b)`` (N,) at the ticks and mid-ticks of ``period`` (s): what the checks read.

    ``linear``: the plan's reading between points (constant ``a`` per segment, the reachability
    plans) or the SOCP's (:func:`testbed.reference.grid_times`).
    """
    tg = grid_times(s, a, b, linear)
    if not float(tg[-1]) / float(period) <= MAX_SERVO_TICKS:
        raise ServoUnchecked(float(tg[-1]), float(period))
    t_tick, t_mid = servo_samples(float(tg[-1]), float(period))
    t_all = np.concatenate([t_tick, t_mid])
    s_t, sd, sdd = time_law(s, a, b, t_all, tg, linear)
    dh = path.dh(s_t)
    dq, ddq = dh * sd[:, None], path.ddh(s_t) * (sd**2)[:, None] + dh * sdd[:, None]
    seg = np.clip(np.searchsorted(s, s_t, side="right") - 1, 0, len(s) - 2)
    return ServoSamples(robot, s_t, seg, path.h(s_t), dh, dq, ddq, len(t_tick), sd, sdd)


def servo_violations(path: JointPath, robot: Robot, g: Grid, period: float, a: np.ndarray, b: np.ndarray,
                     linear: bool = False) -> list[Overrun] | None:
    """Samples at ``period`` that break one of the grid's constraints, or None.

    Returns ``(kind, segment, joint, ratio)`` groups, one per broken constraint, in the
    constraints' order: ``kind`` names the limit a repair tightens (``"torque"``: ticks and
    mid-ticks, the plan's friction model; ``"accel"``: ticks, against ``qdd_max`` times the larger
    profile value of the sample's segment); ``ratio`` is the overrun factor.
    """
    smp = sample(path, robot, g.s, a, b, period, linear)
    out = [v for c in g.constraints if (v := c.servo_overrun(g, smp)) is not None]
    return out or None


def tighten(scales: dict[str, np.ndarray], over: list[Overrun], floor: np.ndarray, compound: bool = True) -> np.ndarray:
    """Tighten the limits of the ``2 REPAIR_REACH`` grid points around each violating sample by its overrun.

    ``compound=True`` (the first way, every plan's): the offsets around a sample are applied one after the
    other, each from the limits the one before left, so a point with overruns on several of its segments is
    tightened by up to ``2 REPAIR_REACH`` factors (measured on the default jerk plan: 0.9940 where one factor
    is 0.9968). ``compound=False`` (the careful repair, :meth:`planners.convex.ConvexTopp._socp_loop`): each
    point is tightened once, by the largest overrun around it, from the limits before this repair.

    ``scales``: each kind's limit per point, fraction of the limit, (N, n), changed in place.
    ``floor``, (N, n): the torque a point needs at rest (gravity and Coulomb friction), as a fraction
    of ``tau_max``. Slowing down removes only the part of the torque above it, so one repair keeps
    at least ``REPAIR_KEEP`` of the room above it (a large overrun on a coarse grid would otherwise
    tighten a limit below what holding the path needs, and no motion would be left).
    Returns the grid points whose limits changed (indices, sorted).
    """
    before = np.hstack(list(scales.values()))
    start = scales if compound else {k: v.copy() for k, v in scales.items()}  # the careful way reads the limits before
    for kind, seg, joint, ratio in over:
        target = scales[kind]
        f = 1.0 / (1.0 + REPAIR_GAIN * (ratio - 1.0)) - REPAIR_MARGIN
        for d in range(-REPAIR_REACH + 1, REPAIR_REACH + 1):
            k = np.clip(seg + d, 0, len(target) - 1)
            old = start[kind][k, joint]
            low = floor[k, joint] if kind == "torque" else 0.0
            keep = np.where(old > low, low + REPAIR_KEEP * (old - low), old)
            np.minimum.at(target, (k, joint), np.maximum(old * f, keep))
    return np.nonzero(np.any(np.hstack(list(scales.values())) != before, axis=1))[0]
