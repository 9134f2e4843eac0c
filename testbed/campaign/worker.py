"""One run of a campaign, inside a worker process: its experiment made real (plan, reference) and its
controller synthesized once per process, then run through the experiment's runner."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from testbed.campaign.spec import RunSpec
from testbed.errors import TestbedError
from testbed.experiment import outputs, realize, row_of, simulate_on, synthesize, units

__all__ = ["joints_of", "outputs", "run_batch", "run_one", "units"]


def joints_of(rows: Sequence[dict[str, Any]]) -> int:
    """The joint count of a campaign's rows (their ``rms_theta_i`` columns)."""
    return sum(1 for k in (rows[0] if rows else {}) if k.startswith("rms_theta_"))


_CACHE: dict[tuple, Any] = {}


def _setup(spec: RunSpec) -> Any:
    """The run's plan and reference (:func:`testbed.experiment.realize` of its experiment), made once per worker
    process."""
    key = ("setup", spec.model, spec.reference, spec.study)
    if key not in _CACHE:
        _CACHE[key] = realize(spec.experiment())
    return _CACHE[key]


def _controller(spec: RunSpec) -> Any:
    key = ("ctl", spec.model, spec.reference, spec.study, spec.controller, spec.options)
    if key not in _CACHE:
        _CACHE[key] = synthesize(_setup(spec), spec.controller, dict(spec.options))
    return _CACHE[key]  # the runner resets it


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Outputs of one run (``error`` set and outputs NaN when it failed)."""
    from testbed.defaults import default_plant

    t0 = time.perf_counter()
    out: dict[str, Any] = {"error": None}
    try:
        st = _setup(spec)
        out = {**{k: float("nan") for k in outputs(st.robot.n)}, "error": None}
        run = simulate_on(default_plant(st.robot, spec.seed, **dict(spec.plant)), _controller(spec), st.reference)
        out.update(row_of(st.robot, run))
    except TestbedError as exc:
        out["error"] = f"{type(exc).__name__}: {exc}"
    out["wall_s"] = time.perf_counter() - t0
    return out


def run_batch(specs: Sequence[RunSpec]) -> list[dict[str, Any]]:
    """Outputs of several runs in one worker (one task)."""
    return [run_one(s) for s in specs]
