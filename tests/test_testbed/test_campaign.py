"""Campaigns: local and Ray backends agree bit for bit, resume, faults, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, cli, m16ib_defaults, m16ib_text
from testbed import campaign as C
from testbed.errors import ConfigError


def _ray_leftovers() -> set[str]:
    """Ray's folders where a local cluster could leave them: ``$TMPDIR/ray`` (Ray's default) and the testbed's own
    cluster folders (testbed.campaign.backends.ray_temp_dir) under ``$TMPDIR`` and ``/tmp``."""
    import tempfile

    from testbed.campaign.backends import RAY_TEMP_PREFIX

    roots = {Path(tempfile.gettempdir()), Path("/tmp")}
    found = {str(p) for r in roots if r.is_dir() for p in r.glob(RAY_TEMP_PREFIX + "*")}
    return found | {str(r / "ray") for r in roots if (r / "ray").exists() and r != Path("/tmp")}


def test_backends_agree_bit_for_bit(tmp_path, monkeypatch):
    """The local and Ray backends give the same rows to the bit, and the local Ray cluster's folder is gone when
    the campaign ends (issue 41: Ray leaves one per command under the temp folder). It runs under a TMPDIR of
    over 107 - 64 characters (issue 55: Ray's Unix sockets under a long TMPDIR failed with "AF_UNIX path length
    cannot exceed 107 bytes"): the cluster takes a short folder of its own."""
    pytest.importorskip("ray", reason="the cluster extra is installed by .ci/run")
    import tempfile

    long = tmp_path / ("long-temp-folder-" + "x" * 60)
    long.mkdir()
    monkeypatch.setenv("TMPDIR", str(long))
    monkeypatch.setattr(tempfile, "tempdir", None)
    assert len(str(long)) > 60
    specs = C.expand([1, 2], ["pid", "pwa"])
    a = C.run_campaign(specs, tmp_path / "local", jobs=2, progress=False)
    before = _ray_leftovers()
    b = C.run_campaign(specs, tmp_path / "ray", backend="ray", jobs=2, progress=False)
    assert _ray_leftovers() <= before, _ray_leftovers() - before
    assert list(long.iterdir()) == [], list(long.iterdir())  # no $TMPDIR/ray left, empty or not
    assert a.computed == b.computed == 4 and a.failed == b.failed == 0
    for ra, rb in zip(a.rows, b.rows):
        assert ra["key"] == rb["key"]
        for k in C.outputs(6):
            if k != "wall_s":
                assert ra[k] == rb[k], (k, ra[k], rb[k])


def test_the_ray_folder_is_short_under_a_long_tmpdir(tmp_path, monkeypatch):
    """ray_temp_dir: under TMPDIR where Ray's socket paths fit in 107 bytes, else under /tmp."""
    from testbed.campaign.backends import RAY_SESSION_TAIL, UNIX_PATH_MAX, ray_temp_dir

    long = tmp_path / ("y" * 80)
    long.mkdir()
    monkeypatch.delenv("RAY_TMPDIR", raising=False)
    monkeypatch.setenv("TMPDIR", str(long))
    d = ray_temp_dir()
    try:
        assert d.parent == Path("/tmp") and len(str(d)) + RAY_SESSION_TAIL <= UNIX_PATH_MAX, d
        tail = len("/session_2026-12-24_21-15-41_123456_4194304/sockets/plasma_store")
        assert len(str(d)) + tail <= UNIX_PATH_MAX
    finally:
        d.rmdir()
    import tempfile

    short = Path(tempfile.mkdtemp(prefix="s", dir="/tmp"))  # /tmp/sXXXXXXXX: room enough
    monkeypatch.setenv("TMPDIR", str(short))
    try:
        d = ray_temp_dir()
        assert d.parent == short
        d.rmdir()
    finally:
        short.rmdir()


def test_resume_reuses_rows(tmp_path):
    r1 = C.run_campaign(C.expand([1, 2], ["pid"]), tmp_path, jobs=2, progress=False)
    r2 = C.run_campaign(C.expand([1, 2, 3, 4], ["pid"]), tmp_path, jobs=2, progress=False)
    assert (r1.computed, r1.reused) == (2, 0)
    assert (r2.computed, r2.reused) == (2, 2)
    rows = C.read_rows(tmp_path)
    assert sorted(r["seed"] for r in rows) == [1, 2, 3, 4]
    first = {r["key"]: r for r in r1.rows}
    for r in r2.rows:  # reused rows are the very same
        if r["key"] in first:
            assert r == first[r["key"]]
    # the engine's results equal a direct run of the same plant
    import controllers
    from testbed import metrics, sim
    from testbed.defaults import default_plant, setup
    st = setup()
    run = sim.run(default_plant(st.robot, 3), controllers.make("pid", st.robot, st.reference), st.reference)
    row = next(r for r in r2.rows if r["seed"] == 3)
    assert np.allclose([row[f"rms_theta_{i}"] for i in range(1, 7)], metrics.rms(run)["rms_theta"], rtol=0, atol=0)


def _children(pid: int) -> list[int]:
    """Worker processes of ``pid`` (multiprocessing's resource tracker left out)."""
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            kids = [int(c) for c in f.read().split()]
    except OSError:
        return []
    out = []
    for k in kids:
        try:
            with open(f"/proc/{k}/cmdline", "rb") as f:
                if b"resource_tracker" in f.read():
                    continue
        except OSError:
            continue
        out.append(k)
    return out


def test_killed_worker_is_retried_and_no_row_is_lost(tmp_path):
    out = tmp_path / "c"
    p = subprocess.Popen([sys.executable, "-m", "testbed.cli", "campaign", "--controllers", "pid", "--seeds", "1-12",
                          "--jobs", "2", "--batch", "2", "--out", str(out), "--json"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (out / C.RUNS_FILE).exists() and time.time() - t0 < 120:
        time.sleep(0.05)
    before = {r["key"]: r for r in C.read_rows(out)}
    assert 0 < len(before) < 12 and p.poll() is None  # killed mid-campaign
    kids = [c for c in _children(p.pid) if c != p.pid]
    assert kids, "no worker process found"
    os.kill(kids[0], signal.SIGKILL)
    stdout, stderr = p.communicate(timeout=300)
    assert p.returncode == 0, stderr
    res = json.loads(stdout)
    assert res["retried"] >= 1 and res["failed"] == 0 and res["rows"] == 12
    after = {r["key"]: r for r in C.read_rows(out)}
    assert len(after) == 12
    for k, r in before.items():  # every row finished before the kill is still there, unchanged
        assert after[k] == r


def test_diverging_run_is_recorded_and_the_campaign_goes_on(tmp_path):
    """A model whose joint-2 spring is 1000x too stiff for the 1 ms RK4 step (5e9 Nm/rad: omega h of 7.6, outside
    RK4's stability region): the flexible plant diverges, the rigid variant (no springs) of the same grid runs."""
    text = m16ib_text()
    i = text.index('name="spring2"')
    j = text.index('stiffness="', i) + len('stiffness="')
    k = text.index('"', j)
    model = tmp_path / "stiff.xml"
    model.write_text(text[:j] + repr(1000 * float(text[j:k])) + text[k:])
    m16ib_defaults(tmp_path)
    r = cli("campaign", "--model", str(model), "--controllers", "pid", "--seeds", "1", "--grid", "rigid=true,false",
            "--out", str(tmp_path / "c"), "--json")
    assert r.returncode == 1, r.stderr  # the campaign finished; a failed run makes the exit code 1
    assert json.loads(r.stdout)["failed"] == 1
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("testbed: error: 1 of 2 runs failed") and "SimulationDiverged" in last, r.stderr
    again = cli("campaign", "--model", str(model), "--controllers", "pid", "--seeds", "1", "--grid",
                "rigid=true,false", "--out", str(tmp_path / "c"), "--allow-failures")
    assert again.returncode == 0 and "runs failed" not in again.stderr, again.stderr  # reused rows, allowed
    rows = {json.loads(x["plant"])["rigid"]: x for x in C.read_rows(tmp_path / "c")}
    assert rows[False]["error"].startswith("SimulationDiverged") and np.isnan(rows[False]["rms_theta_1"])
    assert rows[True]["error"] is None and np.isfinite(rows[True]["rms_theta_1"])


def test_summarize_counts_wins_per_seed(tmp_path):
    res = C.run_campaign(C.expand([1, 2, 3], ["pid", "pwa"]), tmp_path, jobs=2, progress=False)
    s = C.summarize(res.rows)
    for key in ("wrist", "cartesian", "all_joints"):
        for n in ("pid", "pwa"):  # recount from the rows
            expect = 0
            for seed in (1, 2, 3):
                g = {x["controller"]: x for x in res.rows if x["seed"] == seed}
                if key == "wrist":
                    score = {c: np.mean([g[c][f"rms_theta_{i}"] for i in (4, 5, 6)]) for c in g}
                elif key == "cartesian":
                    score = {c: np.linalg.norm([g[c][f"rms_{a}"] for a in "xyz"]) for c in g}
                else:
                    score = {c: np.mean([g[c][f"rms_theta_{i}"] for i in range(1, 7)]) for c in g}
                expect += min(score, key=score.get) == n
            assert s["wins"][0]["wins"][key][n] == expect
    r = cli("campaign", "--summarize", str(tmp_path), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["stats"]["pid"]["runs"] == 3
    # the text names each controller as given (a user's module:Class is case-sensitive)
    renamed = [{**x, "controller": {"pid": "mypd:PD", "pwa": "pwa"}[x["controller"]]} for x in res.rows]
    text = C.summary_table(C.summarize(renamed))
    assert "mypd:PD " in text and "MYPD" not in text and "PWA" not in text, text


@pytest.mark.parametrize("args, needle", [
    (["--grid", "payload_rel="], "has no value"),
    (["--grid", "foo=1"], "unknown plant field 'foo'"),
    (["--grid", "payload_rel=2"], "payload_rel must be a number in"),
    (["--seeds", "5-1"], "is empty"),
    (["--seeds", "x"], "seeds must be"),
    (["--out", "/proc/nonexistent/c"], "cannot write"),
    (["-o", "pwa.gamma=8"], "not in this run"),
    (["-o", "pid.nope=1"], "has no option"),
    (["--backend", "ray", "--address", "127.0.0.1:1"], "no Ray cluster answers"),
])
def test_bad_input_one_line_exit_2_before_any_run(tmp_path, args, needle):
    base = {"--controllers": "pid", "--seeds": "1", "--out": str(tmp_path / "c")}
    base.update(dict(zip(args[::2], args[1::2])))
    t0 = time.time()
    r = cli("campaign", *[x for kv in base.items() for x in kv])
    assert r.returncode == 2, r.stderr
    assert needle in r.stderr and r.stderr.strip().count("\n") == 0, r.stderr
    assert time.time() - t0 < 30
    assert not (tmp_path / "c").exists()


def test_empty_grid_is_refused():
    with pytest.raises(ConfigError, match="empty"):
        C.expand([], ["pid"])


def test_compare_seeds_is_a_campaign(tmp_path):
    r = cli("compare", "--seeds", "1-2", "--controllers", "pid,pwa", "--out", str(tmp_path / "c"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["table"].endswith("runs.parquet") and d["computed"] == 4
    assert set(d["stats"]) == {"pid", "pwa"} and sum(d["wins"]["wrist"].values()) == 2
    r2 = cli("compare", "--seeds", "1-2", "--seed", "5", "--out", str(tmp_path / "c"))
    assert r2.returncode == 2 and "drop --seed" in r2.stderr


def test_rows_carry_one_column_per_plant_field(tmp_path):
    res = C.run_campaign(C.expand([1], ["pid"], {"payload_rel": [0.01, 0.02]}), tmp_path, progress=False)
    rows = C.read_rows(tmp_path)
    assert sorted(r["plant_payload_rel"] for r in rows) == [0.01, 0.02]
    assert all(r["plant_delay"] is None and r["error"] is None for r in rows) and res.computed == 2
    assert all(f"plant_{f}" in rows[0] for f in C.GRID_FIELDS)
    assert all(k in rows[0] for k in C.outputs(6) + ["seed", "controller", "options", "model_hash", "version", "error"])


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads in /proc (Linux, as CI)")
def test_reading_a_campaign_starts_no_arrow_thread(tmp_path):
    """A pool thread alive at exit can abort the interpreter (apache/arrow#34314): the reader starts none. In a
    fresh process: the threads after reading the table are those after importing pyarrow."""
    C.write_rows(tmp_path, [{"seed": s, "controller": "pid", "rms_theta_1": 0.1 * s, "error": None} for s in range(50)])
    code = ("import os, pathlib, pyarrow, pyarrow.parquet\n"
            "from testbed.campaign.store import read_rows\n"
            "before = len(os.listdir('/proc/self/task'))\n"
            f"rows = read_rows(pathlib.Path({str(tmp_path)!r}))\n"
            "print(before, len(os.listdir('/proc/self/task')), len(rows))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == out[1] and out[2] == "50", out


def test_two_campaigns_into_one_folder_keep_every_row(tmp_path):
    """Issue 55: two ``testbed campaign`` processes into one folder at once, over overlapping seeds (30-35 and
    33-38, one run per batch so that their writes interleave). Each replaced runs.parquet with its own copy, so
    the last writer's rows were all that was left (16 of 24); under the folder's lock each write merges the file
    as it is, so afterwards it holds every seed of both, each run once."""
    from conftest import HANG_GUARD_S

    out = tmp_path / "shared"
    cmd = [sys.executable, "-m", "testbed.cli", "campaign", "--controllers", "pid", "--jobs", "1", "--batch", "1",
           "--out", str(out), "--json", "--seeds"]
    procs = [subprocess.Popen([*cmd, seeds], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for seeds in ("30-35", "33-38")]
    results = [p.communicate(timeout=HANG_GUARD_S) for p in procs]
    for p, (o, e) in zip(procs, results):
        assert p.returncode == 0, e[-800:]
        assert json.loads(o)["rows"] == 6
    rows = C.read_rows(out)
    seeds = sorted(r["seed"] for r in rows)
    assert seeds == list(range(30, 39)), seeds  # 9 runs: 30-38, none lost, none twice
    assert len({r["key"] for r in rows}) == len(rows)
    assert not [r for r in rows if r["error"]]


def _own_path(folder: Path) -> Path:
    """A researcher's joint path (a CSV of 12 waypoints through the default path, shifted on joint 1)."""
    from testbed.defaults import setup

    q = setup().path.h(np.linspace(0, 1, 12))
    q[:, 0] += 0.05
    f = folder / "mine.csv"
    f.write_text("q1,q2,q3,q4,q5,q6\n" + "\n".join(",".join(f"{v:.12g}" for v in row) for row in q) + "\n")
    return f


def _direct(seed: int, **study) -> np.ndarray:
    """PID's RMS (theta, xyz) on the study's set-up and the plant of ``seed``, run here (no campaign)."""
    import controllers
    from testbed import metrics, sim
    from testbed.defaults import default_plant, setup

    st = setup(**study)
    run = sim.run(default_plant(st.robot, seed), controllers.make("pid", st.robot, st.reference), st.reference)
    r = metrics.rms(run)
    return np.r_[r["rms_theta"], r["rms_xyz"]]


def test_the_seeds_study_runs_a_users_path_and_a_saved_plan(tmp_path):
    """Issue 53: `compare --seeds` over the user's own path (and over a saved plan): each row is the direct run
    of that path's set-up on the seed's plant, to the bit; the path's file and its hash are in the row, so
    the default path's rows in the same folder are other runs."""
    f = _own_path(tmp_path)
    out = tmp_path / "c"
    r = cli("compare", "--seeds", "1-2", "--controllers", "pid", "--path", str(f), "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    rows = {row["seed"]: row for row in C.read_rows(out)}
    axes = C.axes(6)
    for seed in (1, 2):
        assert np.array_equal([rows[seed][a] for a in axes], _direct(seed, path=str(f)))
        study = json.loads(rows[seed]["study"])
        assert study["path"] == str(f.resolve()) and len(study["path_sha256"]) == 64
    r = cli("compare", "--seeds", "1", "--controllers", "pid", "--out", str(out), "--json")  # the default path
    assert r.returncode == 0 and json.loads(r.stdout)["computed"] == 1, r.stderr[-800:]
    plan = tmp_path / "p.npz"
    assert cli("plan", "--path", str(f), "--out", str(plan)).returncode == 0
    r = cli("compare", "--seeds", "3", "--controllers", "pid", "--plan", str(plan), "--duration", "6",
            "--out", str(tmp_path / "p"), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    row = C.read_rows(tmp_path / "p")[0]
    assert np.array_equal([row[a] for a in axes], _direct(3, plan_file=str(plan), duration=6.0))


def test_a_campaign_study_field_is_checked_and_keyed():
    """check_study: an unknown field is refused naming it; defaults leave the key as it was (old folders' rows
    are reused); a path file edited under the same name is another run."""
    import tempfile

    with pytest.raises(ConfigError, match="unknown study field.*'gamma'"):
        C.check_study({"gamma": 0.1})
    assert C.check_study({"path": None, "duration": "planned"}) == ()
    plain = C.RunSpec(1, "pid")
    assert "study" not in json.loads(plain.key("h", "v"))
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "p.csv"
        f.write_text("0,0,0,0,0,0\n")
        a = C.RunSpec(1, "pid", study=C.check_study({"path": str(f)}))
        k1 = a.key("h", "v")
        f.write_text("0,0,0,0,0,1\n")
        assert a.key("h", "v") != k1


def test_the_ensemble_runs_on_a_users_path(tmp_path):
    """Issue 53: `compare --ensemble 2 --path FILE`: both members plan the user's path on their own robots;
    member 0's PID row is the direct run of that path on the default plant."""
    f = _own_path(tmp_path)
    r = cli("compare", "--ensemble", "2", "--controllers", "pid,atv", "--path", str(f), "--out",
            str(tmp_path / "e"), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    rows = [row for row in C.read_rows(tmp_path / "e") if row["seed"] == 0 and row["controller"] == "pid"]
    assert len(rows) == 1 and np.array_equal([rows[0][a] for a in C.axes(6)], _direct(0, path=str(f)))
    assert json.loads(r.stdout)["ensemble"]["members"] == 2


def test_a_campaign_grid_over_a_planner_option(tmp_path):
    """Issue 53: `campaign --grid lam=0.02,0.1`: each lambda's rows are the direct runs of that lambda's plan
    (to the bit), the summary keeps the two settings apart, and a bad value is refused before any run."""
    r = cli("campaign", "--controllers", "pid", "--seeds", "1", "--grid", "lam=0.02,0.1", "--out",
            str(tmp_path / "c"), "--json")
    assert r.returncode == 0, r.stderr[-800:]
    d = json.loads(r.stdout)
    assert set(d["summary"]["stats"]) == {"pid [lam=default]", "pid [lam=0.1]"}, list(d["summary"]["stats"])
    rows = {json.loads(row["study"]).get("lam", 0.02): row for row in C.read_rows(tmp_path / "c")}
    for lam in (0.02, 0.1):
        assert np.array_equal([rows[lam][a] for a in C.axes(6)], _direct(1, lam=lam))
    with pytest.raises(ConfigError, match="lam must be"):
        C.parse_grid(["lam=-1"])
    with pytest.raises(ConfigError, match="--grid N"):
        C.parse_grid(["N=12.5"])
    plant, study = C.parse_grid(["payload_rel=0.01", "N=600,1200", "duration=planned,6"])
    assert plant == {"payload_rel": [0.01]} and study == {"N": [600, 1200], "duration": ["planned", 6.0]}
