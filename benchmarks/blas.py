"""BLAS threads: ATV's and PWA's synthesis with one OpenBLAS thread per process against OpenBLAS's own threads.

The testbed sets one BLAS thread per process (``testbed/__init__.py``). This measures what that buys: each
synthesis on the default reference, in fresh processes, alone and two at once (as a 2-job campaign or the
test suite's two workers run them), with ``OPENBLAS_NUM_THREADS`` = 1 and = the machine's core count.
Medians over :data:`REPEATS` rounds; the setup (plan, reference) is outside the timing.

Run: python -m benchmarks.blas
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys

from benchmarks._util import save

REPEATS = 3
CONTROLLERS = ("atv", "pwa")
PROBE = f"""
import json, time
CONTROLLERS = {CONTROLLERS!r}
import controllers
from testbed.defaults import setup
st = setup(None)
out = {{}}
for name in CONTROLLERS:
    t0 = time.perf_counter()
    controllers.make(name, st.robot, st.reference)
    out[name] = time.perf_counter() - t0
print(json.dumps(out))
"""


def round_(threads: int, at_once: int) -> list[dict[str, float]]:
    """One round: ``at_once`` processes started together, each timing every synthesis; their timings."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
    procs = [subprocess.Popen([sys.executable, "-c", PROBE], env=env, stdout=subprocess.PIPE, text=True)
             for _ in range(at_once)]
    outs = [p.communicate()[0] for p in procs]
    if any(p.returncode for p in procs):
        raise SystemExit(f"a probe failed: {[p.returncode for p in procs]}")
    return [json.loads(o.strip().splitlines()[-1]) for o in outs]


def main() -> None:
    cores = os.cpu_count() or 1
    data: dict[str, dict[str, dict[str, float]]] = {}
    for at_once in (1, 2):
        for threads in sorted({1, cores}):
            rows = [r for _ in range(REPEATS) for r in round_(threads, at_once)]
            key = f"{at_once}_at_once"
            data.setdefault(key, {})[f"threads_{threads}"] = {n: statistics.median(r[n] for r in rows)
                                                               for n in CONTROLLERS}
            print(f"{at_once} at once, {threads} BLAS thread(s): "
                  + ", ".join(f"{n} {data[key][f'threads_{threads}'][n]:.2f} s" for n in CONTROLLERS), flush=True)
    print(save("blas", {"repeats": REPEATS, "cores": cores, **data}))


if __name__ == "__main__":
    main()
