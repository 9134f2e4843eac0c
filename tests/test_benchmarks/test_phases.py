"""Issue 54's phase table: the code's phases are timed only where ``$TESTBED_PHASES`` names a file, and a
``testbed compare`` run through them names every phase the benchmark's table shows, the workers' included."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

from conftest import HANG_GUARD_S, ROOT
from testbed.progress import PHASES_ENV, phase


def test_a_phase_appends_one_line_where_the_variable_names_a_file_and_nothing_otherwise(tmp_path, monkeypatch):
    log = tmp_path / "phases.jsonl"
    monkeypatch.delenv(PHASES_ENV, raising=False)
    with phase("off"):
        pass
    assert not log.exists()
    monkeypatch.setenv(PHASES_ENV, str(log))
    t0 = time.perf_counter()
    with phase("sleep"):
        time.sleep(0.05)
    outside = time.perf_counter() - t0
    (line,) = [json.loads(x) for x in log.read_text().splitlines()]
    assert line["phase"] == "sleep" and line["pid"] == os.getpid()
    assert 0.05 <= line["s"] <= outside  # the block's own time, inside what the caller saw


def test_compare_times_the_robot_the_plan_each_controller_and_the_render(tmp_path):
    log = tmp_path / "phases.jsonl"
    env = dict(os.environ) | {PHASES_ENV: str(log)}
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--controllers", "pid,atv", "--json",
                        "--cache", str(tmp_path / "cache"), "--rrd", str(tmp_path / "c.rrd")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=HANG_GUARD_S)
    wall = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr[-2000:]
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    names = {x["phase"] for x in lines}
    for want in ("robot: load and compile, the options' checks", "plan and reference, or their cache read",
                 "synthesis or its cache read: pid", "run: pid", "synthesis or its cache read: atv", "run: atv",
                 "recording", "cache write", "render"):
        assert want in names, (want, sorted(names))
    main = min(x["pid"] for x in lines if x["phase"] == "render")
    assert sum(x["s"] for x in lines if x["pid"] == main) < wall  # the phases lie inside the command's time
