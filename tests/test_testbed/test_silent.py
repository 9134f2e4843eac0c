"""Issue 22, the silent wrong answers: controller reuse, grid-campaign summaries, the exported URDF's
inertia, the rated speeds, and the ensemble's intervals around the default plant."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import controllers
from conftest import cli, m16ib_defaults, m16ib_text
from testbed import campaign as C
from testbed import sim
from testbed.defaults import default_plant, setup
from testbed.errors import TestbedError


@pytest.fixture(scope="module")
def st():
    return setup()


def _short(st, ticks: int = 800):
    """The first ``ticks`` of the default reference then a hold (a run that is quick but moves every joint)."""
    from dataclasses import replace

    ref = st.reference
    return replace(ref, t=ref.t[:ticks], theta_d=ref.theta_d[:ticks], dtheta_d=ref.dtheta_d[:ticks],
                   ddtheta_d=ref.ddtheta_d[:ticks], u_d=ref.u_d[:ticks], u_hold=ref.u_hold[:ticks],
                   q_d=ref.q_d[:ticks], H=min(ref.H, ticks - 100))


@pytest.mark.parametrize("name", controllers.names())
def test_one_controller_object_run_twice_is_bitwise_the_same(st, name):
    """Every registered controller: the second run of the same object on an identical plant equals the
    first to the last bit (``sim.run`` calls ``reset``), and equals a fresh object's run."""
    ref = _short(st)
    ctl = controllers.make(name, st.robot, ref)
    a = sim.run(default_plant(st.robot, 3), ctl, ref)
    b = sim.run(default_plant(st.robot, 3), ctl, ref)
    c = sim.run(default_plant(st.robot, 3), controllers.make(name, st.robot, ref), ref)
    for x in (b, c):
        assert np.array_equal(a.theta, x.theta) and np.array_equal(a.u, x.u)
        for k, v in a.diagnostics.items():
            assert np.array_equal(v, x.diagnostics[k], equal_nan=True), k


def test_grid_campaign_summary_has_one_row_per_controller_and_setting(tmp_path):
    """``--grid payload_rel=0.01,0.05`` with two controllers and three seeds: four summary rows of three runs
    each, whose means are the rows' own means (recomputed here), and a "(of 3 seeds)" count."""
    specs = C.expand([1, 2, 3], ["pid", "pwa"], {"payload_rel": [0.01, 0.05]})
    res = C.run_campaign(specs, tmp_path, jobs=2, progress=False)
    s = C.summarize(res.rows)
    rows = s["by_inputs"]
    keys = {(e["controller"], e["inputs"]["payload_rel"]) for e in rows}
    assert keys == {("pid", 0.01), ("pid", 0.05), ("pwa", 0.01), ("pwa", 0.05)} and len(rows) == 4
    for e in rows:
        mine = [r for r in res.rows
                if r["controller"] == e["controller"] and r["plant_payload_rel"] == e["inputs"]["payload_rel"]]
        assert e["runs"] == 3 == len(mine)
        assert np.isclose(e["mean"][0], np.mean([r["rms_theta_1"] for r in mine]), rtol=1e-12)
    assert "of 3 seeds" in C.summary_table(s)


def test_a_second_model_into_the_same_folder_is_refused(tmp_path):

    C.run_campaign(C.expand([0], ["pid"]), tmp_path / "c", jobs=1, progress=False)
    other = tmp_path / "other.xml"
    other.write_text(m16ib_text().replace('mass="18.37"', 'mass="18.4"'))
    m16ib_defaults(tmp_path)
    with pytest.raises(TestbedError, match="another model"):
        C.run_campaign(C.expand([0], ["pid"], model=str(other)), tmp_path / "c", jobs=1, progress=False)
    r = cli("campaign", "--controllers", "pid", "--seeds", "0", "--model", str(other), "--out", str(tmp_path / "c"))
    assert r.returncode == 2 and "another model" in r.stderr


def test_exported_urdf_and_srdf_carry_the_rotor_inertia(tmp_path, st):
    """``export-urdf`` then pinocchio (URDF + SRDF rotor parameters): the mass matrix at home, and at a
    random pose, equals the rigid model's (link inertia plus reflected rotor inertia G^2 J_m) to 1e-9."""
    out = tmp_path / "m.urdf"
    r = cli("export-urdf", "--out", str(out))
    assert r.returncode == 0, r.stderr
    srdf = out.with_suffix(".srdf")
    assert srdf.exists()
    model = pin.buildModelFromUrdf(str(out))
    pin.loadRotorParameters(model, str(srdf), False)
    model.armature = model.rotorInertia * model.rotorGearRatio**2
    data = model.createData()
    for q in (st.robot.home_q, np.array([0.3, -0.2, 0.4, 1.0, -0.7, 2.0])):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        ref = st.robot.rigid.M(q)
        assert np.allclose(M, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max()), np.abs(M - ref).max()
    # the rotors matter: their reflected inertia is more than 1 % of every diagonal entry
    G, J = st.robot.G, st.robot.J_m
    assert np.all(G**2 * J > 0.01 * np.diag(st.robot.rigid.M(st.robot.home_q)))


def test_a_study_planned_with_the_rated_speeds_respects_them():
    """max |dq| / max_speed <= 1 + 1e-6 on the 1 kHz reference of the accel study planned with the rated speeds
    (``speed_limits=True``: the M-16iB's folder plans without them, as the thesis does), and the plan's own check
    agrees; the accel plan without them exceeds them and says so in its speed ratio (the default jerk plan keeps
    them on the fitted path: test_study_path)."""
    from planners import speed_ratio
    from testbed.defaults import setup

    default = setup(variant="accel")
    assert default.robot.defaults.speed_limits is False and np.max(speed_ratio(default.plan, default.robot)) > 1
    st = setup(variant="accel", speed_limits=True)
    G = st.robot.G
    vmax = st.robot.drive.max_speed
    ratio = np.abs(st.reference.dtheta_d / G).max(0) / vmax
    print("speed ratio per joint", ratio.round(6))
    assert ratio.max() <= 1 + 1e-6
    assert np.allclose(speed_ratio(st.plan, st.robot), ratio, rtol=1e-6, atol=1e-9)


def _wilson_low(k: int, n: int) -> float:
    from scipy.stats import binomtest

    return binomtest(int(k), n).proportion_ci(method="wilson").low


@pytest.mark.slow
def test_ensemble_intervals_contain_the_default_plant(tmp_path):
    """``compare --ensemble 16``: member 0 is the default plant (its rows equal ``testbed compare``'s to the
    last digit), and the 5-95 % intervals contain the default plant's ratios on at least 75 % of the
    axes (measured 81 % with 32 members)."""
    r = cli("compare", "--ensemble", "16", "--controllers", "pid,atv,pwa", "--out", str(tmp_path / "e"), "--json")
    assert r.returncode == 0, r.stderr[-1500:]
    e = json.loads(r.stdout)["ensemble"]
    assert e["n"] == 16
    rows = C.read_rows(tmp_path / "e")
    m0 = {x["controller"]: x for x in rows if x["seed"] == 0}
    c = cli("compare", "--controllers", "pid,atv,pwa", "--json", "--rrd", str(tmp_path / "c.rrd"))
    comp = json.loads(c.stdout)["controllers"]
    inside, total = 0, 0
    for name in ("atv", "pwa"):
        assert [m0[name][f"rms_theta_{i}"] for i in range(1, 7)] == comp[name]["rms_theta"]
        ratio0 = (np.r_[comp[name]["rms_theta"], comp[name]["rms_xyz"]]
                  / np.r_[comp["pid"]["rms_theta"], comp["pid"]["rms_xyz"]])
        lo, hi = np.array(e["ratio_to_pid"][name]["lo"]), np.array(e["ratio_to_pid"][name]["hi"])
        inside += int(np.sum((ratio0 >= lo) & (ratio0 <= hi)))
        total += len(ratio0)
    print("inside", inside, "of", total)
    assert inside >= 0.75 * total
    # the verdict, recomputed from the campaign's rows: better / worse where the 95 % Wilson interval of the
    # members' share clears the threshold (scipy's Wilson interval, an independent implementation)
    from testbed.studies.ensemble import HELD

    for name in ("atv", "pwa"):
        by = {x["seed"]: x for x in rows if x["controller"] == name}
        pid = {x["seed"]: x for x in rows if x["controller"] == "pid"}
        R = np.array([[by[k][a] / pid[k][a] for a in C.axes(6)] for k in sorted(by)])
        lows = [(_wilson_low(b, len(R)), _wilson_low(w, len(R))) for b, w in zip((R < 1).sum(0), (R > 1).sum(0))]
        want = ["better" if lb >= HELD else "worse" if lw >= HELD else "undecided" for lb, lw in lows]
        assert e["verdict"][name]["axes"] == want, (name, e["verdict"][name])
