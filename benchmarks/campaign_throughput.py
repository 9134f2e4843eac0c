"""Campaign throughput (issue 54): 1000 PID runs of the default experiment (seeds 1-1000) with ``--jobs 2``, the
median of 3 fresh campaigns, and where the time goes; a serial loop over 100 of the runs in the same process is the
peer (the same rows: checked).

Measured per campaign: the wall time; the workers' start (a fresh pool: the processes and their imports, timed on
a pool that runs nothing), each worker's first batch beyond its runs (its plan, reference and synthesis, made
once per worker), the parent's Parquet merges (``merge_rows``, summed) and the runs themselves (the rows'
``wall_s``: the closed loop alone).

Run: python -m benchmarks.campaign_throughput [--runs 1000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from benchmarks._util import save
from testbed import campaign
from testbed.procs import pool, warm


def one(runs: int, jobs: int) -> dict[str, float]:
    """One fresh campaign of ``runs`` PID runs: its wall time and its parts (module doc)."""
    merges: list[float] = []
    merge = campaign.merge_rows

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = merge(*args, **kwargs)
        merges.append(time.perf_counter() - t0)
        return out

    campaign.merge_rows = timed
    try:
        specs = campaign.expand(list(range(1, runs + 1)), ["pid"])
        with tempfile.TemporaryDirectory() as d:
            res = campaign.run_campaign(specs, d, jobs=jobs, progress=False)
    finally:
        campaign.merge_rows = merge
    loops = [r["wall_s"] for r in res.rows]
    return {"wall_s": res.wall_s, "merge_s": sum(merges), "merges": len(merges), "loop_s": sum(loops),
            "loop_median_s": statistics.median(loops), "failed": res.failed, "rows": res.rows}


def start_s(jobs: int) -> float:
    """A fresh pool of ``jobs`` workers importing the campaign's worker module: the processes' start, s."""
    t0 = time.perf_counter()
    with pool(jobs) as ex:
        warm(ex, jobs, "testbed.campaign.worker")
    return time.perf_counter() - t0


def first_batch_s() -> float:
    """A worker's first run beyond a warm one: its plan, reference and synthesis (this process, fresh caches)."""
    from testbed.campaign import worker

    specs = campaign.expand([1, 2], ["pid"])
    worker._CACHE.clear()
    t0 = time.perf_counter()
    campaign.run_one(specs[0])
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    campaign.run_one(specs[1])
    return first - (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--serial", type=int, default=100, help="runs of the serial peer")
    args = ap.parse_args()
    specs = campaign.expand(list(range(1, args.serial + 1)), ["pid"])
    campaign.run_one(specs[0])  # this process's plan and synthesis, outside the peer's time
    t0 = time.perf_counter()
    serial = [campaign.run_one(s) for s in specs]
    serial_per_run = (time.perf_counter() - t0) / len(specs)
    print(f"serial loop: {serial_per_run * 1e3:.0f} ms per run ({len(specs)} runs)", flush=True)
    parts = []
    for k in range(args.repeats):
        p = one(args.runs, args.jobs)
        parts.append(p)
        print(f"campaign {k + 1}: {p['wall_s']:.1f} s for {args.runs} runs ({p['merges']} merges, "
              f"{p['merge_s']:.1f} s; loops {p['loop_s']:.1f} s)", flush=True)
    cols = campaign.outputs(campaign.joints_of(serial))
    same = all(a[k] == b[k] for a, b in zip(serial, parts[0]["rows"]) for k in cols if k != "wall_s")
    med = {k: statistics.median(p[k] for p in parts) for k in ("wall_s", "merge_s", "loop_s", "loop_median_s")}
    starts = [start_s(args.jobs) for _ in range(3)]
    firsts = [first_batch_s() for _ in range(3)]
    data = {"runs": args.runs, "jobs": args.jobs, "repeats": args.repeats,
            "campaign_s": [p["wall_s"] for p in parts], "campaign_s_median": med["wall_s"],
            "per_1000_s": 1000 * med["wall_s"] / args.runs, "merge_s_median": med["merge_s"],
            "merges": parts[0]["merges"], "loop_s_median": med["loop_s"], "loop_per_run_s": med["loop_median_s"],
            "worker_start_s": statistics.median(starts), "first_batch_extra_s": statistics.median(firsts),
            "serial_runs": len(specs), "serial_per_run_s": serial_per_run,
            "failed": sum(p["failed"] for p in parts), "identical_results": same}
    print("wrote", save("campaign", data))


if __name__ == "__main__":
    main()
