"""The sampled velocity loop of one motor, and the lightest rotor a PID's velocity gain is stable on.

At the velocity loop's frequencies (hundreds of Hz at the thesis's gains) the joint's spring decouples the
link from its rotor, so the loop sees the rotor inertia ``J_m`` alone: ``J_m dw/dt = u``, the torque held
over each period ``Ts`` (zero-order hold), the speed measured as the encoder difference over one period,
``u_k = -K_V w_hat_{k-d}`` computed from the measurement ``d`` ticks before it is applied (the computation
delay, :class:`testbed.model.plant.PlantConfig` ``delay``). Its stability depends on ``kappa = K_V Ts / J_m``
alone; :func:`kappa_critical` is the largest stable one, from the loop's eigenvalues: 2 without a delay
(the forward-Euler bound ``|1 - kappa| < 1``) and ``2 (sqrt 2 - 1) = 0.828`` with one tick.

The thesis's PID ran on its robot at the printed ``K_V`` (Sec. 3.3, 4.6), so its rotors lie above the floor
``J_m >= MARGIN K_V Ts / kappa_critical(d)``: :data:`MARGIN` is a gain margin of 1.5 (3.5 dB; at it the
loop's slowest pole other than the position integrator has radius 0.875 per tick with one tick of delay,
settling in about 8 ticks). Stage 1 uses the floor as a bound (:mod:`testbed.identify.stage1`), the ensemble
keeps only draws above it (:mod:`testbed.identify.posterior`), and a plant whose delay puts a rotor under it
is refused, naming the joint (:func:`check_delay`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from testbed.config import Bound
from testbed.errors import ConfigError

MARGIN = 1.5  # gain margin of the velocity loop the thesis's PID ran with (module doc)
MAX_DELAY = 1  # ticks the plant implements (testbed.sim.loop_kernels.command)


def loop_matrix(kappa: float, delay: int) -> np.ndarray:
    """The velocity loop's state matrix in units of ``Ts`` and ``J_m`` (state: angle, speed, the angle one
    tick before, and the torque waiting under a delay), for ``kappa = K_V Ts / J_m``."""
    n = 3 + delay
    e = np.eye(n)
    c = -kappa * (e[0] - e[2])  # u = -K_V (theta_k - theta_{k-1}) / Ts, in these units
    u = c if delay == 0 else e[3]  # the torque applied now: computed now, or one tick ago
    A = np.zeros((n, n))
    A[0] = e[0] + e[1] + 0.5 * u  # theta += w Ts + u Ts^2 / (2 J_m)
    A[1] = e[1] + u  # w += u Ts / J_m
    A[2] = e[0]
    if delay:
        A[3] = c
    return A


@lru_cache(maxsize=4)
def kappa_critical(delay: int) -> float:
    """The largest stable ``K_V Ts / J_m`` with ``delay`` ticks (bisection on the loop's spectral radius,
    the position integrator's eigenvalue 1 set aside)."""
    def unstable(k: float) -> bool:
        ev = np.sort(np.abs(np.linalg.eigvals(loop_matrix(k, delay))))
        return bool(ev[-2] > 1.0 + 1e-12) if np.isclose(ev[-1], 1.0) else bool(ev[-1] > 1.0 + 1e-12)

    lo, hi = 1e-3, 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return lo


def rotor_floor(K_V: np.ndarray, Ts: float, delay: int, margin: float = MARGIN) -> np.ndarray:
    """The lightest rotor per joint (kg m^2) on which velocity gains ``K_V`` (n,) Nm s/rad at period ``Ts`` s
    and ``delay`` ticks keep the gain margin ``margin``: ``margin K_V Ts / kappa_critical(delay)``."""
    return margin * np.asarray(K_V, float) * Ts / kappa_critical(delay)


def check_delay(delay: object, J_m: np.ndarray, K_V: np.ndarray, Ts: float, where: str) -> None:
    """Refuse a delay the plant cannot apply, or one under which ``K_V`` makes a rotor's sampled velocity
    loop unstable (one line naming the joint, its ``K_V Ts / J_m`` and the stable limit)."""
    if not Bound(0.0, MAX_DELAY, integer=True).admits(delay):
        raise ConfigError(f"{where}: delay must be 0 or {MAX_DELAY} tick, got {delay!r}")
    kappa = np.asarray(K_V, float) * Ts / np.asarray(J_m, float)
    limit = kappa_critical(int(delay))
    bad = np.flatnonzero(kappa >= limit)
    if len(bad):
        j = int(bad[0])
        raise ConfigError(f"{where}: a delay of {delay} tick makes joint {j + 1}'s velocity loop unstable at the "
                          f"default gains: K_V Ts / J_m = {kappa[j]:.3f}, stable below {limit:.3f} (rotor inertia "
                          f"{J_m[j]:.3g} kg m^2; it needs more than {K_V[j] * Ts / limit:.3g})")
