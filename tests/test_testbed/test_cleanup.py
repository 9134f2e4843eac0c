"""Cleaning up: no worker outlives a killed parent, and MuJoCo's warnings leave no MUJOCO_LOG.TXT behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from conftest import ROOT, cli

GUARD_S = 300  # hang guard of the waits below (the workers appear within seconds)
# how long the killed command's processes may take to go: the reapers act within a second or two unloaded; a
# loaded machine (the suite's two workers and a Ray cluster starting) has taken over 5 s, so this is a hang guard
REAP_GUARD_S = 60


def _until_gone(alive: Callable[[], set[int]]) -> set[int]:
    """Poll ``alive()`` until it is empty or REAP_GUARD_S pass; returns what is still alive then."""
    t0 = time.monotonic()
    left = alive()
    while left and time.monotonic() - t0 < REAP_GUARD_S:
        time.sleep(0.5)
        left = alive()
    return left


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":  # a zombie is dead
                parents[int(d.name)] = int(fields[1])
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out.update(kids)
        todo += kids
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("args", [
    ["campaign", "--controllers", "pid,pwa", "--seeds", "1-6", "--jobs", "2"],
    ["compare", "--controllers", "pid,atv,pwa", "--jobs", "2"],
    ["identify", "--jobs", "2"],  # its stage-2 workers start with the command, stage 1 still running
], ids=["campaign", "compare", "identify"])
def test_sigkill_of_the_parent_leaves_no_worker(tmp_path, args):
    out = {"campaign": ["--out", str(tmp_path / "c")], "compare": ["--rrd", str(tmp_path / "c.rrd")]}.get(args[0], [])
    proc = subprocess.Popen([sys.executable, "-m", "testbed.cli", *args, *out], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0, kids = time.monotonic(), set()
        while len(kids) < 2 and time.monotonic() - t0 < GUARD_S and proc.poll() is None:
            time.sleep(0.2)
            kids = _children(proc.pid)
        assert len(kids) >= 2, "the workers never started"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=GUARD_S)
        left = _until_gone(lambda: {k for k in kids if _alive(k)})
        assert not left, f"workers alive {REAP_GUARD_S} s after SIGKILL of their parent: {left}"
    finally:
        if proc.poll() is None:
            proc.kill()


def _with_cmdline(text: str) -> set[int]:
    """Live processes whose command line or environment holds ``text`` (Ray's agents rename their command
    line, ``ray::DashboardAgent``; their environment keeps the command's TMPDIR)."""
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                cmd = (d / "cmdline").read_bytes() + (d / "environ").read_bytes()
            except OSError:
                continue
            if text.encode() in cmd and _alive(int(d.name)):
                out.add(int(d.name))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_a_ray_campaign_leaves_no_ray_process(tmp_path):
    """Issue 41: a local Ray cluster's raylet, GCS server and agents are their own process trees (no prctl of the
    command reaches them); after a kill -9 of ``testbed campaign --backend ray`` none is left alive
    (testbed.procs.Reaper; polled, REAP_GUARD_S a hang guard). The cluster's processes are told apart from any
    other Ray on the machine by their session folder, under this test's own temp folder."""
    pytest.importorskip("ray")
    import tempfile

    # short: Ray's socket paths under it must stay within AF_UNIX's 107 bytes (pytest's folders are too long);
    # removed at the end
    temp = Path(tempfile.mkdtemp(prefix="tb-ray-", dir="/tmp" if Path("/tmp").is_dir() else None))
    env = {**os.environ, "TMPDIR": str(temp)}
    proc = subprocess.Popen([sys.executable, "-m", "testbed.cli", "campaign", "--backend", "ray", "--controllers",
                             "pid", "--seeds", "0-40", "--out", str(tmp_path / "c")], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=open(tmp_path / "err.txt", "w"),  # noqa: SIM115
                            start_new_session=True)
    try:
        t0, ray = time.monotonic(), set()
        while time.monotonic() - t0 < GUARD_S and proc.poll() is None:
            ray = _with_cmdline(str(temp))
            if any("raylet" in Path(f"/proc/{p}/cmdline").read_bytes().decode(errors="replace") for p in ray
                   if _alive(p)):
                break
            time.sleep(0.2)
        time.sleep(1.0)
        ray = _with_cmdline(str(temp))
        assert len(ray) >= 3, f"the local Ray cluster never started: {(tmp_path / 'err.txt').read_text()[-500:]}"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=GUARD_S)
        left = _until_gone(lambda: _with_cmdline(str(temp)))
        what = {p: Path(f"/proc/{p}/cmdline").read_bytes().replace(b"\0", b" ")[:90] for p in left if _alive(p)}
        assert not left, f"Ray processes alive {REAP_GUARD_S} s after SIGKILL of the command: {what}"
    finally:
        if proc.poll() is None:
            proc.kill()
        for p in _with_cmdline(str(temp)):  # a failed run's leftovers: not this suite's to keep
            os.kill(p, signal.SIGKILL)
        import shutil

        shutil.rmtree(temp, ignore_errors=True)


def test_a_diverging_run_leaves_no_mujoco_log(tmp_path):
    """MuJoCo's warning handler is Python's: a NaN torque warns on stderr and writes no MUJOCO_LOG.TXT."""
    (tmp_path / "nanpid.py").write_text(
        "import numpy as np\nfrom controllers.pid import PID\n\n\nclass C(PID):\n    def __call__(self, k, theta, "
        "dtheta):\n        u = super().__call__(k, theta, dtheta)\n        return u * np.nan if k >= 4 else u\n")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{ROOT}"}
    r = subprocess.run([sys.executable, "-m", "testbed.cli", "simulate", "--controller", "nanpid:C",
                        "--robot", "m16ib"], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=GUARD_S)
    assert r.returncode == 2 and "diverged at tick 4" in r.stderr, r.stderr
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_temporary_files_go_under_pytest(temp_under_pytest, tmp_path_factory):
    """The testbed's, Ray's and the commands' temp folders lie under this run's pytest folder."""
    import tempfile

    base = tmp_path_factory.getbasetemp().resolve()
    base = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base  # the run's folder, the workers'
    assert Path(tempfile.gettempdir()).resolve().is_relative_to(base)
    r = subprocess.run([sys.executable, "-c", "import tempfile; print(tempfile.gettempdir())"], capture_output=True,
                       text=True, timeout=GUARD_S)
    assert Path(r.stdout.strip()).resolve().is_relative_to(base), r.stdout
    ray_utils = pytest.importorskip("ray._common.utils", reason="the cluster extra is installed by .ci/run")
    assert Path(ray_utils.get_default_system_temp_dir()).resolve().is_relative_to(base)


EXIT_PLANNER = '''
import atexit
import pathlib
import threading
import time
from dataclasses import dataclass

import planners

MARK = pathlib.Path(__file__).with_name("exit_handler_ran")


def _mark():
    MARK.write_text("ran")


atexit.register(_mark)


def _slow_thread():
    time.sleep(1.0)
    pathlib.Path(__file__).with_name("thread_finished").write_text("done")


@dataclass(frozen=True)
class PlainConfig:
    lam: float = 0.02  # below 0.02: a non-daemon thread is left running at the end


class Plain(planners.Planner):
    Config = PlainConfig

    def plan(self, path, robot):
        if self.config.lam < 0.02:
            threading.Thread(target=_slow_thread).start()
        return planners.make("jerk", lam=0.02).plan(path, robot)
'''


def test_the_quick_exit_runs_the_exit_handlers_and_waits_for_a_working_thread(tmp_path):
    """The command line ends without the interpreter's teardown (testbed.cli.command), after the exit
    handlers and the flush of stdout: a user's atexit handler runs, the JSON on stdout is whole, and a
    non-daemon thread still working at the end is waited for (the normal exit) instead of cut off."""
    (tmp_path / "plainplan.py").write_text(EXIT_PLANNER)
    r = cli("plan", "--variant", "plainplan:Plain", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["t_f"] > 0
    assert (tmp_path / "exit_handler_ran").read_text() == "ran"
    assert not (tmp_path / "thread_finished").exists()
    r = cli("plan", "--variant", "plainplan:Plain", "--lam", "0.01", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "thread_finished").read_text() == "done"
