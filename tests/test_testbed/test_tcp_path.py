"""TCP waypoint files through the IK (issue 23): positions and orientations written from the forward
kinematics of a joint path come back as that joint path at the waypoints; bad TCP files are refused.

The reference is pinocchio's forward kinematics of joint waypoints the test draws itself (random
paths from home to home); the loader only sees the Cartesian poses.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from conftest import cli
from testbed.errors import PathError
from testbed.path.files import load_path
from testbed.path.random import random_path

K = 12  # waypoints


def poses(robot, q):
    """TCP positions (K, 3) m and rotations (K, 3, 3) of joint waypoints ``q`` (K, 6)."""
    out = [robot.rigid.frame_pose(qk, "tcp") for qk in q]
    return np.array([p for p, _ in out]), np.array([R for _, R in out])


def chord(p, R):
    """The documented default s: position chord plus 0.1 m per rad of tool rotation (angle from the trace)."""
    turn = [np.arccos(np.clip((np.trace(R[k].T @ R[k + 1]) - 1) / 2, -1, 1)) for k in range(len(R) - 1)]
    d = np.linalg.norm(np.diff(p, axis=0), axis=1) + 0.1 * np.array(turn)
    s = np.concatenate([[0], np.cumsum(d)])
    return s / s[-1]


def write_csv(f, rows, header):
    f.write_text(header + "\n" + "\n".join(",".join(f"{v:.17g}" for v in r) for r in rows) + "\n")
    return f


@pytest.mark.parametrize("seed", [5, 23, 41])
def test_tcp_poses_come_back_as_the_joint_waypoints(robot, tmp_path, seed):
    q = random_path(robot, seed, amp=0.5).h(np.linspace(0, 1, K))
    p, R = poses(robot, q)
    euler = Rotation.from_matrix(R).as_euler("ZYX")
    path = load_path(write_csv(tmp_path / "tcp.csv", np.hstack([p, euler]), "x,y,z,psi,theta,phi"), robot)
    s = chord(p, R)
    err = np.abs(path.h(s) - q).max()
    p2, R2 = poses(robot, path.h(s))
    print(f"seed {seed}: joint error at the waypoints {err:.2e} rad, TCP {np.abs(p2 - p).max():.2e} m")
    assert err < 1e-8
    assert np.abs(p2 - p).max() < 1e-10 and np.abs(R2 - R).max() < 1e-10
    # the same poses as .npz with an explicit s
    np.savez(tmp_path / "tcp.npz", p=p, euler=euler, s=np.linspace(0, 1, K))
    path2 = load_path(tmp_path / "tcp.npz", robot)
    assert np.abs(path2.h(np.linspace(0, 1, K)) - q).max() < 1e-8


def test_positions_only_keep_the_home_orientation(robot, tmp_path):
    q = random_path(robot, 7, amp=0.4).h(np.linspace(0, 1, K))
    p, _ = poses(robot, q)
    path = load_path(write_csv(tmp_path / "xyz.csv", p, "x,y,z"), robot)
    R_home = robot.rigid.frame_pose(robot.home_q, "tcp")[1]
    s = np.linspace(0, 1, 200)
    p2, R2 = poses(robot, path.h(s))
    assert np.abs(R2 - R_home[None]).max() < 1e-8  # at the IK samples and between them (the joint spline)
    d = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s_k = np.concatenate([[0], np.cumsum(d)]) / d.sum()
    assert np.abs(poses(robot, path.h(s_k))[0] - p).max() < 1e-10


def test_tcp_file_plans_and_simulates_from_the_cli(robot, tmp_path):
    q = random_path(robot, 5, amp=0.5).h(np.linspace(0, 1, K))
    p, R = poses(robot, q)
    f = write_csv(tmp_path / "tcp.csv", np.hstack([p, Rotation.from_matrix(R).as_euler("ZYX")]), "x,y,z,psi,theta,phi")
    r = cli("plan", "--path", str(f), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    d = json.loads(r.stdout)
    assert d["t_f"] > 0 and d["torque_ratio"] <= 1 + 1e-6
    r = cli("simulate", "--path", str(f), "--controller", "pid", "--json", "--rrd", str(tmp_path / "t.rrd"))
    assert r.returncode == 0, r.stderr[-800:]
    assert json.loads(r.stdout)["path"] == str(f)


@pytest.mark.parametrize(("text", "match"), [
    # issue 55: the user's waypoint named (it named a spline sample, s = 0.0000)
    ("x,y,z\n5,0,1\n5.1,0,1\n5.2,0,1\n5.3,0,1\n", "waypoint 1 at TCP .5.000, 0.000, 1.000. m cannot be reached"),
    ("x,y,z,psi\n1,0,1,0\n1.1,0,1,0\n1.2,0,1,0\n1.3,0,1,0\n", "header is x,y,z or x,y,z,psi,theta,phi"),
    ("x,y,z\n1,0,1,0\n1.1,0,1,0\n1.2,0,1,0\n1.3,0,1,0\n", "header names 3 columns, the rows have 4"),
    ("x,y,z\n1,0,1\n1,0,1\n1.2,0,1\n1.3,0,1\n", "TCP waypoints 1 and 2 are equal"),
    ("x,y,z\n1,0,1\nnan,0,1\n1.2,0,1\n1.3,0,1\n", "waypoint 2, p column 1 is nan"),
    ("x,y,z\n1,0,1\n1.2,0,1\n", "at least 4 waypoints, got 2"),
    ("x,y,z,psi,theta,phi\n1,0,1,0,0,180\n1.1,0,1,0,0,170\n1.2,0,1,0,0,160\n1.3,0,1,0,0,150\n", "degrees?"),
])
def test_bad_tcp_files_are_refused_in_one_line(robot, tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(PathError, match=match.replace("(", r"\(")):
        load_path(f, robot)


def test_a_tcp_npz_with_joints_too_is_refused(robot, tmp_path):
    np.savez(tmp_path / "both.npz", p=np.zeros((4, 3)), q=np.zeros((4, 6)))
    with pytest.raises(PathError, match="both 'q'"):
        load_path(tmp_path / "both.npz", robot)


def test_an_unreachable_tcp_file_exits_2_from_the_cli(tmp_path):
    f = tmp_path / "far.csv"
    f.write_text("x,y,z\n5,0,1\n5.1,0,1\n5.2,0,1\n5.3,0,1\n")
    r = cli("plan", "--path", str(f))
    assert r.returncode == 2 and "waypoint 1 at TCP" in r.stderr and r.stderr.strip().count("\n") == 0


def test_euler_angles_that_wrap_at_pi_are_unwrapped(robot, tmp_path):
    """At home the tool's roll is pi: waypoints rolling through it are written wrapped (3.04, 3.14, -3.04,
    -2.94 rad). Splined as written, the roll would swing by 2 pi between them; unwrapped it turns 0.3 rad,
    and the wrist stays within 0.35 rad of home."""
    p0 = robot.rigid.frame_pose(robot.home_q, "tcp")[0]
    roll = np.angle(np.exp(1j * (np.pi + np.array([-0.1, 0.0, 0.1, 0.2]))))  # wrapped into (-pi, pi]
    assert roll[2] < 0  # the file really holds the jump
    rows = [[*(p0 + [0.0, 0.05 * k, 0.0]), 0.0, 0.0, roll[k]] for k in range(4)]
    path = load_path(write_csv(tmp_path / "wrap.csv", rows, "x,y,z,psi,theta,phi"), robot)
    q = path.h(np.linspace(0, 1, 400))
    assert np.abs(q - robot.home_q).max() < 0.35
