"""The loop's kernels built ahead of time (testbed/aot_kernels.py): the same runs as numba's JIT kernels, bit
for bit; a fresh process runs without importing numba; a changed source builds a new module; a failed build
falls back to the JIT kernels once and for all; a controller holding an extension function pickles."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest

import controllers
from testbed import aot_kernels, sim
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot

FIELDS = ("theta", "dtheta", "theta_meas", "dtheta_meas", "q", "dq", "u", "u_cmd", "acc", "tcp")


@pytest.fixture
def fresh_library(monkeypatch):
    """library()'s answer computed again under this test's environment, and again after it."""
    aot_kernels.library.cache_clear()
    yield monkeypatch
    monkeypatch.undo()
    aot_kernels.library.cache_clear()


def _need_aot() -> None:
    failed = aot_kernels.library_dir() / (aot_kernels.module_name() + ".failed")
    if failed.exists():
        pytest.skip(f"this machine could not build the extension module: {failed.read_text().strip()}")


def _runs(robot: Robot, ref, names: tuple[str, ...]) -> dict[str, sim.Run]:
    out = {}
    for name in names:
        cfg = PlantConfig(seed=3)
        ctl = controllers.make(name, robot, ref, velocity=cfg.velocity)
        out[name] = sim.run(Plant(robot, cfg), ctl, ref)
    return out


def test_aot_runs_are_the_jit_runs_bit_for_bit(fresh_library, plan_of):
    """PID, ATV, PWA and TV-LQR on the default jerk reference (encoder noise on, seed 3): every recorded array
    and the controllers' diagnostics identical with the extension module and with numba's JIT."""
    _need_aot()
    r = Robot.load()
    ref = plan_of("jerk").sample(r)
    names = ("pid", "atv", "pwa", "tvlqr")
    assert aot_kernels.which() == "aot"
    aot = _runs(r, ref, names)
    fresh_library.setenv(aot_kernels.ENV, "jit")
    aot_kernels.library.cache_clear()
    assert aot_kernels.which() == "jit"
    jit = _runs(r, ref, names)
    for name in names:
        for f in FIELDS:
            assert np.array_equal(getattr(aot[name], f), getattr(jit[name], f)), (name, f)
        assert aot[name].diagnostics.keys() == jit[name].diagnostics.keys()
        for k, v in aot[name].diagnostics.items():
            assert np.array_equal(v, jit[name].diagnostics[k], equal_nan=v.dtype.kind == "f"), (name, k)
    assert (aot["pwa"].diagnostics["region"][: ref.H] > 0).any()  # the scheduler moved: its kernel was exercised


def test_a_fresh_process_runs_without_numba(tmp_path, plan_of):
    """A PID run on the default plant (flexible joints, encoders) in a fresh process, its reference read from a
    file: the kernels come from the extension module and numba is never imported."""
    _need_aot()
    ref = plan_of("jerk").sample(Robot.load())
    f = tmp_path / "ref.pkl"
    f.write_bytes(pickle.dumps(ref))
    code = (
        "import pickle, sys\n"
        "import controllers\n"
        "from testbed import aot_kernels, sim\n"
        "from testbed.model.plant import Plant, PlantConfig\n"
        "from testbed.model.robot import Robot\n"
        "r = Robot.load()\n"
        f"ref = pickle.loads(open({str(f)!r}, 'rb').read())\n"
        "run = sim.run(Plant(r, PlantConfig()), controllers.make('pid', r, ref), ref)\n"
        "print(aot_kernels.which(), 'numba' in sys.modules, len(run.t))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.split() == ["aot", "False", str(len(ref))], out.stderr[-2000:]


def test_a_changed_kernel_source_names_a_new_module(tmp_path, monkeypatch):
    """The module's name follows the kernels' sources: one byte changed in one of them, another name; the same
    bytes again, the same name."""
    copies = {}
    for module, _ in aot_kernels.KERNELS.values():
        src = aot_kernels._source(module)
        copies[module] = tmp_path / src.name
        copies[module].write_bytes(src.read_bytes())
    monkeypatch.setattr(aot_kernels, "_source", lambda module: copies[module])
    name = aot_kernels.module_name()
    f = copies["controllers.tick_kernels"]
    text = f.read_bytes()
    f.write_bytes(text.replace(b"q <= 1.0", b"q <= 1.1"))
    assert aot_kernels.module_name() != name
    f.write_bytes(text)
    assert aot_kernels.module_name() == name


def test_a_failed_build_falls_back_to_jit_once(tmp_path, fresh_library):
    """A build that fails leaves its note: the JIT kernels are handed out, and a later process (here: the cache
    cleared) does not try again."""
    calls = []

    def fail(folder, name):
        calls.append(name)
        raise RuntimeError("no C compiler (a test's)")

    fresh_library.delenv(aot_kernels.ENV, raising=False)
    fresh_library.setattr(aot_kernels, "library_dir", lambda: tmp_path)
    fresh_library.setattr(aot_kernels, "module_name", lambda: "testbed_kernels_test")
    fresh_library.setattr(aot_kernels, "build", fail)
    k = aot_kernels.kernel("pid")
    assert hasattr(k, "py_func")  # numba's dispatcher
    assert "no C compiler" in (tmp_path / "testbed_kernels_test.failed").read_text()
    aot_kernels.library.cache_clear()
    assert aot_kernels.which() == "jit" and calls == ["testbed_kernels_test"]


def test_a_reset_controller_pickles_and_runs_the_same(run_of, plan_of):
    """A PID after reset() holds an extension function (which does not pickle): its pickle leaves it out and
    fetches it again on load, and the loaded controller runs the same ticks."""
    r = Robot.load()
    ref = plan_of("jerk").sample(r)
    ctl = controllers.make("pid", r, ref)
    ctl.reset()
    copy = pickle.loads(pickle.dumps(ctl))
    assert "_kernel" not in ctl.__getstate__()
    a = sim.run(Plant(r, PlantConfig()), ctl, ref)
    b = sim.run(Plant(r, PlantConfig()), copy, ref)
    assert np.array_equal(a.u_cmd, b.u_cmd) and np.array_equal(a.theta, b.theta)


def test_a_build_from_scratch_loads_and_leaves_no_scratch(tmp_path, monkeypatch):
    """A real build into an empty folder (what a fresh machine does once): the module loads and its PID tick gives
    the JIT tick's bits; nothing is left in the temporary folder (pycc's compiler probes write there) nor beside the
    module."""
    import importlib.util

    from controllers import tick_kernels

    _need_aot()
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setenv("TMPDIR", str(scratch))
    path = aot_kernels.build(tmp_path / "lib", "testbed_kernels_scratch")
    spec = importlib.util.spec_from_file_location("testbed_kernels_scratch", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rng = np.random.default_rng(5)
    n, K = 6, 8
    args = [rng.normal(size=n), rng.normal(size=n), *(rng.normal(size=(K, n)) for _ in range(3)),
            *(np.abs(rng.normal(size=n)) for _ in range(3))]
    outs = []
    for f in (mod.pid, tick_kernels.pid):
        integral, log = np.zeros(n), np.zeros((K, n))
        outs.append((f(3, *args, integral, log, np.full(n, 0.5), 1e-3, True), integral, log))
    for a, b in zip(*outs):
        assert np.array_equal(a, b)
    assert list(scratch.iterdir()) == [] and [p.name for p in (tmp_path / "lib").iterdir()] == [path.name]
