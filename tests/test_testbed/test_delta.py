"""The model error Delta, the default plant built from it, the thesis-duration plan and the ensemble's members.

Independent references: the MJCF's own numbers (masses, friction, springs) read back from MuJoCo, the rigid
model's inverse dynamics of the slowed motion, the thesis's PID row (the fit's target, with the fit's
tolerance), and a direct synthesis on a member's model file.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import controllers
from conftest import ROOT, THESIS, cli, m16ib_defaults, m16ib_text
from testbed import metrics, sim
from testbed.defaults import default_plant, setup
from testbed.errors import ModelError
from testbed.model.plant import DELTA_FIELDS, Delta, Plant, PlantConfig, body_names
from testbed.model.robot import Robot


def _masses(plant: Plant) -> dict[str, float]:
    m = plant.model
    return {b: float(m.body_mass[m.body(b).id]) for b in body_names(m, plant.n)}


def test_delta_moves_the_payload_each_link_and_each_joint_s_friction_alone(robot):
    """Each factor moves its own parameters by exactly its factor, and nothing else: the payload's mass and
    inertia, link j's, joint j's viscous and Coulomb friction on both its dofs (link and rotor side)."""
    base = Plant(robot, perturb=False)
    zero = {"payload_rel": 0.0, "links_rel": 0.0, "friction_rel": 0.0}
    n = robot.n
    for field, j in (("payload_rel", None), ("links_rel", 2), ("friction_rel", 4)):
        value = -0.037 if j is None else tuple(0.037 if i == j else 0.0 for i in range(n))
        p = Plant(robot, PlantConfig(seed=0, **(zero | {field: value})))
        m0, m1 = _masses(base), _masses(p)
        for b in m0:
            hit = (field == "payload_rel" and b == "payload") or (field == "links_rel" and b == f"link{j + 1}")
            f = (1 - 0.037 if field == "payload_rel" else 1.037) if hit else 1.0
            assert m1[b] == pytest.approx(f * m0[b], rel=1e-12), (field, b)
            i0, i1 = base.model.body_inertia[base.model.body(b).id], p.model.body_inertia[p.model.body(b).id]
            assert np.allclose(i1, f * i0, rtol=1e-12)
        f = np.ones(base.model.nv)
        if field == "friction_rel":
            f[[base.q_dof[j], base.theta_dof[j]]] = 1.037
        assert np.allclose(p.model.dof_damping, f * base.model.dof_damping, rtol=1e-12)
        assert np.allclose(p.model.dof_frictionloss, f * base.model.dof_frictionloss, rtol=1e-12)
        assert np.array_equal(p.model.tendon_stiffness, base.model.tendon_stiffness)


def test_seed_zero_is_the_identified_delta_and_seeds_draw_inside_the_intervals(robot):
    """Seed 0: the model file's factors as they are, the model's springs. Seed k: each factor uniform in its
    signed interval, each stiffness in its interval at the same damping ratio."""
    sizes = robot.plant_defaults
    d0 = Plant(robot, seed=0).delta
    assert d0.payload == sizes["payload_rel"]
    assert np.array_equal(d0.links, sizes["links_rel"]) and np.array_equal(d0.friction, sizes["friction_rel"])
    assert d0.stiffness is None
    iv, K_iv = robot.delta_intervals, robot.stiffness_interval
    assert K_iv is not None
    I_link = robot.link_inertia().diagonal()
    for k in range(1, 25):
        p = Plant(robot, seed=k)
        d = p.delta
        for f, v in zip(DELTA_FIELDS, (d.payload, d.links, d.friction)):
            lo, hi = iv[f]
            assert np.all((lo - 1e-15 <= v) & (v <= hi + 1e-15)), (k, f, v, iv[f])
        K = p.model.tendon_stiffness[: robot.n]
        assert np.all((K >= K_iv[:, 0] * (1 - 1e-12)) & (K <= K_iv[:, 1] * (1 + 1e-12))), k
        zeta = p.model.tendon_damping[: robot.n] / (2 * np.sqrt(K * I_link))
        assert np.allclose(zeta, robot.damping_ratios(), rtol=1e-9)


def _model_with(tmp_path, name: str, value: str) -> str:
    text = m16ib_text()
    text, n = re.subn(rf'<numeric name="{name}" data="[^"]*"', f'<numeric name="{name}" data="{value}"', text)
    if n == 0:  # a numeric the file does not have yet
        text = text.replace("<custom>", f'<custom><numeric name="{name}" data="{value}" />', 1)
    target = tmp_path / f"{name}.xml"
    target.write_text(text)
    m16ib_defaults(tmp_path)
    return str(target)


@pytest.mark.parametrize("name, value, message", [
    ("delta_payload", "-1", "must lie in (-0.5, 1.5)"),
    ("delta_links", "nan", "not finite"),
    ("delta_friction", "1.5", "must lie in (-0.5, 1.5)"),
    ("delta_friction", "0 0 0 0 0 -0.6", "must lie in (-0.5, 1.5)"),
    ("delta_payload_lo", "0.5", "must not exceed delta_payload_hi"),
    ("delta_payload", "0.5", "must lie in its interval"),
    ("damping_ratio", "-0.02", "must lie in >= 0"),
    ("stiffness_lo", "1 1 1 1 1", "must not exceed stiffness_hi"),
])
def test_bad_delta_fields_are_refused_in_one_line_naming_the_field(tmp_path, name, value, message):
    model = _model_with(tmp_path, name, value)
    with pytest.raises(ModelError) as exc:
        Robot.load(model)
    assert name in str(exc.value) or "delta" in str(exc.value), exc.value
    for cmd in (["info", "--model", model], ["plan", "--model", model, "--grid-points", "100"]):
        r = cli(*cmd)
        assert r.returncode == 2, (cmd, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0] and model in lines[0], r.stderr


def test_time_scaled_plan_is_the_same_path_motion_slower_with_the_rigid_models_torque(robot, plan_of):
    """``Plan.time_scaled``: the path point at ``alpha t`` is the original's at ``t``, speeds over ``alpha``,
    accelerations over ``alpha^2``, and the torque is the rigid model's inverse dynamics of that motion
    (pinocchio's RNEA with friction, computed here independently of the plan)."""
    from testbed.model.dynamics import inverse_dynamics

    plan = plan_of("jerk", lam=0.02)
    alpha = 4.238 / plan.t_f
    slow = plan.time_scaled(4.238, robot)
    assert slow.t_f == pytest.approx(4.238, rel=1e-12) and slow.time_scale == pytest.approx(alpha, rel=1e-12)
    t = np.linspace(0.0, plan.t_f, 377)
    q0, dq0, ddq0, sg0 = plan.motion(t)
    q1, dq1, ddq1, sg1 = slow.motion(alpha * t)
    assert np.allclose(q1, q0, atol=1e-9)
    assert np.allclose(dq1, dq0 / alpha, atol=1e-8)
    assert np.allclose(ddq1, ddq0 / alpha**2, atol=1e-6 * np.abs(ddq0).max())
    tau = inverse_dynamics(robot, slow.q, slow.dq, slow.ddq, np.sign(plan.path.dh(plan.s)))
    assert np.allclose(slow.tau, tau, rtol=0, atol=1e-9 * np.abs(tau).max())
    assert slow.torque_ratio < plan.torque_ratio
    with pytest.raises(Exception, match="shorter than the plan's travel time"):
        plan.time_scaled(0.9 * plan.t_f, robot)


@pytest.fixture(scope="module")
def default_pid(robot):
    st = setup()
    ref = st.reference
    run = sim.run(default_plant(robot), controllers.make("pid", robot, ref), ref)
    return st, run


def _pid_ratio(robot, default_pid) -> np.ndarray:
    _, run = default_pid
    r = metrics.rms(run)
    ratio = np.r_[r["rms_theta"], r["rms_xyz"]] / THESIS.TABLE_5_1.motor_side("pid", robot.G)
    print("PID / Table 5.1 (th1..th6, x, y, z):", np.round(ratio, 3))
    return ratio


MISSED = [0]  # th1: see the xfail below


def test_default_plants_pid_row_is_within_the_fit_tolerance(robot, default_pid):
    """The fit target on the plant ``testbed compare`` runs (its 20-bit encoders, not the fit's exact ones): the
    entries of Table 5.1's PID row, the joints in rad at the joint, within a factor 1.5, but joint 1."""
    ratio = np.delete(_pid_ratio(robot, default_pid), MISSED)
    assert np.all((ratio >= 1 / 1.5) & (ratio <= 1.5)), ratio


@pytest.mark.xfail(strict=True, reason="measured on the plant identified jointly with the travel times on issue 51's "
                   "path: th1 0.50 of Table 5.1's PID row, with joint 1's friction factor at the fit's bound (+140 %) "
                   "and K_I's scale free; the jerk plan brings tau_1 to its limit at some instants, yet the entry "
                   "grows in a line with the factor and would need about +510 % (scenarios.pid_row_floor; "
                   "docs/identification.md)")
def test_joint_1_of_the_pid_row_is_within_the_fit_tolerance(robot, default_pid):
    ratio = _pid_ratio(robot, default_pid)[MISSED]
    assert np.all((ratio >= 1 / 1.5) & (ratio <= 1.5)), ratio


def test_pid_keeps_the_commanded_torque_within_1_02_u_max_on_the_default_plant(robot, default_pid):
    _, run = default_pid
    peak = metrics.u_peak_ratio(run)  # the commanded torque, before saturation
    assert np.allclose(peak, np.abs(run.u_cmd).max(0) / robot.u_max)
    assert np.all(peak <= 1.02), peak


ZERO_DELTA = {"payload_rel": 0.0, "links_rel": 0.0, "friction_rel": 0.0}


def test_without_model_error_pid_saturates_joint_2_on_the_rigid_reference_and_not_on_the_flexible(robot):
    """Issue 39, the ensemble's saturation isolated (scenarios.ensemble_saturation): the plan uses joint 2's whole
    torque range, so the plant's own need beyond the rigid model's (the springs' motion on a rigid reference)
    drives PID past u_max. Without model error the default plant saturates joint 2 on hundreds of ticks
    (measured 970, peak 1.29 u_max: well past the default plant's 1.02); the flexible-joint-aware reference, which
    plans the springs' motion, leaves almost none (measured 2, peak 1.002). The identified model error gives back
    the headroom (the test above; stage 2 keeps PID's commanded torque within the limits); members whose draws do
    not, saturate."""
    plant = default_plant(robot, 0, **ZERO_DELTA)
    rigid = setup().reference
    flexible = setup(reference="flexible").reference
    assert np.abs(rigid.u_hold[:, 1]).max() / robot.u_max[1] > 0.99  # the plan sits at joint 2's limit
    runs = {name: sim.run(plant, controllers.make("pid", robot, ref), ref)
            for name, ref in (("rigid", rigid), ("flexible", flexible))}
    sat = {k: int(np.any(r.sat[:r.H], axis=1).sum()) for k, r in runs.items()}
    peak = {k: float(metrics.u_peak_ratio(r)[1]) for k, r in runs.items()}
    assert sat["rigid"] > 300 and peak["rigid"] > 1.1, (sat, peak)
    assert sat["flexible"] < 0.05 * sat["rigid"] and peak["flexible"] < 1.05, (sat, peak)


def test_delta_factor_is_the_fits_number_with_an_interval(robot):
    """The model file's factors are stage 2's answers, each inside its interval, inside the allowed range."""
    from testbed.model.model_error import FACTOR_RANGE

    iv = robot.delta_intervals
    for f, v in robot.plant_defaults.items():
        lo, hi = iv[f]
        assert np.all((FACTOR_RANGE[0] < lo) & (lo <= np.asarray(v)) & (np.asarray(v) <= hi)
                      & (hi < FACTOR_RANGE[1])), (f, lo, v, hi)
        assert np.all(hi > lo), f


def test_ensemble_member_is_synthesized_on_its_own_model(tmp_path, robot):
    """Member 1's PWA gains differ from member 0's and equal a direct synthesis on member 1's model file
    (the campaign worker's synthesis is the one the ensemble runs)."""
    from testbed.campaign import worker
    from testbed.studies.ensemble import members

    ms = members(None, 2, tmp_path)
    assert ms[0]["model"] is None and ms[1]["model"].endswith("member0001.xml")
    m1 = Robot.load(ms[1]["model"])
    assert not np.allclose(m1.rigid.M(m1.home_q), robot.rigid.M(robot.home_q), rtol=1e-3)
    spec = worker.RunSpec(1, "pwa", (), (), "rigid", ms[1]["model"])
    spec0 = worker.RunSpec(0, "pwa", (), (), "rigid", None)
    k1, k0 = worker._controller(spec), worker._controller(spec0)
    direct = controllers.make("pwa", m1, setup(ms[1]["model"]).reference)
    assert np.array_equal(k1.K_pos, direct.K_pos) and np.array_equal(k1.K_vel, direct.K_vel)
    L = min(len(k0.K_pos), len(k1.K_pos))
    assert np.max(np.abs(k1.K_pos[:L] - k0.K_pos[:L])) > 1e-3 * np.max(np.abs(k0.K_pos))
    # deterministic: the same member file again (a rerun reuses its runs)
    again = members(None, 2, tmp_path / "again")
    assert (tmp_path / "again" / "members" / "member0001.xml").read_text() == (
        tmp_path / "members" / "member0001.xml").read_text()
    assert again[1]["joint_damping"] == ms[1]["joint_damping"]


def test_ensemble_over_the_time_budget_is_refused_before_any_run(tmp_path):
    r = cli("compare", "--ensemble", "100000", "--out", str(tmp_path / "e"))
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip().splitlines()
    assert len(line) == 1 and "time budget" in line[0] and "about" in line[0], r.stderr
    assert not (tmp_path / "e").exists()


def test_seed_ranges_too_large_are_refused_at_once():
    r = cli("campaign", "--controllers", "pid", "--seeds", "0-100000000", "--out", "/tmp/never-written")
    assert r.returncode == 2 and "more than" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_plant_without_delta_numerics_is_its_own_model(tmp_path):
    """A model that was never identified: Delta is zero (no silent borrowing of the M-16iB's sizes)."""
    text = m16ib_text()
    text = re.sub(r'<numeric name="delta_[a-z_]*" data="[^"]*" ?/>', "", text)
    p = tmp_path / "bare.xml"
    p.write_text(text)
    r = Robot.load(p)
    assert r.plant_defaults == {"payload_rel": 0.0, "links_rel": (0.0,) * r.n, "friction_rel": (0.0,) * r.n}
    d = Delta.draw(r, PlantConfig(seed=0, **r.plant_defaults))
    assert d.payload == 0.0 and not np.any(d.links) and not np.any(d.friction) and d.stiffness is None


def test_k0_experiment_sets_each_friction_against_its_own_bound(robot):
    """``scenarios.identify_k0_floor`` at the nominal start: the viscous friction of every fit against the
    viscous bound and the Coulomb friction against the Coulomb bound (each list recomputed here from the
    fitted values and the prior), at the three stated weightings; the conclusion is one of its two forms."""
    from scenarios.identify_k0_floor import GOAL, WEIGHTINGS, study
    from testbed.identify import load_prior

    res = study(relax=False, starts=1)
    prior = load_prior()
    assert set(res["weightings"]) == set(WEIGHTINGS)
    for rows in res["weightings"].values():
        for r in rows.values():
            assert r["viscous_over"] == [i + 1 for i, v in enumerate(r["D_v"]) if v > prior[f"q{i + 1}.viscous"].hi]
            assert r["coulomb_over"] == [i + 1 for i, v in enumerate(r["F_C"]) if v > prior[f"q{i + 1}.coulomb"].hi]
    r = res["best_all_six"]
    if r["max_fitted"] > GOAL:
        assert res["conclusion"].startswith("not met together")
    elif r["viscous_over"] or r["coulomb_over"]:
        assert res["conclusion"].startswith("met within") and "above its cited bound" in res["conclusion"]
    else:
        assert res["conclusion"].startswith("the ATV matrices and the PWA pair can be met")


def test_ensemble_robots_keep_the_thesis_pid_stable(tmp_path):
    """Every drawn robot has its rotors above the floor (the velocity loop's gain margin with the plant's one-tick
    delay, testbed.model.servo_loop), and the loop's stability bound is where the thesis's PID breaks on the
    plant: joint 1's rotor at 0.8x the bound saturates PID on most ticks (and the default plant refuses it, naming
    joint 1), at the floor joint 1 tracks with no saturation."""
    from testbed.errors import ConfigError
    from testbed.identify import posterior
    from testbed.model.robot import Robot
    from testbed.model.servo_loop import MARGIN

    post = posterior.load(ROOT / "models" / "m16ib" / "m16ib.xml")
    floor = posterior.rotor_floor(Robot.load())
    rotors = [post["parameters"].index(f"theta{i + 1}.J_m") for i in range(len(floor))]
    for k in range(1, 21):
        v = posterior.draw(post, np.random.default_rng([7, k]), floor)
        assert np.all(v[rotors] > floor), (k, v[rotors], floor)
    text = m16ib_text()
    bound = floor[0] / MARGIN
    for J1, breaks in ((0.8 * bound, True), (floor[0], False)):
        m = re.search(r'<joint[^>]*name="theta1"[^>]*>', text)
        tag = re.sub(r'armature="[^"]*"', f'armature="{float(J1)!r}"', m.group(0))
        path = tmp_path / f"rotor{J1:.3g}.xml"
        path.write_text(text[:m.start()] + tag + text[m.end():])
        m16ib_defaults(tmp_path)
        st = setup(str(path))
        assert st.robot.J_m[0] == pytest.approx(J1)
        if breaks:
            with pytest.raises(ConfigError, match="makes joint 1's velocity loop unstable"):
                default_plant(st.robot)
        plant = Plant(st.robot, PlantConfig(**st.robot.defaults.plant))  # the same plant, past the refusal
        run = sim.run(plant, controllers.make("pid", st.robot, st.reference), st.reference)
        saturated = int(np.any(run.sat[: run.H], axis=1).sum())
        print(J1, "saturated ticks", saturated, "joint 1 RMS", metrics.rms(run)["rms_theta"][0])
        assert (saturated > run.H // 4) == breaks, (J1, saturated)
        if not breaks:  # joint 1's loop, the one the rotor sets (the default plant touches joint 4's limit)
            assert int(run.sat[: run.H, 0].sum()) == 0


def test_the_pid_row_experiment_halves_and_doubles_the_robot_s_own_k_i():
    """``scenarios.pid_row_floor``'s K_I cases are half and double the robot's default K_I (robot.json: the rule
    2 K_P at stage 2's scale), taken from the robot folder (the experiment once read a PIDConfig default that the
    robot folders removed)."""
    from scenarios.pid_row_floor import cases
    from testbed.defaults import setup

    d = setup().robot.defaults
    opts = {name: options for name, _, options, _ in cases()}
    robot = setup().robot
    np.testing.assert_allclose(d.K_I, 2 * np.asarray(d.K_P) * robot.ki_scale, rtol=1e-12)
    np.testing.assert_allclose(opts["K_I halved"]["K_I"], 0.5 * np.asarray(d.K_I), rtol=1e-12)
    np.testing.assert_allclose(opts["K_I doubled"]["K_I"], 2 * np.asarray(d.K_I), rtol=1e-12)


def test_the_joint_1_friction_line_of_the_pid_row_experiment():
    """``scenarios.pid_row_floor.joint_1_line`` on made-up entries: an exact line ``a + b f`` through the three
    cases gives back ``a`` and ``b``, no residual, the factor ``(1/1.5 - a) / b`` and the y entry's slope; a bent
    one, its largest residual from the least-squares line (two thirds of the bend, at the middle point)."""
    from scenarios.pid_row_floor import JOINT_1_FRICTION, joint_1_line

    def res(th1, y):
        names = (*JOINT_1_FRICTION, "default plant")
        return {"cases": {n: {"ratio": [a] + [1.0] * 6 + [1.0, b, 1.0]} for n, a, b in zip(names, th1, y)}}

    a, b, f1 = 0.1, 0.2, 1.4
    out = joint_1_line(res([a, a + b * f1 / 2, a + b * f1], [0.8, 0.75, 0.7]), f1)
    assert out["intercept"] == pytest.approx(a, abs=1e-12) and out["slope"] == pytest.approx(b, abs=1e-12)
    assert out["residual"] < 1e-12 and out["needed"] == pytest.approx((1 / 1.5 - a) / b, rel=1e-12)
    assert out["y_slope"] == pytest.approx(-0.1 / f1, rel=1e-12)
    bent = joint_1_line(res([a, a + b * f1 / 2 + 0.03, a + b * f1], [0.8, 0.75, 0.7]), f1)
    assert bent["residual"] == pytest.approx(2 * 0.03 / 3, rel=1e-9)


def test_the_pid_row_experiment_s_swung_path_at_the_robot_s_own_swing_is_the_default_study():
    """``scenarios.pid_row_floor``'s swing cases re-plan the study on a path of another ``swing`` (a factor of the
    folder's); at the robot folder's own swing (factor 1) the set-up is the default study's (the same plan, bit for
    bit, and reference), so the cases differ from the default plant by the path alone."""
    from scenarios.pid_row_floor import _swung
    from testbed.defaults import setup

    st = setup()
    own = _swung(1.0)
    assert own.plan.t_f == st.plan.t_f
    np.testing.assert_array_equal(own.plan.b, st.plan.b)
    np.testing.assert_array_equal(own.reference.theta_d, st.reference.theta_d)
