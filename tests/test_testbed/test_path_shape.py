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


@pytest.mark.parametrize(("body", "field"), [
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0}, "turn"),
    ({"swing": float("nan"), "reach": 1.0, "lift": 1.0, "turn": 1.0}, "swing"),
    ({"swing": 1.0, "reach": "far", "lift": 1.0, "turn": 1.0}, "reach"),
    ({"swing": 1.0, "reach": 1.0, "lift": -2.0, "turn": 1.0}, "lift"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 1.0, "twist": 1.0}, "twist"),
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
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": float("nan")}, "'turn' must lie in [0.3, 3], got nan"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.3, "turn": 1.0}, "singularity"),
    ({"swing": 1.0, "reach": 1.0, "lift": 1.0, "turn": 2.0}, "joint 5"),
])
def test_the_path_fit_command_refuses_in_one_line_with_exit_2(tmp_path, body, says):
    f = tmp_path / "shape.json"
    f.write_text(json.dumps(body))
    r = subprocess.run([sys.executable, "-m", "scenarios.path_fit", "--shape", str(f)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], r.stderr
