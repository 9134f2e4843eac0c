"""The printed gains as the model predicts them: the real syntheses (``atv-thesis``, ``pwa-thesis``) on
the full rigid model, along each start of the family (:data:`testbed.identify.home.FAMILY`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from testbed.experiment import synthesize_on
from testbed.identify.home import ETAS, HORIZON, TARGETS, Start, Targets, rel_fro, start_motion
from testbed.model.robot import Robot
from testbed.reference import reference_from_trajectory

REPORT_HORIZON = HORIZON + 100  # ticks of the references the syntheses run on (K(0) converged, test)


def start_reference(robot: Robot, plan: Any, start: Start, ticks: int = REPORT_HORIZON) -> Any:
    """The first ``ticks`` ticks of a start of ``plan`` as a Reference (then a short hold)."""
    motion, _ = start_motion(plan, start)
    Ts = robot.defaults.servo_period
    return reference_from_trajectory(robot, motion, ticks * Ts, Ts, hold=10 * Ts)


def real_gains(robot: Robot, plan: Any, start: Start) -> dict[str, np.ndarray]:
    """Every target's prediction by the real synthesis on ``robot`` along ``start``, ``{name: (n, n)}``."""
    ref = start_reference(robot, plan, start)
    out: dict[str, np.ndarray] = {}
    for eta in ETAS:
        atv = synthesize_on("atv-thesis", robot, ref, eta=eta)
        out[f"atv_k1_eta{eta:g}"], out[f"atv_k2_eta{eta:g}"] = atv.K_pos[0], atv.K_vel[0]
    pwa = synthesize_on("pwa-thesis", robot, ref)
    out["pwa_kpos_1"], out["pwa_kvel_1"] = pwa.K_pos[0], pwa.K_vel[0]
    return out


def sign_mismatches(K: np.ndarray, K_ref: np.ndarray, frac: float = 0.05) -> list[list[int]]:
    """1-based entries whose printed magnitude is at least ``frac`` of its row's diagonal and whose sign differs."""
    out = []
    for i in range(K_ref.shape[0]):
        for j in range(K_ref.shape[1]):
            if abs(K_ref[i, j]) >= frac * abs(K_ref[i, i]) and np.sign(K[i, j]) != np.sign(K_ref[i, j]):
                out.append([i + 1, j + 1])
    return out


def gain_table(robot: Robot, plan: Any, starts: tuple[Start, ...], tg: Targets) -> dict[str, dict[str, Any]]:
    """Per target: the error at every start (relative Frobenius), its band over the family, the best start,
    and the sign mismatches at the nominal start."""
    preds = [real_gains(robot, plan, s) for s in starts]
    out = {}
    for t in TARGETS:
        T = tg.printed[t]
        errs = [rel_fro(p[t], T) for p in preds]
        k = int(np.argmin(errs))
        out[t] = {"error": errs[0], "band": [min(errs), max(errs)], "errors": errs, "best_start": starts[k].label,
                  "sign_mismatches": sign_mismatches(preds[0][t], T), "prediction": preds[0][t]}
    return out
