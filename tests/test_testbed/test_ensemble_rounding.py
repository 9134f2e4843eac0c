"""Issue 41: the ensemble's verdict holds on any machine. The same small ensemble under two BLAS settings (the
testbed's one thread, and OpenBLAS at two threads on its generic SSE3 kernels, as another CPU would pick others)
gives the same verdict lines and members' ratios that agree to a stated tolerance."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import HANG_GUARD_S, ROOT
from testbed import BLAS_THREADS

SETTINGS = {"one thread": dict.fromkeys(BLAS_THREADS, "1"),
            "two threads, generic kernels": {**dict.fromkeys(BLAS_THREADS, "2"), "OPENBLAS_CORETYPE": "Prescott"}}
RATIO_TOL = 1e-3  # relative: a member's RMS ratio to PID between the settings


@pytest.mark.slow
def test_a_small_ensemble_gives_the_same_verdict_under_two_blas_settings(tmp_path):
    out = {}
    for label, env in SETTINGS.items():
        r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--ensemble", "6", "--controllers",
                            "pid,atv,pwa", "--out", str(tmp_path / label.replace(" ", "_").replace(",", "")),
                            "--json"], cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True,
                           timeout=HANG_GUARD_S)
        assert r.returncode == 0, r.stderr[-1500:]
        out[label] = json.loads(r.stdout)["ensemble"]
    a, b = out.values()
    for name in ("atv", "pwa"):
        assert a["verdict"][name]["axes"] == b["verdict"][name]["axes"], name
        for key in ("median", "lo", "hi"):
            x, y = np.asarray(a["ratio_to_pid"][name][key]), np.asarray(b["ratio_to_pid"][name][key])
            assert np.allclose(x, y, rtol=RATIO_TOL, atol=0), (name, key, np.max(np.abs(x / y - 1)))
