"""Measures of a plan: exactness on the grid, feasibility against RNEA, speed at the servo rate."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planners.grid import path_coefficients
from planners.options import EQ_TOL, GAP_TOL, TORQUE_TOL
from testbed.model.dynamics import inverse_dynamics

if TYPE_CHECKING:
    from planners.grid import Grid
    from testbed.model.robot import Robot
    from testbed.reference import Plan


def exactness(g: Grid, a: np.ndarray, b: np.ndarray, c: np.ndarray, restored: np.ndarray | None = None) -> dict:
    """The acceptance measures: relaxation gap, cone residual, eq. (2.21) residual, torque (and its ratio) at the
    points.

    ``restored`` (N,) bool: points whose viscous rows read the tangent of ``sqrt(b)`` (an upper bound,
    :func:`planners.socp.apply_sqrt_terms`), not ``c``: their rows hold for the motion whatever ``c`` is, so they
    have no relaxation gap (the loop restores only points outside them, by the same measure; an SOCP restored
    everywhere about a feasible motion was refused at a gap of 4.3e-6 on such points, with its torque at
    1.0000000 of the limits).

    The relaxation gap is ``max(sqrt(b) - c)``: where ``c`` lies below ``sqrt(b)`` the relaxation is not tight
    (:data:`~planners.options.GAP_TOL`). ``c`` above ``sqrt(b)`` is no gap but the solver's residual on the cone
    ``c^2 <= b``, which it meets to its tolerance in the cone's own units, ``c^2 - b``: read as ``c - sqrt(b)`` it is
    that residual over ``2 sqrt(b)``, large where the plan nearly stops (measured: 4.5e-6 at ``sqrt(b) = 0.01``,
    a cone residual of 9e-8). The motion is ``(a, b)`` alone (its times come from ``b``), so either reading of
    ``c`` leaves it as checked here.
    """
    rb = np.sqrt(b)
    tau = g.A[0] * a[:, None] + g.A[1] * b[:, None] + g.A[2] * rb[:, None] + g.A[3]
    open_ = np.ones(len(b), bool) if restored is None else ~np.asarray(restored, bool)
    gap = float(np.max(rb - c, initial=0.0, where=open_))
    cone = float(max(0.0, np.max(c * c - b)))
    eq = float(np.max(np.abs(np.diff(b) - np.diff(g.s) * (a[1:] + a[:-1]))) / max(1.0, float(b.max())))
    ratio = float(np.max(np.abs(tau) / g.tm))
    return {"gap": gap, "cone": cone, "eq": eq, "ratio": ratio, "tau": tau,
            "ok": gap <= GAP_TOL and cone <= GAP_TOL and eq <= EQ_TOL and ratio <= 1 + TORQUE_TOL}


def speed_ratio(plan: Plan, robot: Robot, Ts: float = 1e-3) -> np.ndarray:
    """Peak ``|dq| / max_speed`` per joint of the plan sampled at ``Ts``, shape (n,)."""
    t = np.arange(0.0, plan.t_f, Ts)
    return np.max(np.abs(plan.motion(t)[1]), axis=0) / np.asarray(robot.drive.max_speed, float)


def feasibility_residual(plan: Plan, robot: Robot) -> float:
    """``max |tau - RNEA(q, dq, ddq)|`` over the moving grid points, Nm.

    RNEA uses the plan's model (its friction switches); the ends, at rest, are left
    out because Coulomb friction at rest is set-valued.
    """
    cfg = plan.config
    inner = slice(1, plan.N - 1)
    dq = plan.dq[inner]
    tau = inverse_dynamics(robot, plan.q[inner], dq, plan.ddq[inner], np.sign(dq), cfg.viscous, cfg.coulomb)
    return float(np.max(np.abs(plan.tau[inner] - tau)))


def full_model_torque(plan: Plan, robot: Robot) -> np.ndarray:
    """Torque the full rigid model (all friction) needs for the plan's motion, (N, n), Nm."""
    A1, A2, A3, A4 = path_coefficients(plan.path, robot, plan.s, True, True)
    return A1 * plan.a[:, None] + A2 * plan.b[:, None] + A3 * np.sqrt(plan.b)[:, None] + A4

