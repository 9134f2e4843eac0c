"""The planner's constraint objects: a user's Cartesian speed limit, the built-in limits as objects,
a constraint without a reachability form, and bad constraints.

The TCP speed is measured independently of the constraint's own bound: the plan is sampled at
0.1 ms and ``|J_p(q) dq|`` is taken from pinocchio's frame Jacobian at each sample (the bound itself
is built from ``h'`` and samples of the path, not from the plan's motion).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
import scipy.sparse as sp

import planners
from planners import socp
from planners.constraints import AccelLimit, Constraint, TcpSpeedLimit
from testbed.errors import ConfigError
from testbed.path.random import random_path

N = 600
pytestmark = pytest.mark.filterwarnings("ignore:grid N = 600 is coarse")


def tcp_speed(plan, robot, dt: float = 1e-4) -> np.ndarray:
    """TCP speed of the plan sampled every ``dt`` s (from 0 to t_f), m/s."""
    rm = robot.rigid
    data = rm.new_data()
    q, dq = plan.motion(np.arange(0.0, plan.t_f, dt))[:2]
    return np.array([np.linalg.norm(pin.computeFrameJacobian(rm.model, data, qk, rm.tcp_frame,
                                                             pin.LOCAL_WORLD_ALIGNED)[:3] @ wk)
                     for qk, wk in zip(q, dq, strict=True)])


@pytest.fixture(scope="module", params=["default", 3, 17])
def case(request, robot, path):
    """A path, its unconstrained time-optimal plan, and a TCP limit at 60 % of that plan's peak speed."""
    p = path if request.param == "default" else random_path(robot, request.param)
    free = planners.make("time-optimal", N=N).plan(p, robot)
    return p, free, 0.6 * float(tcp_speed(free, robot, 1e-3).max())


@pytest.mark.parametrize("method", ["reach", "socp"])
def test_tcp_speed_limit_holds_between_the_grid_points_and_binds(robot, case, method):
    p, free, v = case
    lim = planners.make("time-optimal", N=N, method=method, constraints=(TcpSpeedLimit(v),)).plan(p, robot)
    peak = float(tcp_speed(lim, robot).max())
    print(method, f"v_max {v:.4f} m/s, peak {peak:.7f} m/s, t_f {free.t_f:.4f} -> {lim.t_f:.4f} s")
    assert peak <= v * (1 + 1e-6)
    assert peak >= v * (1 - 1e-3)  # it binds: the plan runs at the limit somewhere
    assert lim.t_f > free.t_f  # a binding limit costs time
    assert lim.torque_ratio <= 1 + 1e-6  # and the torque limits still hold
    assert f"TcpSpeedLimit(v_max={v!r}, frame='tcp')" in lim.status  # the plan says what it kept


def test_both_methods_plan_the_tcp_limit_alike(robot, case):
    """Reachability (linear b between points) and the SOCP (quadratic b, conservative rows between points)
    model the same limit: their travel times differ by less than the coarser plan's own grid-error
    estimate (``Plan.grid_error``, from a plan on half the points)."""
    p, _, v = case
    plans = [planners.make("time-optimal", N=N, method=m, constraints=(TcpSpeedLimit(v),)).plan(p, robot)
             for m in ("reach", "socp")]
    diff = abs(plans[1].t_f - plans[0].t_f) / plans[0].t_f
    print(f"t_f reach {plans[0].t_f:.5f} s, socp {plans[1].t_f:.5f} s ({100 * diff:.2f} %), grid errors "
          f"{plans[0].grid_error:.4f} / {plans[1].grid_error:.4f}")
    assert diff < max(p.grid_error for p in plans)


def test_the_jerk_variant_keeps_a_tcp_limit(robot, path):
    """The jerk plan's coarse screening plan and its local re-solves see the user's constraint too."""
    free = planners.make("jerk", N=N).plan(path, robot)
    v = 0.7 * float(tcp_speed(free, robot, 1e-3).max())
    lim = planners.make("jerk", N=N, constraints=(TcpSpeedLimit(v),)).plan(path, robot)
    assert tcp_speed(lim, robot).max() <= v * (1 + 1e-6)
    assert lim.t_f > free.t_f


def test_the_acceleration_variant_is_the_time_optimal_one_plus_its_constraint(robot, path):
    """The accel variant's limit as an object added to the time-optimal variant gives the same SOCP plan,
    bit for bit (the constraint object is the whole difference between the two variants)."""
    acc = planners.make("accel", N=N, method="socp").plan(path, robot)
    limit = AccelLimit(tuple(float(v) for v in robot.defaults.qdd_max))
    added = planners.make("time-optimal", N=N, method="socp", constraints=(limit,)).plan(path, robot)
    for f in ("a", "b", "c", "tau"):
        assert np.array_equal(getattr(acc, f), getattr(added, f))


@dataclass(frozen=True)
class JointSpeedCap(Constraint):
    """A user's constraint with SOCP rows only: ``b <= cap`` at every point."""

    cap: float = 1.0

    def conic_rows(self, g, scale, nvar, col):
        n = len(g.s)
        M = sp.csr_matrix((np.ones(n), (np.arange(n), n + np.arange(n))), shape=(n, nvar))  # the b column of each point
        return [socp.Rows(M, np.zeros(n), np.zeros(n, int), np.full(n, self.cap))]


def test_a_constraint_without_a_reachability_form_plans_with_the_socp(robot, path):
    free = planners.make("time-optimal", N=N).plan(path, robot)
    cap = 0.5 * float(free.b.max())
    plan = planners.make("time-optimal", N=N, constraints=(JointSpeedCap(cap),)).plan(path, robot)
    assert "SOCP after" in plan.status and "JointSpeedCap" in plan.status
    assert plan.b.max() <= cap * (1 + 1e-7)
    assert plan.t_f > free.t_f


@pytest.mark.parametrize("v", [0.0, -1.0, float("nan"), float("inf"), True, "1"])
def test_bad_tcp_speed_limits_are_refused(v):
    with pytest.raises(ConfigError, match="v_max"):
        TcpSpeedLimit(v)


def test_bad_constraints_are_refused(robot, path):
    with pytest.raises(ConfigError, match="Constraint"):
        planners.make("time-optimal", constraints=("tcp<1",))
    with pytest.raises(ConfigError, match="must be a tuple"):
        planners.make("time-optimal", constraints=TcpSpeedLimit(1.0))
    with pytest.raises(ConfigError, match="no frame 'nope'"):
        planners.make("time-optimal", N=N, constraints=(TcpSpeedLimit(1.0, frame="nope"),)).plan(path, robot)


def test_tcp_speed_from_the_cli(robot, path):
    """``plan --tcp-speed`` keeps the limit (its own peak, and an independent one at 0.1 ms from the saved plan),
    and ``simulate --tcp-speed`` runs on the same plan (same t_f)."""
    import json

    from conftest import cli

    r = cli("plan", "--tcp-speed", "1.5", "--json")
    assert r.returncode == 0, r.stderr[-800:]
    d = json.loads(r.stdout)
    assert d["tcp_speed_limit"] == 1.5 and d["tcp_speed_peak"] <= 1.5 * (1 + 1e-6)
    assert "TcpSpeedLimit(v_max=1.5" in d["status"]
    free = json.loads(cli("plan", "--json").stdout)
    assert d["t_f"] > free["t_f"] and free["tcp_speed_limit"] is None
    r = cli("simulate", "--controller", "pid", "--tcp-speed", "1.5", "--duration", "planned", "--json")
    assert r.returncode == 0, r.stderr[-800:]
    assert json.loads(r.stdout)["t_f"] == d["t_f"]


def test_each_constraint_is_built_from_the_robot_once_and_carries_its_numbers(robot):
    """Issue 40: the built-in limits are constructed with their numbers (toppra's convention), so a user's
    :class:`JointSpeedLimit` with its own ``v_max`` is the same class the variants use, and it binds."""
    from planners.constraints import AccelLimit, JointSpeedLimit, TorqueLimit

    pl = planners.make("accel", N=400, servo_period=None)
    built = {type(c): c for c in pl.constraints_for(robot)}
    assert built[TorqueLimit].tau_max == tuple(robot.tau_max)
    assert built[JointSpeedLimit].v_max == tuple(robot.drive.max_speed)
    assert built[AccelLimit].qdd_max == tuple(robot.defaults.qdd_max)
    path = random_path(robot, 1733, style="sines")
    half = tuple(0.5 * robot.drive.max_speed)
    own = planners.make("time-optimal", N=400, servo_period=None, speed_limits=False,
                        constraints=(JointSpeedLimit(half),)).plan(path, robot)
    rated = planners.make("time-optimal", N=400, servo_period=None).plan(path, robot)
    dq = path.dh(own.s) * np.sqrt(own.b)[:, None]  # the link speeds at the grid points
    assert np.max(np.abs(dq) / np.array(half)) <= 1 + 1e-6
    assert np.max(np.abs(dq) / np.array(half)) > 1 - 1e-3  # it binds: the plan rides the halved limit
    assert own.t_f > rated.t_f
