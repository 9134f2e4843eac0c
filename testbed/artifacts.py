"""The one writer of every artifact (recordings, URDF, PNG, Parquet, model files).

A regular file is replaced atomically (a temporary file in the same folder, then a
rename), so a failed write leaves the old file or nothing. A symbolic link is followed:
its target is what gets replaced. An existing non-regular file (a device, a FIFO, a
folder) is refused, never replaced. New files get the user's umask; a replaced file
keeps its mode.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from testbed.errors import ConfigError, TestbedError

RUNS_FILE = "runs.parquet"  # a campaign's table, DIR/runs.parquet (testbed.campaign.store)


def _umask() -> int:
    u = os.umask(0)
    os.umask(u)
    return u


def resolve_target(path: str | Path, what: str = "output") -> Path:
    """The file that writing ``path`` replaces; raises if it is not a regular file or absent."""
    p = Path(path)
    if str(path) == "":
        raise ConfigError(f"{what}: empty path")
    if p.is_symlink():
        p = p.resolve()
    if p.is_dir():
        raise ConfigError(f"cannot write {what} {path}: it is a directory")
    if p.exists() and not stat.S_ISREG(p.stat().st_mode):
        raise ConfigError(f"cannot write {path}: not a regular file (refusing to replace it)")
    return p


def check_writable_dir(d: str | Path, what: str) -> None:
    """Raise unless a file can be created in folder ``d`` (tried, so that it holds for root too)."""
    d = Path(d)
    if not d.is_dir():
        raise ConfigError(f"cannot write {what}: directory {d} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".write-test.", dir=d)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ConfigError(f"cannot write {what}: {exc.strerror}") from None


def check_writable(path: str | Path, what: str = "output", suffixes: tuple[str, ...] = ()) -> Path:
    """Check before the work that ``path`` can be written; returns the file that will be replaced."""
    p = resolve_target(path, what)
    if suffixes and p.suffix.lower() not in suffixes:
        raise ConfigError(f"{what} {path}: expected a file ending in {' or '.join(suffixes)}")
    check_writable_dir(p.parent if str(p.parent) else Path("."), f"{what} {path}")
    return p


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path`` atomically."""
    target = resolve_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    tmp_p = Path(tmp)
    try:
        yield tmp_p
        mode = stat.S_IMODE(target.stat().st_mode) if target.exists() else 0o666 & ~_umask()
        os.chmod(tmp_p, mode)
        os.replace(tmp_p, target)
    except OSError as exc:
        tmp_p.unlink(missing_ok=True)
        raise TestbedError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        tmp_p.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see the module doc); returns the written file."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return resolve_target(path)


def write_npz(path: str | Path, **arrays: object) -> Path:
    """Write ``arrays`` to a ``.npz`` file atomically (no pickle: plain numeric arrays); returns the file."""
    import numpy as np

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})
    return resolve_target(path)
