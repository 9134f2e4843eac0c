"""One run of a campaign, inside a worker process: plan, reference and synthesis cached per process."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from testbed.campaign.spec import RunSpec
from testbed.errors import TestbedError
from testbed.model.plant import PlantConfig


def outputs(n: int) -> list[str]:
    """The output columns of a run on an ``n``-joint robot."""
    return ([f"rms_theta_{i}" for i in range(1, n + 1)] + ["rms_x", "rms_y", "rms_z"]
            + [f"u_peak_ratio_{i}" for i in range(1, n + 1)] + ["acc_overshoot", "saturated_ticks", "wall_s"])


def units(n: int) -> dict[str, str]:
    """The outputs' units (rms_theta: motor side; rms_x/y/z: TCP, metres, as stored)."""
    return {**{f"rms_theta_{i}": "rad" for i in range(1, n + 1)}, "rms_x": "m", "rms_y": "m", "rms_z": "m",
            **{f"u_peak_ratio_{i}": "1" for i in range(1, n + 1)}, "acc_overshoot": "m/s^2",
            "saturated_ticks": "ticks", "wall_s": "s"}


def joints_of(rows: Sequence[dict[str, Any]]) -> int:
    """The joint count of a campaign's rows (their ``rms_theta_i`` columns)."""
    return sum(1 for k in (rows[0] if rows else {}) if k.startswith("rms_theta_"))

_CACHE: dict[tuple, Any] = {}


def _setup(spec: RunSpec) -> Any:
    """The run's plan and reference (:func:`testbed.defaults.setup` of its model, reference and study fields),
    made once per worker process."""
    from testbed.defaults import setup

    key = ("setup", spec.model, spec.reference, spec.study)
    if key not in _CACHE:
        study = spec.study_of()
        _CACHE[key] = setup(spec.model, study["variant"], study["lam"], study["N"], reference=spec.reference,
                            path=study["path"], duration=study["duration"], plan_file=study["plan"])
    return _CACHE[key]


def _controller(spec: RunSpec) -> Any:
    import controllers

    key = ("ctl", spec.model, spec.reference, spec.study, spec.controller, spec.options)
    if key not in _CACHE:
        st = _setup(spec)
        _CACHE[key] = controllers.make(spec.controller, st.robot, st.reference, **dict(spec.options))
    return _CACHE[key]  # sim.run resets it


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Outputs of one run (``error`` set and outputs NaN when it failed)."""
    from testbed import metrics, sim
    from testbed.model.plant import Plant

    t0 = time.perf_counter()
    out: dict[str, Any] = {"error": None}
    try:
        st = _setup(spec)
        out = {**{k: float("nan") for k in outputs(st.robot.n)}, "error": None}
        ctl = _controller(spec)
        plant = Plant(st.robot, PlantConfig(seed=spec.seed, **{**st.robot.defaults.plant, **dict(spec.plant)}))
        run = sim.run(plant, ctl, st.reference)
        r = metrics.rms(run)
        out.update({f"rms_theta_{i + 1}": float(v) for i, v in enumerate(r["rms_theta"])})
        out.update({f"rms_{a}": float(v) for a, v in zip("xyz", r["rms_xyz"])})
        out.update({f"u_peak_ratio_{i + 1}": float(v) for i, v in enumerate(metrics.u_peak_ratio(run))})
        out["acc_overshoot"] = float(metrics.accelerometer_metrics(st.robot, run)["acc_overshoot"])
        out["saturated_ticks"] = float(np.any(run.sat[: run.H], axis=1).sum())
    except TestbedError as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
    out["wall_s"] = time.perf_counter() - t0
    return out


def run_batch(specs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """Outputs of several runs in one worker (one task)."""
    return [run_one(s) for s in specs]
