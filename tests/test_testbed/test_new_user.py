"""Issue 55, what a new user met (third trial): each silent wrong answer, traceback and confusing line as a test
of its own (the one-line refusals are in the bad-input catalogue, tests/test_testbed/test_bad_input.py)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planners
from conftest import HANG_GUARD_S, ROOT
from testbed.defaults import path_of, robot_of
from testbed.defaults.setup import robot_plan_options


def _main(capsys, *argv: str) -> tuple[int, str, str]:
    """``testbed ARGV`` in-process: exit code, stdout, stderr."""
    from testbed.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return int(code or 0), out.out, out.err


@pytest.mark.parametrize("robot_name", [None, "puma560"])
def test_the_sweep_plans_as_testbed_plan_does(robot_name):
    """`testbed sweep` printed t_f = 4.522 s at lambda 0.02 where `testbed plan` gives 4.202 s: it planned
    without the robot folder's planner options (the M-16iB's linear ramp). Now each sweep row is the plan of
    the study's own options, to the bit, on the M-16iB and on the PUMA 560's folder (N = 300: the same code
    path as the default grid, in a tenth of the time)."""
    from testbed.model import robots
    from testbed.studies.sweep import sweep_lambda

    model = None if robot_name is None else str(robots.model_of(robot_name))
    robot = robot_of(model)
    data, text = sweep_lambda(model, 300, None, lambdas=(0.02,))
    options = robot_plan_options(robot, "jerk")
    own = planners.make("jerk", lam=0.02, N=300, **options).plan(path_of(robot), robot)
    assert data["rows"][0]["t_f"] == own.t_f
    assert data["planner_options"] == options
    if robot_name is None:  # the case that was wrong: the folder's ramp changes the travel time (1.3 % on the
        # rated-speed path, 8 % on the earlier one), a thousand times the solver's accuracy and more
        bare = planners.make("jerk", lam=0.02, N=300).plan(path_of(robot), robot)
        assert abs(bare.t_f - own.t_f) > 1e-3 * own.t_f, (bare.t_f, own.t_f)


def test_a_cache_folder_that_is_a_file_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    """XDG_CACHE_HOME naming a file: `testbed compare` raised NotADirectoryError; now one line naming the
    variable and the file, exit 2, nothing written."""
    f = tmp_path / "not-a-folder"
    f.write_text("x")
    monkeypatch.setenv("XDG_CACHE_HOME", str(f))
    before = sorted(p.name for p in tmp_path.iterdir())
    code, _, err = _main(capsys, "compare", "--controllers", "pid")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert f"$XDG_CACHE_HOME = {f}" in lines[0] and "is not a folder" in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == before and f.read_text() == "x"


@pytest.mark.parametrize("command", [["simulate"], ["compare", "--controllers", "pid"]])
def test_spawn_without_a_display_is_refused_before_the_work(tmp_path, monkeypatch, capsys, command):
    """`--spawn` with no display: rerun's viewer failed with its own winit error after the whole run, and the
    command exited 0. Now one line before any work (no recording written)."""
    import sys

    if not sys.platform.startswith("linux"):
        pytest.skip("the display variables are Linux's")
    for v in ("DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(v, raising=False)
    rrd = tmp_path / "x.rrd"
    code, _, err = _main(capsys, *command, "--rrd", str(rrd), "--spawn")
    assert code == 2 and "needs a display" in err.strip().splitlines()[-1], err
    assert not rrd.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("v_max", [1e5, 1e9])
def test_a_tcp_limit_that_cannot_bind_gives_the_plain_plan(v_max):
    """`--tcp-speed 1e5` took 6-12 s and ended "not exactly feasible" with a plan of 2.8e298 s. A convex
    program's optimum that keeps an added limit is the optimum with it, so a limit far above the plain plan's
    TCP speed must give the plain plan: its travel time to 1e-6, exactly feasible."""
    from planners.constraints import TcpSpeedLimit

    robot = robot_of(None)
    kw = robot_plan_options(robot, "jerk")
    plain = planners.make("jerk", lam=0.02, **kw).plan(path_of(robot), robot)
    limited = planners.make("jerk", lam=0.02, constraints=(TcpSpeedLimit(v_max),), **kw).plan(path_of(robot), robot)
    assert abs(limited.t_f - plain.t_f) <= 1e-6 * plain.t_f, (limited.t_f, plain.t_f)
    assert limited.feas_residual < 1e-6 and limited.torque_ratio <= 1 + 1e-6


def test_a_planar_robot_s_still_axis_has_no_ratio(capsys, tmp_path):
    """`compare --robot toy_1dof`: the arm moves in x-z, so PID's y error is 0; the ratio 0/0 printed a raw numpy
    warning and nan. Now that axis has no ratio ('-', JSON null) and no side in the verdict; no warning."""
    code, out, err = _main(capsys, "compare", "--robot", "toy_1dof", "--controllers", "pid,atv", "--rrd",
                           str(tmp_path / "t.rrd"), "--json")
    assert code == 0, err[-800:]
    assert "invalid value" not in err and "warning" not in err, err
    d = json.loads(out)
    ours = d["ratios_to_pid"]["atv"]["ours"]
    assert ours[2] is None and all(isinstance(x, float) for i, x in enumerate(ours) if i != 2), ours
    assert d["verdict"]["atv"]["of"] == 3 and d["verdict"]["atv"]["better"][2] is None
    assert d["controllers"]["pid"]["rms_xyz"][1] <= 1e-12  # the premise: y does not move
    code, out, err = _main(capsys, "compare", "--robot", "toy_1dof", "--controllers", "pid,atv", "--rrd",
                           str(tmp_path / "t.rrd"))
    row = next(ln for ln in out.splitlines() if ln.startswith("atv/PID ours"))
    assert row.split()[4] == "-" and "nan" not in out, row


def test_a_campaign_summary_names_the_default_not_none(tmp_path):
    """A folder holding default runs and runs with payload_rel = 0.05: the summary printed
    `[payload_rel=None]` for the default ones; now `[payload_rel=default]` (an explicit None stays None)."""
    from testbed import campaign as C

    rows = C.run_campaign(C.expand([1], ["pid"]), tmp_path, jobs=1, progress=False).rows
    rows += C.run_campaign(C.expand([1], ["pid"], {"payload_rel": [0.05]}), tmp_path, jobs=1, progress=False).rows
    s = C.summarize(rows)
    assert set(s["stats"]) == {"pid [payload_rel=default]", "pid [payload_rel=0.05]"}, list(s["stats"])
    text = C.summary_table(s)
    assert "None" not in text and "[payload_rel=default]" in text


def test_help_names_only_the_flags_a_command_has():
    """`compare --help` for --plan named --variant, --lam, --n and --tcp-speed, which compare does not have; the
    budget's help left out the +delay step of its ladder."""
    from testbed.cli import build_parser
    from testbed.cli.budget_command import LADDER
    from testbed.studies.budget import STEPS

    sub = next(a for a in build_parser()._actions if a.dest == "cmd").choices
    own = {name: {s for a in p._actions for s in a.option_strings} for name, p in sub.items()}
    for name in ("compare", "simulate", "certify"):
        text = next(a.help for a in sub[name]._actions if a.dest == "plan_file")
        named = set(re.findall(r"--[a-z][a-z-]*", text.split("refused with", 1)[-1]))
        assert named <= own[name], (name, named - own[name])
    assert LADDER == " -> ".join(step for step, _ in STEPS)
    assert LADDER in " ".join(sub["budget"].description.split())


def test_the_default_exports_are_ignored_by_git():
    """A default `testbed export-urdf` writes m16ib.urdf and m16ib.srdf into the working folder; both are in
    .gitignore (the SRDF was not: `git status` showed it)."""
    from testbed.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "cmd").choices
    urdf = Path(sub["export-urdf"].get_default("out"))
    ignored = set((ROOT / ".gitignore").read_text().split())
    assert {urdf.name, urdf.with_suffix(".srdf").name} <= ignored


def test_the_recording_line_names_the_file_where_it_is(tmp_path):
    """`testbed compare` without --rrd writes into the user cache folder; its recording line names that file
    (the README's block said `compare.rrd`, a file the user does not have in the working folder)."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--controllers", "pid"], cwd=tmp_path,
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-800:]
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("recording: "))
    shown = line.split()[1]
    assert Path(shown).expanduser().is_file() and Path(shown).expanduser() == tmp_path / "cache/testbed/compare.rrd"
    assert not (tmp_path / "compare.rrd").exists()


def test_a_plan_file_s_times_must_be_its_grid_s():
    """A saved plan whose t_f or t was edited ran as another motion under a header with the wrong travel time;
    Plan.load now holds t to grid_times(s, a, b) and t_f to t[-1] (TIME_RTOL), and a plan it wrote, also one
    time-scaled, passes to the bit."""
    import tempfile

    from testbed.errors import TrajectoryError
    from testbed.reference import Plan, grid_times

    robot = robot_of(None)
    plan = planners.make("time-optimal", N=80, servo_period=None, grid_check=False).plan(path_of(robot), robot)
    assert np.array_equal(plan.t, grid_times(plan.s, plan.a, plan.b, plan.reading == "linear"))
    with tempfile.TemporaryDirectory() as d:
        for p in (plan, plan.time_scaled(1.7 * plan.t_f, robot)):
            f = p.save(Path(d) / "p.npz")
            back = Plan.load(f)
            assert back.t_f == p.t_f and np.array_equal(back.t, p.t)
        with np.load(f) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["t"] = arrays["t"] * (1 + 1e-6)  # a millionth: a thousand times the tolerance
        np.savez(Path(d) / "q.npz", **arrays)
        with pytest.raises(TrajectoryError, match="field 't' is not the time law of its grid"):
            Plan.load(Path(d) / "q.npz")


def test_the_readme_s_time_claim_is_a_measurement_with_its_machine():
    """The README's test command's time is the suite block, rendered from benchmarks/results/suite.json (a run of
    that very command, with its machine); the README said 'ten minutes', the pyproject '13 min against 17', and
    the suite took 619 s on a fresh machine."""
    import sys

    sys.path.insert(0, str(ROOT))
    from benchmarks.suite_time import readme_test_command
    from testbed.docs.blocks import BY_NAME
    from testbed.docs.build import block

    d = json.loads((ROOT / "benchmarks/results/suite.json").read_text())
    assert d["command"] == readme_test_command() and d["wall_s"] > 0 and d["counts"].get("passed", 0) > 900
    assert block((ROOT / "README.md").read_text(), "suite").strip() == BY_NAME["suite"].body().strip()
    assert "13 min" not in (ROOT / "pyproject.toml").read_text()
    assert "ten minutes" not in (ROOT / "README.md").read_text()


@pytest.mark.parametrize("args, said_", [
    *[(["compare", "--duration", v], "argument --duration: duration") for v in ("-1", "nan", "soon", "0")],
    *[(["plan", "--grid-points", v], "argument --grid-points/--N: grid points N") for v in ("3", "9000", "1000000000")],
    (["plan", "--grid-points", "abc"], "argument --grid-points/--N: invalid int value: 'abc'"),
])
def test_a_bad_duration_or_grid_is_refused_before_the_heavy_imports(args, said_):
    """Issue 54's startup item: `testbed compare --duration -1` planned first (its line said so) and took 1.6 s,
    `testbed plan --grid-points 3` loaded the robot first (1.2 s); now argparse refuses each in one line, exit 2,
    before mujoco, pinocchio or the planners are imported (read from the interpreter's own import log, not from a
    clock)."""
    r = subprocess.run([sys.executable, "-X", "importtime", "-m", "testbed.cli", *args],
                       capture_output=True, text=True, cwd=ROOT, timeout=HANG_GUARD_S)
    assert r.returncode == 2
    said = [ln for ln in r.stderr.splitlines() if not ln.startswith("import time:")]
    assert len(said) == 1 and said_ in said[0], said
    imported = {ln.split("|")[-1].strip() for ln in r.stderr.splitlines() if ln.startswith("import time:")}
    assert not imported & {"mujoco", "pinocchio", "planners", "scipy", "cvxpy"}, sorted(imported & {"mujoco"})
