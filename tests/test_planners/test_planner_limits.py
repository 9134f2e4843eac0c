"""Planner limits: rated speeds, joint ranges, a path that does not move, grid size."""

from __future__ import annotations

import numpy as np
import pytest

import planners
from conftest import cli
from testbed.errors import ConfigError, PathError
from testbed.path import JointPath
from testbed.path.random import random_path


@pytest.mark.parametrize("variant", ["time-optimal", "accel", "jerk"])
@pytest.mark.parametrize("which", ["default", 11, 12])
def test_speed_limits_hold_at_the_servo_rate(robot, path, variant, which):
    p = path if which == "default" else random_path(robot, which)
    free = planners.make(variant, N=600, speed_limits=False).plan(p, robot)
    lim = planners.make(variant, N=600).plan(p, robot)  # rated speeds are the default
    r_free, r_lim = planners.speed_ratio(free, robot), planners.speed_ratio(lim, robot)
    print(variant, which, r_free.max().round(4), r_lim.max().round(7))
    assert r_lim.max() <= 1 + 1e-6
    if variant == "time-optimal":  # a constraint cannot shorten a time-optimal plan (the others trade jerk)
        assert lim.t_f >= free.t_f * (1 - 1e-9)
        if r_free.max() > 1.01:  # where the limit binds it costs time
            assert lim.t_f > free.t_f


def test_path_outside_joint_range_names_joint_s_value_limit(robot):
    s = np.linspace(0, 1, 21)
    q = np.repeat(robot.home_q[None], len(s), 0)
    q[:, 0] = 3.5 * np.sin(np.pi * s) ** 2  # to 3.5 rad, the limit is 2.967
    with pytest.raises(PathError, match=r"joint 1's range at s = 0\.\d+: q1 = 2\.9\d+ rad, limit 2\.9671 rad"):
        planners.make("time-optimal", N=100).plan(JointPath.from_samples(s, q), robot)


def test_path_that_does_not_move(robot):
    s = np.linspace(0, 1, 5)
    with pytest.raises(PathError, match="the path does not move"):
        planners.make("jerk", N=100).plan(JointPath.from_samples(s, np.repeat(robot.home_q[None], 5, 0)), robot)


def test_config_is_validated_by_make():
    with pytest.raises(ConfigError, match="lam must be"):
        planners.make("jerk", lam=-1)
    with pytest.raises(ConfigError, match=r"would need about \d+\.\d GiB"):
        planners.make("jerk", N=10**9)
    r = cli("plan", "--grid-points", "1000000000")
    assert r.returncode == 2 and "GiB" in r.stderr and r.stderr.strip().count("\n") == 0
    h = " ".join(cli("plan", "--help").stdout.split())  # the help's words, whatever its line wrapping
    assert "--grid-points N" in h and "grid points N (default 1200)" in h
