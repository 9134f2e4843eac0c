"""The closed loop's own per-tick bookkeeping, compiled (numba): the torque saturation and the tick's
records, the divergence test (the encoder is the plant's, testbed/model/encoder.py).

In numpy each of these is a handful of ufunc calls of about 1 us each on 6-vectors; one compiled call
does the same arithmetic (same order, so the runs are bit for bit those of the numpy loop; a test checks
it against the numpy formulas).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def command(k: int, u_cmd: np.ndarray, u_max: np.ndarray, u_prev: np.ndarray, delay: bool, th_m: np.ndarray,
            dth_m: np.ndarray, th_meas: np.ndarray, dth_meas: np.ndarray, u_cmd_all: np.ndarray,
            u_all: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Saturate the command at ``+-u_max`` (NaN stays NaN, as ``np.clip``'s values), choose the applied
    torque (the previous tick's saturated command under a one-tick ``delay``), record the tick's row ``k``
    of the measured state and both torques. Returns the saturated command, the applied torque (n,), Nm,
    and whether the command is finite."""
    n = u_cmd.shape[0]
    u_sat = np.empty(n)
    finite = True
    for j in range(n):
        v = u_cmd[j]
        if not np.isfinite(v):
            finite = False
        lo = -u_max[j]
        a = lo if v < lo else v
        u_sat[j] = u_max[j] if a > u_max[j] else a
    u_apply = u_prev if delay else u_sat
    for j in range(n):
        th_meas[k, j] = th_m[j]
        dth_meas[k, j] = dth_m[j]
        u_cmd_all[k, j] = u_cmd[j]
        u_all[k, j] = u_apply[j]
    return u_sat, u_apply, finite


@njit(cache=True)
def peak_speed(qvel: np.ndarray, dofs: np.ndarray, scale: np.ndarray, warnings: np.ndarray) -> tuple[float, int]:
    """``max |qvel[dofs] scale|`` (the motor speeds), rad/s, NaN if any is NaN; and the total of MuJoCo's
    warning counters ``warnings`` (a strided view of ``MjData.warning.number``: numpy's sum of it costs
    about 10 us)."""
    out = 0.0
    for j in range(dofs.shape[0]):
        v = abs(qvel[dofs[j]] * scale[j])
        if v != v:
            out = v
            break
        if v > out:
            out = v
    total = 0
    for i in range(warnings.shape[0]):
        total += warnings[i]
    return out, total
