"""Issue 38: the default study runs the thesis's plan at its own travel time, on the M-16iB folder's path shape
(fitted to the thesis's travel times), with the thesis's constraint set and no time scaling; and issue 41's
answers before work and a run that leaves the checkout clean."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import planners
from conftest import ROOT, THESIS, cli
from planners.constraints import TcpSpeedLimit
from testbed.defaults import setup
from testbed.defaults.setup import default_path, duration_of
from testbed.errors import ConfigError, ModelError
from testbed.model.robot import DEFAULT_MODEL, Robot
from testbed.path import thesis_path
from testbed.path.shape import load_shape


@pytest.fixture(scope="module")
def study():
    return setup()


def test_the_default_path_is_the_folder_s_fitted_shape(robot):
    """The default path is the family's member at ``models/m16ib/path.json``'s shape, not the typed one."""
    assert robot.defaults.path_shape == str(DEFAULT_MODEL.parent / "path.json")
    s = np.linspace(0, 1, 301)
    fitted = thesis_path(robot, shape=load_shape(robot.defaults.path_shape))
    assert np.array_equal(default_path(robot).h(s), fitted.h(s))
    assert np.max(np.abs(fitted.h(s) - thesis_path(robot).h(s))) > 0.1  # rad: a different path


def test_the_default_study_plans_the_thesis_s_travel_time_without_scaling(study):
    """Table 3.1 / Sec. 3.2: the jerk plan at lambda 0.02 takes 4.238 s; ours within 2 %, run as planned."""
    goal = THESIS.travel_time("jerk", 0.02)
    assert abs(study.plan.t_f / goal - 1) < 0.02, study.plan.t_f
    assert study.plan.config.speed_limits is False  # the thesis's constraint set: torque limits alone
    assert study.plan.time_scale == 1.0


def test_the_thesis_duration_still_stretches_a_faster_plan_and_never_shortens_one(study):
    slow = setup(duration="thesis")
    assert slow.plan.t_f == pytest.approx(max(study.plan.t_f, THESIS.travel_time("jerk", 0.02)), rel=1e-12)


def test_a_folder_s_path_shape_speed_limits_ramp_and_k_i_are_checked(tmp_path):
    import shutil

    for f in ("m16ib.xml", "m16ib.identified.json", "prior.json", "path.json", "m16ib.posterior.json"):
        shutil.copy(DEFAULT_MODEL.parent / f, tmp_path / f)
    data = json.loads((DEFAULT_MODEL.parent / "robot.json").read_text())
    cases = [({"path_shape": "nowhere.json"}, "path_shape must name a shape file"),
             ({"path": None, "path_shape": "path.json"}, "with path 'thesis'"),
             ({"speed_limits": "no"}, "speed_limits must be true or false"),
             ({"ramp": "cubic"}, "ramp must be one of 'cbrt', 'linear', got 'cubic'"),
             ({"K_I": "fitted"}, "K_I must be a value")]
    for change, words in cases:
        (tmp_path / "robot.json").write_text(json.dumps(data | change))
        with pytest.raises(ModelError, match=words) as exc:
            _ = Robot.load(tmp_path / "m16ib.xml").defaults
        assert "robot.json" in str(exc.value)


@pytest.mark.parametrize("v, needs", [(0.001, 2000.0), (0.003, 600.0)])
def test_a_tcp_limit_that_forces_too_long_a_plan_is_refused_before_the_solves(robot, v, needs):
    """The answer comes from the TCP path's length alone: no plan can be shorter than length / v."""
    path = default_path(robot)
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match=rf"the TCP limit {v:g} m/s makes the plan at least \d+ s long") as exc:
        planners.make("jerk", lam=0.02, constraints=(TcpSpeedLimit(v),)).plan(path, robot)
    assert time.perf_counter() - t0 < 60.0  # hang guard: the refusal solves nothing (measured about 0.1 s)
    shown = float(str(exc.value).split("at least ")[1].split(" s")[0])
    q = path.h(np.linspace(0, 1, 4001))
    p = np.array([robot.rigid.frame_pose(qk, "tcp")[0] for qk in q])
    length = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))  # chord length: FK, not the Jacobian
    assert abs(shown - length / v) < 0.01 * length / v + 1
    assert shown > needs


def test_lambda_outside_the_accurate_range_is_refused_and_its_edge_plans(robot):
    with pytest.raises(ConfigError, match=r"lambda 1e\+06 is outside the range where the solver is accurate"):
        planners.make("jerk", lam=1e6)
    plan = planners.make("jerk", lam=planners.options.LAM_MAX, N=300).plan(default_path(robot), robot)
    assert plan.status.startswith("optimal") or "Solved" in plan.status, plan.status


def test_a_duration_too_long_to_hold_is_refused_with_its_memory():
    with pytest.raises(ConfigError, match=r"duration 1e\+06 s needs about \d+\.\d GB"):
        duration_of(1e6, "jerk", 0.02, None)
    r = cli("simulate", "--duration", "1e6")
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0 and "GB" in r.stderr, r.stderr


def test_compare_leaves_the_checkout_clean_and_records_into_the_user_cache(tmp_path):
    """The Quickstart's compare, run from the checkout: nothing new in it; the recording in $XDG_CACHE_HOME."""
    before = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True,
                            text=True).stdout
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    r = subprocess.run([sys.executable, "-m", "testbed.cli", "compare", "--controllers", "pid", "--json"], cwd=ROOT,
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert Path(data["rrd"]) == tmp_path / "xdg" / "testbed" / "compare.rrd" and Path(data["rrd"]).is_file()
    assert Path(data["cache"]["folder"]).parent == tmp_path / "xdg" / "testbed"
    assert data["t_f"] == data["t_f_planned"]  # no time scaling
    after = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True,
                           text=True).stdout
    assert after == before


def _travel_times():
    from scenarios.path_fit import CHECK_N, plan_of, targets
    from testbed.defaults import robot_of

    robot = robot_of(None)
    path = default_path(robot)
    return [(v, lam, goal, plan_of(robot, path, v, lam, CHECK_N).t_f) for v, lam, goal in targets(robot)]


@pytest.fixture(scope="module")
def travel_times():
    return _travel_times()


def test_the_default_study_s_executed_plans_keep_every_joint_at_or_below_its_rated_speed():
    """Issue 51: the jerk plans the thesis ran on the robot (lambda = 0.02 and 0.2, Fig. 3.7 and 3.9), planned as
    the default study plans them (the thesis's constraint set, torque limits alone), peak at or below every
    joint's rated speed in their 1 kHz samples (the rounding of a peak on a sample: 0.1 %)."""
    from planners.measures import speed_ratio
    from scenarios.path_fit import CHECK_N, EXECUTED, SPEED_SLACK, plan_of
    from testbed.defaults import robot_of

    robot = robot_of(None)
    path = default_path(robot)
    for lam in EXECUTED:
        rho = speed_ratio(plan_of(robot, path, "jerk", lam, CHECK_N), robot)
        print(lam, np.round(rho, 4))
        assert np.all(rho <= 1.0 + SPEED_SLACK), (lam, rho)


def test_the_fitted_path_s_plans_take_the_thesis_s_travel_times(travel_times):
    """Issue 38's fit target on the default path and model (the thesis's constraint set, problem, grid and
    ramps, N = 1200): the time-optimal, accel and every Table 3.1 plan within 2 % of the thesis's t_f."""
    assert len(travel_times) == 12
    for v, lam, goal, t_f in travel_times:
        print(v, lam, round(t_f, 4), goal, round(t_f / goal, 4))
        assert abs(t_f / goal - 1) < 0.02, (v, lam, t_f, goal)


# round 6's fitted shape: its executed jerk plan at lambda = 0.02 ran joint 1 at 1.34x its rated speed on round 6's
# model (issue 51), 1.27x on the model identified jointly with the travel times
FAST_SHAPE = {"swing": 1.0994, "reach": 1.5899, "lift": 1.3372, "turn": 1.4327, "ends": 0.0876}


def test_a_shape_whose_executed_plan_breaks_the_rated_speeds_is_run_with_a_warning_naming_joint_and_ratio(tmp_path):
    """Issue 51's bad input: a robot folder planning without the rated speeds (as the thesis does) is not refused,
    but a path whose executed plan turns a joint faster than its rated speed gets one warning naming each such joint
    and its ratio, against the peak of the plan's own 1 kHz samples; run slow enough, none."""
    import shutil
    import warnings

    from planners.measures import speed_ratio
    from testbed.errors import TestbedWarning
    from testbed.experiment import Experiment
    from testbed.experiment.realize import realize

    for f in ("m16ib.xml", "m16ib.identified.json", "prior.json", "robot.json", "m16ib.posterior.json",
              "comparison.json", "printed_gains.json"):
        shutil.copy(DEFAULT_MODEL.parent / f, tmp_path / f)
    (tmp_path / "path.json").write_text(json.dumps({"shape": FAST_SHAPE}))
    model = str(tmp_path / "m16ib.xml")
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        st = realize(Experiment(robot=model, duration="planned"))
    rho = speed_ratio(st.plan, st.robot)
    over = [j for j in range(6) if rho[j] > 1.001]
    assert 0 in over  # the case is the one it says: joint 1 over its rated speed (1.27x on today's model)
    msgs = [str(w.message) for w in said if issubclass(w.category, TestbedWarning)]
    assert len(msgs) == 1, msgs
    for j in over:
        assert f"joint {j + 1} at {rho[j]:.2f}x" in msgs[0]
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        slow = realize(Experiment(robot=model, duration=2.0 * st.plan.t_f * float(rho.max())))
    assert max(speed_ratio(slow.plan, slow.robot)) < 1.0
    assert not [w for w in said if issubclass(w.category, TestbedWarning)]
