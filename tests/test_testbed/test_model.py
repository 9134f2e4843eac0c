"""Issue: the plant model, its rigid twin, and the skeleton."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from conftest import cli, m16ib_text, rel_err
from testbed.errors import ModelError
from testbed.model.mjutil import full_inertia, warning_count
from testbed.model.plant import EXACT, Plant
from testbed.model.robot import Robot

# Thesis Table A.1, standard DH: (alpha, a, theta offset, d)
DH = [(np.pi / 2, 0.15, 0.0, 0.65), (0.0, 0.77, np.pi / 2, 0.0), (np.pi / 2, 0.10, 0.0, 0.0),
      (-np.pi / 2, 0.0, 0.0, 0.74), (np.pi / 2, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.10)]


def dh_flange(q: np.ndarray) -> np.ndarray:
    """Independent forward kinematics: T_0^6 from the DH table, 4x4."""
    T = np.eye(4)
    for (alpha, a, off, d), qi in zip(DH, q):
        th = qi + off
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                          [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def test_forward_kinematics_matches_dh_table(robot):
    rng = np.random.default_rng(1)
    m = robot.mj_model
    d = mujoco.MjData(m)
    pb, fs = m.body("payload").id, m.site("flange").id
    # the payload frame is DH frame 6 (the flange), so the TCP site position is its offset in frame 6
    assert np.allclose(m.site_pos[fs], m.body_pos[pb]) and np.allclose(m.site_quat[fs], m.body_quat[pb])
    p_tcp = m.site_pos[m.site("tcp").id]
    for q in [robot.home_q] + [rng.uniform(-1.5, 1.5, 6) for _ in range(20)]:
        T = dh_flange(q)
        expect_flange, expect_tcp = T[:3, 3], T[:3, 3] + T[:3, :3] @ p_tcp
        f_pin, R_pin = robot.rigid.frame_pose(q, "flange")
        assert np.allclose(f_pin, expect_flange, atol=1e-9, rtol=0)
        assert np.allclose(R_pin, T[:3, :3], atol=1e-9, rtol=0)
        assert np.allclose(robot.rigid.tcp(q), expect_tcp, atol=1e-9, rtol=0)
        d.qpos[robot.q_adr] = q
        d.qpos[robot.theta_adr] = robot.G * q
        mujoco.mj_kinematics(m, d)
        assert np.allclose(d.site("tcp").xpos, expect_tcp, atol=1e-9, rtol=0)
    # world frame = DH frame 0: joint 2 sits 0.65 m up
    assert np.isclose(dh_flange(np.zeros(6))[2, 3], robot.rigid.frame_pose(np.zeros(6), "flange")[0][2], atol=1e-12)


def _rigid_mj(robot):
    p = Plant(robot, EXACT)
    return p.model, mujoco.MjData(p.model)


def test_rigid_limit_pinocchio_matches_mujoco(robot):
    """Rigid variant (compliance removed, armature G^2 J_m): M, bias and inverse dynamics agree."""
    m, d = _rigid_mj(robot)
    m.dof_frictionloss[:] = 0.0  # Coulomb is a constraint in MuJoCo; compared separately below
    rm = robot.rigid
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(np.maximum(robot.q_range[:, 0], -2) * 0.9, np.minimum(robot.q_range[:, 1], 2) * 0.9)
        dq, ddq = rng.uniform(-2, 2, 6), rng.uniform(-10, 10, 6)
        d.qpos[:], d.qvel[:] = q, dq
        mujoco.mj_forward(m, d)
        d.qacc[:] = ddq
        assert rel_err(rm.M(q), full_inertia(m, d)) < 1e-8
        assert rel_err(rm.Cdq(q, dq) + rm.g(q), d.qfrc_bias) < 1e-8
        mujoco.mj_inverse(m, d)
        tau = rm.rnea(q, dq, ddq, friction=False) + rm.D_v * dq  # viscous is MuJoCo's joint damping
        assert rel_err(tau, d.qfrc_inverse) < 1e-8


def test_flexible_model_link_block_matches_rigid_twin(robot):
    """Link block of the 12-DOF plant equals pinocchio without armature; the 1e-9 kg rotors set the floor."""
    m = robot.mj_model
    d = mujoco.MjData(m)
    model = pin.buildModelFromXML(robot.urdf)
    data = model.createData()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, dq = rng.uniform(-2, 2, 6), rng.uniform(-2, 2, 6)
        d.qpos[robot.q_adr], d.qpos[robot.theta_adr] = q, robot.G * q
        d.qvel[robot.q_dof], d.qvel[robot.theta_dof] = dq, robot.G * dq
        mujoco.mj_forward(m, d)
        Mp = pin.crba(model, data, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert rel_err(Mp, full_inertia(m, d)[np.ix_(robot.q_dof, robot.q_dof)]) < 1e-8
        assert rel_err(pin.nonLinearEffects(model, data, q, dq), d.qfrc_bias[robot.q_dof]) < 1e-8


def test_coulomb_friction_while_sliding(robot):
    """MuJoCo's friction-loss constraint, once sliding, is exactly the model's F_C sign(dq)."""
    p = Plant(robot, rigid=True, perturb=False)
    m, d = p.model, mujoco.MjData(p.model)
    d.qpos[:] = robot.home_q
    d.qvel[:] = np.array([0.5, -0.4, 0.3, -0.2, 0.6, -0.7])
    mujoco.mj_forward(m, d)
    assert np.allclose(d.qfrc_constraint, -robot.rigid.F_C * np.sign(d.qvel), rtol=1e-9, atol=0)


def test_urdf_loads_in_yourdfpy_with_same_kinematics(robot, tmp_path):
    import yourdfpy

    f = tmp_path / "m16ib.urdf"
    f.write_text(robot.urdf)
    u = yourdfpy.URDF.load(str(f), build_scene_graph=True, load_meshes=False)
    q = np.array([0.3, -0.2, 0.4, 0.5, -1.0, 0.7])
    u.update_cfg(q)
    T = u.get_transform("tcp", u.base_link)
    assert np.allclose(T[:3, 3], robot.rigid.tcp(q), atol=1e-9)


SPONG_XML = """
<mujoco><option timestep="0.0002" integrator="RK4" gravity="0 0 -9.81"/>
<worldbody>
  <body name="rotor1"><inertial pos="0 0 0" mass="1e-9" diaginertia="1e-12 1e-12 1e-12"/>
    <joint name="theta1" axis="0 1 0" armature="{Jm}"/></body>
  <body name="link1"><inertial pos="0 0 -{l}" mass="{mass}" diaginertia="{Ic} {Ic} {Ic}"/>
    <joint name="q1" axis="0 1 0"/></body>
</worldbody>
<tendon><fixed name="spring1" stiffness="{K}" damping="{D}" springlength="0">
  <joint joint="q1" coef="1"/><joint joint="theta1" coef="{c}"/></fixed></tendon>
<actuator><motor name="u1" joint="theta1"/></actuator>
</mujoco>"""


def test_flexible_joint_matches_spong_ode():
    """One flexible joint under a sinusoidal motor torque against scipy's integration of Spong's model."""
    Jm, G, K, D, mass, l, Ic = 5e-4, 50.0, 2e4, 5.0, 10.0, 0.3, 0.05
    m = mujoco.MjModel.from_xml_string(SPONG_XML.format(Jm=Jm, l=l, mass=mass, Ic=Ic, K=K, D=D, c=-1 / G))
    d = mujoco.MjData(m)
    Il = Ic + mass * l**2
    u = lambda t: 0.8 * np.sin(7 * t)  # noqa: E731
    th_adr, q_adr = m.joint("theta1").qposadr[0], m.joint("q1").qposadr[0]

    def rhs(t, x):
        q, dq, th, dth = x
        spring = K * (th / G - q) + D * (dth / G - dq)
        return [dq, (spring - mass * 9.81 * l * np.sin(q)) / Il, dth, (u(t) - spring / G) / Jm]

    T = 1.0
    sol = solve_ivp(rhs, (0, T), [0.1, 0, 0.1 * G + mass * 9.81 * l * np.sin(0.1) / K * G * 0, 0],
                    rtol=1e-12, atol=1e-12, dense_output=True, method="DOP853")
    d.qpos[q_adr], d.qpos[th_adr] = 0.1, sol.y[2, 0]
    h = m.opt.timestep
    err = 0.0
    for k in range(int(round(T / h))):
        d.ctrl[0] = u(k * h + h / 2)  # midpoint torque: RK4 holds ctrl over the step
        mujoco.mj_step(m, d)
        if (k + 1) % 500 == 0:
            x = sol.sol((k + 1) * h)
            err = max(err, abs(d.qpos[q_adr] - x[0]), abs(d.qpos[th_adr] - x[2]) / G)
    # A held torque differs from the continuous one by O(h^2) per step; the rest is RK4 error.
    assert err < 1e-7


def test_clean_pd_hold_two_seconds(robot):
    import controllers
    from testbed import sim
    from testbed.model.plant import PlantConfig
    from testbed.reference import reference_from_trajectory

    hold = reference_from_trajectory(robot, lambda t: (np.repeat(robot.home_q[None], len(t), 0),
                                                       np.zeros((len(t), 6)), np.zeros((len(t), 6)),
                                                       np.zeros((len(t), 6))), 1.0, hold=1.0)
    plant = Plant(robot, PlantConfig(perturb=False))  # clean: the feedforward's gravity is the plant's
    run = sim.run(plant, controllers.make("pid", robot, hold), hold)
    assert len(run.t) == 2001
    assert warning_count(plant.data) == 0
    assert np.all(np.isfinite(run.theta))
    assert np.max(np.abs(run.reference.theta_d - run.theta)) < 0.05  # motor rad; link < 1e-3 rad


def test_physical_sanity(robot):
    assert robot.payload_mass == pytest.approx(18.37, abs=1e-12)
    assert 150 <= robot.arm_mass <= 220
    g = robot.rigid.g(robot.home_q)
    assert np.all(np.abs(g) < 0.5 * robot.tau_max), g / robot.tau_max
    f1 = robot.locked_rotor_modes()[0]
    assert 8.0 <= f1 <= 40.0, f1
    assert np.allclose(robot.tau_max, [1782.4, 1789.7, 1647.2, 97.2, 108.5, 79.1], rtol=1e-12)
    assert np.allclose(robot.u_max, [10.21, 10.21, 8.60, 4.30, 1.58, 1.58])
    assert np.all((robot.J_m >= 1e-4) & (robot.J_m <= 1e-2))  # identification's bounds (issue 10)


def test_payload_inertia_is_that_of_its_steel_geometry(robot):
    """The explicit payload inertial equals what MuJoCo computes from the two steel boxes."""
    m = robot.mj_model
    b = m.body("payload").id
    boxes = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b]
    geoms = "".join(
        f'<geom type="box" size="{" ".join(map(str, m.geom_size[g]))}" pos="{" ".join(map(str, m.geom_pos[g]))}" '
        f'quat="{" ".join(map(str, m.geom_quat[g]))}" density="7850"/>' for g in boxes)
    t = mujoco.MjModel.from_xml_string(
        f'<mujoco><worldbody><body name="p"><freejoint/>{geoms}</body></worldbody></mujoco>')
    assert t.body_mass[1] == pytest.approx(18.37, rel=1e-9)
    assert np.allclose(t.body_ipos[1], m.body_ipos[b], atol=1e-9)
    Rt = Rotation.from_quat(t.body_iquat[1][[1, 2, 3, 0]]).as_matrix()
    Rm = Rotation.from_quat(m.body_iquat[b][[1, 2, 3, 0]]).as_matrix()
    assert np.allclose(Rt @ np.diag(t.body_inertia[1]) @ Rt.T, Rm @ np.diag(m.body_inertia[b]) @ Rm.T, atol=1e-9)


@pytest.mark.parametrize("content, needle", [
    (None, "model file not found"),
    ("<mujoco><worldbody>", "cannot load model"),
    ('<mujoco><worldbody><body><joint name="q1"/><geom size="0.1"/></body></worldbody></mujoco>', "lacks required"),
])
def test_bad_model_gives_clear_error_and_exit_2(tmp_path, content, needle):
    f = tmp_path / "bad.xml"
    if content is not None:
        f.write_text(content)
    with pytest.raises(ModelError, match=needle):
        Robot.load(f)
    r = cli("info", "--model", str(f))
    assert r.returncode == 2
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr


def test_missing_elements_are_named(tmp_path):
    s = m16ib_text().replace('<motor name="u3"', '<motor name="other3"')
    s = s.replace('name="enc_vel5"', 'name="something"')
    f = tmp_path / "m.xml"
    f.write_text(s)
    with pytest.raises(ModelError) as e:
        Robot.load(f)
    assert "actuator 'u3'" in str(e.value) and "sensor 'enc_vel5'" in str(e.value)


def test_info_json():
    r = cli("info", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    for key in ("G", "u_max", "tau_max", "payload_mass", "home_q", "flange_home", "tcp_home", "modes_hz"):
        assert key in data
    assert data["payload_mass"] == pytest.approx(18.37)
    assert np.allclose(data["flange_home"], dh_flange(np.array(data["home_q"]))[:3, 3], atol=1e-9)


def test_export_urdf_cli(tmp_path, robot):
    out = tmp_path / "m.urdf"
    r = cli("export-urdf", "--out", str(out))
    assert r.returncode == 0, r.stderr
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == 6
    data = model.createData()
    q = np.array([0.1, 0.2, -0.3, 0.4, -1.2, 0.5])
    pin.framesForwardKinematics(model, data, q)
    assert np.allclose(data.oMf[model.getFrameId("tcp")].translation, robot.rigid.tcp(q), atol=1e-12)
    bad = cli("export-urdf", "--out", str(tmp_path / "no" / "m.urdf"))
    assert bad.returncode == 2 and "does not exist" in bad.stderr


@pytest.mark.parametrize("turn", [0.3, -1.2, 3.0])
def test_payload_turn_rotates_the_payload_mass_about_the_flange_axis(robot, turn):
    """PlantConfig.payload_turn (the sessions study's cross-joint error): the payload's world inertia tensor and
    centre of mass are those of the unturned plant rotated by ``turn`` about the flange axis through the payload
    frame's origin; its mass, the TCP and the IMU site stay; zero turn leaves the model as it was, bit for bit."""
    from testbed.model.plant import PlantConfig

    def world(plant):
        m, d = plant.model, plant.data
        mujoco.mj_forward(m, d)
        b = m.body("payload").id
        R = d.xmat[b].reshape(3, 3)  # the body frame: its z is the flange axis
        Ri = d.ximat[b].reshape(3, 3)  # the principal axes of the payload's inertia
        return (d.xpos[b].copy(), R.copy(), d.xipos[b].copy(), Ri @ np.diag(m.body_inertia[b]) @ Ri.T,
                float(m.body_mass[b]), d.site_xpos.copy())

    base = Plant(robot, PlantConfig())
    turned = Plant(robot, PlantConfig(payload_turn=turn))
    for p in (base, turned):  # the same pose (not reset(): its sag under gravity depends on the payload)
        p.data.qpos[:] = 0.3
    o, R, c0, I0, m0, sites0 = world(base)
    o1, R1, c1, I1, m1, sites1 = world(turned)
    Rz = Rotation.from_rotvec([0.0, 0.0, turn]).as_matrix()
    Q = R @ Rz @ R.T  # the turn in world coordinates
    np.testing.assert_allclose(o1, o, atol=1e-12)
    np.testing.assert_allclose(c1 - o, Q @ (c0 - o), atol=1e-12)
    np.testing.assert_allclose(I1, Q @ I0 @ Q.T, atol=1e-12 * np.abs(I0).max())
    assert m1 == m0 and np.allclose(sites1, sites0, atol=1e-12)
    assert np.linalg.norm(c1 - c0) > 0.01 * abs(np.sin(turn / 2))  # the L's CoM sits 56 mm off the axis
    same = Plant(robot, PlantConfig(payload_turn=0.0)).model
    assert np.array_equal(same.body_ipos, base.model.body_ipos)
    assert np.array_equal(same.body_iquat, base.model.body_iquat)


@pytest.mark.parametrize("bad", [float("nan"), 4.0, -3.2])
def test_a_payload_turn_out_of_range_is_refused(bad):
    from testbed.errors import ConfigError
    from testbed.model.plant import PlantConfig

    with pytest.raises(ConfigError, match="payload_turn"):
        PlantConfig(payload_turn=bad)
