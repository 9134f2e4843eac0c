"""Affine time-varying (ATV) LQ tracking controller, thesis Ch. 4.

The motor-side model is discretized by forward Euler (4.5)-(4.6) and linearized at
every servo tick of the reference (4.12). The reference's infeasibility under the
discrete model, ``(v_k, w_k)``, enters the augmented LTV system (4.16), whose LQ
solution (4.20) gives ``K1(k)``, ``K2(k)`` and the compensation ``alpha_k`` (4.21):

.. math::
    u_k = u_k^* - \\alpha_k + K_1(k)(\\theta_k^* - \\theta_k) + K_2(k)(\\dot\\theta_k^* - \\dot\\theta_k)
    \\quad (4.22)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np

from controllers.base import (
    Controller,
    LinearFeedback,
    SynthesisReport,
    TrackingConfig,
    check_choices,
    coupling_mask,
    diagonal_weights,
    robot_default,
    scheduled_feedback,
    weight,
)
from controllers.linearize import continuous_along, euler_discrete, zoh_discrete
from testbed.config import NON_NEGATIVE
from testbed.errors import ConfigError
from testbed.model.robot import Robot
from testbed.reference import Reference
from testbed.util import check_psd

DISCRETIZATION = ("zoh", "euler")


@dataclass(frozen=True)
class LQConfig(TrackingConfig):
    """The LQ trackers' (ATV, TV-LQR) weights: :class:`controllers.base.TrackingConfig` plus the terminal
    weights (thesis Sec. 4.3).

    Attributes
    ----------
    Qf_pos_scale, Qf_vel_scale : float
        Terminal weights ``Qf_pos = 100 Q_pos``, ``Qf_vel = 6 Q_vel`` (thesis ``Qf1``, ``Qf2``).
    """

    Qf_pos_scale: Annotated[float, NON_NEGATIVE] = 100.0
    Qf_vel_scale: Annotated[float, NON_NEGATIVE] = 6.0


@dataclass(frozen=True)
class ATVConfig(LQConfig):
    """ATV weights and options: :class:`LQConfig` plus the discrete model and ``alpha``.

    Attributes
    ----------
    drop_alpha : tuple of int
        1-based joints whose ``alpha`` is not applied. The thesis's experiments (Table 4.1)
        dropped ``alpha_1`` as too large for the robot (its variant, ``atv-thesis``, does);
        with the exact discretization ``alpha_1`` is small and kept (default ``()``).
    discretization : {"zoh", "euler"}
        ``euler``: the thesis's forward-Euler model (4.5)-(4.6), whose own error shows up in
        ``v_k, w_k``; ``zoh``: the exact discretization of the linearization (matrix
        exponential) with ``v_k, w_k`` from the rigid model integrated over the tick with the
        torque held, so ``alpha`` answers only real infeasibility.
    alpha : {"on", "off"}
        Apply the compensation ``alpha_k`` (joints in ``drop_alpha`` excepted) or not.

    The thesis's literal variant is ``discretization="euler", alpha="on"``
    (:data:`controllers.presets.THESIS_VARIANT`); the default is the one that tracks its own model
    (docs/controllers.md).
    """

    drop_alpha: tuple[int, ...] = ()
    discretization: str = "zoh"
    alpha: str = "on"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_choices(self, {"discretization": DISCRETIZATION, "alpha": ("on", "off")})




def affine_lq(
    Ad: np.ndarray, Bd: np.ndarray, vw: np.ndarray, Q: np.ndarray, R: np.ndarray, Qf: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Backward recursion (4.20) of the augmented problem (4.18).

    Leading batch dimensions ``...`` run independent problems at once (the identification's
    finite differences); a problem alone has none.

    Parameters
    ----------
    Ad : (..., H, nx, nx), Bd : (..., H, nx, nu), vw : (..., H, nx)
        ATV dynamics ``x_{k+1} = Ad_k x_k + Bd_k u_k + vw_k``.
    Q, Qf : (nx, nx)
        Stage and final state weights (PSD).
    R : (nu, nu)
        Torque weight (PD).

    Returns
    -------
    Kbar : (..., H, nu, nx + 1)
        ``[K1 K2 alpha]`` per step; the optimal input is ``-Kbar_k [x_k; 1]``.
    P0 : (..., nx + 1, nx + 1)
        Cost-to-go at k = 0: the optimal cost is ``[x_0; 1]^T P0 [x_0; 1]``.
    """
    *batch, H, nx, nu = Bd.shape
    Qb = np.zeros((nx + 1, nx + 1))
    Qb[:nx, :nx] = Q
    P = np.zeros((*batch, nx + 1, nx + 1))
    P[..., :nx, :nx] = Qf
    Kbar = np.empty((*batch, H, nu, nx + 1))
    Ab = np.broadcast_to(np.eye(nx + 1), (*batch, nx + 1, nx + 1)).copy()
    Bb = np.zeros((*batch, nx + 1, nu))
    T = (lambda X: X.T) if not batch else (lambda X: np.swapaxes(X, -1, -2))  # noqa: E731
    for k in range(H - 1, -1, -1):
        Ab[..., :nx, :nx] = Ad[..., k, :, :]
        Ab[..., :nx, nx] = vw[..., k, :]
        Bb[..., :nx, :] = Bd[..., k, :, :]
        PB = P @ Bb
        K = np.linalg.solve(R + T(Bb) @ PB, T(PB) @ Ab)
        Acl = Ab - Bb @ K
        P = Qb + T(K) @ R @ K + T(Acl) @ P @ Acl
        P = 0.5 * (P + T(P))
        Kbar[..., k, :, :] = K
    return Kbar, P


class ATV(Controller):
    """ATV LQ tracker; synthesis (linearization and Riccati) in the constructor."""

    Config = ATVConfig
    name = "atv"
    tick_kernel = "scheduled"

    def __init__(self, robot: Robot, reference: Reference, config: ATVConfig | None = None) -> None:
        super().__init__(robot, reference, config)
        cfg = self.config
        self.setup_tracking()
        n = self.n
        Q1 = np.diag(weight("Q_pos", cfg.Q_pos, n))
        Q2 = np.diag(weight("Q_vel", cfg.Q_vel, n))
        R = np.diag(weight("R", robot_default(cfg.R, robot.defaults.R_atv), n))
        Q = np.block([[Q1, np.zeros((n, n))], [np.zeros((n, n)), Q2]])
        check_psd("Q", Q)
        check_psd("R", R, strict=True)
        bad = [j for j in cfg.drop_alpha if not 1 <= j <= n]
        if bad:
            raise ConfigError(f"drop_alpha names joints outside 1..{n}: {bad}")
        mask = coupling_mask(cfg.coupling, n, self.robot.defaults.arm_joints)
        Qf = np.block([[cfg.Qf_pos_scale * Q1, np.zeros((n, n))], [np.zeros((n, n)), cfg.Qf_vel_scale * Q2]])
        H = reference.H
        if H < 2:
            raise ConfigError(f"atv: reference trajectory shorter than 2 ticks ({H})")
        # gains for every moving tick 0..H-1, as PWA and TV-LQR have: the last tick's transition ends
        # at the first hold sample (a reference without a hold has gains up to H-2)
        m = min(H, len(reference) - 1)
        x = reference.x_d[: m + 1]
        # linearize at the torque of the state's instant (as PWA does); the held torque u_ff
        # drives the tick's infeasibility (v_k, w_k)
        F, A, B = continuous_along(robot.rigid, x[:m], reference.u_d[:m], cfg.eta)
        if cfg.gains == "diagonal":
            q1, q2 = diagonal_weights(A[0], B[0], np.diag(R), self.K_P, self.K_V)
            Q1, Q2 = np.diag(q1), np.diag(q2)
            Q = np.block([[Q1, np.zeros((n, n))], [np.zeros((n, n)), Q2]])
            Qf = np.block([[cfg.Qf_pos_scale * Q1, np.zeros((n, n))], [np.zeros((n, n)), cfg.Qf_vel_scale * Q2]])
        if cfg.discretization == "euler":
            F_ff = F if self.u_ff is reference.u_d else np.array(
                [robot.rigid.f(x[k], self.u_ff[k], cfg.eta) for k in range(m)])  # the field only, no Jacobians
            Ad, Bd, vw = euler_discrete(F_ff, A, B, x, reference.Ts)
        else:
            Ad, Bd, vw = zoh_discrete(robot.rigid, A, B, x, self.u_ff[:m], cfg.eta, reference.Ts)
        Kbar, _ = affine_lq(Ad, Bd, vw, Q, R, Qf)
        self.Q, self.R = Q, R
        self.H = m  # gains exist for the ticks k = 0 .. H-1
        self.K_pos_full = Kbar[:, :, :n].copy()
        self.K_vel_full = Kbar[:, :, n : 2 * n].copy()
        self.K_pos = self.K_pos_full * mask  # the gains applied
        self.K_vel = self.K_vel_full * mask
        self.alpha = Kbar[:, :, 2 * n].copy()
        self.alpha_applied = self.alpha.copy() if cfg.alpha == "on" else np.zeros_like(self.alpha)
        for j in cfg.drop_alpha:
            self.alpha_applied[:, j - 1] = 0.0
        self.vw = vw
        self.report = SynthesisReport.from_gains(self.K_pos, self.K_vel, alpha=self.alpha, v=vw[:, :n], w=vw[:, n:])
        K = len(reference)
        pad = lambda a: np.concatenate([a, np.full((K - len(a),) + a.shape[1:], np.nan)])  # noqa: E731
        syn = self.report
        self._diag = {
            "sigma_max_K_pos": pad(syn.sigma_max_pos), "sigma_max_K_vel": pad(syn.sigma_max_vel),
            "sigma_min_K_pos": pad(syn.sigma_min_pos), "sigma_min_K_vel": pad(syn.sigma_min_vel),
            "alpha": pad(self.alpha), "v": pad(vw[:, :n]), "w": pad(vw[:, n:]),
        }
        self.reset()

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """``K_pos(k)``, ``K_vel(k)`` (thesis ``K1(k)``, ``K2(k)``) as applied (coupling mask included),
        shape (H, n, n) each."""
        return self.K_pos, self.K_vel

    def linear_feedback(self, run: Any) -> LinearFeedback:
        """``K_pos(k)``, ``K_vel(k)`` on the ticks that have them, the PD law after (as the tick applies them)."""
        k = np.arange(run.H)
        return scheduled_feedback(self.K_pos, self.K_vel, np.where(k < self.H, k, -1), self.K_P, self.K_V)

    def reset(self) -> None:
        """ATV keeps no state between ticks; its diagnostics are the synthesis along the ticks."""
        self.diagnostics = dict(self._diag)
        # the tick's kernel (compiled: loaded by the runs only) and its arguments, gathered once per run (sim.run
        # resets first): no attribute lookups per tick
        from testbed.aot_kernels import kernel

        self._kernel = kernel(self.tick_kernel)
        self._tick = (self.ref.theta_d, self.dtheta_ref, self.u_ff, self.alpha_applied, self.K_pos, self.K_vel,
                      int(self.H), self.K_P, self.K_V)

    def __call__(self, k: int, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        return self._kernel(k, theta, dtheta, *self._tick)
