"""A campaign's table: ``DIR/runs.parquet``, read through one open file and replaced atomically."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from testbed.artifacts import RUNS_FILE
from testbed.errors import ConfigError, TestbedError


def read_rows(out: Path) -> list[dict[str, Any]]:
    """Rows of ``out/runs.parquet`` (empty list if none)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = Path(out) / RUNS_FILE
    if not p.exists():
        return []
    try:  # one open file: a campaign replacing the file meanwhile cannot mix two versions
        with open(p, "rb") as f:
            # no thread pool: pq.read_table (the dataset reader) starts a pool thread even with use_threads=False,
            # and a pool thread alive at interpreter exit can abort the process ("terminate called without an
            # active exception", apache/arrow#34314, open); ParquetFile.read starts none (measured: /proc/self/task)
            return pq.ParquetFile(pa.BufferReader(f.read())).read(use_threads=False).to_pylist()
    except Exception as exc:  # pyarrow raises many kinds
        raise TestbedError(f"cannot read {p}: {exc}") from None


def write_rows(out: Path, rows: list[dict[str, Any]]) -> None:
    """Replace ``out/runs.parquet`` atomically with ``rows``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from testbed.artifacts import atomic_path

    p = Path(out) / RUNS_FILE
    columns = list(dict.fromkeys(k for r in rows for k in r))  # every row's columns: pyarrow reads the first's only
    with atomic_path(p) as tmp:
        pq.write_table(pa.Table.from_pylist([{k: r.get(k) for k in columns} for r in rows]), tmp)


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold an exclusive lock on the campaign folder ``out`` (``flock`` of the folder itself: no lock file is
    left behind, and a killed holder's lock goes with its process). Campaigns writing into one folder take turns
    at each read-merge-write of ``runs.parquet``, so that none replaces the file with a copy lacking the other's
    rows."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on Linux or macOS: no lock (one writer per folder)
        yield
        return
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def merge_rows(out: Path, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Add ``rows`` to ``out/runs.parquet`` under the folder's lock: the file as it is now on disk (another
    campaign's rows included), then each of ``rows`` whose ``key`` it lacks; returns what was written."""
    with folder_lock(out):
        on_disk = read_rows(out)
        keys = {r["key"] for r in on_disk}
        merged = on_disk + [r for r in rows if r["key"] not in keys]
        write_rows(out, merged)
    return merged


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


