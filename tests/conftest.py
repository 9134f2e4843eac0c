"""Shared, session-cached objects: robot, default path, plans, references, runs."""

from __future__ import annotations

import testbed  # noqa: F401  first: it sets one BLAS thread per process before numpy loads

# isort: split
import functools
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import controllers
import planners
from testbed import sim
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.path import thesis_path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # benchmarks/ (not installed) holds oracles the tests share with the benchmarks
    sys.path.insert(1, str(ROOT))
M16IB = ROOT / "models" / "m16ib" / "m16ib.xml"


def m16ib_text() -> str:
    """The shipped M-16iB as one MJCF text: its model file with the identified values of its overlay applied
    (``m16ib.identified.json``, :mod:`testbed.model.overlay`), the model ``Robot.load()`` compiles."""
    from testbed.model.overlay import model_text

    return model_text(M16IB)


def m16ib_defaults(folder: Path) -> Path:
    """Make M-16iB model files written into ``folder`` robots of the M-16iB's folder: its robot.json (gains,
    limits, path) and prior beside them, as a robot folder has (a bare MJCF gets the rules instead)."""
    from testbed.model.robot_defaults import copy_defaults

    copy_defaults(M16IB, folder)
    (Path(folder) / "prior.json").write_bytes((M16IB.parent / "prior.json").read_bytes())
    return Path(folder)


def pytest_configure(config: pytest.Config) -> None:
    """Build the loop's compiled kernels before any xdist worker starts (:mod:`testbed.aot_kernels`: 10-20 s the
    first time on a machine and code version, a file lookup after), so that no test pays it inside its guard."""
    if not hasattr(config, "workerinput"):
        from testbed.aot_kernels import library

        library()


@pytest.fixture(scope="session", autouse=True)
def temp_under_pytest(tmp_path_factory) -> Iterator[Path]:
    """Every temporary file of the run under pytest's own temp folder: the testbed's (tempfile), Ray's (it
    reads TMPDIR on Linux) and those of the commands the tests start (they inherit the environment)."""
    # short: Ray's socket paths below it must stay under the 107 bytes of AF_UNIX (the xdist workers share
    # their run's folder, /tmp/pytest-of-USER/pytest-N)
    base = tmp_path_factory.getbasetemp()
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    d = (base.parent / f"t{worker}") if worker else base / "t"  # one per worker: each removes its own at the end
    d.mkdir(exist_ok=True)
    os.environ["TMPDIR"] = str(d)
    os.environ["XDG_CACHE_HOME"] = str(d / "cache")  # testbed compare's default recording and cache
    tempfile.tempdir = None  # gettempdir() reads TMPDIR again
    yield d
    shutil.rmtree(d, ignore_errors=True)  # the suite removes what it wrote (pytest's own folders: its policy)


SKIP_DIRS = {".git", ".venv", "venv", "__pycache__", ".pytest_cache", ".ruff_cache", "out"}  # caches; out/ a user's


def _tree_files() -> set[Path]:
    """Every file of the checkout but caches, the environment and git's own."""
    out: set[Path] = set()
    for d, dirs, files in os.walk(ROOT):
        dirs[:] = [x for x in dirs if x not in SKIP_DIRS and not x.endswith(".egg-info")]
        out.update(Path(d) / f for f in files)
    return out


@pytest.fixture(scope="session", autouse=True)
def checkout_untouched():
    """The tests write only under pytest's temp folders: no file appears in the checkout during the run
    (a command with a default output file, ``compare.rrd`` for one, run from the checkout would leave it)."""
    before = _tree_files()
    yield
    new = sorted(str(f.relative_to(ROOT)) for f in _tree_files() - before)
    assert not new, f"the tests wrote into the checkout: {new}"


@pytest.fixture(scope="session")
def robot() -> Robot:
    return Robot.load()


@pytest.fixture(scope="session")
def path(robot):
    return thesis_path(robot)


@lru_cache(maxsize=16)
def _plan(variant: str, n: int = 1200, viscous: bool = True, lam: float | None = None, tau_scale: float = 1.0):
    r = Robot.load()
    kw: dict = {"N": n, "viscous": viscous}
    if lam is not None:
        kw["lam"] = lam
    if tau_scale != 1.0:
        kw["tau_max"] = tuple(tau_scale * r.tau_max)
    return planners.make(variant, **kw).plan(thesis_path(r), r)


@pytest.fixture(scope="session")
def plan_of():
    return _plan


@lru_cache(maxsize=16)
def _run(variant: str, controller: str, seed: int = 0, **plant: object):
    r = Robot.load()
    ref = _plan(variant).sample(r)
    cfg = PlantConfig(seed=seed, **plant)
    ctl = controllers.make(controller, r, ref, velocity=cfg.velocity)
    return sim.run(Plant(r, cfg), ctl, ref)


@pytest.fixture(scope="session")
def run_of():
    return _run


HANG_GUARD_S = 600  # a command's hang guard, s: 5x and more the slowest one's measured time but identify's
IDENTIFY_GUARD_S = 2400  # identify's: 79-91 s measured unloaded on 2 cores with one BLAS thread (244 s with two)


def cli(*args: str, cwd: Path | None = None, timeout: float = HANG_GUARD_S) -> subprocess.CompletedProcess:
    """Run ``testbed`` as a user would (same interpreter), capturing output; ``timeout`` is a hang guard only."""
    return subprocess.run([sys.executable, "-m", "testbed.cli", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=timeout)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


class _Published:
    """The M-16iB folder's published numbers, read once on first use (the tests' view of ``comparison.json``
    and ``robot.json``): ``K_P``, ``K_V``, ``QDD_MAX``, ``TABLE_4_1``, ``TABLE_5_1``, ``JOINT_UNIT``,
    ``travel_time``."""

    @functools.cached_property
    def _loaded(self) -> dict:
        from testbed.model.published import comparison_of

        r = Robot.load()
        c = comparison_of(r)
        return {"K_P": tuple(r.defaults.K_P), "K_V": tuple(r.defaults.K_V), "QDD_MAX": tuple(r.defaults.qdd_max),
                "TABLE_4_1": c.tables["Table 4.1"], "TABLE_5_1": c.tables["Table 5.1"],
                "JOINT_UNIT": c.table.joint_unit, "travel_time": c.travel_time}

    def __getattr__(self, name: str):
        if name == "_loaded":  # not yet computed: cached_property's own lookup, not a published number
            raise AttributeError(name)
        try:
            return self._loaded[name]
        except KeyError:
            raise AttributeError(name) from None


THESIS = _Published()
