"""Issue 53: the experiment as one value (testbed.experiment): frozen and hashable, read from JSON with unknown
fields refused, keyed by content; realized as the default set-up is; the runner's typed result is the campaign
row and the compare JSON to the bit."""

from __future__ import annotations

import json
from dataclasses import FrozenInstanceError
from pathlib import Path

import numpy as np
import pytest

from testbed.errors import ConfigError
from testbed.experiment import Experiment, RunResult, realize, run_all


def test_an_experiment_is_a_frozen_hashable_value_that_round_trips_through_json():
    e = Experiment.of(options={"pwa": {"gamma": 8.0}, "pid": {}}, plant={"payload_rel": 0.05}, seed=3,
                      controllers=("pid", "pwa"), duration=5.0)
    assert hash(e) == hash(Experiment.from_dict(json.loads(json.dumps(e.to_dict()))))
    assert Experiment.from_dict(json.loads(json.dumps(e.to_dict()))) == e
    assert e.options_of("pwa") == {"gamma": 8.0} and e.options_of("pid") == {} and e.plant_fields["payload_rel"] == 0.05
    assert e.key() == Experiment.from_dict(e.to_dict()).key() and e.key() != e.with_(seed=4).key()
    with pytest.raises(FrozenInstanceError):
        e.seed = 5  # type: ignore[misc]
    assert len({e, e.with_(seed=3), e.with_(seed=4)}) == 2


@pytest.mark.parametrize("data, needle", [
    ({"seeds": 3}, "unknown field(s) 'seeds'"),
    ({"controllers": ["pid"], "options": {"pwa": {"gamma": 8}}}, "names controller(s) pwa"),
    ({"path": "a.csv", "plan": "p.npz"}, "'path' (a.csv) is not used with it"),
    ({"reference": "wobbly"}, "'reference' must be one of"),
    ({"seed": -1}, "'seed' must be a non-negative integer"),
    ({"controllers": ["pid", "pid"]}, "each controller once"),
    ([1, 2], "an experiment is a JSON object"),
])
def test_a_bad_experiment_is_refused_naming_the_field(data, needle):
    with pytest.raises(ConfigError) as exc:
        Experiment.from_dict(data, "e.json")
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_the_key_holds_a_file_by_its_content(tmp_path):
    f = tmp_path / "mine.csv"
    f.write_text("0,0,0,0,0,0\n")
    e = Experiment(path=str(f))
    k = e.key()
    f.write_text("0,0,0,0,0,0.1\n")
    assert e.key() != k


def test_realize_is_the_default_setup_and_the_runner_is_the_campaign_s_row():
    """The default experiment realized is `testbed.defaults.setup()` to the bit, and PID's RunResult.row() is the
    campaign worker's row of the same run (seed 2) to the bit; its JSON is metrics.summary's."""
    from testbed import campaign, metrics
    from testbed.defaults import setup

    st = realize(Experiment())
    ref = setup()
    assert st.plan.t_f == ref.plan.t_f and np.array_equal(st.reference.u_d, ref.reference.u_d)
    exp = Experiment(controllers=("pid",), seed=2)
    res = run_all(st, exp)["pid"]
    assert isinstance(res, RunResult)
    row = campaign.run_one(campaign.RunSpec(2, "pid"))
    mine = res.row(st.robot)
    assert all(mine[k] == row[k] for k in campaign.outputs(6) if k != "wall_s"), (mine, row)
    assert res.to_json()["rms_theta"] == metrics.summary(st.robot, res.run)["rms_theta"]


def test_a_users_experiment_file_runs_through_testbed_compare(tmp_path):
    """A user's experiment in one JSON file outside the repository: `testbed compare --experiment FILE` runs it,
    and its numbers are those of the same flags."""
    from conftest import cli

    e = Experiment.of(controllers=("pid",), seed=1, plant={"payload_rel": 0.03})
    f = tmp_path / "mine.json"
    f.write_text(json.dumps(e.to_dict()))
    r = cli("compare", "--experiment", str(f), "--json", "--rrd", str(tmp_path / "a.rrd"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-800:]
    flags = cli("compare", "--controllers", "pid", "--seed", "1", "--plant", "payload_rel=0.03", "--json", "--rrd",
                str(tmp_path / "b.rrd"), cwd=tmp_path)
    a, b = json.loads(r.stdout), json.loads(flags.stdout)
    assert a["controllers"]["pid"]["rms_theta"] == b["controllers"]["pid"]["rms_theta"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"controllers": ["pid"], "gamma": 3}))
    r = cli("compare", "--experiment", str(bad), cwd=tmp_path)
    assert r.returncode == 2 and "unknown field(s) 'gamma'" in r.stderr and r.stderr.strip().count("\n") == 0
    left = sorted(p.name for p in Path(tmp_path).iterdir())
    assert left == [".testbed-cache", "a.rrd", "b.rrd", "bad.json", "mine.json"], left


def test_testbed_run_lists_every_runnable_scenario_and_runs_one_as_python_m_does(tmp_path):
    """`testbed run --list` names every scenario module with a __main__ block (read from the sources), and
    `testbed run NAME -- ARGS` prints what `python -m scenarios.NAME ARGS` prints; an unknown name is one line."""
    import subprocess
    import sys

    from conftest import ROOT, cli

    runnable = sorted(p.stem for p in (ROOT / "scenarios").glob("*.py")
                      if 'if __name__ == "__main__":' in p.read_text() and not p.stem.startswith("_"))
    r = cli("run", "--list")
    assert r.returncode == 0 and [ln.split()[0] for ln in r.stdout.strip().splitlines()] == runnable
    r = cli("run", "table_units", "--", "--json")
    direct = subprocess.run([sys.executable, "-m", "scenarios.table_units", "--json"], cwd=ROOT, capture_output=True,
                            text=True, timeout=600)
    assert r.returncode == 0 and direct.returncode == 0, r.stderr[-500:]
    assert json.loads(r.stdout) == json.loads(direct.stdout)
    r = cli("run", "no_such_study")
    assert r.returncode == 2 and "unknown experiment 'no_such_study'" in r.stderr
    assert r.stderr.strip().count("\n") == 0
    e = tmp_path / "e.json"
    e.write_text(json.dumps(Experiment(controllers=("pid",)).to_dict()))
    r = cli("run", str(e), cwd=tmp_path)
    assert r.returncode == 0 and "RMS tracking errors" in r.stdout, r.stderr[-500:]
