"""The main job end to end in fresh processes: ``testbed compare --json`` fresh (``--no-cache``) and
rerun with its cache, and ``--seeds 1-20`` (twenty plants: ``--seeds 20`` is the one seed 20).

Run: python -m benchmarks.compare_speed
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._util import save

ROOT = Path(__file__).resolve().parent.parent
SEEDS = "1-20"  # the robustness campaign's seeds, campaign --seeds grammar


def timed(args: list[str]) -> tuple[float, dict]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "testbed.cli", *args], capture_output=True, text=True, cwd=ROOT,
                       check=True)
    return time.perf_counter() - t0, json.loads(r.stdout)


def main() -> None:
    with tempfile.TemporaryDirectory() as d:
        walls, cached = [], []
        data = {}
        for _ in range(3):  # fresh: --no-cache plans and synthesizes every time
            w, data = timed(["compare", "--json", "--no-cache", "--rrd", str(Path(d) / "c.rrd")])
            walls.append(w)
            print(f"compare, fresh: {w:.1f} s", flush=True)
        timed(["compare", "--json", "--rrd", str(Path(d) / "c.rrd")])  # fills the cache
        for _ in range(3):
            w, hit = timed(["compare", "--json", "--rrd", str(Path(d) / "c.rrd")])
            assert all(v == "reused" for k, v in hit["cache"].items() if k != "folder"), hit["cache"]
            cached.append(w)
            print(f"compare, rerun with the cache: {w:.1f} s", flush=True)
        walls.sort()
        cached.sort()
        # a fresh folder: a rerun into one with rows reuses them (and takes seconds)
        w20, rob = timed(["compare", "--seeds", SEEDS, "--json", "--out", str(Path(d) / "seeds")])
    print(f"compare --seeds {SEEDS}: {w20:.1f} s", flush=True)
    print("wrote", save("compare", {"compare_wall_s_median": walls[1], "compare_walls": walls,
                                    "compare_cached_wall_s_median": cached[1], "compare_cached_walls": cached,
                                    "robustness_seeds": SEEDS, "robustness_20_wall_s": w20, "compare": data,
                                    "robustness": rob}))


if __name__ == "__main__":
    main()
