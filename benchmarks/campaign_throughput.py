"""Campaign throughput: 200 PID runs (seeds 1-200) on the local pool vs a serial loop, same run.

Run: python -m benchmarks.campaign_throughput [--runs 200]
"""

from __future__ import annotations

import argparse
import tempfile
import time

from benchmarks._util import save
from testbed import campaign


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    specs = campaign.expand(list(range(1, args.runs + 1)), ["pid"])
    t0 = time.perf_counter()
    serial = [campaign.run_one(s) for s in specs]  # this process: plan and synthesis once, like a worker
    serial_s = time.perf_counter() - t0
    print(f"serial loop: {serial_s:.1f} s for {len(specs)} runs", flush=True)
    with tempfile.TemporaryDirectory() as d:
        res = campaign.run_campaign(specs, d, jobs=args.jobs)
    print(f"campaign ({args.jobs} jobs): {res.wall_s:.1f} s, speed-up {serial_s / res.wall_s:.2f}x", flush=True)
    cols = campaign.outputs(campaign.joints_of(serial))
    same = all(a[k] == b[k] for a, b in zip(serial, res.rows) for k in cols if k != "wall_s")
    print("wrote", save("campaign", {"runs": len(specs), "jobs": args.jobs, "serial_s": serial_s,
                                     "campaign_s": res.wall_s, "speedup": serial_s / res.wall_s,
                                     "identical_results": same}))


if __name__ == "__main__":
    main()
