"""Issue: joint paths and the convex near time-optimal planners."""

from __future__ import annotations

import json

import numpy as np
import pytest

import planners
from conftest import cli
from planners.convex import accel_profile, full_model_torque
from planners.peers import toppra_time
from testbed.errors import ConfigError, PathError, PlanningError
from testbed.path import CartesianPath, JointPath, default_cartesian_path, joint_path_from_cartesian
from testbed.path.random import random_path

VARIANTS = ["time-optimal", "accel", "jerk"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_exactness_at_1200(plan_of, robot, variant):
    p = plan_of(variant)
    assert p.N == 1200
    assert p.gap_c_sqrt_b <= 1e-6
    assert p.feas_residual <= 1e-6 * robot.tau_max.max()
    assert np.all(np.abs(p.tau) <= robot.tau_max * (1 + 1e-6))
    # the plan's tau is the real torque with s_dot = sqrt(b): recomputed here by RNEA on the
    # motion itself (q, dq, ddq at the grid), not through the planner's coefficients a1..a4
    rm = robot.rigid
    q, dh, ddh = p.path.h(p.s), p.path.dh(p.s), p.path.ddh(p.s)
    dq, ddq = dh * np.sqrt(p.b)[:, None], ddh * p.b[:, None] + dh * p.a[:, None]
    for k in range(1, p.N - 1, 7):
        tau = rm.rnea(q[k], dq[k], ddq[k], friction=False) + rm.D_v * dq[k] + rm.F_C * np.sign(dh[k])
        assert np.allclose(tau, p.tau[k], rtol=0, atol=1e-9 * robot.tau_max.max()), k


def test_variant_relations(plan_of, robot, path):
    pure, accel = plan_of("time-optimal"), plan_of("accel")
    jerk0 = plan_of("jerk", lam=0.0)
    # lam = 0 is the accel variant solved the same way (the SOCP; accel's default is reachability)
    accel_socp = planners.make("accel", method="socp").plan(path, robot)
    assert jerk0.t_f == pytest.approx(accel_socp.t_f, rel=1e-6)
    tfs = [plan_of("jerk", lam=lam).t_f for lam in (0.0, 0.004, 0.02, 0.1)]
    assert all(b > a for a, b in zip(tfs, tfs[1:])), tfs
    assert pure.t_f <= accel.t_f <= plan_of("jerk").t_f


@pytest.mark.parametrize("variant", VARIANTS)
def test_grid_convergence(plan_of, variant):
    a, b = plan_of(variant, 1200), plan_of(variant, 4800)
    assert abs(a.t_f - b.t_f) / b.t_f < 0.01, (a.t_f, b.t_f)


def test_accel_profile_is_zero_at_the_ends_and_leaves_rest_in_finite_time(plan_of, robot, path):
    p = plan_of("accel")
    cfg = p.config
    qm = np.asarray(cfg.qdd_max)
    # the motion leaving (and reaching) rest: within the profile of the end segment, which vanishes with it;
    # reachability (constant pseudo-acceleration per segment) on its graded ends: under 5 % of qdd_max
    for q in (p, planners.make("accel", method="socp").plan(path, robot)):
        end_prof = accel_profile(q.s[[1, -2]], cfg)
        assert np.all(np.abs(q.ddq[[0, -1]]) <= end_prof[:, None] * qm * (1 + 1e-6)), q.status
    assert np.all(np.abs(p.ddq[[0, -1]]) < 0.05 * qm)
    assert accel_profile(np.array([0.0, 1.0]), cfg).tolist() == [0.0, 0.0]
    # linear ramp (literal Fig. 3.1): t_f grows with N; the cube-root ramp converges
    lin = [planners.make("accel", ramp="linear", N=n).plan(p.path, robot).t_f for n in (300, 1200)]
    cbrt = [plan_of("accel", n).t_f for n in (300, 1200)]
    assert (lin[1] - lin[0]) / lin[0] > 3 * abs(cbrt[1] - cbrt[0]) / cbrt[0]


@pytest.mark.parametrize(("seed", "variant"), [(11, "jerk"), (12, "accel")])
def test_the_linear_ramp_is_a_grid_constraint_and_the_torques_keep_the_servo_rate(robot, seed, variant):
    """ramp="linear" (the thesis's eq. 3.4): the profile holds at every grid point (zero acceleration at both
    ends, to the solver's tolerance), the 1 kHz feedforward keeps the torque limits, and the plan checked at
    the servo rate is within 0.5 % of the grid-only plan (measured: 0.01-0.05 % on seeds 11-13; read at the
    servo samples the linear ramp cost the default path 3 %)."""
    jp = random_path(robot, seed, style="waypoints")
    kw = {"ramp": "linear", "method": "socp", "speed_limits": False} | ({"lam": 0.02} if variant == "jerk" else {})
    grid = planners.make(variant, servo_period=None, **kw).plan(jp, robot)
    p = planners.make(variant, servo_period=1e-3, **kw).plan(jp, robot)
    qm = np.asarray(p.config.qdd_max)
    prof = accel_profile(p.s, p.config)[:, None] * qm
    inner = slice(1, len(p.s) - 1)
    assert np.all(np.abs(p.ddq[inner]) <= prof[inner] * (1 + 1e-6) + 1e-9 * qm)
    assert np.all(np.abs(p.ddq[[0, -1]]) <= 1e-6 * qm)
    assert np.max(np.abs(p.sample(robot, 1e-3).u_d) / robot.u_max) <= 1 + 1e-6
    assert grid.t_f <= p.t_f <= 1.005 * grid.t_f


@pytest.mark.parametrize("which", ["default", 11, 12, 13])
def test_peer_agreement_with_toppra(robot, path, which):
    pytest.importorskip("toppra")
    jp = path if which == "default" else random_path(robot, which, style="waypoints")
    # like for like: both grid-only (toppra does not check between its grid points)
    ours = planners.make("time-optimal", viscous=False, N=1200, servo_period=None).plan(jp, robot).t_f
    peer = toppra_time(jp, robot, 1200)
    assert abs(ours - peer) / peer < 0.005, (ours, peer)


def test_viscous_friction_matters(plan_of, robot):
    p = plan_of("time-optimal", viscous=False)
    ratio = np.max(np.abs(full_model_torque(p, robot)) / robot.tau_max)
    print(f"plan without viscous friction needs {100 * (ratio - 1):.1f} % more torque than allowed")
    assert ratio > 1.02
    assert p.t_f < plan_of("time-optimal").t_f


def test_reference_is_consistent_and_feasible(plan_of, robot):
    p = plan_of("jerk")
    ref = p.sample(robot)
    H, Ts = ref.H, ref.Ts
    assert H == int(np.floor(p.t_f / Ts)) + 1
    # exact dynamic feasibility of u_d with respect to the rigid model at every sample
    q, dq, ddq = ref.q_d[:H], robot.to_link(ref.dtheta_d[:H]), robot.to_link(ref.ddtheta_d[:H])
    rm = robot.rigid
    for k in range(1, H - 1, 97):
        tau = rm.rnea(q[k], dq[k], ddq[k], friction=False) + rm.D_v * dq[k] + rm.F_C * np.sign(dq[k])
        assert np.allclose(robot.u_to_tau(ref.u_d[k]), tau, rtol=0, atol=1e-9)
    # speeds are derivatives of the angles (central differences, O(Ts^2))
    fd = (ref.theta_d[2:H] - ref.theta_d[: H - 2]) / (2 * Ts)
    scale = np.abs(ref.dtheta_d[:H]).max(0)
    assert np.max(np.abs(fd - ref.dtheta_d[1 : H - 1]) / scale) < 2e-3
    # between grid points too: the planner repairs the plan at the servo rate (issue 13)
    assert np.max(np.abs(ref.u_d) / robot.u_max) <= 1 + 1e-6
    assert np.max(np.abs(ref.u_hold) / robot.u_max) <= 1 + 1e-6
    # the plan's grid torque and the sampled torque agree at the grid times
    assert np.all(np.diff(p.t) > 0) and p.t[-1] == pytest.approx(p.t_f)


def test_default_path_moves_all_joints_away_from_singularity(path):
    q = path.h(np.linspace(0, 1, 1200))
    assert np.all(q.max(0) - q.min(0) > 0.5)
    assert np.min(np.abs(q[:, 4])) > 0.3  # q5 = 0 is the wrist singularity
    assert np.allclose(q[0], q[-1], atol=1e-9)


def test_torque_limits_below_gravity_name_joint_and_s(robot, path):
    tm = robot.tau_max.copy()
    tm[1] = 100.0
    with pytest.raises(PlanningError, match=r"joint 2 .* s = "):
        planners.make("time-optimal", tau_max=tuple(tm), N=200).plan(path, robot)


def test_bad_paths():
    s = np.linspace(0, 1, 20)
    q = np.zeros((20, 6))
    with pytest.raises(PathError, match=r"q: sample 6, joint 1 is nan: not finite"):
        JointPath.from_samples(s, np.where(np.arange(20)[:, None] == 5, np.nan, q))
    s2 = s.copy()
    s2[4] = s2[6]
    with pytest.raises(PathError, match="increase strictly"):
        JointPath.from_samples(s2, q)
    with pytest.raises(PathError, match="at least"):
        JointPath.from_samples(s[:3], q[:3])


def test_bad_planner_config(robot, path):
    with pytest.raises(ConfigError, match=r"grid points N must be"):  # validated by make(), before any work
        planners.make("jerk", N=5)
    with pytest.raises(ConfigError, match="lam"):
        planners.make("jerk", lam=-0.1).plan(path, robot)
    with pytest.raises(ConfigError, match="lam"):
        planners.make("jerk", lam=float("nan")).plan(path, robot)
    with pytest.raises(ConfigError, match="unknown planner"):
        planners.make("fastest")


def test_unreachable_cartesian_point_is_named(robot):
    base = default_cartesian_path(robot)
    p = base.p_ctrl.copy()
    p[16] = [3.0, 0.0, 1.0]  # 3 m away: beyond the reach
    bad = CartesianPath(base.s_ctrl, p, base.euler_ctrl, base.R_base)
    with pytest.raises(PathError, match=r"unreachable Cartesian point at s = 0\.\d+, TCP"):
        joint_path_from_cartesian(robot, bad, 200)


@pytest.mark.parametrize("args, needle", [
    (["plan", "--lam", "-1"], "lam"), (["plan", "--grid-points", "5"], "grid points N must be"),
    (["plan", "--variant", "x"], "invalid choice")])
def test_plan_cli_bad_input_exit_2(args, needle):
    r = cli(*args)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr


def test_plan_cli_json():
    r = cli("plan", "--variant", "time-optimal", "--grid-points", "600", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("t_f", "solve_s", "n", "gap_c_sqrt_b", "feas_residual"):
        assert k in d
    assert d["n"] == 600 and d["gap_c_sqrt_b"] <= 1e-6


@pytest.mark.slow
def test_sweep_lambda_cli(tmp_path):
    """Thesis Table 3.1: t_f rises with lambda, strongly at the top of the range.

    How closely t_f / t_f(0) follows the thesis's curve is a validation number (README): within
    10 % on the round-1 estimate, up to 12 % (lambda = 0.1) on the identified model."""
    png = tmp_path / "sweep.png"
    r = cli("sweep", "lambda", "--json", "--png", str(png))
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    tf = np.array([row["t_f"] for row in rows])
    thesis = np.array([row["thesis_t_f"] for row in rows])
    assert np.all(np.diff(tf) > 0)
    print("t_f / t_f(0):", (tf / tf[0]).round(3), "thesis:", (thesis / thesis[0]).round(3))
    assert tf[-1] / tf[0] > 2.0 and thesis[-1] / thesis[0] > 2.0
    assert png.stat().st_size > 0


def test_exactness_reads_c_above_sqrt_b_as_the_cone_s_residual_not_a_gap(robot, path):
    """A plan nearly at rest mid-path (sqrt(b) = 0.01): c above sqrt(b) by 4.5e-6 is a cone residual
    c^2 - b of 9e-8 (accepted, the solver's tolerance), c below sqrt(b) by 2e-6 is a relaxation gap (refused), and
    a cone residual of 2e-6 where b is large is refused too. Against hand values of the three measures."""
    from planners.grid import make_grid
    from planners.measures import exactness

    p = planners.make("time-optimal").plan(path, robot)  # for its grid on the default path
    g = make_grid(path, robot, p.s, planners.make("time-optimal").constraints_for(robot), True, True)
    b = np.full(len(p.s), 1e-4)
    a = np.zeros_like(b)
    for c_shift, ok, gap, cone in ((4.5e-6, True, 0.0, (0.01 + 4.5e-6) ** 2 - 1e-4),
                                   (-2e-6, False, 2e-6, 0.0)):
        c = np.sqrt(b) + c_shift
        m = exactness(g, a, b, c)
        assert m["gap"] == pytest.approx(gap, abs=1e-15) and m["cone"] == pytest.approx(cone, rel=1e-9)
        assert m["ok"] is (ok and m["ratio"] <= 1 + 1e-6), m
    big = np.full(len(p.s), 4.0)
    m = exactness(g, a, big, np.sqrt(big + 2e-6))
    assert m["cone"] == pytest.approx(2e-6, rel=1e-6) and not m["ok"]
    # a restored point's rows read the tangent of sqrt(b), not c: its c below sqrt(b) is no gap; the points
    # not restored keep theirs
    c = np.sqrt(b) - 2e-6
    restored = np.zeros(len(b), bool)
    restored[: len(b) // 2] = True
    assert exactness(g, a, b, c, restored)["gap"] == pytest.approx(2e-6, abs=1e-15)
    c[len(b) // 2:] = np.sqrt(b[len(b) // 2:])
    m = exactness(g, a, b, c, restored)
    assert m["gap"] == 0.0 and m["ok"] is (m["ratio"] <= 1 + 1e-6)
