"""A comparison you can trust: defaults without artifacts, ZOH-ATV, TV-LQR, coupling, the error
budget, the 2-DOF count."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import controllers
from conftest import THESIS, cli
from controllers.pwa import select_operating_points
from scenarios.coupling_ablation import ablation
from testbed import metrics, sim
from testbed.defaults import setup
from testbed.identify.home import rel_fro
from testbed.model.plant import EXACT, Plant
from testbed.model.robot import Robot
from testbed.reference import Reference
from testbed.studies import budget


@pytest.fixture(scope="module")
def st():
    return setup()


@pytest.mark.parametrize("name", ["pid", "atv", "pwa", "tvlqr"])
def test_default_controllers_track_their_own_model(st, name):
    """Must show 1: on the exact plant every default tracks within 0.25x the thesis's PID row (its joint
    entries in rad at the joint, on the motor side times G).

    (The thesis's literal ATV, ``atv-thesis``, is many times ATV there: its alpha answers the forward-Euler
    model's own error, README Findings.)"""
    ctl = controllers.make(name, st.robot, st.reference, velocity="exact")
    e = metrics.rms(sim.run(Plant(st.robot, EXACT), ctl, st.reference))["rms_theta"]
    ratio = e / THESIS.TABLE_5_1.motor_side("pid", st.robot.G)[:6]
    print(name, ratio.round(3))
    assert np.all(ratio <= 0.25), ratio


def test_thesis_atv_variant_carries_the_euler_artifact(st):
    """On the exact plant, where the ZOH ATV tracks its own model, the literal variant's alpha (the forward-Euler
    model's error) leaves a joint at several times ATV's error."""
    runs = {}
    for name in ("atv", "atv-thesis"):
        ctl = controllers.make(name, st.robot, st.reference, velocity="exact")
        runs[name] = metrics.rms(sim.run(Plant(st.robot, EXACT), ctl, st.reference))["rms_theta"]
    assert np.max(runs["atv-thesis"] / runs["atv"]) > 3.0, runs


def _feasible_reference(robot: Robot, H: int = 250, Ts: float = 1e-3) -> Reference:
    """A reference the rigid model follows exactly, torques held over each tick: integrated here by a
    classical RK4 at 64 steps per tick (the ZOH discretization's own ``rk4_tick`` takes 2, so the test
    measures that integrator's error too; sign friction makes adaptive integrators grind at the speed
    reversals)."""
    rm = robot.rigid
    t = Ts * np.arange(H)
    g = robot.tau_to_u(rm.g(robot.home_q))
    u = g[None] + 0.3 * robot.u_max[None] * np.sin(2 * np.pi * 1.5 * t)[:, None]
    x = np.empty((H, 2 * robot.n))
    x[0] = np.r_[robot.to_motor(robot.home_q), np.zeros(robot.n)]
    h = Ts / 64
    for k in range(H - 1):
        y = x[k]
        for _ in range(64):
            k1 = rm.f(y, u[k], None)
            k2 = rm.f(y + 0.5 * h * k1, u[k], None)
            k3 = rm.f(y + 0.5 * h * k2, u[k], None)
            k4 = rm.f(y + h * k3, u[k], None)
            y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[k + 1] = y
    n = robot.n
    return Reference(Ts=Ts, t=t, theta_d=x[:, :n], dtheta_d=x[:, n:], ddtheta_d=np.gradient(x[:, n:], Ts, axis=0),
                     u_d=u, u_hold=u, q_d=robot.to_link(x[:, :n]), H=H)


def test_zoh_atv_infeasibility_vanishes_on_an_exactly_feasible_reference(robot):
    """On ticks where no joint's speed reverses (sign friction is smooth there), ZOH's ``v_k, w_k`` vanish
    against the independent fine integration (measured 6e-12), while forward Euler's model error stays
    (>= 2.6e-3). At the reversals (the first ticks from rest) the two integrators resolve the sign switch
    differently (1.5e-2): a property of Coulomb friction at zero speed, not of the discretization."""
    ref = _feasible_reference(robot)
    zoh = controllers.make("atv", robot, ref, discretization="zoh")
    euler = controllers.make("atv", robot, ref, discretization="euler")
    v = ref.dtheta_d
    smooth = np.all((np.sign(v[:-1]) == np.sign(v[1:])) & (np.abs(v[:-1]) > 1e-3) & (np.abs(v[1:]) > 1e-3), axis=1)
    smooth = smooth[:len(zoh.vw)]
    assert smooth.sum() > 200
    print("ZOH |vw| max", np.abs(zoh.vw[smooth]).max(), "Euler min", np.abs(euler.vw[smooth]).max(1).min())
    assert np.max(np.abs(zoh.vw[smooth])) < 1e-9
    assert np.min(np.abs(euler.vw[smooth]).max(1)) > 1e-3


def test_tvlqr_gains_approach_zoh_atv_as_ts_shrinks(st):
    """ZOH-ATV's discrete LQR differs from the continuous one by O(Ts): the gap halves with Ts.

    Measured at k = 0: 0.131, 0.065, 0.032 (position gains) at Ts = 1, 0.5, 0.25 ms. Tolerance:
    each halving of Ts shrinks the gap by 0.4-0.6 (first order), and it is below 5 % at 0.25 ms."""
    gaps = []
    for Ts in (1e-3, 5e-4, 2.5e-4):
        ref = st.plan.sample(st.robot, Ts=Ts)
        a = controllers.make("atv", st.robot, ref, coupling="full")
        b = controllers.make("tvlqr", st.robot, ref, coupling="full")
        gaps.append(max(rel_fro(b.K_pos[0], a.K_pos[0]), rel_fro(b.K_vel[0], a.K_vel[0])))
    r1, r2 = gaps[1] / gaps[0], gaps[2] / gaps[1]
    assert 0.4 < r1 < 0.6 and 0.4 < r2 < 0.6, gaps
    assert gaps[2] < 0.05


@pytest.mark.parametrize("name", ["atv", "pwa", "tvlqr"])
def test_diagonal_coupling_applies_only_diagonal_entries(st, name):
    full = controllers.make(name, st.robot, st.reference, coupling="full")
    diag = controllers.make(name, st.robot, st.reference, coupling="diagonal")
    rng = np.random.default_rng(4)
    k = 700
    e, de = 1e-3 * rng.standard_normal(6), 1e-2 * rng.standard_normal(6)
    theta, dtheta = st.reference.theta_d[k] - e, diag.dtheta_ref[k] - de
    if name == "pwa":  # the region found for this state; same operating points in both
        diag.region = int(np.searchsorted(diag.op_index, k, side="right") - 1)  # where the run would be
        i = diag.find_region(np.concatenate([theta, dtheta]))
        assert i >= 0
        Kp, Kv, off = full.K_pos[i], full.K_vel[i], 0.0
    else:
        Kp, Kv = full.gains()[0][k], full.gains()[1][k]
        off = full.alpha_applied[k] if name == "atv" else 0.0
    if name == "pwa":
        diag.region = i
    u = diag(k, theta, dtheta)
    expect = diag.u_ff[k] - off + np.diag(Kp) * e + np.diag(Kv) * de
    assert np.allclose(u, expect, rtol=1e-12, atol=1e-12)
    assert np.count_nonzero(diag.gains()[0][0] - np.diag(np.diag(diag.gains()[0][0]))) == 0


def test_blocks_coupling_keeps_arm_and_wrist_apart(st):
    ctl = controllers.make("atv", st.robot, st.reference)  # default: blocks
    K1, K2 = ctl.gains()
    assert np.all(K1[:, :3, 3:] == 0) and np.all(K1[:, 3:, :3] == 0) and np.all(K2[:, :3, 3:] == 0)
    assert np.any(K1[:, :3, :3] != 0) and np.any(K1[:, 3:, 3:] != 0)


def test_diagonal_gains_match_pid(st):
    """gains="diagonal": position diagonals equal K_P; speed diagonals equal K_V where an LQR can
    have them, else (joint 4 here: PID's K_V4 = 0.062 is below the LQR floor) the weight is at its
    limit and the gain at the floor, above K_V."""
    from controllers.base import Q2_FLOOR

    pwa = controllers.make("pwa", st.robot, st.reference, gains="diagonal", coupling="full")
    kp, kv = np.diag(pwa.K_pos[0]), np.diag(pwa.K_vel[0])
    assert np.allclose(kp, pwa.K_P, rtol=1e-6)
    match = np.abs(kv / pwa.K_V - 1) < 1e-6
    floor = np.diag(pwa.Q)[6:] <= Q2_FLOOR
    assert np.all(match | (floor & (kv > pwa.K_V))), (kv, pwa.K_V)
    assert match.sum() >= 5
    print("speed gains at the floor:", np.flatnonzero(~match) + 1, kv[~match], pwa.K_V[~match])


def test_budget_first_step_is_a_direct_exact_run(st, tmp_path):
    data = budget.budget(["pid", "pwa"], tmp_path, seed=0, progress=False)
    assert data["steps"] == ["exact", "+delay", "+stiction", "+encoders", "+flexibility", "+model error"]
    for name in ("pid", "pwa"):
        ctl = controllers.make(name, st.robot, st.reference, velocity="exact")
        run = sim.run(Plant(st.robot, EXACT), ctl, st.reference)
        r = metrics.rms(run)
        assert data["controllers"][name]["rms_theta"][0] == r["rms_theta"].tolist()
        assert data["controllers"][name]["rms_xyz"][0] == r["rms_xyz"].tolist()
        # the last step is the default plant
        ctl2 = controllers.make(name, st.robot, st.reference)
        from testbed.defaults import default_plant
        r2 = metrics.rms(sim.run(default_plant(st.robot, 0), ctl2, st.reference))
        assert data["controllers"][name]["rms_theta"][-1] == r2["rms_theta"].tolist()


def test_budget_cli_json_and_png(tmp_path):
    png = tmp_path / "b.png"
    r = cli("budget", "--controllers", "pid", "--png", str(png), "--out", str(tmp_path / "c"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert len(d["controllers"]["pid"]["rms_theta"]) == 6 and len(d["controllers"]["pid"]["rms_theta"][0]) == 6
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def ablation_finding(tmp_path_factory):
    return ablation([0], str(tmp_path_factory.mktemp("ablation")))["finding"]


def test_coupling_ablation_finding(ablation_finding):
    """The ablation of the MIMO trackers' coupling (identified model, seed 0): with the thesis's full coupling the
    arm joints are worse than PID's (this round's plant: up to 1.63x on joints 1-3)."""
    for m, f in ablation_finding.items():
        print(m, f)
        assert max(f["arm_full_over_pid"]) > 1.5


@pytest.mark.xfail(strict=True, reason="measured on the plant identified jointly with the travel times on issue 51's "
                   "path: dropping the wrist-to-arm gains removes none of ATV's arm-joint error (0 %; round 4's plant: "
                   "39 %) and leaves joint 2 at 2.22x PID's: the arm joints' error is the model error's (mostly "
                   "friction), not the coupling's (docs/budget.md, the ablation block)")
def test_dropping_the_wrist_to_arm_gains_removes_the_arm_joints_error(ablation_finding):
    for f in ablation_finding.values():
        assert f["arm_error_removed_by_blocks"] > 0.2
        assert max(f["arm_blocks_over_pid"]) < 1.25


@pytest.mark.parametrize("args, needle", [
    (["-o", "atv.nope=1"], "has no option"),
    (["-o", "atv.coupling=foo"], "coupling must be one of"),
    (["-o", "pid.coupling=blocks"], "has no option"),
    (["-o", "atv.discretization=rk"], "discretization must be one of"),
    (["-o", "atv"], "CTL.FIELD=VALUE"),
])
def test_bad_options_exit_2(args, needle):
    r = cli("simulate", "--controller", args[1].split(".")[0].split("=")[0] if "." in args[1] else "pid", *args)
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and r.stderr.strip().count("\n") == 0, r.stderr


def _textbook_2dof_count(convention: str) -> int:
    """Operating points of an independent 2-DOF arm (Kelly, Santibanez and Loria's M, C, g with the
    thesis's values), linearized by central differences. ``convention``: ``"kelly"`` (q from the downward
    vertical, gravity in sin q, the thesis's source) or ``"horizontal"`` (q = 0 horizontal, gravity in cos q)."""
    m1, m2, l1, lc1, lc2, I1, I2, d1, d2, g = 6.5225, 2.0458, 0.26, 0.0983, 0.0229, 0.1213, 0.0116, 0.05, 0.01, 9.81

    def M(q):
        c2 = np.cos(q[1])
        a = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
        b = m2 * (lc2**2 + l1 * lc2 * c2) + I2
        return np.array([[a, b], [b, m2 * lc2**2 + I2]])

    def h(q, dq):
        hh = -m2 * l1 * lc2 * np.sin(q[1])
        trig = np.sin if convention == "kelly" else np.cos
        G = g * np.array([(m1 * lc1 + m2 * l1) * trig(q[0]) + m2 * lc2 * trig(q[0] + q[1]),
                          m2 * lc2 * trig(q[0] + q[1])])
        return np.array([2 * hh * dq[0] * dq[1] + hh * dq[1] ** 2, -hh * dq[0] ** 2]) + G + [d1 * dq[0], d2 * dq[1]]

    def f(x, u):
        return np.r_[x[2:], np.linalg.solve(M(x[:2]), u - h(x[:2], x[2:]))]

    b, c, w = np.array([np.pi / 4, np.pi / 3]), np.array([np.pi / 9, np.pi / 6]), np.array([2.0, 1.0])
    t = 1e-3 * np.arange(3001)
    E = 1 - np.exp(-2 * t**3)
    dE = 6 * t**2 * np.exp(-2 * t**3)
    ddE = (12 * t - 36 * t**4) * np.exp(-2 * t**3)
    s, cs = np.sin(w * t[:, None]), np.cos(w * t[:, None])
    q = (b + c * s) * E[:, None]
    dq = (b + c * s) * dE[:, None] + c * w * cs * E[:, None]
    ddq = (b + c * s) * ddE[:, None] + 2 * c * w * cs * dE[:, None] - c * w**2 * s * E[:, None]
    A, B = np.zeros((len(t), 4, 4)), np.zeros((len(t), 4, 2))
    for k in range(len(t)):
        x, u = np.r_[q[k], dq[k]], M(q[k]) @ ddq[k] + h(q[k], dq[k])
        for i in range(4):
            e = np.zeros(4)
            e[i] = 1e-6
            A[k][:, i] = (f(x + e, u) - f(x - e, u)) / 2e-6
        for i in range(2):
            e = np.zeros(2)
            e[i] = 1e-6
            B[k][:, i] = (f(x, u + e) - f(x, u - e)) / 2e-6
    return len(select_operating_points(A, B, 0.01))


def test_2dof_operating_points_match_an_independent_textbook_model():
    """The 2-DOF study's L equals an independent implementation of Kelly et al.'s arm (the thesis's
    ref. [15], gravity in sin q), and differs from the horizontal textbook convention's (the round-2 model)."""
    from scenarios.toys import study

    L = study("2dof")["L"]
    print("L", L, "kelly", _textbook_2dof_count("kelly"), "horizontal", _textbook_2dof_count("horizontal"))
    assert L == _textbook_2dof_count("kelly")
    assert _textbook_2dof_count("horizontal") != L


def test_reference_arrays_are_read_only_and_not_shared(st):
    """A controller (or a user) cannot change the reference under another: writing into any array raises,
    and the arrays are the Reference's own copies (a caller's array edited afterwards changes nothing)."""
    ref = st.reference
    for name in ("t", "theta_d", "dtheta_d", "ddtheta_d", "u_d", "u_hold", "q_d"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(ref, name)[0, ...] = 1.0
    mine = ref.theta_d.copy()
    r2 = replace(ref, theta_d=mine)
    mine[:] = 0.0
    assert np.array_equal(r2.theta_d, ref.theta_d)
    ctl = controllers.make("pid", st.robot, ref, velocity="exact")
    run1 = sim.run(Plant(st.robot, EXACT), ctl, ref)
    assert np.array_equal(ref.theta_d, r2.theta_d)  # a run leaves it as it was
    assert np.isfinite(run1.theta).all()
