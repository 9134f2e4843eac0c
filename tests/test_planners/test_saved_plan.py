"""A saved plan runs from the command line: ``--plan FILE`` on simulate, compare and certify."""

from __future__ import annotations

import json

import pytest

from conftest import cli


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    d = tmp_path_factory.mktemp("plans")
    r = cli("plan", "--out", str(d / "p.npz"), "--json")
    assert r.returncode == 0, r.stderr
    r1 = cli("plan", "--robot", "toy_1dof", "--out", str(d / "toy.npz"))
    assert r1.returncode == 0, r1.stderr
    r2 = cli("plan", "--robot", "puma560", "--out", str(d / "puma.npz"))
    assert r2.returncode == 0, r2.stderr
    return d


def test_simulate_with_a_saved_plan_is_the_run_of_that_plan(saved):
    """The saved plan is the planned one (testbed plan runs as planned): the same run as --duration planned, to
    the last digit (Plan.save / load keep it bit for bit)."""
    a = cli("simulate", "--plan", str(saved / "p.npz"), "--json")
    b = cli("simulate", "--duration", "planned", "--json")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    da, db = json.loads(a.stdout), json.loads(b.stdout)
    assert da["t_f"] == db["t_f"] and da["rms_theta"] == db["rms_theta"] and da["rms_xyz"] == db["rms_xyz"]
    assert da["plan_file"] == str(saved / "p.npz")


def test_a_saved_plan_can_be_run_slower(saved):
    r = cli("simulate", "--plan", str(saved / "p.npz"), "--duration", "4.5", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["t_f"] == pytest.approx(4.5, abs=1e-9)


def test_compare_and_certify_run_a_saved_plan(saved, tmp_path):
    r = cli("compare", "--plan", str(saved / "p.npz"), "--controllers", "pid,pwa", "--json", "--rrd",
            str(tmp_path / "c.rrd"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["path"].startswith("saved plan") and d["variant"] == "jerk" and d["lam"] == 0.02
    r = cli("certify", "--plan", str(saved / "p.npz"), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["status"] in ("certified", "not certified")


@pytest.mark.parametrize("args, needle", [
    (["simulate", "--variant", "accel"], "--variant is not used with --plan"),
    (["simulate", "--lam", "0.1"], "--lam is not used with --plan"),
    (["certify", "--grid-points", "600"], "--grid-points is not used with --plan"),
])
def test_a_saved_plan_refuses_what_would_replan(saved, args, needle):
    r = cli(*args, "--plan", str(saved / "p.npz"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr, r.stderr


def test_a_plan_of_another_six_joint_robot_is_refused_not_run(saved):
    """The case where a wrong input would look plausible: the PUMA's plan has six joints like the M-16iB's; its
    torques are not the M-16iB's inverse dynamics, so it is refused (and runs on the PUMA it was made for)."""
    r = cli("simulate", "--plan", str(saved / "puma.npz"))
    assert r.returncode == 2 and "was not planned for the robot" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    r = cli("simulate", "--robot", "puma560", "--plan", str(saved / "puma.npz"), "--json")
    assert r.returncode == 0, r.stderr


def test_a_plan_of_another_robot_or_no_plan_is_refused(saved, tmp_path):
    r = cli("simulate", "--plan", str(saved / "toy.npz"))
    assert r.returncode == 2 and "has 1 joints" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    r = cli("compare", "--plan", str(tmp_path / "missing.npz"))
    assert r.returncode == 2 and "no plan file" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    r = cli("simulate", "--plan", str(tmp_path / "junk.npz"))
    assert r.returncode == 2 and "junk.npz" in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_a_builtin_variant_resolves_to_its_class():
    import planners
    from planners.convex import ConvexTopp

    assert planners.resolve("jerk") is ConvexTopp and planners.resolve("time-optimal") is ConvexTopp


def _rewrite_meta(src, dest, edit):
    """Copy plan file ``src`` to ``dest`` with its JSON meta changed by ``edit`` (a dict in place)."""
    import numpy as np

    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays.pop("meta")))
    edit(meta)
    with open(dest, "wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
    return dest


def test_plan_files_carry_their_version_and_an_older_one_loads_the_same(saved, tmp_path):
    """Issue 40: a saved plan says its file version; one of an earlier release (no version field: version 1; its
    config in the module planners.config, since renamed; version 2: the grid size named n, now N) loads and gives
    the same plan to the bit; a newer version is refused in one line naming it."""
    import numpy as np

    from testbed.reference import Plan

    with np.load(saved / "p.npz") as z:
        assert json.loads(str(z["meta"]))["version"] == Plan.VERSION
    now = Plan.load(saved / "p.npz")
    def earlier(m):  # as the earlier releases wrote it: no version, the configs in planners/config.py, grid n
        m.pop("version")
        m["config_class"] = m["config_class"].replace("planners.options:", "planners.config:")
        m["config"]["n"] = m["config"].pop("N")

    def version2(m):  # the version field, the grid still n
        m.update(version=2)
        m["config"]["n"] = m["config"].pop("N")

    for name, edit in (("v1", earlier), ("v2", version2)):
        old = Plan.load(_rewrite_meta(saved / "p.npz", tmp_path / f"{name}.npz", edit))
        assert old.t_f == now.t_f and np.array_equal(old.tau, now.tau) and old.config == now.config, name
        assert old.config.N == now.N
    newer = _rewrite_meta(saved / "p.npz", tmp_path / "v9.npz", lambda m: m.update(version=9))
    r = cli("simulate", "--plan", str(newer))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "has version 9" in r.stderr, r.stderr


def test_the_old_grid_flag_plans_the_same_and_names_the_new_one():
    """``--n`` stays for one release as a deprecated alias of ``--grid-points``: the same plan, and one
    warning line saying which name to use."""
    new = cli("plan", "--variant", "time-optimal", "--grid-points", "300", "--json")
    old = cli("plan", "--variant", "time-optimal", "--n", "300", "--json")
    assert new.returncode == 0 and old.returncode == 0, old.stderr
    assert json.loads(old.stdout)["t_f"] == json.loads(new.stdout)["t_f"]
    said = [ln for ln in old.stderr.splitlines() if "deprecated" in ln]
    assert len(said) == 1 and "--n" in said[0] and "--grid-points" in said[0], old.stderr
    assert "deprecated" not in new.stderr


def test_the_ensemble_runs_a_saved_plan_with_each_member_s_own_feedforward(saved, tmp_path):
    """Issue 53: ``compare --ensemble N --plan FILE`` runs the saved motion on every member. Member 0 (the nominal
    robot) runs the file itself: its rows equal ``compare --seeds 0 --plan FILE``'s. Member 1 runs the same motion
    (the same grid and time law) with its own torques: its plan passes the saved-plan check on its own drawn robot
    and is refused on the nominal one, whose inverse dynamics it is not (the check of another robot's plan)."""
    import numpy as np

    from testbed import campaign
    from testbed.defaults.setup import saved_setup
    from testbed.errors import ConfigError
    from testbed.model.robot import Robot
    from testbed.reference import Plan

    plan = str(saved / "p.npz")
    r = cli("compare", "--ensemble", "2", "--plan", plan, "--controllers", "pid,pwa", "--out", str(tmp_path / "e"),
            "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)["ensemble"]
    assert d["members"] == 2 and d["saved_plan"]["file"] == plan and d["saved_plan"]["torque_ratio_max"] > 0
    s = cli("compare", "--seeds", "0", "--plan", plan, "--controllers", "pid,pwa", "--out", str(tmp_path / "s"),
            "--json")
    assert s.returncode == 0, s.stderr
    rows = {(x["seed"], x["controller"]): x for x in campaign.read_rows(tmp_path / "e")}
    alone = {x["controller"]: x for x in campaign.read_rows(tmp_path / "s")}
    axes = campaign.axes_of(list(alone.values()))
    for name in ("pid", "pwa"):
        assert [rows[(0, name)][a] for a in axes] == [alone[name][a] for a in axes], name
    own, member = Plan.load(plan), Plan.load(tmp_path / "e" / "members" / "plan0001.npz")
    for f in ("s", "a", "b", "t"):
        assert np.array_equal(getattr(own, f), getattr(member, f)), f
    assert not np.allclose(own.tau, member.tau, rtol=1e-6, atol=1e-6)
    drawn = Robot.load(tmp_path / "e" / "members" / "member0001.xml")
    saved_setup(drawn, tmp_path / "e" / "members" / "plan0001.npz")  # its own robot's torques: accepted
    with pytest.raises(ConfigError, match="was not planned for the robot"):
        saved_setup(Robot.load(), tmp_path / "e" / "members" / "plan0001.npz")


def test_the_ensemble_refuses_another_robot_s_plan_before_drawing_a_member(saved, tmp_path):
    """A saved plan of another six-joint robot (the PUMA's) is refused in one line, exit 2, before any member
    is drawn or written (the folder holds no member model)."""
    out = tmp_path / "e"
    r = cli("compare", "--ensemble", "2", "--plan", str(saved / "puma.npz"), "--controllers", "pid", "--out",
            str(out))
    assert r.returncode == 2 and "was not planned for the robot" in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not list(out.rglob("member*.xml"))
