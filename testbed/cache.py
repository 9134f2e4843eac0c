"""A content-addressed cache of a study's plan and syntheses (``testbed compare --cache DIR``).

An entry's key is the SHA-256 of everything its value is made from: the testbed's own source code and the
versions of the numerical libraries (:func:`code_digest`), the compiled robot model and its defaults
(:func:`robot_digest`), the path's spline, the planner's inputs, and for a synthesis the controller's name
and options. Changing any of them changes the key, so a stale entry is never found, only left behind.
A user's controller (``module:Class``) or planner is never cached: its code is not in the key.

An entry is ``<kind>-<key>.pkl``: the SHA-256 of its payload in hex, a newline, then the payload (a
pickle). A payload whose hash does not match (a truncated or edited file) is reported, deleted and
recomputed, never used. Entries are written atomically when the study has finished (a failed study writes
none), so parallel studies may share a folder. The
pickles are the testbed's own objects written by this process's user: do not point ``--cache`` at a
folder others can write.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
import types
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from testbed.progress import log

PACKAGES = ("testbed", "planners", "controllers")  # the code a plan or a synthesis is made by
LIBRARIES = ("numpy", "scipy", "mujoco", "pinocchio", "clarabel", "cvxpy", "numba")
CONTROLLER_LINKS = ("robot", "ref", "_kernel", "_tick")  # re-attached on load (reset() rebuilds the tick's)
ROOT = Path(__file__).resolve().parent.parent
CACHE_ENV = "XDG_CACHE_HOME"  # the XDG base-directory variable; unset: ~/.cache


def user_cache_dir() -> Path:
    """The testbed's user cache folder, ``$XDG_CACHE_HOME/testbed`` (``~/.cache/testbed`` where unset): where
    ``testbed compare`` keeps its recording, its cache and its campaigns unless ``--rrd`` / ``--cache`` /
    ``--out`` name a place, so that a run leaves the working folder (the repository, in the Quickstart) clean."""
    import os

    from testbed.errors import ConfigError

    base = os.environ.get(CACHE_ENV) or str(Path.home() / ".cache")
    d = Path(base) / "testbed"
    up = d
    while not up.exists() and up.parent != up:  # the folder and its missing parents are made: the first that exists
        up = up.parent
    if not up.is_dir():
        where = f"${CACHE_ENV} = {base}" if os.environ.get(CACHE_ENV) else f"the user cache folder {base}"
        raise ConfigError(f"{where}: {up} is not a folder, so the user cache folder {d} cannot be made; point "
                          f"{CACHE_ENV} at a folder (or give --rrd FILE and --cache DIR / --no-cache, or --out DIR)")
    return d


def _feed(h: Any, obj: Any, depth: int = 0) -> None:
    """Feed ``obj``'s content into hash ``h``, type by type (arrays by dtype, shape and bytes)."""
    if depth > 12:
        raise TypeError("cache key: object nested too deep to hash")
    if obj is None or isinstance(obj, bool | int | float | complex | str):
        h.update(f"{type(obj).__name__}:{obj!r};".encode())
    elif isinstance(obj, bytes):
        h.update(b"bytes:%d;" % len(obj) + obj)
    elif isinstance(obj, np.generic):
        _feed(h, obj.item(), depth + 1)
    elif isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        if a.dtype == object:
            h.update(f"objarray:{a.shape};".encode())
            for x in a.ravel():
                _feed(h, x, depth + 1)
        else:
            h.update(f"array:{a.dtype.str}:{a.shape};".encode() + a.tobytes())
    elif isinstance(obj, Path):
        h.update(f"path:{obj};".encode())
    elif isinstance(obj, dict):
        h.update(f"dict:{len(obj)};".encode())
        for k in sorted(obj, key=repr):
            _feed(h, k, depth + 1)
            _feed(h, obj[k], depth + 1)
    elif isinstance(obj, list | tuple):
        h.update(f"{type(obj).__name__}:{len(obj)};".encode())
        for x in obj:
            _feed(h, x, depth + 1)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        h.update(f"dataclass:{type(obj).__qualname__};".encode())
        for f in dataclasses.fields(obj):
            _feed(h, f.name, depth + 1)
            _feed(h, getattr(obj, f.name), depth + 1)
    elif isinstance(obj, type | types.FunctionType | types.BuiltinFunctionType | types.MethodType):
        h.update(f"code:{getattr(obj, '__module__', '')}.{obj.__qualname__};".encode())  # its code: code_digest
    elif hasattr(obj, "__dict__"):
        h.update(f"object:{type(obj).__module__}.{type(obj).__qualname__};".encode())
        _feed(h, vars(obj), depth + 1)
    else:
        raise TypeError(f"cache key: cannot hash a {type(obj).__qualname__}")


def digest(*parts: Any) -> str:
    """The SHA-256 (hex) of ``parts``' content."""
    h = hashlib.sha256()
    for p in parts:
        _feed(h, p)
    return h.hexdigest()


@lru_cache(maxsize=1)
def code_digest() -> str:
    """The SHA-256 of the testbed's source files (every ``.py`` of :data:`PACKAGES`) and of the versions of
    :data:`LIBRARIES`: an entry made by other code is never found."""
    from importlib.metadata import PackageNotFoundError, version

    h = hashlib.sha256()
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    for lib in LIBRARIES:
        try:
            v = version(lib)
        except PackageNotFoundError:
            v = "absent"
        h.update(f"{lib}={v};".encode())
    return h.hexdigest()


def robot_digest(robot: Any) -> str:
    """The SHA-256 of a robot as the planner and the controllers see it: the compiled MuJoCo model (every
    number MuJoCo holds, in its binary form) and the robot's defaults (gains, weights, limits, path)."""
    import mujoco

    buf = np.empty(mujoco.mj_sizeModel(robot.mj_model), dtype=np.uint8)
    mujoco.mj_saveModel(robot.mj_model, None, buf)
    return digest(buf, robot.defaults)


class Cache:
    """The entries of one folder (created on the first write).

    Parameters
    ----------
    folder : path
        Where the entries live.
    """

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.setup_key: str | None = None  # the key of the study's plan and reference, once known
        self.said: dict[str, str] = {}  # per entry of the study ("setup", a controller's name): reused or computed
        self.pending: list[tuple[str, str, bytes]] = []  # entries :meth:`put` keeps until :meth:`flush`

    def _file(self, kind: str, key: str) -> Path:
        return self.folder / f"{kind}-{key}.pkl"

    def get(self, kind: str, key: str) -> Any | None:
        """The value stored under ``kind``/``key``, or None (absent, or corrupt: then reported and deleted)."""
        p = self._file(kind, key)
        try:
            raw = p.read_bytes()
        except OSError:
            return None
        head, _, payload = raw.partition(b"\n")
        if head.decode(errors="replace") != hashlib.sha256(payload).hexdigest():
            log(f"testbed: cache entry {p} is corrupt (its hash does not match its content): recomputed")
            p.unlink(missing_ok=True)
            return None
        try:
            return pickle.loads(payload)
        except Exception as exc:  # an entry of another code version that hashes right but does not load
            log(f"testbed: cache entry {p} does not load ({type(exc).__name__}): recomputed")
            p.unlink(missing_ok=True)
            return None

    def put(self, kind: str, key: str, value: Any) -> None:
        """Keep ``value`` for ``kind``/``key``; :meth:`flush` writes it. A study flushes only when it has
        finished, so that a failed one (a user's controller that raises, say) leaves no file behind."""
        self.pending.append((kind, key, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)))

    def flush(self) -> None:
        """Write the kept entries, each atomically (a folder that cannot be written is reported, and the study
        stands without them)."""
        from testbed.artifacts import atomic_path
        from testbed.errors import TestbedError

        pending, self.pending = self.pending, []
        try:
            for kind, key, payload in pending:
                self.folder.mkdir(parents=True, exist_ok=True)
                with atomic_path(self._file(kind, key)) as tmp:
                    tmp.write_bytes(hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload)
        except (OSError, TestbedError) as exc:
            log(f"testbed: cache {self.folder} not written ({exc}): the next run computes again")


def controller_state(ctl: Any) -> tuple[type, dict[str, Any]]:
    """What a synthesized controller is without its links to the robot and the reference (its class and
    attributes): the value a synthesis entry holds."""
    return type(ctl), {k: v for k, v in vars(ctl).items() if k not in CONTROLLER_LINKS}


def controller_from(state: tuple[type, dict[str, Any]], robot: Any, reference: Any) -> Any:
    """The controller of :func:`controller_state`, linked again to ``robot`` and ``reference``."""
    cls, attrs = state
    ctl = cls.__new__(cls)
    ctl.__dict__.update(attrs)
    ctl.robot, ctl.ref = robot, reference
    return ctl
