"""Benchmark helpers: medians over repeats, machine facts, JSON output."""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"


def median_time(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """Median wall time of ``fn()`` over ``repeats`` calls, and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux; the platform's processor string elsewhere)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> dict[str, Any]:
    """What ran the benchmark: CPU model and count, OS, Python, the BLAS thread setting, and when."""
    return {"cpu_count": os.cpu_count(), "processor": platform.processor() or platform.machine(),
            "cpu": cpu_model(), "system": f"{platform.system()} {platform.release()}",
            "python": platform.python_version(), "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
            "date": time.strftime("%Y-%m-%d", time.gmtime())}


def machine_line(m: dict[str, Any]) -> str:
    """The machine a result came from, in words (older results name fewer facts)."""
    what = m.get("cpu") or m.get("processor", "unknown CPU")
    parts = [f"{what}, {m.get('cpu_count', '?')} cores"]
    if "system" in m:
        parts.append(m["system"])
    parts.append(f"Python {m.get('python', '?')}")
    if "date" in m:
        parts.append(m["date"])
    return "Measured on " + "; ".join(parts) + " (shared and noisy: compare ratios within one table)."


def save(name: str, data: dict) -> Path:
    """Write ``benchmarks/results/<name>.json``, with the machine that ran it."""
    RESULTS.mkdir(exist_ok=True)
    p = RESULTS / f"{name}.json"
    p.write_text(json.dumps({"machine": machine(), **data}, indent=1))
    return p
