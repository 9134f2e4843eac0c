"""Layer 2, the path: joint paths h(s) and the Cartesian TCP path with its inverse kinematics."""

from testbed.path.cartesian import (
    IK_SAMPLES,
    N_CONTROL,
    CartesianPath,
    default_cartesian_path,
    joint_path_from_cartesian,
    solve_ik,
    thesis_path,
)
from testbed.path.joint import MIN_SAMPLES, JointPath, check_s

__all__ = ["IK_SAMPLES", "MIN_SAMPLES", "N_CONTROL", "CartesianPath", "JointPath", "check_s", "default_cartesian_path",
           "joint_path_from_cartesian", "solve_ik", "thesis_path"]
