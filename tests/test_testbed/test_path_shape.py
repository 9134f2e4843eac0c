"""Issue 38: the path family's shape parameters, their file and their refusals."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from testbed.errors import ConfigError, PathError
from testbed.path import thesis_path
from testbed.path.shape import PathShape, load_shape


def test_the_unit_shape_is_the_default_path_bit_for_bit(robot, path):
    s = np.linspace(0.0, 1.0, 997)
    np.testing.assert_array_equal(thesis_path(robot, shape=PathShape()).h(s), path.h(s))


def test_a_scale_scales_its_terms_of_the_cartesian_path(robot):
    """reach 1.3 moves every x control point 1.3x as far from home, and leaves y and z where they were."""
    from testbed.path import default_cartesian_path

    base, big = default_cartesian_path(robot), default_cartesian_path(robot, PathShape(reach=1.3))
    p0 = base.p_ctrl[0]
    np.testing.assert_allclose(big.p_ctrl[:, 0] - p0[0], 1.3 * (base.p_ctrl[:, 0] - p0[0]), atol=1e-15)
    np.testing.assert_array_equal(big.p_ctrl[:, 1:], base.p_ctrl[:, 1:])
    np.testing.assert_array_equal(big.euler_ctrl, base.euler_ctrl)


def test_the_offsets_move_the_loop_and_add_the_wiggle_and_zero_is_the_earlier_family(robot):
    """Issue 51's offsets: ``out`` and ``height`` move every x and z control point by the offset times
    ``sin(pi s)^2`` (zero at home), ``wiggle`` adds ``wiggle sin(10 pi s) sin(pi s)`` to y, each leaving the other
    axes and the Euler angles as they were; all zero is the earlier family's path (the shipped one, bit for bit)."""
    from testbed.path import default_cartesian_path
    from testbed.path.shape import parameter_of

    k = dict(swing=0.9, reach=1.2, lift=1.1, turn=0.8, ends=0.3)
    base = default_cartesian_path(robot, PathShape(**k))
    moved = default_cartesian_path(robot, PathShape(**k, out=0.2, height=-0.1, wiggle=0.15))
    s = parameter_of(np.linspace(0.0, 1.0, len(base.s_ctrl)), k["ends"])
    env = np.sin(np.pi * s) ** 2
    np.testing.assert_allclose(moved.p_ctrl[:, 0] - base.p_ctrl[:, 0], 0.2 * env, atol=1e-15)
    np.testing.assert_allclose(moved.p_ctrl[:, 2] - base.p_ctrl[:, 2], -0.1 * env, atol=1e-15)
    np.testing.assert_allclose(moved.p_ctrl[:, 1] - base.p_ctrl[:, 1],
                               0.15 * np.sin(10 * np.pi * s) * np.sin(np.pi * s), atol=1e-15)
    np.testing.assert_array_equal(moved.euler_ctrl, base.euler_ctrl)
    np.testing.assert_allclose(moved.p_ctrl[[0, -1]], base.p_ctrl[[0, -1]], atol=1e-15)  # home at both ends
    zero = default_cartesian_path(robot, PathShape(**k, out=0.0, height=0.0, wiggle=0.0))
    np.testing.assert_array_equal(zero.p_ctrl, base.p_ctrl)


def test_an_earlier_round_s_shape_file_reads_the_offsets_as_zero(tmp_path):
    f = tmp_path / "old.json"
    f.write_text(json.dumps({"shape": {"swing": 1.1, "reach": 1.5, "lift": 1.3, "turn": 1.4, "ends": 0.1}}))
    sh = load_shape(f)
    assert (sh.out, sh.height, sh.wiggle) == (0.0, 0.0, 0.0) and sh.reach == 1.5


def test_the_ends_parameter_is_monotone_with_its_slope_at_home():
    """s(u) = u - (1 - e) sin(2 pi u) / (2 pi): s(0) = 0, s(1) = 1, ds/du = e at both ends (against a central
    difference), strictly increasing on the allowed range."""
    from testbed.path.shape import ENDS_BOUNDS, parameter_of

    u = np.linspace(0.0, 1.0, 2001)
    h = 1e-6
    for e in (ENDS_BOUNDS[0], 0.1, 0.5, 1.0, ENDS_BOUNDS[1]):
        s = parameter_of(u, e)
        assert s[0] == 0.0 and abs(s[-1] - 1.0) < 1e-15 and np.all(np.diff(s) > 0)
        for u0 in (h, 1.0 - h):
            slope = (parameter_of(np.array([u0 + h]), e) - parameter_of(np.array([u0 - h]), e))[0] / (2 * h)
            assert slope == pytest.approx(e, abs=1e-6)
    np.testing.assert_array_equal(parameter_of(u, 1.0), u)


def test_ends_below_one_slows_the_joints_at_home_in_proportion(robot):
    """The joint path's h'(0) and h'(1) scale with ``ends`` (the spline through the 33 controls blurs it: 10 %)."""
    s = np.array([0.0, 1.0])
    base = thesis_path(robot, shape=PathShape()).dh(s)
    slow = thesis_path(robot, shape=PathShape(ends=0.5)).dh(s)
    big = np.abs(base) > 0.1 * np.abs(base).max()
    np.testing.assert_allclose(slow[big] / base[big], 0.5, rtol=0.1)


@pytest.mark.parametrize(("body", "field"), [
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0}, "ends"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 0.0}, "ends"),
    ({"swing": float("nan"), "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 1.0}, "swing"),
    ({"swing": 1.0, "reach": "far", "lift": 1.0, "turn": 1.0, "ends": 1.0}, "reach"),
    ({"swing": 1.0, "reach": 1.0, "lift": -2.0, "turn": 1.0, "ends": 1.0}, "lift"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 1.0, "twist": 1.0}, "twist"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 1.0, "out": 0.7}, "out"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 1.0, "height": float("inf")}, "height"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 1.0, "wiggle": None}, "wiggle"),
])
def test_a_bad_shape_file_names_the_file_and_the_field(tmp_path, body, field):
    f = tmp_path / "shape.json"
    f.write_text(json.dumps({"shape": body}))
    with pytest.raises(ConfigError, match=rf"{f}.*'{field}'"):
        load_shape(f)


def test_a_shape_that_leaves_the_ranges_or_nears_the_wrist_singularity_is_refused(robot):
    with pytest.raises(PathError, match="joint 5 .* outside"):
        thesis_path(robot, shape=PathShape(turn=2.0))
    with pytest.raises(PathError, match="singularity q5 = 0"):
        thesis_path(robot, shape=PathShape(lift=1.3))


@pytest.mark.parametrize(("body", "says"), [
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": float("nan"), "ends": 1.0},
     "'turn' must lie in [0.3, 3], got nan"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "ends": 2.5}, "'ends' must lie in [0.02, 1.5], got 2.5"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.3, "turn": 1.0, "ends": 1.0}, "singularity"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 2.0, "ends": 1.0}, "joint 5"),
])
def test_the_path_fit_command_refuses_in_one_line_with_exit_2(tmp_path, body, says):
    f = tmp_path / "shape.json"
    f.write_text(json.dumps(body))
    r = subprocess.run([sys.executable, "-m", "scenarios.path_fit", "--shape", str(f)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], r.stderr
