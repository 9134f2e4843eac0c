"""Issue: closed-loop simulation, PID + feedforward, sensors, recordings."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import controllers
from conftest import cli
from testbed import metrics, sim
from testbed.errors import ConfigError, SimulationDiverged, TrajectoryError
from testbed.metrics import record
from testbed.model.plant import EXACT, Plant


@pytest.fixture(scope="module")
def margin_ref(plan_of, robot):
    """The jerk plan at 97 % of the torque limits: feedback has room, nothing saturates."""
    return plan_of("jerk", tau_scale=0.97).sample(robot)


def _max_errors(run):
    H = run.H
    e = np.abs(run.reference.theta_d[:H] - run.theta[:H])
    return e.max(0), float(np.abs(run.tcp[:H] - run.tcp_ref[:H]).max())


def test_feedforward_chain_on_exact_plant(robot, margin_ref):
    """Plan -> sampling -> simulation on MuJoCo's copy of the controllers' model.

    Open loop the arm drifts under gravity (9.8 mm), so the thesis's PD closes the loop; with the
    mid-tick feedforward the TCP stays within 0.05 mm of the plan and the links within 2e-4 rad.
    """
    run = sim.run(Plant(robot, EXACT), controllers.make("pid", robot, margin_ref, velocity="exact"), margin_ref)
    e_theta, e_tcp = _max_errors(run)
    print("exact plant, hold feedforward: max motor error", e_theta, "rad, TCP", 1e3 * e_tcp, "mm")
    assert not run.sat.any()
    assert e_tcp < 5e-5
    assert np.max(e_theta / robot.G) < 2e-4
    sample = sim.run(Plant(robot, EXACT),
                     controllers.make("pid", robot, margin_ref, velocity="exact", feedforward="sample"), margin_ref)
    e_tcp_sample = _max_errors(sample)[1]
    print("sampled feedforward (half a tick late): TCP", 1e3 * e_tcp_sample, "mm")
    assert e_tcp_sample > 5 * e_tcp


def test_thesis_findings_pure_vs_jerk_under_pid(run_of, robot):
    """Thesis Figs. 2.5 and 3.7: the pure time-optimal plan (as planned, at the limits) against the jerk plan as
    the thesis ran it: the default study, on the path fitted to its travel times, as planned."""
    from testbed.defaults import default_plant, setup

    st = setup()
    pure_st = setup(variant="time-optimal")  # the same path, robot and constraint set, without the jerk term
    pure = sim.run(default_plant(robot), controllers.make("pid", robot, pure_st.reference), pure_st.reference)
    jerk = sim.run(default_plant(robot), controllers.make("pid", robot, st.reference), st.reference)
    up_pure, up_jerk = metrics.u_peak_ratio(pure), metrics.u_peak_ratio(jerk)
    acc_pure, acc_jerk = metrics.accelerometer_metrics(robot, pure), metrics.accelerometer_metrics(robot, jerk)
    print("peak |u|/u_max pure", up_pure.round(3), "jerk", up_jerk.round(3))
    print("acc overshoot pure", acc_pure, "jerk", acc_jerk)
    # pure time-optimal: the applied torques exceed the limits, by far
    assert up_pure.max() > 1.2
    # jerk-penalized: far smaller excursions and accelerometer overshoot
    assert up_jerk.max() < 1.05
    assert acc_jerk["acc_overshoot"] < 0.25 * acc_pure["acc_overshoot"]
    assert acc_jerk["peak_jerk"] < 0.25 * acc_pure["peak_jerk"]

    def ends(run):  # error over the first and last 5 % of the motion
        H = run.H
        m = max(1, H // 20)
        e = np.abs(run.reference.theta_d[:H] - run.theta[:H]) / robot.u_max
        return float(np.r_[e[:m], e[H - m:H]].max())
    # Round 1 measured > 2x here; most of that was the pure plan's last tick (a -88,000 rad/s^2
    # deceleration, 48x u_max) that the servo-rate repair of issue 13 removed. The finding
    # that remains: the pure plan's ends are still tracked worse (1.7x measured).
    assert ends(pure) > ends(jerk)


def test_determinism_same_seed_bitwise(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    short = replace(ref, t=ref.t[:400], theta_d=ref.theta_d[:400], dtheta_d=ref.dtheta_d[:400],
                    ddtheta_d=ref.ddtheta_d[:400], u_d=ref.u_d[:400], u_hold=ref.u_hold[:400],
                    q_d=ref.q_d[:400], H=400)
    runs = [sim.run(Plant(robot, seed=7), controllers.make("pid", robot, short), short) for _ in range(2)]
    for name in ("theta", "q", "u", "acc", "tcp"):
        assert np.array_equal(getattr(runs[0], name), getattr(runs[1], name))
    other = sim.run(Plant(robot, seed=8), controllers.make("pid", robot, short), short)
    assert not np.array_equal(runs[0].theta, other.theta)


def test_recording_reads_back(run_of, robot, tmp_path):
    runs = [run_of("jerk", "pid"), run_of("jerk", "pwa")]
    path = record.record(runs, robot.mj_model, tmp_path / "two.rrd")
    ents = record.read_entities(path)
    K = len(runs[0].t)
    for lb in ("pid", "pwa"):
        assert ents[f"/runs/{lb}/world/link5"] == K
        assert ents[f"/runs/{lb}/world/payload"] == K
        assert ents[f"/runs/{lb}/error/theta"] >= K
        assert ents[f"/runs/{lb}/accelerometer"] >= K
        assert ents[f"/runs/{lb}/torque/j2"] >= K
        assert f"/runs/{lb}/world/payload/payload_leg_b" in ents
        assert f"/runs/{lb}/world/tcp_reference" in ents
    assert "/runs/pwa/diagnostics/region" in ents
    assert not list(tmp_path.glob("*.part"))


def test_a_recording_written_run_by_run_is_the_same_and_a_failed_one_leaves_nothing(run_of, robot, tmp_path):
    """record.Recording (compare records each run as its worker returns it): the runs added one by one give the
    entities and row counts of record(); an error inside the block leaves neither the file nor its temporary."""
    runs = [run_of("jerk", "pid"), run_of("jerk", "pwa")]
    whole = record.read_entities(record.record(runs, robot.mj_model, tmp_path / "whole.rrd"))
    with record.Recording(robot.mj_model, tmp_path / "each.rrd", ["pid", "pwa"]) as rec:
        for run in runs:
            rec.add(run, run.controller)
    assert record.read_entities(rec.out) == whole
    with pytest.raises(RuntimeError, match="a worker failed"):
        with record.Recording(robot.mj_model, tmp_path / "failed.rrd", ["pid", "pwa"]) as rec:
            rec.add(runs[0], "pid")
            raise RuntimeError("a worker failed")
    assert not (tmp_path / "failed.rrd").exists() and not list(tmp_path.glob("*.part"))


def test_the_recorded_link_poses_are_the_links_frames_in_pinocchio(robot, run_of):
    """The recording's link and payload poses come from the run's link angles (issue 54: runs no longer carry
    them): MuJoCo's body positions at those angles, in the flexible model and in its rigid variant (the rotors
    carry no link), equal pinocchio's frames of the same links (a second kinematics) at 1e-12 m."""
    from testbed.model.plant import Plant, body_names, link_poses

    run = run_of("jerk", "pid")
    names = body_names(robot.mj_model, robot.n)
    ks = np.arange(0, len(run.t), 97)
    pos, quat = link_poses(robot.mj_model, run.q[ks], names)
    rigid = Plant(robot, EXACT).model
    pos_r, quat_r = link_poses(rigid, run.q[ks], names)
    assert np.allclose(pos, pos_r, atol=1e-12) and np.allclose(quat, quat_r, atol=1e-12)
    for j, name in enumerate(names):
        ref = np.array([robot.rigid.frame_pose(q, name)[0] for q in run.q[ks]])
        assert np.max(np.abs(pos[:, j] - ref)) < 1e-12, name
    assert np.allclose(np.linalg.norm(quat, axis=2), 1.0)


def test_the_reference_imu_reading_is_computed_once_per_reference_and_robot(robot, run_of):
    """The reference's accelerometer reading is kept per (robot, reference) pair: two runs on one reference
    share it (read-only), a new reference object gets its own, equal to the direct computation."""
    from testbed.metrics.tracking import _imu_reading, reference_accelerometer

    a = run_of("jerk", "pid")
    b = replace(a, controller="another run on the same reference")
    first = reference_accelerometer(robot, a)
    assert reference_accelerometer(robot, b) is first and not first.flags.writeable
    other = replace(a.reference, theta_d=a.reference.theta_d.copy())
    fresh = reference_accelerometer(robot, replace(a, reference=other))
    assert fresh is not first and np.array_equal(fresh, _imu_reading(robot, a.reference))


def test_servo_period_must_be_multiple_of_physics_step(robot, plan_of):
    ref = plan_of("jerk").sample(robot, Ts=1.1e-3 + 1e-5)
    with pytest.raises(ConfigError, match="not an integer multiple"):
        sim.run(Plant(robot), controllers.make("pid", robot, ref), ref)


def test_bad_reference(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    bad = ref.theta_d.copy()
    bad[10, 2] = np.nan
    with pytest.raises(TrajectoryError,
                       match=r"reference theta_d \(ticks x joints\) must be finite values; entry \[10, 2\] is nan"):
        replace(ref, theta_d=bad)
    with pytest.raises(TrajectoryError, match="shape"):
        replace(ref, u_d=ref.u_d[:-1])


def test_divergence_stops_with_partial_run(robot, plan_of):
    ref = plan_of("jerk").sample(robot)

    class Unstable:
        name, velocity, diagnostics = "unstable", "difference", {}

        def reset(self):
            pass

        def __call__(self, k, theta, dtheta):
            return ref.u_hold[k] - 1e3 * (ref.theta_d[k] - theta) if k > 50 else ref.u_hold[k]

    with pytest.raises(SimulationDiverged, match="diverged at tick") as e:
        sim.run(Plant(robot), Unstable(), ref)
    assert e.value.run is not None and 50 < len(e.value.run.t) < len(ref)


def test_velocity_convention_mismatch_is_refused(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    with pytest.raises(ConfigError, match="speed"):
        sim.run(Plant(robot, EXACT), controllers.make("pid", robot, ref), ref)


def test_unwritable_recording_path(robot, tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        record.check_writable(tmp_path / "nope" / "x.rrd")
    afile = tmp_path / "afile"
    afile.write_text("")
    with pytest.raises(ConfigError, match="does not exist"):
        record.check_writable(afile / "x.rrd")
    with pytest.raises(ConfigError, match="is a directory"):
        record.check_writable(tmp_path)


def test_simulate_cli_bad_rrd_exit_2(tmp_path):
    r = cli("simulate", "--rrd", str(tmp_path / "missing" / "r.rrd"))
    assert r.returncode == 2 and "does not exist" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "missing").exists()


def test_simulate_cli_json(tmp_path):
    out = tmp_path / "sim.rrd"
    r = cli("simulate", "--controller", "pid", "--json", "--rrd", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert len(d["rms_theta"]) == 6 and len(d["rms_xyz"]) == 3 and len(d["u_peak_ratio"]) == 6
    assert d["rrd"] == str(out) and out.stat().st_size > 0


def test_one_tick_delay_option(robot, plan_of):
    ref = plan_of("jerk").sample(robot)
    short = replace(ref, t=ref.t[:300], theta_d=ref.theta_d[:300], dtheta_d=ref.dtheta_d[:300],
                    ddtheta_d=ref.ddtheta_d[:300], u_d=ref.u_d[:300], u_hold=ref.u_hold[:300],
                    q_d=ref.q_d[:300], H=300)
    now = sim.run(Plant(robot), controllers.make("pid", robot, short), short)
    late = sim.run(Plant(robot, delay=1), controllers.make("pid", robot, short), short)
    assert np.allclose(late.u[1:], np.clip(late.u_cmd[:-1], -robot.u_max, robot.u_max))
    assert not np.array_equal(now.theta, late.theta)


@pytest.mark.slow
def test_pid_scenario_script(tmp_path):
    import subprocess
    import sys

    from conftest import ROOT

    r = subprocess.run([sys.executable, "-m", "scenarios.fig_2_5_time_optimal", "--json", "--out", str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert max(d["u_peak_ratio"]) > 1.2  # the pure time-optimal plan overruns the limits (thesis Fig. 2.5)
    assert (tmp_path / "pid_time-optimal.png").stat().st_size > 0
    assert (tmp_path / "pid_time-optimal.rrd").stat().st_size > 0
