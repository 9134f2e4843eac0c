"""Robots as folders: the PUMA 560 against roboticstoolbox, a robot of another joint count through the whole
pipeline, the written rules for a bare MJCF, and a search of the source for the M-16iB's numbers."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import HANG_GUARD_S, ROOT, cli
from testbed.errors import ConfigError
from testbed.model import robots
from testbed.model.robot_defaults import W_PID

PUMA = ROOT / "models" / "puma560"


@pytest.fixture(scope="module")
def puma():
    return robots.load("puma560")


@pytest.fixture(scope="module")
def rtb_puma():
    """roboticstoolbox's Puma560 with the one inertia the folder had to change (README: Armstrong's link-3
    moments are no mass distribution's; link 1's free moments do not enter any joint torque)."""
    rtb = pytest.importorskip("roboticstoolbox", reason="the peers extra is installed by .ci/run")
    p = rtb.models.DH.Puma560()
    p.links[2].I = np.diag([0.0735, 0.086, 0.0125])
    return p


def test_the_folder_types_the_published_set(rtb_puma):
    """build.py's numbers are roboticstoolbox's (Corke and Armstrong-Helouvry 1994), except the two documented
    inertia changes and the gear's sign (a motor direction convention)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("puma_build", PUMA / "build.py")
    b = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(b)
    for i, L in enumerate(rtb_puma.links):
        assert (L.d, L.a, L.alpha) == pytest.approx(b.DH[i], abs=1e-12)
        assert L.m == b.MASS[i] and np.allclose(L.r, b.COM[i], atol=0)
        assert L.Jm == b.J_M[i] and abs(L.G) == b.GEAR[i] and L.B == b.B_M[i]
        assert np.allclose(np.abs(L.Tc), b.TC_M[i], atol=0)
        assert np.allclose(np.rad2deg(L.qlim), b.QLIM[i], atol=1e-9)
    assert b.INERTIA[2] == (0.066, 0.086, 0.0125)  # published; the plant uses Iyy - Izz = 0.0735 for Ixx
    assert b.INERTIA_USED[2][0] == pytest.approx(b.INERTIA[2][1] - b.INERTIA[2][2], abs=1e-15)


def test_puma_twin_matches_roboticstoolbox_rnea_with_reflected_rotors(puma, rtb_puma):
    """The rigid twin (pinocchio from our MJCF, G^2 J_m as armature) against roboticstoolbox's RNEA (its own
    Newton-Euler on DH frames, with G^2 J_m) at random states, friction off on both: 1e-9 relative."""
    peer = rtb_puma.nofriction(coulomb=True, viscous=True)
    rng = np.random.default_rng(560)
    worst = 0.0
    for _ in range(50):
        q, dq, ddq = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3, 3, 6), rng.uniform(-20, 20, 6)
        ours = puma.rigid.rnea(q, dq, ddq, friction=False)
        ref = peer.rne(q, dq, ddq)
        worst = max(worst, float(np.max(np.abs(ours - ref)) / np.max(np.abs(ref))))
    print("largest relative difference", worst)
    assert worst < 1e-9
    # the rotors enter: without them the peers disagree by far more than the tolerance
    no_rotor = peer.copy()
    for L in no_rotor.links:
        L.Jm = 0.0
    q, dq, ddq = rng.uniform(-1, 1, 6), np.zeros(6), np.ones(6)
    assert np.max(np.abs(puma.rigid.rnea(q, dq, ddq, False) - no_rotor.rne(q, dq, ddq))) > 1.0


def test_puma_viscous_friction_matches_roboticstoolbox(puma, rtb_puma):
    """Motor viscous friction reflected through the gear, ``G^2 B dq``, as roboticstoolbox's friction model."""
    peer = rtb_puma.nofriction(coulomb=True, viscous=False)
    rigid_only = rtb_puma.nofriction(coulomb=True, viscous=True)
    rng = np.random.default_rng(1)
    q, dq = rng.uniform(-1, 1, 6), rng.uniform(-2, 2, 6)
    theirs = peer.rne(q, dq, np.zeros(6)) - rigid_only.rne(q, dq, np.zeros(6))
    ours = puma.drive.D_v * dq
    assert np.allclose(ours, theirs, rtol=1e-12, atol=1e-12)


def test_the_puma_default_path_is_reachable_and_away_from_singularities(puma):
    import pinocchio as pin

    from testbed.defaults import path_of

    jp = path_of(str(robots.model_of("puma560")))
    q = jp.h(np.linspace(0, 1, 400))
    assert np.all(q.max(0) - q.min(0) > 0.3)  # every joint moves
    m, d, fid = puma.rigid.model, puma.rigid.new_data(), puma.rigid.tcp_frame
    smallest = min(np.linalg.svd(pin.computeFrameJacobian(m, d, x, fid, pin.LOCAL_WORLD_ALIGNED),
                                 compute_uv=False)[-1] for x in q)
    assert smallest > 0.1 and np.min(np.abs(q[:, 4])) > 0.5
    assert np.all(q >= puma.q_range[:, 0]) and np.all(q <= puma.q_range[:, 1])


def test_the_rules_give_a_critically_damped_pd_and_comparable_lq_weights(puma):
    """The PID rule's loop on each joint's own inertia: a double pole at -w with w <= W_PID, below the sampled
    speed loop's floor; the LQ rule's R = 1 / K_P^2."""
    d = puma.defaults
    assert set(d.source[k] for k in ("K_P", "K_V", "K_I", "R_atv", "R_pwa", "qdd_max")) == {"rule"}
    J = np.diag(puma.rigid.M(puma.home_q)) / puma.G**2
    for j in range(6):
        roots = np.roots([J[j], d.K_V[j], d.K_P[j]])
        assert np.allclose(roots, roots[0], rtol=1e-6) and roots[0].real < 0  # double real root
        assert -roots[0].real <= W_PID * (1 + 1e-6)  # np.roots of a double root: sqrt(eps) relative
    assert np.all(d.K_V <= puma.J_m / d.servo_period)
    assert np.allclose(d.R_atv, 1 / d.K_P**2) and np.array_equal(d.K_I, 2 * d.K_P)
    assert np.all(d.qdd_max > 0) and d.comparison is None


def test_the_m16ib_folder_gives_the_thesis_numbers_and_a_bare_copy_gets_the_rules(tmp_path):
    """No silent borrowing: the M-16iB's robot.json names the thesis's gains; its MJCF alone gets the rules."""
    m = robots.load("m16ib")
    # eq. (2.25) / Sec. 4.3 and Sec. 3.1.2, as printed
    assert tuple(m.defaults.K_P) == (4.4717, 4.0786, 0.8297, 1.4449, 0.0399, 0.1415)
    assert tuple(m.defaults.qdd_max) == (60.0, 60.0, 60.0, 30.0, 30.0, 30.0)
    assert m.defaults.path == "thesis" and m.defaults.comparison.table.source == "Table 5.1"
    shutil.copy(robots.model_of("m16ib"), tmp_path / "m16ib.xml")
    from testbed.model.robot import Robot

    bare = Robot.load(tmp_path / "m16ib.xml")
    assert bare.defaults.path is None and bare.defaults.comparison is None
    assert not np.allclose(bare.defaults.K_P, m.defaults.K_P)
    r = cli("compare", "--model", str(tmp_path / "m16ib.xml"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "has no default path" in r.stderr, r.stderr


def test_compare_on_the_puma_prints_pid_atv_pwa_without_thesis_rows(tmp_path):
    r = cli("compare", "--robot", "puma560", "--controllers", "pid,atv,pwa", "--json", "--rrd", str(tmp_path / "c.rrd"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert list(d["controllers"]) == ["pid", "atv", "pwa"]
    assert d["path"].startswith("puma560 default")
    for name in ("atv", "pwa"):
        assert d["ratios_to_pid"][name]["thesis"] is None and d["verdict"][name]["thesis_better_axes"] is None
        ours = np.r_[d["controllers"][name]["rms_theta"], d["controllers"][name]["rms_xyz"]]
        pid = np.r_[d["controllers"]["pid"]["rms_theta"], d["controllers"]["pid"]["rms_xyz"]]
        assert d["verdict"][name]["better_axes"] == int(np.sum(ours / pid < 1))
    h = cli("compare", "--robot", "puma560", "--controllers", "pid,atv", "--rrd", str(tmp_path / "h.rrd"))
    assert "thesis" not in h.stdout.split("Comparability")[0], h.stdout


def test_certify_on_the_puma_gives_a_status_with_its_margin():
    r = cli("certify", "--robot", "puma560", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] in ("certified", "not certified") and d["regions"] > 1
    assert d["status"] != "certified" or d["min_margin"] > 0
    print(d["status"], d["min_margin"], d["solver_status"])


def test_the_error_budget_runs_on_the_puma(tmp_path):
    r = cli("budget", "--robot", "puma560", "--controllers", "pid", "--out", str(tmp_path / "b"))
    assert r.returncode == 0, r.stderr
    assert "thesis PID" not in r.stdout and r.stdout.count("pid ") >= 5, r.stdout  # names as given


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_a_two_seed_campaign_on_the_puma(tmp_path, backend):
    if backend == "ray":
        pytest.importorskip("ray", reason="the cluster extra is installed by .ci/run")
    r = cli("campaign", "--robot", "puma560", "--controllers", "pid", "--seeds", "0-1", "--backend", backend,
            "--jobs", "2", "--out", str(tmp_path / "c"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["computed"] == 2 and d["failed"] == 0
    assert d["summary"]["axes"] == [f"rms_theta_{i}" for i in range(1, 7)] + ["rms_x", "rms_y", "rms_z"]


def test_the_pipeline_on_a_one_joint_robot(tmp_path):
    """plan, simulate with every built-in controller, compare and certify on the thesis's 1-DOF arm: nothing
    assumes six joints."""
    import controllers

    r = cli("plan", "--robot", "toy_1dof", "--json")
    assert r.returncode == 0, r.stderr
    assert len(json.loads(r.stdout)["speed_ratio"]) == 1
    for name in controllers.names():
        r = cli("simulate", "--robot", "toy_1dof", "--controller", name, "--json")
        assert r.returncode == 0, (name, r.stderr)
        d = json.loads(r.stdout)
        assert len(d["rms_theta"]) == 1 and np.isfinite(d["rms_theta"][0]) and d["rms_theta"][0] < 0.05, (name, d)
    r = cli("compare", "--robot", "toy_1dof", "--controllers", "pid,atv,pwa", "--json", "--rrd",
            str(tmp_path / "c.rrd"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # four axes, of which y (the planar arm does not move it) has no ratio: three count (issue 55)
    assert len(d["ratios_to_pid"]["pwa"]["ours"]) == 4 and d["verdict"]["pwa"]["of"] == 3
    r = cli("certify", "--robot", "toy_1dof", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["status"] in ("certified", "not certified")


def test_a_users_robot_folder_outside_the_package(tmp_path):
    """docs/robots.md's example: a folder with its MJCF, robot.json and path, named by its path."""
    text = (ROOT / "docs/robots.md").read_text()
    m = re.search(r"<!-- BEGIN example-robot -->\n```json\n(.*?)```\n<!-- END example-robot -->", text, re.S)
    assert m, "docs/robots.md has no example-robot block"
    d = tmp_path / "myarm"
    d.mkdir()
    shutil.copy(PUMA / "puma560.xml", d / "myarm.xml")
    (d / "waypoints.csv").write_text((PUMA / "path.csv").read_text())
    (d / "robot.json").write_text(m.group(1))
    r = cli("compare", "--robot", str(d), "--controllers", "pid,atv", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    ours = robots.load(str(d)).defaults
    assert np.allclose(ours.K_P, json.loads(m.group(1))["K_P"])
    assert data["controllers"]["pid"]["rms_theta"][0] > 0


def _toy_copy(tmp_path):
    d = tmp_path / "arm"
    shutil.copytree(robots.folder_of("toy_1dof"), d)
    return d


def test_robots_resolve_through_the_one_registry_class(tmp_path):
    """Robots, controllers and planners share :class:`Registry`; a registered folder loads as by its path."""
    import controllers
    import planners
    from testbed.plugins import Registry

    assert all(isinstance(r, Registry) for r in (robots.REGISTRY, controllers.REGISTRY, planners.REGISTRY))
    assert set(robots.names()) >= {"m16ib", "puma560", "toy_1dof", "toy_2dof"}
    d = _toy_copy(tmp_path)
    robots.register("arm_registered_here", d)
    try:
        a, b = robots.load("arm_registered_here"), robots.load(str(d))
        assert a.path == b.path and np.array_equal(a.defaults.K_P, b.defaults.K_P)
        with pytest.raises(ConfigError, match="taken"):
            robots.register("arm_registered_here", d)
        with pytest.raises(ConfigError, match="not a robot folder"):
            robots.register("not_a_robot", tmp_path)
    finally:
        robots.REGISTRY.registered.pop("arm_registered_here", None)


def test_an_installed_packages_entry_point_and_module_name_give_a_robot(tmp_path):
    """A package's entry point in group testbed.robots (its object: the folder's path) and ``file.py:NAME``
    name a robot on the command line, end to end in fresh processes; a ``module:NAME`` that holds no robot
    folder is one line and exit 2."""
    d = _toy_copy(tmp_path)
    site = tmp_path / "site"
    site.mkdir()
    (site / "myrobots.py").write_text(f"ARM = {str(d)!r}\nNOT_A_FOLDER = {str(tmp_path)!r}\n")
    info = site / "myrobots-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: myrobots\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[{robots.ENTRY_POINT_GROUP}]\nmyarm = myrobots:ARM\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}

    def info_of(name: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "testbed.cli", "info", "--robot", name, "--json"], env=env,
                              capture_output=True, text=True, cwd=tmp_path, timeout=HANG_GUARD_S)

    by_path = info_of(str(d))
    assert by_path.returncode == 0, by_path.stderr
    for name in ("myarm", f"{site / 'myrobots.py'}:ARM", "myrobots:ARM"):
        r = info_of(name)
        assert r.returncode == 0, (name, r.stderr)
        assert json.loads(r.stdout) == json.loads(by_path.stdout), name
    bad = info_of("myrobots:NOT_A_FOLDER")
    assert bad.returncode == 2 and "not a robot folder" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


SOURCE_DIRS = ("testbed", "controllers", "planners", "scenarios", "benchmarks")
# a joint count typed into code: range(6), range(1, 7), [:6], [6:], np.eye(6), n = 6, (4, 5, 6), "...[6,6]"
JOINT_COUNT = re.compile(r"range\((?:1, )?[67]\)|\[:6\]|\[6:\]|\bN = 6\b|\bn = 6\b|np\.eye\(6\)|\(4, 5, 6\)|"
                         r"n: int = 6\b|\[6, ?6\]|\b6 if\b")
MIN_DIGITS = 3  # a folder's number is searched for where it has this many significant digits (not 60.0, 0.001)


def _significant(x: float) -> str | None:
    """``x`` as a JSON or MJCF file writes it, where it has MIN_DIGITS significant digits or more."""
    s = repr(float(x))
    s = s.rstrip("0").rstrip(".") if "." in s else s
    digits = s.lstrip("-").replace(".", "").strip("0")
    return s if len(digits) >= MIN_DIGITS and "e" not in s else None


def folder_numbers(folder: Path) -> set[str]:
    """Every number a robot folder holds with MIN_DIGITS significant digits or more: its robot.json and the files
    beside it (comparison rows, printed gains), and its MJCF's gear ratios, torque limits and payload mass."""
    from testbed.model.robot import Robot

    found: set[str] = set()

    def walk(v: object) -> None:
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
        elif isinstance(v, int | float) and not isinstance(v, bool) and (s := _significant(v)) is not None:
            found.add(s)

    for f in ("robot.json", "comparison.json", "printed_gains.json"):  # path.json: fitted scales, not typed
        if (folder / f).is_file():
            walk(json.loads((folder / f).read_text()))
    robot = Robot.load(next(folder.glob("*.xml")))
    for v in (*robot.G, *robot.tau_max, *robot.u_max, robot.payload_mass):
        for places in (2, 3, 4):  # a ratio as a reader would type it (174.57), or closer
            if (s := _significant(round(float(v), places))) is not None:
                found.add(s)
    return found


def guard_hits(numbers: set[str], roots: tuple[Path, ...]) -> list[str]:
    """Lines of code (strings and comments blanked) under ``roots`` that type a joint count or one of
    ``numbers`` (as a whole token)."""
    pattern = re.compile(r"(?<![\w.])(?:" + "|".join(re.escape(n) for n in sorted(numbers, key=len, reverse=True))
                         + r")(?![\w]|\.\d)")
    hits = []
    for root in roots:
        for p in sorted(root.rglob("*.py")):
            for i, code in enumerate(_code_only(p.read_text()), 1):
                if JOINT_COUNT.search(code) or pattern.search(code):
                    hits.append(f"{p}:{i}: {code.strip()}")
    return hits


def _code_only(text: str) -> list[str]:
    """The lines of a Python source with every string and comment blanked (tokenize), so that docstrings may
    cite the thesis's numbers and code may not."""
    import io
    import tokenize

    lines = [list(ln) for ln in text.splitlines()]
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in (tokenize.STRING, tokenize.COMMENT) or tok.type == getattr(tokenize, "FSTRING_MIDDLE", -1):
            (r0, c0), (r1, c1) = tok.start, tok.end
            for r in range(r0, r1 + 1):
                row = lines[r - 1]
                a = c0 if r == r0 else 0
                b = c1 if r == r1 else len(row)
                row[a:b] = " " * (b - a)
    return ["".join(ln) for ln in lines]


def test_the_search_sees_code_and_not_docstrings():
    src = 'x = (4, 5, 6)\n"""K_P = 4.4717"""\ny = 1  # range(1, 7)\n'
    assert [bool(JOINT_COUNT.search(c) or "4.4717" in c) for c in _code_only(src)] == [True, False, False]


@pytest.fixture(scope="module")
def robot_numbers() -> set[str]:
    """The numbers of every shipped robot folder (gains, limits, gear ratios, published rows, 4.238, ...)."""
    found: set[str] = set()
    for folder in sorted(p.parent for p in (ROOT / "models").glob("*/robot.json")):
        found |= folder_numbers(folder)
    return found


def test_no_joint_count_or_robot_number_outside_the_folders_and_the_tests(robot_numbers):
    """A search of the source outside models/ and tests/: the joint count comes from the robot, each robot's
    numbers from its folder (docstrings and comments may cite them; code may not)."""
    assert {"4.4717", "4.238", "18.37", "1782.4"} <= robot_numbers  # the search knows the M-16iB's numbers
    hits = guard_hits(robot_numbers, tuple(ROOT / d for d in SOURCE_DIRS))
    assert not hits, "\n".join(hits)


@pytest.mark.parametrize("planted", ["G = 174.57", "for i in range(6):", "x = v[6:]", "u = 4.4717 * e",
                                     "t_f = 4.238"])
@pytest.mark.parametrize("where", ["controllers", "planners", "testbed", "scenarios"])
def test_the_guard_fails_on_a_planted_number_or_joint_count(tmp_path, robot_numbers, planted, where):
    """A gear ratio of the M-16iB, a gain, a travel time or a literal range(6) planted in a copy of a package is
    found; the same lines in a string are not."""
    d = tmp_path / where
    shutil.copytree(ROOT / where, d, ignore=shutil.ignore_patterns("__pycache__"))
    assert not guard_hits(robot_numbers, (d,))
    (d / "planted.py").write_text(f'"""{planted}"""\n')
    assert not guard_hits(robot_numbers, (d,))
    (d / "planted.py").write_text(planted + "\n")
    assert len(guard_hits(robot_numbers, (d,))) == 1


def test_the_toys_keep_their_regions():
    """The toys moved into folders: same L and certificate as before the move (scenarios.toys' study)."""
    from scenarios.toys import study

    # measured on the commit before the move (git show 033d184:scenarios/toys.py): L 121 and 93, RMS below
    for name, L, rms in (("1dof", 121, [0.01307979]), ("2dof", 93, [0.00991932, 0.00055281])):
        res = study(name)
        assert res["L"] == L and np.allclose(res["rms"], rms, rtol=0, atol=5e-9), (name, res["L"], res["rms"])
