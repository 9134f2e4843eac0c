"""Campaigns: grids of independent closed-loop runs, on a local process pool or on Ray.

A campaign is the product of seeds x plant fields (any :class:`PlantConfig` field) x
controllers x controller options x reference kind. Each run is one row of
``DIR/runs.parquet``: its inputs (with a model-file hash and the package version, which
together with the inputs form the row's ``key``), its outputs, and an ``error`` column for
a run that failed. Rows already present with the same key are reused, new rows are
appended in batches (the file is replaced atomically after each batch), so a killed
campaign loses at most the batch in flight.

Plan, reference and controller synthesis happen once per worker process (a per-process
cache keyed by model, reference kind, controller and options), not once per run. The
local backend is the default; ``backend="ray"`` runs the same batches as Ray tasks, with
bit-identical results.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, fields
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from testbed.errors import ConfigError, TestbedError
from testbed.model.plant import PlantConfig

RUNS_FILE = "runs.parquet"
REFERENCES = ("rigid", "flexible")
BACKENDS = ("local", "ray")
GRID_FIELDS = tuple(f.name for f in fields(PlantConfig) if f.name != "seed")
N = 6
OUTPUTS = ([f"rms_theta_{i}" for i in range(1, N + 1)] + ["rms_x", "rms_y", "rms_z"]
           + [f"u_peak_ratio_{i}" for i in range(1, N + 1)] + ["acc_overshoot", "saturated_ticks", "wall_s"])
MAX_RETRIES = 2  # re-submissions of a run whose worker process died


def package_version() -> str:
    """Version of the installed ``m16ib-testbed`` distribution."""
    try:
        return version("m16ib-testbed")
    except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
        return "0+unknown"


# ---- the grid ------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: all its inputs."""

    seed: int
    controller: str
    plant: tuple[tuple[str, Any], ...] = ()
    options: tuple[tuple[str, Any], ...] = ()
    reference: str = "rigid"
    model: str | None = None

    def inputs(self, model_hash: str, pkg: str) -> dict[str, Any]:
        """The row's input columns: ``plant`` and ``options`` as JSON (authoritative), and one
        ``plant_<field>`` column per PlantConfig field for filtering (``None``: not set by the grid,
        the default plant's value; tuples as JSON text)."""
        plant = dict(self.plant)
        cols = {f"plant_{k}": (json.dumps(plant[k]) if isinstance(plant.get(k), (list, tuple)) else plant.get(k))
                for k in GRID_FIELDS}
        return {"seed": self.seed, "controller": self.controller, "reference": self.reference,
                "plant": json.dumps(plant, sort_keys=True), "options": json.dumps(dict(self.options), sort_keys=True),
                "model_hash": model_hash, "version": pkg, **cols}

    def key(self, model_hash: str, pkg: str) -> str:
        """Identity of the run: its inputs, the model file's hash and the package version."""
        return json.dumps({"seed": self.seed, "controller": self.controller, "reference": self.reference,
                           "plant": dict(self.plant), "options": dict(self.options), "model_hash": model_hash,
                           "version": pkg}, sort_keys=True)


def parse_seeds(text: str) -> list[int]:
    """``"A-B"`` (inclusive), ``"A"`` or a comma list; raises :class:`ConfigError` otherwise."""
    out: list[int] = []
    bad = ConfigError(f"seeds must be A-B, A or a comma list of non-negative integers, got {text!r}")
    for part in str(text).split(","):
        part = part.strip()
        a, sep, b = part.partition("-")
        if not (a.isdigit() and (not sep or b.isdigit())):
            raise bad
        lo, hi = int(a), int(b) if sep else int(a)
        if lo > hi:
            raise ConfigError(f"seed range {part!r} is empty (start {lo} > end {hi})")
        out.extend(range(lo, hi + 1))
    return sorted(set(out))


def parse_value(text: str) -> Any:
    """A command-line value: JSON (numbers, lists, true/false/null) or else the string itself."""
    try:
        v = json.loads(text)
    except json.JSONDecodeError:
        return text
    return tuple(v) if isinstance(v, list) else v


def parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    """``["mass_rel=0.01,0.05", ...]`` into ``{field: values}``, checked against PlantConfig."""
    grid: dict[str, list[Any]] = {}
    for item in items:
        name, sep, vals = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(f"--grid takes FIELD=V1,V2,..., got {item!r}")
        if name not in GRID_FIELDS:
            raise ConfigError(f"unknown plant field {name!r} in --grid; choose from {', '.join(GRID_FIELDS)}")
        values = [parse_value(v.strip()) for v in vals.split(",") if v.strip()]
        if not values:
            raise ConfigError(f"--grid {name} has no values")
        for v in values:  # PlantConfig validates ranges and kinds
            try:
                PlantConfig(**{name: v})
            except TypeError as exc:
                raise ConfigError(f"bad value {v!r} for plant field {name}: {exc}") from None
        grid[name] = values
    return grid


def parse_options(items: Sequence[str], controllers: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``["pwa.gamma=8", ...]`` into ``{controller: {field: value}}``, checked against the configs."""
    import controllers as ctl_pkg

    out: dict[str, dict[str, Any]] = {}
    for item in items:
        lhs, sep, val = item.partition("=")
        ctl, dot, fld = lhs.strip().partition(".")
        if not sep or not dot or not ctl or not fld:
            raise ConfigError(f"-o takes CTL.FIELD=VALUE, got {item!r}")
        if ctl not in ctl_pkg.REGISTRY:
            raise ConfigError(f"-o {item!r}: unknown controller {ctl!r}; choose from {', '.join(ctl_pkg.REGISTRY)}")
        if ctl not in controllers:
            raise ConfigError(f"-o {item!r}: controller {ctl!r} is not in this run ({', '.join(controllers)})")
        ctl_pkg.check_options(ctl, {fld: parse_value(val.strip())})
        out.setdefault(ctl, {})[fld] = parse_value(val.strip())
    return out


def expand(seeds: Sequence[int], controllers: Sequence[str], grid: dict[str, list[Any]] | None = None,
           options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid",
           model: str | None = None) -> list[RunSpec]:
    """All runs of the grid, in a deterministic order."""
    if reference not in REFERENCES:
        raise ConfigError(f"reference must be one of {REFERENCES}, got {reference!r}")
    if len(set(controllers)) != len(controllers):
        raise ConfigError(f"controller listed twice: {','.join(controllers)}")
    grid = grid or {}
    options = options or {}
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for name, values in grid.items():
        combos = [c + ((name, v),) for c in combos for v in values]
    specs = [RunSpec(int(s), c, combo, tuple(sorted(options.get(c, {}).items())), reference, model)
             for combo in combos for c in controllers for s in seeds]
    if not specs:
        raise ConfigError("the campaign grid is empty")
    return specs


# ---- one run, inside a worker ------------------------------------------------------------
_CACHE: dict[tuple, Any] = {}


def _setup(model: str | None, reference: str) -> Any:
    from testbed.studies.study import setup

    key = ("setup", model, reference)
    if key not in _CACHE:
        _CACHE[key] = setup(model, reference=reference)
    return _CACHE[key]


def _controller(spec: RunSpec) -> Any:
    import controllers

    key = ("ctl", spec.model, spec.reference, spec.controller, spec.options)
    if key not in _CACHE:
        st = _setup(spec.model, spec.reference)
        _CACHE[key] = controllers.make(spec.controller, st.robot, st.reference, **dict(spec.options))
    ctl = _CACHE[key]
    ctl.reset()
    return ctl


def run_one(spec: RunSpec) -> dict[str, Any]:
    """Outputs of one run (``error`` set and outputs NaN when it failed)."""
    from testbed import metrics, sim
    from testbed.model.plant import Plant

    t0 = time.perf_counter()
    out: dict[str, Any] = {k: float("nan") for k in OUTPUTS}
    out["error"] = None
    try:
        st = _setup(spec.model, spec.reference)
        ctl = _controller(spec)
        plant = Plant(st.robot, PlantConfig(seed=spec.seed, **dict(spec.plant)))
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


# ---- backends --------------------------------------------------------------------------
class Progress:
    """A one-line progress bar with an ETA on stderr."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        self.total, self.label, self.enabled = total, label, enabled and total > 0
        self.done = 0
        self.t0 = time.perf_counter()

    def update(self, k: int) -> None:
        self.done += k
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else float("nan")
        bar = "#" * (30 * self.done // self.total)
        print(f"\r  {self.label} [{bar:30s}] {self.done}/{self.total} runs, {el:.0f} s, ETA {eta:.0f} s ",
              end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.enabled:
            print("", file=sys.stderr, flush=True)


def _batches(specs: Sequence[RunSpec], size: int) -> list[list[RunSpec]]:
    return [list(specs[i : i + size]) for i in range(0, len(specs), size)]


def run_local(specs: Sequence[RunSpec], jobs: int, batch: int,
              sink: Callable[[list[RunSpec], list[dict[str, Any]]], None], progress: Progress,
              executor: ProcessPoolExecutor | None = None) -> int:
    """Run on a process pool; a batch whose worker died is re-submitted (up to MAX_RETRIES).

    ``executor``: a pool kept by the caller across campaigns, so that the workers' caches
    (plan, synthesis) survive; a fresh pool replaces it if a worker dies.
    Returns the number of re-submitted runs.
    """
    pending = {i: b for i, b in enumerate(_batches(specs, batch))}
    tries = dict.fromkeys(pending, 0)
    retried = 0
    while pending:
        broken = False
        own = executor is None
        ex = executor if executor is not None else ProcessPoolExecutor(max_workers=max(1, min(jobs, len(pending))))
        try:
            futs = {ex.submit(run_batch, b): i for i, b in pending.items()}
            while futs:
                done, _ = wait(futs, return_when=FIRST_COMPLETED)
                for f in done:
                    i = futs.pop(f)
                    try:
                        rows = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    sink(pending.pop(i), rows)
                    progress.update(len(rows))
                if broken:
                    break
        finally:
            if own or broken:
                ex.shutdown(wait=True, cancel_futures=True)
        if broken:
            executor = None
            for i in pending:
                tries[i] += 1
                if tries[i] > MAX_RETRIES:
                    raise TestbedError(f"a worker process died {tries[i]} times on the same batch; giving up")
            retried += sum(len(b) for b in pending.values())
    return retried


def check_address(address: str, timeout: float = 10.0) -> None:
    """Raise :class:`ConfigError` if a Ray head at ``host:port`` does not answer within ``timeout`` s."""
    if address == "auto":
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit():
        raise ConfigError(f"--address must be HOST:PORT or 'auto', got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise ConfigError(f"no Ray cluster answers at {address}: {exc.strerror or exc}") from None


def run_ray(specs: Sequence[RunSpec], jobs: int, batch: int, address: str | None,
            sink: Callable[[list[RunSpec], list[dict[str, Any]]], None], progress: Progress) -> int:
    """Run the batches as Ray tasks (Ray re-runs a task whose worker died). Returns 0."""
    try:
        import ray
    except ImportError:
        raise ConfigError("the ray backend needs the cluster extra: pip install -e \".[cluster]\"") from None
    started = not ray.is_initialized()
    if started:
        kw: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False, "logging_level": "ERROR"}
        try:
            if address:
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=jobs, **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ConfigError(f"cannot start or reach a Ray cluster ({address or 'local'}): {exc}") from None
    try:
        task = ray.remote(max_retries=MAX_RETRIES)(run_batch)
        bs = _batches(specs, batch)
        refs = {task.remote(b): i for i, b in enumerate(bs)}
        while refs:
            done, _ = ray.wait(list(refs), num_returns=1)
            for r in done:
                i = refs.pop(r)
                rows = ray.get(r)
                sink(bs[i], rows)
                progress.update(len(rows))
    finally:
        if started:
            ray.shutdown()
    return 0


# ---- storage ---------------------------------------------------------------------------
def read_rows(out: Path) -> list[dict[str, Any]]:
    """Rows of ``out/runs.parquet`` (empty list if none)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = Path(out) / RUNS_FILE
    if not p.exists():
        return []
    try:  # one open file: a campaign replacing the file meanwhile cannot mix two versions
        with open(p, "rb") as f:
            # no reader threads: a pyarrow thread pool alive at interpreter exit can abort the process
            return pq.read_table(pa.BufferReader(f.read()), use_threads=False).to_pylist()
    except Exception as exc:  # pyarrow raises many kinds
        raise TestbedError(f"cannot read {p}: {exc}") from None


def write_rows(out: Path, rows: list[dict[str, Any]]) -> None:
    """Replace ``out/runs.parquet`` atomically with ``rows``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from testbed.artifacts import atomic_path

    p = Path(out) / RUNS_FILE
    with atomic_path(p) as tmp:
        pq.write_table(pa.Table.from_pylist(rows), tmp)


def check_out(out: Path) -> None:
    """Raise before any run if ``out`` cannot hold the campaign's file."""
    from testbed.artifacts import check_writable_dir

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} exists and is not a directory")
    base = out
    while not base.exists():  # the folder and its missing parents are created: the first existing one counts
        if base.parent == base:
            break
        base = base.parent
    if not base.is_dir():
        raise ConfigError(f"--out {out}: {base} is not a directory")
    check_writable_dir(base, f"--out {out}")


# ---- the campaign ------------------------------------------------------------------------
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
        return {"rows": len(self.rows), "computed": self.computed, "reused": self.reused, "failed": self.failed,
                "retried": self.retried, "table": self.table, "backend": self.backend, "wall_s": self.wall_s}


def run_campaign(specs: Sequence[RunSpec], out: str | Path, backend: str = "local", jobs: int = 2,
                 address: str | None = None, batch: int = 4, progress: bool = True,
                 executor: ProcessPoolExecutor | None = None) -> CampaignResult:
    """Run every spec not already in ``out/runs.parquet``; returns the rows of all specs.

    ``executor`` (local backend): a caller's process pool reused across campaigns.
    """
    from testbed.model.robot import DEFAULT_MODEL
    from testbed.studies.identify import model_hash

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
    have = {r["key"]: r for r in existing}
    todo = [s for k, s in keyed.items() if k not in have]
    reused = len(keyed) - len(todo)
    out.mkdir(parents=True, exist_ok=True)
    store = list(existing)

    def sink(batch_specs: list[RunSpec], rows: list[dict[str, Any]]) -> None:
        for s, r in zip(batch_specs, rows):
            k = s.key(hashes[s.model], pkg)
            store.append({"key": k, **s.inputs(hashes[s.model], pkg), **r})
            have[k] = store[-1]
        write_rows(out, store)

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


# ---- summaries -------------------------------------------------------------------------
AXES = [f"rms_theta_{i}" for i in range(1, N + 1)] + ["rms_x", "rms_y", "rms_z"]


def summarize(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Mean and std per controller and axis over the successful rows, and win counts per seed.

    Wins compare controllers on the same seed and plant fields: wrist (mean of joints 4-6),
    Cartesian (norm of x, y, z), all joints (mean of 1-6); a seed counts only where every
    controller finished.
    """
    rows = [r for r in rows if not r["error"]]
    names = list(dict.fromkeys(r["controller"] for r in rows))  # the campaign's own order
    stats: dict[str, Any] = {}
    for n in names:
        a = np.array([[r[k] for k in AXES] for r in rows if r["controller"] == n])
        stats[n] = {"runs": len(a), "mean": a.mean(0).tolist(), "std": a.std(0).tolist()}
    groups: dict[tuple, dict[str, dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["seed"], r["plant"], r["reference"]), {})[r["controller"]] = r
    wins = {k: dict.fromkeys(names, 0) for k in ("wrist", "cartesian", "all_joints")}
    for g in groups.values():
        if len(g) != len(names) or len(names) < 2:
            continue
        score = {
            "wrist": {n: np.mean([g[n][f"rms_theta_{i}"] for i in (4, 5, 6)]) for n in names},
            "cartesian": {n: np.linalg.norm([g[n][k] for k in ("rms_x", "rms_y", "rms_z")]) for n in names},
            "all_joints": {n: np.mean([g[n][f"rms_theta_{i}"] for i in range(1, 7)]) for n in names},
        }
        for key, d in score.items():
            wins[key][min(d, key=d.get)] += 1
    return {"controllers": names, "axes": AXES, "stats": stats, "wins": wins,
            "groups": sum(1 for g in groups.values() if len(g) == len(names))}


def summary_table(s: dict[str, Any]) -> str:
    """:func:`summarize` as text: mean +- std (rad, mm) and wins."""
    lines = ["mean +- std over the runs (theta rad, x y z mm); wins counted per seed"]
    for n in s["controllers"]:
        st = s["stats"][n]
        th = " ".join(f"{m:.4f}+-{d:.4f}" for m, d in zip(st["mean"][:6], st["std"][:6]))
        xyz = " ".join(f"{1e3 * m:.3f}+-{1e3 * d:.3f}" for m, d in zip(st["mean"][6:], st["std"][6:]))
        lines.append(f"{n.upper():6s} ({st['runs']} runs) theta {th}  xyz {xyz}")
    for key, d in s["wins"].items():
        lines.append(f"wins on {key:10s}: " + ", ".join(f"{n.upper()} {c}" for n, c in d.items())
                     + f" (of {s['groups']} seeds)")
    return "\n".join(lines)


def jobs_default() -> int:
    """Default number of worker processes: the CPUs, at most 2 (the CI machine)."""
    return max(1, min(2, os.cpu_count() or 1))
