"""The closed loop's compiled kernels ahead of time: one extension module per machine and code version, built
once by numba's ``pycc`` from the kernels' own functions and loaded without importing numba.

The kernels (the encoder, the loop's bookkeeping, the built-in controllers' ticks) are numba functions with
``cache=True``: their machine code loads from numba's disk cache, but the first compiled call in a process
still sets up numba's target context (its typing and lowering registries, about 0.15-0.3 s on 2 cores,
``benchmarks/sim_speed.py --first-run``), which every ``testbed simulate`` and every compare worker paid on
its first run. An extension module built from the same functions is a plain import (a few ms). The JIT
kernels stay the definition (``testbed/model/encoder.py``, ``testbed/sim/loop_kernels.py``,
``controllers/tick_kernels.py``) and the fallback: with ``TESTBED_KERNELS=jit``, or where the build fails (no C
compiler, a numba without ``pycc``), :func:`kernel` hands out the JIT function and the loop runs as before.
Both compile the same functions with the same arithmetic (no fast-math, no contraction), so a run is bit for
bit the same either way (``tests/test_testbed/test_aot_kernels.py``).

The module's name carries the SHA-256 of the kernels' source files, this file, and the Python, numpy, numba
and platform it was built for: a change to any of them builds a new one, a stale one is never loaded. It is
written beside numba's cache of the kernels (``testbed/__pycache__``; the user cache folder's ``kernels``
where that cannot be written) atomically (built in a temporary folder,
then renamed), so parallel processes may build it at once. A failed build leaves a note beside it (the same
name, ``.failed``) so that later processes take the JIT kernels without trying again.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import platform
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import Any

ENV = "TESTBED_KERNELS"  # "aot" (the default) or "jit": numba's JIT kernels, no extension module
BUILD_TIMEOUT_S = 600.0  # a hang guard: the build takes 10-30 s on 2 cores
ROOT = Path(__file__).resolve().parent.parent

# every exported kernel: its module, and its one signature, in the types the callers pass (float64 arrays of
# any layout, MuJoCo's int32 addresses and warning counters, Python ints and bools)
_F1, _F2, _F3 = "f8[:]", "f8[:, :]", "f8[:, :, :]"
KERNELS: dict[str, tuple[str, str]] = {
    "encoder": ("testbed.model.encoder", f"UniTuple({_F1}, 2)({_F1}, i4[:], f8, {_F1}, f8)"),
    "command": ("testbed.sim.loop_kernels",
                f"Tuple(({_F1}, {_F1}, b1))(i8, {_F1}, {_F1}, {_F1}, b1, {_F1}, {_F1}, {_F2}, {_F2}, {_F2}, {_F2})"),
    "peak_speed": ("testbed.sim.loop_kernels", f"Tuple((f8, i8))({_F1}, i4[:], {_F1}, i4[:])"),
    "pid": ("controllers.tick_kernels",
            f"{_F1}(i8, {_F1}, {_F1}, {_F2}, {_F2}, {_F2}, {_F1}, {_F1}, {_F1}, {_F1}, {_F2}, {_F1}, f8, b1)"),
    "scheduled": ("controllers.tick_kernels",
                  f"{_F1}(i8, {_F1}, {_F1}, {_F2}, {_F2}, {_F2}, {_F2}, {_F3}, {_F3}, i8, {_F1}, {_F1})"),
    "find_region": ("controllers.tick_kernels", f"i8({_F1}, {_F3}, {_F2}, i8, i8)"),
    "pwa": ("controllers.tick_kernels",
            f"Tuple(({_F1}, i8))(i8, {_F1}, {_F1}, i8, {_F2}, {_F2}, {_F2}, {_F3}, {_F2}, {_F3}, {_F3}, i8, {_F1}, "
            f"{_F1}, i8, i8[:], b1[:])"),
}


def _source(module: str) -> Path:
    """The source file of a kernel module, found without importing it (importing it imports numba)."""
    return ROOT / (module.replace(".", "/") + ".py")


def module_name() -> str:
    """The extension module's name: ``testbed_kernels_`` and 16 hex digits of everything it is built from."""
    from importlib.metadata import version

    import numpy

    h = hashlib.sha256()
    for f in sorted({_source(m) for m, _ in KERNELS.values()} | {Path(__file__).resolve()}):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    for part in (sys.version, numpy.__version__, version("numba"), platform.machine(), platform.system()):
        h.update(part.encode() + b"\0")
    return f"testbed_kernels_{h.hexdigest()[:16]}"


def library_dir() -> Path:
    """Where the extension modules are kept: beside numba's own cache of the same kernels, this package's
    ``__pycache__`` folder, where it can be written; else the user cache folder's ``kernels``."""
    here = Path(__file__).resolve().parent / "__pycache__"
    try:
        here.mkdir(exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    from testbed.cache import user_cache_dir

    return user_cache_dir() / "kernels"


def _suffix() -> str:
    import importlib.machinery

    return importlib.machinery.EXTENSION_SUFFIXES[0]


def build(folder: Path, name: str) -> Path:
    """Build the extension module ``name`` into ``folder`` in a fresh process (numba's pycc and the system's C
    compiler), atomically; returns its path.

    Raises
    ------
    RuntimeError
        The build failed or ran past :data:`BUILD_TIMEOUT_S` (the message holds the end of its output).
    """
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / (name + _suffix())
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        # TMPDIR: pycc's compiler probes leave their scratch files in the temporary folder; this one goes with them
        env = dict(os.environ, TMPDIR=tmp,
                   PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])))
        try:
            r = subprocess.run([sys.executable, "-m", "testbed.aot_kernels", tmp, name], env=env, cwd=tmp,
                               capture_output=True, text=True, timeout=BUILD_TIMEOUT_S, check=False)
        except subprocess.TimeoutExpired as exc:
            raise RuntimeError(f"the kernels' build ran past {BUILD_TIMEOUT_S:.0f} s") from exc
        built = Path(tmp) / (name + _suffix())
        if r.returncode != 0 or not built.exists():
            raise RuntimeError(f"the kernels' build failed ({r.returncode}): {(r.stderr or r.stdout)[-600:].strip()}")
        os.replace(built, target)
    return target


@lru_cache(maxsize=1)
def library() -> ModuleType | None:
    """The loaded extension module, built first if this machine has none for this code; None where
    ``$TESTBED_KERNELS`` is ``jit`` or the build failed (now or before: its ``.failed`` note)."""
    if os.environ.get(ENV, "aot").strip().lower() == "jit":
        return None
    try:
        folder, name = library_dir(), module_name()
        path = folder / (name + _suffix())
        failed = folder / (name + ".failed")
        if not path.exists():
            if failed.exists():
                return None
            from testbed.progress import log

            log("compiling the loop's kernels for this machine, once (numba pycc) ...")
            try:
                path = build(folder, name)
            except RuntimeError as exc:
                failed.write_text(str(exc) + "\n")
                log(f"the loop's kernels stay numba's JIT ones: {exc}")
                return None
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            return None
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    except (OSError, ImportError) as exc:
        from testbed.progress import log

        log(f"the loop's kernels stay numba's JIT ones: {exc}")
        return None


def kernel(name: str) -> Any:
    """The kernel ``name`` (a key of :data:`KERNELS`): the extension module's, or numba's JIT function."""
    lib = library()
    if lib is not None:
        return getattr(lib, name)
    return getattr(importlib.import_module(KERNELS[name][0]), name)


def which() -> str:
    """``"aot"`` where the kernels come from the extension module, ``"jit"`` where from numba's JIT."""
    return "aot" if library() is not None else "jit"


def _main(out: str, name: str) -> None:
    """Build the extension module ``name`` into the folder ``out`` (this module's ``python -m`` entry)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pycc's pending deprecation (numba 0.57+)
        from numba.pycc import CC

        cc = CC(name)
        cc.output_dir = out
        cc.verbose = False
        for kname, (module, signature) in KERNELS.items():
            cc.export(kname, signature)(getattr(importlib.import_module(module), kname).py_func)
        cc.compile()


if __name__ == "__main__":
    _main(*sys.argv[1:3])
