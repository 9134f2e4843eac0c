"""PID plus feedforward, thesis eq. (2.25), motor side."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np

from controllers.base import (
    FEEDFORWARD,
    VELOCITY,
    Controller,
    LinearFeedback,
    SynthesisReport,
    check_choices,
    diag_gain,
    robot_default,
)
from testbed.config import NON_NEGATIVE, check_fields
from testbed.model.robot import Robot
from testbed.reference import Reference


@dataclass(frozen=True)
class PIDConfig:
    """PID gains (diagonal, motor side).

    Attributes
    ----------
    K_P : Nm/rad; None: the robot's (the M-16iB's: the thesis's, eq. 2.25).
    K_V : Nm s/rad; None: the robot's.
    K_I : Nm/(rad s); None: the robot's. The thesis does not give its K_I; the M-16iB's default
        ``K_I = 2 K_P`` puts the integral corner at 2 rad/s, well below the PD corner
        ``K_P / K_V`` (10-23 rad/s), so it removes static friction and gravity
        offsets without changing the transient.
    anti_windup : bool
        Conditional integration: the integrator holds while the command is saturated
        in the direction the error would push it.
    feedforward : {"hold", "sample"}
        ``u_d`` term: the mid-tick torque held over the period (default) or the
        torque at the sample instant (half a tick late under a zero-order hold).
    velocity : {"difference", "exact"}
        How the servo's speed signal is formed; must match the plant's
        ``PlantConfig.velocity``. Selects the reference speed it is compared with.
    """

    K_P: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    K_V: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    K_I: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    anti_windup: bool = True
    feedforward: str = "hold"
    velocity: str = "difference"

    def __post_init__(self) -> None:
        check_fields(self)
        check_choices(self, {"feedforward": FEEDFORWARD, "velocity": VELOCITY})


class PID(Controller):
    """``u = u_d + K_P e + K_V de + K_I int(e)``, ``e = theta_d - theta``."""

    Config = PIDConfig
    name = "pid"
    tick_kernel = "pid"

    def __init__(self, robot: Robot, reference: Reference, config: PIDConfig | None = None) -> None:
        super().__init__(robot, reference, config)
        cfg = self.config
        self.setup_tracking()
        self.K_I = diag_gain("K_I", robot_default(cfg.K_I, robot.defaults.K_I), self.n)
        self.u_max = robot.u_max
        self.Ts = reference.Ts
        self.report = SynthesisReport.from_gains(*self.gains())
        self.reset()

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """Position and speed gain matrices applied, shape (1, n, n) each (constant, diagonal)."""
        return np.diag(self.K_P)[None], np.diag(self.K_V)[None]

    def linear_feedback(self, run: Any) -> LinearFeedback:
        """``diag(K_P)``, ``diag(K_V)``, ``diag(K_I)`` on every tick, the integrator held where the anti-windup
        held it in ``run`` (the command saturated in the direction its error pushes it)."""
        H, n = run.H, self.n
        e = self.ref.theta_d[:H] - run.theta_meas[:H]
        push, u = self.K_I * e, run.u_cmd[:H]
        hold = (((u > self.u_max) & (push > 0)) | ((u < -self.u_max) & (push < 0))) if self.config.anti_windup \
            else np.zeros((H, n), bool)
        tile = np.ones((H, 1, 1))
        return LinearFeedback.of(tile * np.diag(self.K_P), tile * np.diag(self.K_V), tile * np.diag(self.K_I), hold)

    def reset(self) -> None:
        """Clear the integrator and diagnostics."""
        n = len(self.K_P)
        self.integral = np.zeros(n)
        self._integral_log = np.zeros((len(self.ref), n))
        self.diagnostics = {"integral": self._integral_log}
        # the tick's kernel (compiled: loaded by the runs only) and its arguments, gathered once per run (sim.run
        # resets first): no attribute lookups per tick
        from testbed.aot_kernels import kernel

        self._kernel = kernel(self.tick_kernel)
        self._tick = (self.ref.theta_d, self.dtheta_ref, self.u_ff, self.K_P, self.K_V, self.K_I, self.integral,
                      self._integral_log, self.u_max, float(self.Ts), bool(self.config.anti_windup))

    def __call__(self, k: int, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        return self._kernel(k, theta, dtheta, *self._tick)
