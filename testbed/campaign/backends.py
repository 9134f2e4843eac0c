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


# Ray's sockets live under its temp folder, <temp>/session_<date>_<time>_<us>_<pid>/sockets/plasma_store, and a
# Unix socket's path holds at most 107 bytes (AF_UNIX's sun_path): the session's part takes up to 64 of them.
UNIX_PATH_MAX = 107
RAY_SESSION_TAIL = 64  # len("/session_2026-12-24_21-15-41_123456_4194304/sockets/plasma_store") + 1, rounded up
RAY_TEMP_PREFIX = "testbed-ray-"  # + mkdtemp's 8 characters


def ray_temp_dir() -> Path:
    """A fresh folder for a local Ray cluster's files, short enough for its Unix sockets: under ``$RAY_TMPDIR``
    or ``$TMPDIR`` where that leaves room, else under ``/tmp`` (a long ``TMPDIR``, as pytest's or a CI's, would
    make Ray fail with "AF_UNIX path length cannot exceed 107 bytes"). The caller removes it."""
    import tempfile

    room = UNIX_PATH_MAX - RAY_SESSION_TAIL - len(RAY_TEMP_PREFIX) - 9
    bases = [os.environ.get("RAY_TMPDIR"), os.environ.get("TMPDIR"), "/tmp"]
    for base in dict.fromkeys(b for b in bases if b):
        if len(os.path.abspath(base)) <= room and os.path.isdir(base) and os.access(base, os.W_OK | os.X_OK):
            return Path(tempfile.mkdtemp(prefix=RAY_TEMP_PREFIX, dir=os.path.abspath(base)))
    raise ConfigError(f"no folder for a local Ray cluster's sockets: TMPDIR {os.environ.get('TMPDIR')!r} is longer "
                      f"than {room} characters (Unix sockets hold {UNIX_PATH_MAX} bytes) and /tmp is not writable; "
                      "set RAY_TMPDIR to a short writable folder")


def _run_ray(ray: Any, specs: Sequence[RunSpec], jobs: int, batch: int, address: str | None,
             sink: Callable[[list[RunSpec], list[dict[str, Any]]], None], progress: Progress, started: bool) -> int:
    """:func:`run_ray` once Ray is imported (``started``: this call starts the cluster or connects to it)."""
    import shutil

    temp = None
    if started:
        kw: dict[str, Any] = {"log_to_driver": False, "include_dashboard": False, "logging_level": "ERROR"}
        # a user's module:Class in the working folder (or on PYTHONPATH) imports on the workers too
        paths = [os.getcwd(), *os.environ.get("PYTHONPATH", "").split(os.pathsep)]
        kw["runtime_env"] = {"env_vars": {"PYTHONPATH": os.pathsep.join(dict.fromkeys(p for p in paths if p))}}
        try:
            if address:
                ray.init(address=address, **kw)
            else:
                temp = ray_temp_dir()  # the local cluster's own folder, removed with it (Ray leaves its files)
                ray.init(num_cpus=jobs, _temp_dir=str(temp), **kw)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            if temp is not None:
                shutil.rmtree(temp, ignore_errors=True)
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
        if temp is not None:
            shutil.rmtree(temp, ignore_errors=True)
    return 0
