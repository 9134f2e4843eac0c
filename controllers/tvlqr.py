"""Continuous-time time-varying LQR (TV-LQR), the formulation thesis Ch. 6 proposes.

The motor-side model is linearized along the reference, ``A(t), B(t)`` (exact pinocchio
derivatives at the reference torque), and the Riccati differential equation

.. math::
    -\\dot P = A^\\top P + P A - P B R^{-1} B^\\top P + Q, \\qquad P(t_f) = T_s Q_f

is integrated backward with ``scipy.integrate.solve_ivp`` (``A, B`` linear between ticks).
The gains ``K(t) = R^{-1} B^\\top P`` are sampled at the servo rate; the law is
``u = u_d + K_pos e + K_vel de``. There is no discretization model, hence no ``alpha``: as
``T_s`` shrinks the ATV gains approach these (``tests/test_testbed/test_comparison.py``). Weights are ATV's:
the discrete stage cost per tick is the continuous one times ``T_s``, so the same ``Q, R``
give the same gains in the limit and ``P(t_f) = T_s Q_f`` matches ATV's terminal weight.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np

from controllers.atv import LQConfig
from controllers.base import (
    Controller,
    LinearFeedback,
    SynthesisReport,
    coupling_mask,
    diagonal_weights,
    robot_default,
    scheduled_feedback,
    weight,
)
from controllers.linearize import continuous_along
from testbed.config import FRACTION
from testbed.errors import ConfigError
from testbed.model.robot import Robot
from testbed.reference import Reference
from testbed.util import check_psd


@dataclass(frozen=True)
class TVLQRConfig(LQConfig):
    """TV-LQR weights and options: ATV's (:class:`controllers.atv.LQConfig`), ``P(t_f) = Ts Qf``.

    Attributes
    ----------
    rtol : float
        Relative tolerance of the backward integration.
    """

    rtol: Annotated[float, FRACTION] = 1e-6


def riccati_backward(t: np.ndarray, A: np.ndarray, B: np.ndarray, Q: np.ndarray, Rinv: np.ndarray,
                     P_f: np.ndarray, rtol: float) -> np.ndarray:
    """``P(t_k)`` at every tick from the Riccati ODE integrated backward from ``P(t[-1]) = P_f``.

    Parameters
    ----------
    t : (H,) tick times, s; A : (H, nx, nx); B : (H, nx, nu); Q, P_f : (nx, nx); Rinv : (nu, nu)

    Returns
    -------
    P : (H, nx, nx)
    """
    H, nx = A.shape[0], A.shape[1]
    Ts = float(t[1] - t[0])
    T = float(t[-1])
    BRB = np.einsum("kiu,uv,kjv->kij", B, Rinv, B)

    def rhs(tau: float, p: np.ndarray) -> np.ndarray:  # tau = T - t, forward in tau
        s = (T - tau) / Ts
        k = min(max(int(np.floor(s)), 0), H - 2)
        w = s - k
        Ak = (1 - w) * A[k] + w * A[k + 1]
        Sk = (1 - w) * BRB[k] + w * BRB[k + 1]
        P = p.reshape(nx, nx)
        AP = Ak.T @ P
        return (AP + AP.T - P @ Sk @ P + Q).ravel()

    from scipy.integrate import solve_ivp  # here, not at import: a cached run never synthesizes

    sol = solve_ivp(rhs, (0.0, T - t[0]), P_f.ravel(), t_eval=(T - t)[::-1], rtol=rtol, atol=1e-9 * max(
        1.0, float(np.abs(P_f).max())), method="RK45")
    if not sol.success:
        raise ConfigError(f"tvlqr: the Riccati integration failed: {sol.message}")
    P = sol.y.T[::-1].reshape(H, nx, nx)
    return 0.5 * (P + np.transpose(P, (0, 2, 1)))


class TVLQR(Controller):
    """Continuous-time TV-LQR tracker; synthesis (linearization, Riccati ODE) in the constructor."""

    Config = TVLQRConfig
    name = "tvlqr"
    tick_kernel = "scheduled"

    def __init__(self, robot: Robot, reference: Reference, config: TVLQRConfig | None = None) -> None:
        super().__init__(robot, reference, config)
        cfg = self.config
        self.setup_tracking()
        n = self.n
        mask = coupling_mask(cfg.coupling, n, self.robot.defaults.arm_joints)
        H = reference.H
        x = reference.x_d[:H]
        _, A, B = continuous_along(robot.rigid, x, reference.u_d[:H], cfg.eta)
        R = weight("R", robot_default(cfg.R, robot.defaults.R_atv), n)
        check_psd("R", np.diag(R), strict=True)
        if cfg.gains == "diagonal":
            q1, q2 = diagonal_weights(A[0], B[0], R, self.K_P, self.K_V)
        else:
            q1, q2 = weight("Q_pos", cfg.Q_pos, n), weight("Q_vel", cfg.Q_vel, n)
        Q = check_psd("Q", np.diag(np.r_[q1, q2]))
        Qf = np.diag(np.r_[cfg.Qf_pos_scale * q1, cfg.Qf_vel_scale * q2])
        P = riccati_backward(reference.t[:H], A, B, Q, np.diag(1.0 / R), reference.Ts * Qf, cfg.rtol)
        K = np.einsum("u,kiu,kij->kuj", 1.0 / R, B, P)  # R^-1 B^T P
        self.H = H
        self._no_offset = np.zeros((H, n))  # the shared time-varying kernel's offset (ATV's alpha)
        self.K_pos, self.K_vel = K[:, :, :n] * mask, K[:, :, n:] * mask
        self.Q, self.R = Q, np.diag(R)
        self.report = SynthesisReport.from_gains(self.K_pos, self.K_vel)
        self.reset()

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """``K_pos(t_k)``, ``K_vel(t_k)`` as applied (coupling mask included), shape (H, n, n): one pair per tick."""
        return self.K_pos, self.K_vel

    def linear_feedback(self, run: Any) -> LinearFeedback:
        """``K_pos(k)``, ``K_vel(k)`` on the ticks that have them, the PD law after (as the tick applies them)."""
        k = np.arange(run.H)
        return scheduled_feedback(self.K_pos, self.K_vel, np.where(k < self.H, k, -1), self.K_P, self.K_V)

    def reset(self) -> None:
        """TV-LQR keeps no state between ticks; fresh diagnostics."""
        self.diagnostics = {}
        # the tick's kernel (compiled: loaded by the runs only) and its arguments, gathered once per run (sim.run
        # resets first): no attribute lookups per tick
        from testbed.aot_kernels import kernel

        self._kernel = kernel(self.tick_kernel)
        self._tick = (self.ref.theta_d, self.dtheta_ref, self.u_ff, self._no_offset, self.K_pos, self.K_vel,
                      int(self.H), self.K_P, self.K_V)

    def __call__(self, k: int, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        return self._kernel(k, theta, dtheta, *self._tick)
