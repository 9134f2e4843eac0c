"""Issue 54, third pass: a cached comparison's process imports no scipy. What replaced scipy on that path is held
here to an independent reference (scipy itself, a conservation law), and the path read back from a cache is held
to evaluate as the one written, to the last digit."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.spatial.transform import Rotation

from testbed.config import FINITE, POSITIVE, Bound, require_array
from testbed.errors import ConfigError
from testbed.model.urdf import GIMBAL_TOL, rpy_of_quat
from testbed.path import JointPath

ULP = 1e-15  # rad: angles of magnitude <= pi agree to a couple of units in the last place


def _quaternions(seed: int) -> np.ndarray:
    """Random quaternions (w, x, y, z), unnormalized, with some on the gimbal lock and some with zero entries."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(3000, 4))
    q[:200, [1, 3]] = 0.0  # a rotation about y alone ...
    q[:100, 2] = q[:100, 0] * rng.choice([-1.0, 1.0], 100)  # ... by exactly +-pi/2: the gimbal lock
    q[200:300, 2:] = 0.0
    return q


@pytest.mark.parametrize("seed", [3, 17])
def test_rpy_of_quat_equals_scipys_euler_angles(seed):
    """The URDF's rpy without scipy equals scipy's ``as_euler("xyz")`` of the same quaternion (a second
    implementation), on random quaternions, at gimbal lock and off it."""
    import warnings

    q = _quaternions(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal-lock warning
        ref = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_euler("xyz")
    ours = np.array([rpy_of_quat(x) for x in q])
    assert np.max(np.abs(ours - ref)) <= ULP
    assert np.all(np.abs(ours) <= np.pi)


@pytest.mark.parametrize("seed", [5, 29])
def test_rpy_of_quat_rebuilds_the_rotation(seed):
    """Fixed-axis x, y, z angles rebuild the quaternion's rotation matrix (R = Rz Ry Rx), away from the gimbal lock
    and on it (where the yaw is zero and the roll holds the whole turn about the locked axis)."""
    q = _quaternions(seed)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                  np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                  np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)
    for Ri, qi in zip(R, q):
        r, p, yw = rpy_of_quat(qi)
        Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
        Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
        Rz = np.array([[np.cos(yw), -np.sin(yw), 0], [np.sin(yw), np.cos(yw), 0], [0, 0, 1]])
        locked = abs(abs(p) - np.pi / 2) <= GIMBAL_TOL
        assert np.allclose(Rz @ Ry @ Rx, Ri, atol=1e-6 if locked else 1e-12)
        if locked:
            assert yw == 0.0


def test_locked_rotor_modes_equal_the_generalized_eigenproblem(robot):
    """The modes from the Cholesky form equal scipy's generalized symmetric eigensolver on the same matrices, on
    the default robot at two poses and with joint springs of another robot's spread."""
    for q in (None, robot.home_q + np.linspace(-0.4, 0.4, robot.n)):
        f = robot.locked_rotor_modes(q)
        w2 = eigh(np.diag(robot.drive.K), robot.link_inertia(q), eigvals_only=True)
        assert np.allclose(f, np.sqrt(w2) / (2 * np.pi), rtol=1e-12, atol=0)
        assert np.all(np.diff(f) >= 0)


def test_locked_rotor_modes_of_a_pendulum_chain_by_hand(robot, monkeypatch):
    """One spring and one inertia: w = sqrt(K / I) (an analytic case), through the same code path."""
    monkeypatch.setattr(type(robot), "link_inertia", lambda self, q=None: np.diag(np.arange(1.0, robot.n + 1)))
    K = np.asarray(robot.drive.K, float)
    assert np.allclose(np.sort(robot.locked_rotor_modes()),
                       np.sort(np.sqrt(K / np.arange(1.0, robot.n + 1)) / (2 * np.pi)), rtol=1e-13)


@pytest.mark.parametrize("seed", [2, 11])
def test_a_pickled_joint_path_evaluates_as_the_one_written(seed):
    """A joint path read back from its pickle (a cache's) gives ``h, h', h''`` equal to the last digit, without
    building its spline until it is evaluated."""
    rng = np.random.default_rng(seed)
    s = np.concatenate([[0.0], np.sort(rng.uniform(0.01, 0.99, 9)), [1.0]])
    path = JointPath.from_samples(s, rng.normal(size=(11, 6)))
    back = pickle.loads(pickle.dumps(path))
    assert back._spline is None and back.n_joints == 6
    x = rng.uniform(0, 1, 500)
    for f in ("h", "dh", "ddh"):
        assert np.array_equal(getattr(back, f)(x), getattr(path, f)(x)), f
    with pytest.raises(AttributeError, match="immutable"):
        back.spline = None


def test_a_cached_set_up_and_the_robot_load_import_no_scipy(robot, tmp_path):
    """In a fresh process: the default robot's load (its URDF, its defaults, the PID rule) and a set-up unpickled
    from a cache (path, plan, reference) import no scipy; evaluating the path then does."""
    from testbed.cache import Cache
    from testbed.experiment import Experiment, realize

    exp = Experiment(controllers=("pid",), N=200, duration="planned")
    cache = Cache(tmp_path / "c")
    realize(exp, cache)
    cache.flush()  # the cache filled, as a study's end does
    code = textwrap.dedent(f"""
        import sys
        from testbed.cache import Cache
        from testbed.experiment import Experiment, realize
        from testbed.experiment.realize import robot_of_experiment
        exp = Experiment(controllers=("pid",), N=200, duration="planned")
        robot_of_experiment(exp).defaults.K_P
        c = Cache({str(tmp_path / "c")!r})
        st = realize(exp, c)
        print(c.said["setup"], sorted(m for m in sys.modules if m.split(".")[0] == "scipy")[:3])
        st.path.h(0.5)
        print("scipy.interpolate" in sys.modules)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split("\n")[:2] == ["reused []", "True"], out.stdout + out.stderr


@pytest.mark.parametrize("bound", [FINITE, POSITIVE, Bound(0.0, 1.0, hi_open=True), Bound(-2.0, 3.0, lo_open=True)])
def test_holds_all_equals_holds_per_entry(bound):
    """The vectorized check answers as the scalar one on every entry, ends, infinities and NaN included."""
    a = np.array([-np.inf, -3.0, -2.0, -1e-300, -0.0, 0.0, 1e-300, 0.5, 1.0, 3.0, 7.0, np.inf, np.nan])
    assert bound.holds_all(a).tolist() == [bound.holds(float(x)) for x in a]


def test_require_array_names_the_first_bad_entry():
    """The vectorized check still names the first bad entry, by index and by axis names."""
    with pytest.raises(ConfigError, match=r"entry \[1, 2\] is nan"):
        require_array([[1.0, 2.0, 3.0], [4.0, 5.0, np.nan]], "gains")
    with pytest.raises(ConfigError, match="waypoint 2, joint 1 is -1.0; it must be a finite positive number"):
        require_array([[1.0, 1.0], [-1.0, 2.0]], "w", POSITIVE, axes=("waypoint", "joint"))
    with pytest.raises(ConfigError, match=r"entry \[3\] is inf"):
        require_array([1.0, 2.0, 3.0, np.inf], "v")
