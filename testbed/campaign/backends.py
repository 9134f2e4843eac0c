"""Backends of a campaign: a local process pool (the default) and Ray tasks, with a progress bar."""

from __future__ import annotations

import contextlib
import os
import socket
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from testbed.campaign.spec import RunSpec
from testbed.campaign.worker import run_batch
from testbed.errors import ConfigError, TestbedError
from testbed.procs import Reaper, pool
from testbed.progress import end_line, progress

BACKENDS = ("local", "ray")
MAX_RETRIES = 2  # re-submissions of a run whose worker process died


class Progress:
    """A one-line progress bar with an ETA on stderr."""

    def __init__(self, total: int, label: str, enabled: bool = True) -> None:
        self.total, self.label, self.enabled = total, label, enabled and total > 0
        self.done = 0
        self.t0 = time.perf_counter()
        if self.enabled:  # at once: the first runs wait for each worker's plan and synthesis
            progress(f"  {self.label} [{'':30s}] 0/{total} runs (each worker plans and synthesizes first) ")

    def update(self, k: int) -> None:
        """Count ``k`` more runs done and redraw the progress line (stderr)."""
        self.done += k
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else float("nan")
        bar = "#" * (30 * self.done // self.total)
        progress(f"  {self.label} [{bar:30s}] {self.done}/{self.total} runs, {el:.0f} s, ETA {eta:.0f} s ")

    def close(self) -> None:
        """End the progress line."""
        if self.enabled:
            end_line()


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
        ex = executor if executor is not None else pool(max(1, min(jobs, len(pending))))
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
        except KeyboardInterrupt:  # stop at once: no waiting for the batches in flight
            _terminate(ex)
            raise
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


def _terminate(ex: ProcessPoolExecutor) -> None:
    """Kill a pool's worker processes (on an interrupt)."""
    for p in list(getattr(ex, "_processes", {}).values()):
        p.terminate()
    ex.shutdown(wait=False, cancel_futures=True)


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
    with Reaper() if started and not address else contextlib.nullcontext():  # a kill -9 takes the cluster too
        return _run_ray(ray, specs, jobs, batch, address, sink, progress, started)


def _run_ray(ray: Any, specs: Sequence[RunSpec], jobs: int, batch: int, address: str | None,
             sink: Callable[[list[RunSpec], list[dict[str, Any]]], None], progress: Progress, started: bool) -> int:
    """:func:`run_ray` once Ray is imported (``started``: this call starts the cluster or connects to it)."""
    if started:
        kw: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False, "logging_level": "ERROR"}
        # a user's module:Class in the working folder (or on PYTHONPATH) imports on the workers too
        paths = [os.getcwd(), *os.environ.get("PYTHONPATH", "").split(os.pathsep)]
        kw["runtime_env"] = {"env_vars": {"PYTHONPATH": os.pathsep.join(dict.fromkeys(p for p in paths if p))}}
        try:
            if address:
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=jobs, **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise ConfigError(f"cannot start or reach a Ray cluster ({address or 'local'}): {exc}") from None
    session = _session_dir(ray) if started and not address else None  # a local cluster's own folder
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
        if session is not None:
            remove_session(session)
    return 0


def _session_dir(ray: Any) -> Path | None:
    """The folder of the local Ray cluster this process started (``<temp>/ray/session_<date>_<pid>``), or None
    where this Ray version does not say."""
    try:
        return Path(ray._private.worker._global_node.get_session_dir_path())
    except Exception:  # noqa: BLE001 - a private API: without it the folder stays, as Ray leaves it
        return None


def remove_session(session: Path) -> None:
    """Remove a finished local cluster's session folder, and Ray's ``session_latest`` link where it points there
    (Ray itself leaves both behind, one per command)."""
    import shutil

    shutil.rmtree(session, ignore_errors=True)
    latest = session.parent / "session_latest"
    try:
        if latest.is_symlink() and Path(os.readlink(latest)).name == session.name:
            latest.unlink()
    except OSError:
        pass


