"""The servo tick: the built-in controllers' compiled ``__call__`` against the same law in plain numpy.

Per-call medians over every tick of the default reference (states: the reference plus a fixed random offset),
5 repeats, in one process. The numpy laws here are the one numpy form of the ticks: the kernels' oracle in
tests/test_controllers/test_kernels.py, which checks that both give the same torques, and this benchmark's
baseline.

Run: python -m benchmarks.tick
"""

from __future__ import annotations

import statistics
import time
import warnings
from collections.abc import Callable

import numpy as np

import controllers
from benchmarks._util import save
from testbed.defaults import setup

REPEATS = 5


def region_of(S: np.ndarray, s: np.ndarray, x: np.ndarray, region: int, window: int) -> int:
    """The PWA scheduler's region for state ``x`` (2n,): the last ellipsoid ``|S_i x + s_i| <= 1`` within
    ``window`` of ``region`` (``S`` (L, 2n, 2n), ``s`` (L, 2n)), -1 where none holds it."""
    lo, hi = max(0, region - window), min(len(S), region + window + 1)
    r = np.einsum("lij,j->li", S[lo:hi], x) + s[lo:hi]
    inside = np.flatnonzero(np.einsum("li,li->l", r, r) <= 1.0)
    return lo + int(inside[-1]) if inside.size else -1


def numpy_law(ctl: controllers.Controller) -> Callable[[int, np.ndarray, np.ndarray], np.ndarray]:
    """The controller's tick in numpy, allocation per operation (the pre-kernel code); PID's and PWA's keep
    their own state (``law.state``: PID's integral, PWA's region), so the law runs beside the controller."""
    ref = ctl.ref
    if ctl.name == "pid":
        integral = np.zeros(ctl.n)

        def pid(k: int, th: np.ndarray, dth: np.ndarray) -> np.ndarray:
            e = ref.theta_d[k] - th
            u = ctl.u_ff[k] + ctl.K_P * e + ctl.K_V * (ctl.dtheta_ref[k] - dth) + ctl.K_I * integral
            step = e * ref.Ts
            if (np.abs(u) > ctl.u_max).any():
                push = ctl.K_I * e
                step[((u > ctl.u_max) & (push > 0)) | ((u < -ctl.u_max) & (push < 0))] = 0.0
            integral[:] += step
            return u

        pid.state = {"integral": integral}  # type: ignore[attr-defined]
        return pid
    if ctl.name == "pwa":
        state = {"region": 0}
        w = int(ctl.config.window)

        def pwa(k: int, th: np.ndarray, dth: np.ndarray) -> np.ndarray:
            e, de = ref.theta_d[k] - th, ctl.dtheta_ref[k] - dth
            if k < ref.H:
                i = region_of(ctl.S, ctl.s, np.concatenate([th, dth]), state["region"], w)
                if i >= 0:
                    state["region"] = i
                    return ctl.u_ff[k] + ctl.K_pos[i] @ e + ctl.K_vel[i] @ de
            return ctl.u_ff[k] + ctl.K_P * e + ctl.K_V * de

        pwa.state = state  # type: ignore[attr-defined]
        return pwa
    offset = getattr(ctl, "alpha_applied", np.zeros(ctl.K_pos.shape[:2]))

    def scheduled(k: int, th: np.ndarray, dth: np.ndarray) -> np.ndarray:
        e, de = ref.theta_d[k] - th, ctl.dtheta_ref[k] - dth
        if k < ctl.H:
            return ctl.u_ff[k] - offset[k] + ctl.K_pos[k] @ e + ctl.K_vel[k] @ de
        return ctl.u_ff[k] + ctl.K_P * e + ctl.K_V * de

    return scheduled


def per_call_us(fn: Callable[[int, np.ndarray, np.ndarray], np.ndarray], theta: np.ndarray,
                dtheta: np.ndarray) -> float:
    """Median over ``REPEATS`` of the mean time of one call over every tick, us."""
    fn(0, theta[0], dtheta[0])  # compile or load the kernel outside the timing
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for k in range(len(theta)):
            fn(k, theta[k], dtheta[k])
        times.append((time.perf_counter() - t0) / len(theta))
    return 1e6 * statistics.median(times)


def main() -> None:
    warnings.simplefilter("ignore")
    st = setup()
    ref, robot = st.reference, st.robot
    rng = np.random.default_rng(0)
    theta = ref.theta_d + 1e-4 * rng.standard_normal(ref.theta_d.shape)
    dtheta = ref.dtheta_d + 1e-3 * rng.standard_normal(ref.theta_d.shape)
    out: dict = {"ticks": len(ref), "repeats": REPEATS}
    for name in ("pid", "atv", "pwa", "tvlqr"):
        ctl = controllers.make(name, robot, ref)
        ctl.reset()
        compiled = per_call_us(ctl, theta, dtheta)
        ctl.reset()
        plain = per_call_us(numpy_law(ctl), theta, dtheta)
        out[name] = {"compiled_us": compiled, "numpy_us": plain, "speedup": plain / compiled}
        print(f"{name}: compiled {compiled:.2f} us, numpy {plain:.2f} us per call ({plain / compiled:.1f}x)",
              flush=True)
    print(f"wrote {save('tick', out)}")


if __name__ == "__main__":
    main()
