"""m16ib-testbed: time-optimal planning and tracking control of a FANUC M-16iB/20.

The packages follow the data flow, one layer each: ``model`` -> ``path`` -> ``reference`` (the
Plan and Reference types) -> plan (the top-level ``planners``) -> control (the top-level
``controllers``) -> ``sim`` (the run) -> ``metrics`` (metrics and recordings) -> ``defaults`` (the
default set-up) -> ``experiment`` (the experiment as one value, its set-up, the one runner) -> ``campaign`` ->
``identify`` -> ``studies`` -> ``cli`` -> ``docs`` (the docs build, rendering committed results).
``errors``, ``config``, ``util``, ``artifacts``, ``plugins``,
``progress``, ``procs``, ``cache``, ``time_budget`` and ``study_defaults`` serve every layer.

The names below load on first use, so that ``import testbed`` (and the command line's start) stays
light.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

# One BLAS thread per process, set here, before numpy loads (a value the user set wins). Every matrix of the
# testbed is small (at most 18 x 18, ATV's zero-order hold) and its parallel work runs in processes, so
# OpenBLAS's own threads only oversubscribe the cores: two ATV syntheses at once on 2 cores took about
# seven times as long with them (``python -m benchmarks.blas``). Entry points that import numpy first
# import testbed before it.
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
for _name, _value in BLAS_THREADS.items():
    os.environ.setdefault(_name, _value)

from testbed.errors import TestbedError  # noqa: E402

_LAZY = {
    "JointPath": "testbed.path:JointPath",
    "Plan": "testbed.reference:Plan",
    "Plant": "testbed.model.plant:Plant",
    "PlantConfig": "testbed.model.plant:PlantConfig",
    "Reference": "testbed.reference:Reference",
    "Robot": "testbed.model.robot:Robot",
    "metrics": "testbed.metrics",
    "path": "testbed.path",
    "record": "testbed.metrics.record",
    "sim": "testbed.sim",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        mod, _, attr = _LAZY[name].partition(":")
        value = importlib.import_module(mod)
        return getattr(value, attr) if attr else value
    raise AttributeError(f"module 'testbed' has no attribute {name!r}")


__all__ = ["JointPath", "Plan", "Plant", "PlantConfig", "Reference", "Robot", "TestbedError", "metrics", "path",
           "record", "sim"]
