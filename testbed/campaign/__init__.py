"""Campaigns: grids of independent closed-loop runs, on a local process pool or on Ray.

A campaign is the product of seeds x plant fields (any :class:`PlantConfig` field) x
controllers x controller options x reference kind (:mod:`testbed.campaign.spec`). Each run is one
row of ``DIR/runs.parquet`` (:mod:`testbed.campaign.store`): its inputs (with a model-file hash and
the package version, which together with the inputs form the row's ``key``), its outputs
(:func:`testbed.campaign.worker.outputs` of the robot's joint count, units in
:func:`~testbed.campaign.worker.units`: RMS in rad and m), and an ``error`` column for a run that failed.
Rows already present with the same key are reused, new rows are appended in batches (the file is replaced
atomically after each batch, under a lock of the folder that campaigns writing into it share:
:func:`~testbed.campaign.store.merge_rows`), so a killed campaign loses at most the batch in flight and two
campaigns into one folder both keep every row.

Plan, reference and controller synthesis happen once per worker process (a per-process cache
keyed by model, reference kind, controller and options), not once per run. The local backend is
the default; ``backend="ray"`` runs the same batches as Ray tasks, with bit-identical results.
Summaries (:mod:`testbed.campaign.summary`) group the rows by every input that varies.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from testbed.campaign.backends import BACKENDS, MAX_RETRIES, Progress, check_address, run_local, run_ray
from testbed.campaign.spec import (
    GRID_FIELDS,
    REFERENCES,
    STUDY_FIELDS,
    RunSpec,
    check_study,
    expand,
    parse_grid,
    parse_options,
    parse_plant,
    parse_seeds,
)
from testbed.campaign.store import RUNS_FILE, check_out, merge_rows, read_rows, write_rows
from testbed.campaign.summary import axes, axes_of, summarize, summary_table
from testbed.campaign.worker import joints_of, outputs, run_batch, run_one, units
from testbed.errors import ConfigError
from testbed.time_budget import RUN_ESTIMATE_S, TIME_BUDGET_S, check_budget, estimate_s

__all__ = ["BACKENDS", "CampaignResult", "GRID_FIELDS", "MAX_RETRIES", "REFERENCES", "RUNS_FILE", "RUN_ESTIMATE_S",
           "RunSpec", "STUDY_FIELDS", "TIME_BUDGET_S", "axes", "axes_of", "check_address", "check_budget",
           "check_out", "check_same_model", "check_study", "estimate_s", "expand", "joints_of", "merge_rows",
           "outputs", "package_version", "parse_grid", "parse_options", "parse_plant", "parse_seeds", "read_rows",
           "run_batch", "run_campaign", "run_one", "summarize", "summary_table", "units", "write_rows"]


def package_version() -> str:
    """Version of the installed ``m16ib-testbed`` distribution."""
    try:
        return version("m16ib-testbed")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "0+unknown"


def check_same_model(out: Path, rows: list[dict[str, Any]], hashes: set[str]) -> None:
    """Raise :class:`ConfigError` if ``out`` holds runs of a model other than ``hashes``."""
    old = sorted({r.get("model_hash") for r in rows} - hashes - {None})
    if old:
        raise ConfigError(f"{out} holds runs of another model (hash {', '.join(old)}; this campaign's: "
                          f"{', '.join(sorted(hashes))}): use another --out, so that summaries never pool models")


@dataclass
class CampaignResult:
    """What a campaign did; ``rows`` are all rows of the campaign's grid (reused and new)."""

    rows: list[dict[str, Any]]
    computed: int
    reused: int
    failed: int
    retried: int
    backend: str
    wall_s: float
    table: str
    extra: dict[str, Any] = field(default_factory=dict)

    def json(self) -> dict[str, Any]:
        """The result as a JSON-ready dict (row count, computed/reused/failed/retried, table, backend, wall s)."""
        return {"rows": len(self.rows), "computed": self.computed, "reused": self.reused, "failed": self.failed,
                "retried": self.retried, "table": self.table, "backend": self.backend, "wall_s": self.wall_s}


def run_campaign(specs: Sequence[RunSpec], out: str | Path, backend: str = "local", jobs: int = 2,
                 address: str | None = None, batch: int = 4, progress: bool = True,
                 executor: ProcessPoolExecutor | None = None) -> CampaignResult:
    """Run every spec not already in ``out/runs.parquet``; returns the rows of all specs.

    ``executor`` (local backend): a caller's process pool reused across campaigns. A folder that
    holds runs of another model file (by hash) is refused: one campaign folder, one model.
    """
    from testbed.model.overlay import model_hash
    from testbed.model.robot import DEFAULT_MODEL

    if backend not in BACKENDS:
        raise ConfigError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if int(jobs) < 1 or int(batch) < 1:
        raise ConfigError(f"jobs and batch must be positive, got {jobs!r}, {batch!r}")
    if not specs:
        raise ConfigError("the campaign grid is empty")
    out = Path(out)
    check_out(out)
    if backend == "ray" and address:
        check_address(address)
    t0 = time.perf_counter()
    pkg = package_version()
    hashes: dict[str | None, str] = {}
    for s in specs:
        if s.model not in hashes:
            hashes[s.model] = model_hash(Path(s.model) if s.model else DEFAULT_MODEL)
    keyed = {s.key(hashes[s.model], pkg): s for s in specs}
    existing = read_rows(out)
    check_same_model(out, existing, set(hashes.values()))
    have = {r["key"]: r for r in existing}
    todo = [s for k, s in keyed.items() if k not in have]
    reused = len(keyed) - len(todo)
    out.mkdir(parents=True, exist_ok=True)

    def sink(batch_specs: list[RunSpec], rows: list[dict[str, Any]]) -> None:
        new = []
        for s, r in zip(batch_specs, rows):
            k = s.key(hashes[s.model], pkg)
            new.append({"key": k, **s.inputs(hashes[s.model], pkg), **r})
            have[k] = new[-1]
        merge_rows(out, new)  # another campaign into the same folder keeps its rows (issue 55)

    bar = Progress(len(todo), f"campaign ({backend}, {jobs} jobs)", progress)
    try:
        if backend == "local":
            retried = run_local(todo, int(jobs), int(batch), sink, bar, executor) if todo else 0
        else:
            retried = run_ray(todo, int(jobs), int(batch), address, sink, bar) if todo else 0
    finally:
        bar.close()
    rows = [have[k] for k in keyed]
    failed = sum(1 for r in rows if r["error"])
    return CampaignResult(rows, len(todo), reused, failed, retried, backend, time.perf_counter() - t0,
                          str(out / RUNS_FILE))
