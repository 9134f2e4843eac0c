"""Flexible-joint-aware references: TCP error, an analytic single joint, limits, bad input."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

import controllers
from conftest import cli, m16ib_defaults, m16ib_text
from testbed import metrics, sim
from testbed.defaults import setup
from testbed.errors import TrajectoryError
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.reference.flexible import deflection, flexible_reference

# one flexible joint: a pendulum link on a spring, its rotor driven through gear G (Spong's model)
SPONG = """<mujoco><compiler angle="radian"/><option timestep="0.0001" integrator="RK4"/>
<custom><numeric name="max_speed" data="20"/></custom>
<worldbody>
  <body name="rotor1"><inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
    <joint name="theta1" type="hinge" axis="0 1 0" armature="{Jm}"/></body>
  <body name="link1"><inertial pos="0 0 -{l}" mass="{mass}" diaginertia="{Ic} {Ic} {Ic}"/>
    <joint name="q1" type="hinge" axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0 0 -{l}" size="0.02"/>
    <site name="tcp" pos="0 0 -{l}"/></body>
</worldbody>
<tendon><fixed name="spring1" stiffness="{K}" damping="{D}" springlength="0">
  <joint joint="q1" coef="1"/><joint joint="theta1" coef="{c}"/></fixed></tendon>
<actuator><motor name="u1" joint="theta1" gear="1" ctrlrange="-100 100"/></actuator>
<sensor><jointpos name="enc_pos1" joint="theta1"/><jointvel name="enc_vel1" joint="theta1"/>
  <framepos name="tcp_pos" objtype="site" objname="tcp"/></sensor>
<keyframe><key name="home" qpos="0 0"/></keyframe></mujoco>"""
JM, G, K, D, MASS, L, IC = 5e-4, 50.0, 2e4, 5.0, 10.0, 0.3, 0.05


@pytest.fixture(scope="module")
def spong(tmp_path_factory):
    p = tmp_path_factory.mktemp("spong") / "spong.xml"
    p.write_text(SPONG.format(Jm=JM, l=L, mass=MASS, Ic=IC, K=K, D=D, c=-1 / G))
    return Robot.load(p)


def _motion(t):
    """A swing to 0.6 rad in 2 s (quintic: zero speed and acceleration at both ends), then rest."""
    T = 2.0
    s = np.clip(np.asarray(t) / T, 0, 1)
    p = 10 * s**3 - 15 * s**4 + 6 * s**5
    dp = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    ddp = (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return 0.6 * p[:, None], 0.6 * dp[:, None], 0.6 * ddp[:, None], np.sign(dp)[:, None]


def _motion7(t):
    """The same swing with zero speed, acceleration and jerk at both ends (septic), then rest."""
    T = 2.0
    s = np.clip(np.asarray(t) / T, 0, 1)
    p = 35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7
    dp = (140 * s**3 - 420 * s**4 + 420 * s**5 - 140 * s**6) / T
    ddp = (420 * s**2 - 1680 * s**3 + 2100 * s**4 - 840 * s**5) / T**2
    return 0.6 * p[:, None], 0.6 * dp[:, None], 0.6 * ddp[:, None], np.sign(dp)[:, None]


def _track(robot, ref, kp=50.0, kv=1.0):
    ctl = controllers.make("pid", robot, ref, K_P=(kp,), K_V=(kv,), K_I=(0.0,), velocity="exact")
    plant = Plant(robot, PlantConfig(perturb=False, encoder_bits=None, velocity="exact"))
    return sim.run(plant, ctl, ref)


def test_spong_joint_tracks_the_flexible_reference_analytic_deflection(spong):
    """Stiff PD on the flexible reference: link error <= 1e-4 rad. On the rigid reference the link
    hangs off by the static deflection, analytically m g l sin(q) / K at rest."""
    from testbed.reference import reference_from_trajectory

    flex = flexible_reference(spong, _motion, 2.0, 1e-3, hold=0.5)
    rigid = reference_from_trajectory(spong, _motion, 2.0, 1e-3, hold=0.5)
    rf, rr = _track(spong, flex), _track(spong, rigid)
    e_flex = np.abs(rf.q[:, 0] - flex.q_d[:, 0])
    assert e_flex.max() <= 1e-4, e_flex.max()
    # at rest in the hold (t = 2.3 s, q = 0.6 rad)
    k = int(round(2.3 / 1e-3))
    static = MASS * 9.81 * L * np.sin(0.6) / K
    assert np.isclose(deflection(spong, flex)[k, 0], static, rtol=1e-3)
    assert np.isclose(rigid.q_d[k, 0] - rr.q[k, 0], static, rtol=0.05)  # the link sags by it


def test_flexible_reference_halves_pid_tcp_error():
    """Flexible plant without mismatch: PID's TCP RMS norm under the flexible reference <= 0.5x the
    rigid reference's (measured about 0.1x); on the default plant it is reported (README)."""
    out = {}
    for kind in ("rigid", "flexible"):
        st = setup(reference=kind)
        run = sim.run(Plant(st.robot, PlantConfig(perturb=False)), controllers.make("pid", st.robot, st.reference),
                      st.reference)
        out[kind] = float(np.linalg.norm(metrics.rms(run)["rms_xyz"]))
    print("PID TCP RMS norm (mm):", {k: round(1e3 * v, 4) for k, v in out.items()})
    assert out["flexible"] <= 0.5 * out["rigid"]


def test_flexible_feedforward_within_limits_when_planned_with_margin():
    """Where the rigid plan saturates, the flexible feedforward adds the rotor's share of the
    deflection's acceleration: it exceeds u_max by a fraction of a percent. Planned with the
    1 % torque margin of ``FLEX_MARGIN``, the 1 kHz flexible feedforward stays within the limits."""
    import planners
    from testbed.reference.flexible import FLEX_MARGIN

    st = setup(duration="planned")  # the plan at its own limits (the thesis duration slows it well inside them)
    over = np.abs(st.plan.sample(st.robot, flexible=True).u_d).max(0) / st.robot.u_max
    print("flexible feedforward / u_max on the unmargined plan:", over.round(5))
    assert over.max() < 1 + FLEX_MARGIN, over
    from testbed.defaults.setup import robot_plan_options

    plan = planners.make("jerk", lam=0.02, N=1200, tau_max=tuple((1 - FLEX_MARGIN) * st.robot.tau_max),
                         **robot_plan_options(st.robot, "jerk")).plan(st.path, st.robot)
    ref = plan.sample(st.robot, flexible=True)
    flex = setup(reference="flexible", duration="planned")  # the default study plans with the margin
    assert np.isclose(flex.plan.t_f, plan.t_f, rtol=1e-9)
    for u in (ref.u_d, ref.u_hold):
        assert np.all(np.abs(u) <= st.robot.u_max * (1 + 1e-6)), (np.abs(u).max(0) / st.robot.u_max)


def test_flexible_reference_on_a_model_without_springs_is_refused(tmp_path):
    text = m16ib_text()
    i = text.index('name="spring3"')
    j = text.index('stiffness="', i) + len('stiffness="')
    k = text.index('"', j)
    p = tmp_path / "nospring.xml"
    p.write_text(text[:j] + "0" + text[k:])
    m16ib_defaults(tmp_path)
    # a model file without a spring is refused at load, naming the tendon and the value
    r = cli("simulate", "--model", str(p), "--reference", "flexible")
    assert r.returncode == 2 and "spring3" in r.stderr and "stiffness='0'" in r.stderr
    assert r.stderr.strip().count("\n") == 0
    # a model built in memory without one reaches the flexible reference's own check
    import copy

    m = copy.deepcopy(Robot.load().mj_model)
    m.tendon_stiffness[2] = 0.0
    robot = Robot(m, p)
    from testbed.reference.flexible import check_springs

    with pytest.raises(TrajectoryError, match=r"joint\(s\) \[3\]"):
        check_springs(robot)


def test_flexible_reference_cli_and_controllers(tmp_path):
    r = cli("simulate", "--controller", "pwa", "--reference", "flexible", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["reference"] == "flexible"
    st = setup(reference="flexible")
    for name in ("atv", "tvlqr"):  # every controller takes it unchanged
        ctl = controllers.make(name, st.robot, st.reference)
        assert np.all(np.isfinite(ctl.gains()[0]))


def test_mujoco_rotor_model_agrees_with_reference_torque(spong):
    """The flexible reference's torque drives the rotor along theta_d open loop (an independent check of
    u_d against MuJoCo's dynamics): error < 1e-5 rad over 0.2 s. The motion starts with zero jerk, so the
    spring's smoothed torque is the link's own and the link follows the plan too."""
    ref = flexible_reference(spong, _motion7, 2.0, 1e-3, hold=0.0)
    m = spong.mj_model
    d = mujoco.MjData(m)
    d.qpos[spong.theta_adr] = ref.theta_d[0]
    d.qpos[spong.q_adr] = ref.q_d[0]
    err = 0.0
    steps = int(round(1e-3 / m.opt.timestep))
    for k in range(200):
        d.ctrl[0] = ref.u_hold[k, 0]
        mujoco.mj_step(m, d, nstep=steps)
        err = max(err, abs(d.qpos[spong.theta_adr[0]] - ref.theta_d[k + 1, 0]) / G)
    assert err < 1e-5, err


def _consistency(ref):
    """Largest |central difference of theta_d - dtheta_d| per joint over the moving ticks, as a fraction of
    the joint's peak speed, and of ddtheta_d against the difference of dtheta_d."""
    d = (ref.theta_d[2:] - ref.theta_d[:-2]) / (2 * ref.Ts)
    dd = (ref.dtheta_d[2:] - ref.dtheta_d[:-2]) / (2 * ref.Ts)
    peak_v = np.abs(ref.dtheta_d).max(0)
    peak_a = np.abs(ref.ddtheta_d).max(0)
    return (np.abs(d - ref.dtheta_d[1:-1]).max(0) / peak_v, np.abs(dd - ref.ddtheta_d[1:-1]).max(0) / peak_a)


@pytest.mark.parametrize("which", ["default", "spong"])
def test_flexible_reference_is_self_consistent_and_holds_still(which, spong):
    """Issue 22: the speed is the derivative of the angle (central differences, 1 % of the peak speed),
    the reference starts at rest, and theta_d does not move during the hold (on the default study and on
    an analytic single joint; on the analytic one the acceleration is consistent too, 2 % of its peak)."""
    if which == "default":
        s = setup(reference="flexible")
        ref, rigid = s.reference, setup().reference
    else:
        ref = flexible_reference(spong, _motion, 2.0, 1e-3, hold=0.5)
        rigid = None
    v, a = _consistency(ref)
    print(which, "speed consistency", v.round(5), "acceleration consistency", a.round(5))
    assert v.max() <= 0.01
    if rigid is None:  # the analytic motion is smooth: its acceleration is consistent too
        assert a.max() <= 0.02
    else:  # the plan's own acceleration steps (where a bound switches) pass into theta_d; reported only
        print("rigid reference's acceleration consistency", _consistency(rigid)[1].round(5))
    H = ref.H
    assert np.all(ref.theta_d[H:] == ref.theta_d[-1]) and np.all(ref.dtheta_d[H:] == 0.0)
    assert np.all(ref.dtheta_d[0] == 0.0)  # at rest; the plan itself starts at full acceleration
    # the spring torque the deflection delivers is the smoothed link torque to the second-order damping term
    from testbed.reference.flexible import spring_remainder

    robot = spong if which == "spong" else setup().robot
    # a fraction of a percent of the spring torque (measured: 1.1e-3, joint 3, on the default study's plan with the
    # thesis's linear ramps, which this bound of 1e-3 held before they came)
    assert spring_remainder(robot, ref).max() < 2e-3
