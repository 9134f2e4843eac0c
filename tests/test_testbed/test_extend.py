"""Issue 23: a researcher's own controller, planner and path, outside the package, run by the README's
own example code (extracted from docs/extending.md), and the save/load round trips."""

from __future__ import annotations

import importlib.util
import json
import re
import sys

import numpy as np
import pytest

from conftest import ROOT, cli


def _block(name: str) -> str:
    text = (ROOT / "docs/extending.md").read_text()
    m = re.search(rf"<!-- BEGIN {name} -->\n```python\n(.*?)```\n<!-- END {name} -->", text, re.S)
    assert m, f"docs/extending.md has no {name} block"
    return m.group(1)


@pytest.fixture(scope="module")
def outside(tmp_path_factory):
    """A folder outside the package with the docs' examples in it (docs/extending.md)."""
    d = tmp_path_factory.mktemp("outside")
    (d / "mypd.py").write_text(_block("example-controller"))
    (d / "margin.py").write_text(_block("example-planner"))
    (d / "slow.py").write_text(_block("example-constraint"))
    return d


def _load(d, name):
    spec = importlib.util.spec_from_file_location(f"outside_{name}", d / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_readme_examples_are_short():
    assert len(_block("example-controller").strip().splitlines()) <= 35
    assert len(_block("example-planner").strip().splitlines()) <= 25
    assert len(_block("example-constraint").strip().splitlines()) <= 25


def test_readme_constraint_example_keeps_its_limits(outside, robot, path):
    """The README's own constraint objects: wrist speeds (pinocchio-free, from the plan's motion) and the TCP
    speed (pinocchio's frame Jacobian at 0.1 ms samples) stay under their limits, and they bind."""
    from test_constraints import tcp_speed

    import planners

    plan = _load(outside, "slow").slow_planner().plan(path, robot)
    free = planners.make("time-optimal").plan(path, robot)
    wrist = planners.speed_ratio(plan, robot)[3:]
    v = tcp_speed(plan, robot)
    print("wrist / rated", wrist.round(7), "TCP peak", v.max().round(7), "t_f", free.t_f, "->", plan.t_f)
    assert wrist.max() <= 0.5 * (1 + 1e-6) and v.max() <= 1.5 * (1 + 1e-6)
    assert max(wrist.max() / 0.5, v.max() / 1.5) >= 1 - 1e-3  # one of them binds
    assert plan.t_f > free.t_f


def test_outside_controller_in_compare_equals_a_direct_run(outside):
    """``compare --controllers pid,mypd:PD`` from the user's folder; its row equals ``sim.run`` of the same
    class through the API on the same default plant (bitwise)."""
    r = cli("compare", "--controllers", "pid,mypd:PD", "--json", "--rrd", str(outside / "c.rrd"), cwd=outside)
    assert r.returncode == 0, r.stderr[-1000:]
    d = json.loads(r.stdout)
    row = d["controllers"]["mypd:PD"]
    assert "mypd:PD" in d["ratios_to_pid"]
    from testbed import metrics, sim
    from testbed.defaults import default_plant, setup

    st = setup()
    PD = _load(outside, "mypd").PD
    run = sim.run(default_plant(st.robot, 0), PD(st.robot, st.reference), st.reference)
    m = metrics.rms(run)
    assert np.array_equal(np.asarray(row["rms_theta"]), m["rms_theta"])
    assert np.array_equal(np.asarray(row["rms_xyz"]), m["rms_xyz"])
    # and PD is not PID (the gains differ): the rows differ
    assert not np.array_equal(np.asarray(d["controllers"]["pid"]["rms_theta"]), m["rms_theta"])


def test_outside_controller_options_and_simulate(outside):
    r = cli("simulate", "--controller", "mypd:PD", "-o", "mypd:PD.kp_scale=1.5", "--json", cwd=outside)
    assert r.returncode == 0, r.stderr[-1000:]
    assert json.loads(r.stdout)["options"] == {"kp_scale": 1.5}
    r = cli("simulate", "--controller", "mypd:PD", "-o", "mypd:PD.kp_scale=abc", cwd=outside)
    assert r.returncode == 2 and "kp_scale" in r.stderr and r.stderr.strip().count("\n") == 0


def test_outside_controller_in_a_local_campaign(outside):
    r = cli("campaign", "--controllers", "pid,mypd:PD", "--seeds", "0-1", "--out", str(outside / "k"), "--json",
            cwd=outside)
    assert r.returncode == 0, r.stderr[-1000:]
    d = json.loads(r.stdout)["summary"]
    names = {e["controller"] for e in d["by_inputs"]}
    assert names == {"pid", "mypd:PD"} and all(e["runs"] == 2 for e in d["by_inputs"])


@pytest.mark.slow
def test_outside_controller_in_a_ray_campaign(outside):
    """The same campaign on Ray (a local cluster): the workers import the user's module too, and the rows
    equal the local backend's."""
    r = cli("campaign", "--controllers", "mypd:PD", "--seeds", "0", "--backend", "ray", "--jobs", "2", "--out",
            str(outside / "ray"), "--json", cwd=outside)
    assert r.returncode == 0, r.stderr[-1000:]
    ray_row = json.loads(r.stdout)["summary"]["by_inputs"][0]
    r = cli("campaign", "--controllers", "mypd:PD", "--seeds", "0", "--out", str(outside / "loc"), "--json",
            cwd=outside)
    loc_row = json.loads(r.stdout)["summary"]["by_inputs"][0]
    assert ray_row["mean"] == loc_row["mean"]


def test_outside_planner_plans_like_the_builtin_it_wraps(outside):
    r = cli("plan", "--variant", "margin:Margin", "--json", cwd=outside)
    assert r.returncode == 0, r.stderr[-1000:]
    t_f = json.loads(r.stdout)["t_f"]
    import planners
    from testbed.defaults import setup

    st = setup(duration="planned")  # the planner's own travel time (plan never rescales)
    direct = planners.make("jerk", lam=0.02, tau_max=tuple(0.9 * st.robot.tau_max)).plan(st.path, st.robot)
    full = planners.make("jerk", lam=0.02).plan(st.path, st.robot)  # the same options at the full torque
    assert t_f == direct.t_f and t_f > full.t_f  # less torque: slower, to the last digit the same plan
    assert json.loads(r.stdout)["planner"] == "margin:Margin"
    r = cli("plan", "--variant", "margin:Margin", cwd=outside)  # issue 55: it printed "variant jerk (lam = 0.02)"
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("variant "))
    assert line.split()[1] == "margin:Margin" and "the plan it returned: jerk" in line, line
    r = cli("plan", "--variant", "margin:Margin", "--grid-points", "600", cwd=outside)
    assert r.returncode == 2 and "has no option 'N'" in r.stderr


def test_a_users_planner_refuses_a_tcp_speed_limit(outside):
    r = cli("plan", "--variant", "margin:Margin", "--tcp-speed", "1.0", cwd=outside)
    assert r.returncode == 2 and "takes no constraint objects" in r.stderr and r.stderr.strip().count("\n") == 0


def test_own_path_file_through_plan_and_simulate(outside):
    """A waypoint CSV (header line, six joints, rad) plans and simulates; its travel time equals the API's."""
    from testbed.defaults import setup

    st = setup()
    q = st.path.h(np.linspace(0, 1, 12))
    f = outside / "waypoints.csv"
    f.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(f"{v:.12g}" for v in row) for row in q) + "\n")
    r = cli("plan", "--path", str(f), "--json", cwd=outside)
    assert r.returncode == 0, r.stderr[-800:]
    t_file = json.loads(r.stdout)["t_f"]
    assert t_file == setup(path=str(f)).plan.t_f
    r = cli("simulate", "--path", str(f), "--json", cwd=outside)
    assert r.returncode == 0 and json.loads(r.stdout)["path"] == str(f)


def test_plan_and_reference_round_trip_bitwise(tmp_path):
    from testbed.defaults import setup
    from testbed.reference import Plan, Reference

    st = setup()
    st.plan.save(tmp_path / "p.npz")
    p2 = Plan.load(tmp_path / "p.npz")
    for k in Plan.ARRAYS:
        assert np.array_equal(getattr(p2, k), getattr(st.plan, k)), k
    assert p2.t_f == st.plan.t_f and p2.config == st.plan.config
    assert np.array_equal(p2.sample(st.robot).theta_d, st.reference.theta_d)
    st.reference.save(tmp_path / "r.npz")
    r2 = Reference.load(tmp_path / "r.npz")
    for k in Reference.ARRAYS:
        assert np.array_equal(getattr(r2, k), getattr(st.reference, k)), k
    assert r2.H == st.reference.H and r2.Ts == st.reference.Ts


def test_controllers_and_planners_share_one_registry_class():
    """One class resolves built-ins, registered classes, entry points and module:Class for both (issue: the two
    registries had different shapes, and planners.resolve("jerk") refused a name it listed)."""
    import controllers
    import planners
    from planners.convex import ConvexTopp
    from testbed.errors import ConfigError
    from testbed.plugins import Registry

    assert isinstance(controllers.REGISTRY, Registry) and isinstance(planners.REGISTRY, Registry)
    assert all(planners.resolve(n) is ConvexTopp for n in planners.BUILTIN)
    for name in controllers.names():
        cls, presets = controllers.resolve(name)
        assert issubclass(cls, controllers.Controller) and presets == controllers.PRESETS.get(name, {})
    with pytest.raises(ConfigError, match="is taken"):
        planners.register("jerk", ConvexTopp)
    with pytest.raises(ConfigError, match="unknown planner variant 'warp'; choose from time-optimal"):
        planners.resolve("warp")
    with pytest.raises(ConfigError, match="without ':' or ','"):
        controllers.register("a,b", controllers.resolve("pid")[0])


def test_the_docs_experiment_runs_as_written_through_compare_and_run(outside):
    """docs/extending.md's experiment file (the user's own controller in it, beside it in the same folder), run by
    `testbed compare --experiment` and `testbed run FILE.json`: the same numbers, and they are the flags' run of the
    same experiment."""
    text = (ROOT / "docs/extending.md").read_text()
    m = re.search(r"<!-- BEGIN example-experiment -->\n```json\n(.*?)```\n<!-- END example-experiment -->", text, re.S)
    assert m, "docs/extending.md has no example-experiment block"
    (outside / "mine.json").write_text(m.group(1))
    a = cli("compare", "--experiment", "mine.json", "--json", "--rrd", str(outside / "x.rrd"), cwd=outside)
    assert a.returncode == 0, a.stderr[-1000:]
    b = cli("run", "mine.json", "--json", cwd=outside)
    assert b.returncode == 0, b.stderr[-1000:]
    c = cli("compare", "--controllers", "pid,mypd:PD", "-o", "mypd:PD.kp_scale=1.5", "--plant", "payload_rel=0.05",
            "--seed", "3", "--duration", "5", "--json", "--rrd", str(outside / "y.rrd"), cwd=outside)
    assert c.returncode == 0, c.stderr[-1000:]
    da, db, dc = (json.loads(r.stdout) for r in (a, b, c))
    for name in ("pid", "mypd:PD"):
        assert da["controllers"][name]["rms_theta"] == db["controllers"][name]["rms_theta"]
        assert da["controllers"][name]["rms_theta"] == dc["controllers"][name]["rms_theta"]
    assert da["t_f"] == 5.0
