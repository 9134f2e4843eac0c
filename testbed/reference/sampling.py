"""Sampling a link-side motion at the servo period into a motor-side :class:`Reference`."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from testbed.config import POSITIVE, require
from testbed.errors import TrajectoryError
from testbed.model.dynamics import inverse_dynamics
from testbed.reference.ticks import HOLD_S, TS_DEFAULT, Reference
from testbed.reference.timing import servo_samples

if TYPE_CHECKING:
    from testbed.model.robot import Robot


def reference_from_trajectory(
    robot: Robot,
    motion: Callable[[np.ndarray], tuple[np.ndarray, ...]],
    t_f: float,
    Ts: float = TS_DEFAULT,
    hold: float = HOLD_S,
) -> Reference:
    """Sample a link-side motion at ``Ts`` into a motor-side :class:`Reference`.

    Parameters
    ----------
    motion : callable
        ``motion(t) -> (q, dq, ddq, coulomb_sign)``, each (m, n), for times ``t`` (m,)
        in ``[0, t_f]``. ``coulomb_sign`` is the direction used for Coulomb friction
        (``sign(dq)``, or the path direction ``sign(h'(s))`` for a plan, which also
        covers the instants at rest).
    t_f : float
        Duration of the motion, s; the final pose is then held for ``hold`` s.
    """
    require(Ts, "servo period Ts (s)", POSITIVE, error=TrajectoryError)
    require(t_f, "motion duration t_f (s)", POSITIVE, error=TrajectoryError)
    rm = robot.rigid

    def sampled(t: np.ndarray) -> tuple[np.ndarray, ...]:
        q, dq, ddq, sgn = motion(t)
        return q, dq, ddq, inverse_dynamics(robot, q, dq, ddq, sgn)

    t_tick, t_mid = servo_samples(t_f, Ts)
    H = len(t_tick)
    q, dq, ddq, tau = sampled(t_tick)
    tau_mid = sampled(t_mid)[3]
    n_hold = int(round(hold / Ts))
    n = q.shape[1]
    q_end = motion(np.array([t_f]))[0][0]
    tau_end = rm.g(q_end)
    rest = lambda v: np.repeat(v[None], n_hold, 0)  # noqa: E731
    zeros = np.zeros((n_hold, n))
    qa = np.vstack([q, rest(q_end)])
    return Reference(
        Ts=Ts,
        t=Ts * np.arange(H + n_hold),
        theta_d=robot.to_motor(qa),
        dtheta_d=robot.to_motor(np.vstack([dq, zeros])),
        ddtheta_d=robot.to_motor(np.vstack([ddq, zeros])),
        u_d=robot.tau_to_u(np.vstack([tau, rest(tau_end)])),
        u_hold=robot.tau_to_u(np.vstack([tau_mid, rest(tau_end)])),
        q_d=qa,
        H=H,
    )

