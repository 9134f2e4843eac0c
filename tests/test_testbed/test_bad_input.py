"""Bad-input catalogue (issue 22): every case gets one line naming the input on stderr and exit 2 (CLI) or a
project error naming it (API), before the work, with no traceback, and leaves no file behind or changed.

The CLI cases run in-process (``testbed.cli.main``: the same code path as the console script, without a
process start per case); a handful also run as a real process, to check the exit code end to end."""

from __future__ import annotations

import json
import os
import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

import controllers
import planners
from conftest import ROOT, cli, m16ib_defaults, m16ib_text
from testbed.errors import ConfigError, ModelError, PathError, TestbedError, TrajectoryError

MODEL = m16ib_text()


def _attr(text: str, element: str, attr: str, value: str) -> str:
    """``text`` with ``attr`` of the element whose opening tag matches ``element`` (a regex) set to ``value``."""
    m = re.search(element, text)
    assert m, element
    tag = m.group(0)
    new = re.sub(rf'\b{attr}="[^"]*"', f'{attr}="{value}"', tag, count=1) if f' {attr}="' in tag else \
        tag.replace(" ", f' {attr}="{value}" ', 1)
    return text[:m.start()] + new + text[m.end():]


def _inertial(text: str, body: str, attr: str, value: str) -> str:
    i = text.index(f'name="{body}"')
    j = text.index("<inertial", i)
    return text[:j] + _attr(text[j:], r"<inertial[^>]*>", attr, value)


def _spring(k: int, attr: str, v: str):
    return lambda t: _attr(t, rf'<fixed[^>]*name="spring{k}"[^>]*>', attr, v)


def _motor(k: int, attr: str, v: str):
    return lambda t: _attr(t, rf'<motor[^>]*name="u{k}"[^>]*>', attr, v)


def _joint(name: str, attr: str, v: str):
    return lambda t: _attr(t, rf'<joint[^>]*name="{name}"[^>]*>', attr, v)


JOINTS = "(6 values: the model has 6 joints)"

# name: (edit of the shipped model's text, what the one line must name)
MODELS = {
    "truncated": (lambda t: t[:3000], "XML parse error: unclosed token"),
    "empty": (lambda t: "", "XML parse error: no element found"),
    "garbage": (lambda t: "\x00\x01binary", "XML parse error"),
    "payload-mass-negative": (lambda t: _inertial(t, "payload", "mass", "-18.37"),
                              "body 'payload' <inertial> mass='-18.37'"),
    "payload-mass-nan": (lambda t: _inertial(t, "payload", "mass", "nan"), "mass='nan' is not finite"),
    "payload-mass-huge": (lambda t: _inertial(t, "payload", "mass", "1e30"), "mass='1e30'"),
    "link2-mass-zero": (lambda t: _inertial(t, "link2", "mass", "0"), "body 'link2' <inertial> mass='0'"),
    "link3-inertia-negative": (lambda t: _inertial(t, "link3", "diaginertia", "0.5 -0.4 0.6"),
                               "diaginertia='0.5 -0.4 0.6'"),
    "link2-inertia-triangle": (lambda t: _inertial(t, "link2", "diaginertia", "5 1 1"), "triangle inequality"),
    "link4-com-inf": (lambda t: _inertial(t, "link4", "pos", "0 inf 0.3"), "pos='0 inf 0.3' is not finite"),
    "spring1-stiffness-zero": (_spring(1, "stiffness", "0"), "<fixed name='spring1'> stiffness='0'"),
    "spring3-stiffness-negative": (_spring(3, "stiffness", "-5"), "<fixed name='spring3'> stiffness='-5'"),
    "spring4-stiffness-nan": (_spring(4, "stiffness", "nan"), "stiffness='nan' is not finite"),
    "spring2-damping-negative": (_spring(2, "damping", "-1"), "<fixed name='spring2'> damping='-1'"),
    "u1-limit-zero": (_motor(1, "ctrlrange", "0 0"), "<motor name='u1'> ctrlrange='0 0'"),
    "u2-limit-negative": (_motor(2, "ctrlrange", "-5 -1"), "<motor name='u2'> ctrlrange='-5 -1'"),
    "u3-gear-zero": (_motor(3, "gear", "0"), "<motor name='u3'> gear='0'"),
    "u4-gear-negative": (_motor(4, "gear", "-2"), "<motor name='u4'> gear='-2'"),
    "theta1-armature-negative": (_joint("theta1", "armature", "-1e-3"), "<joint name='theta1'> armature='-1e-3'"),
    "q2-damping-negative": (_joint("q2", "damping", "-1"), "<joint name='q2'> damping='-1'"),
    "q3-friction-negative": (_joint("q3", "frictionloss", "-0.5"), "<joint name='q3'> frictionloss='-0.5'"),
    "q1-range-inverted": (_joint("q1", "range", "1 -1"), "<joint name='q1'> range='1 -1'"),
    "q5-axis-nan": (_joint("q5", "axis", "0 nan 1"), "axis='0 nan 1' is not finite"),
    "timestep-zero": (lambda t: _attr(t, r"<option[^>]*>", "timestep", "0"), "<option> timestep='0'"),
    "max-speed-negative": (lambda t: _attr(t, r'<numeric name="max_speed"[^>]*>', "data", "-1 2 3 4 5 6"),
                           "<numeric name='max_speed'> data='-1 2 3 4 5 6'"),
    "no-home-key": (lambda t: re.sub(r"<keyframe>.*?</keyframe>", "", t, flags=re.S),
                    "lacks required elements: key 'home'"),
    "no-spring6": (lambda t: re.sub(r'<fixed name="spring6".*?</fixed>', "", t, flags=re.S), "tendon 'spring6'"),
}

CLI_CASES: list[tuple[list[str], str]] = []
# every bad model on info, and a selection on the commands that run on it
def _write(d: Path, data: dict) -> None:
    (d / "robot.json").write_text(json.dumps(data))


def _set(key: str, value: object):
    def edit(d: Path, data: dict) -> None:
        _write(d, {**data, key: value})
    return edit


def _beside(key: str, name: str, content: object):
    """robot.json's ``key`` naming file ``name`` beside it, written with ``content`` (JSON)."""
    def edit(d: Path, data: dict) -> None:
        (d / name).write_text(json.dumps(content))
        _write(d, {**data, key: name})
    return edit


# A robot folder with a missing or malformed piece: (edit of the folder, what the one line names).
ROBOT_FOLDERS = {
    "gains-short": (_set("K_P", [1.0, 2.0]), f"K_P {JOINTS} must hold 6 values, got 2"),
    "gains-negative": (_set("K_V", [0.1, 0.1, -0.1, 0.1, 0.1, 0.1]),
                       f"K_V {JOINTS} must be finite positive values; entry [2] is -0.1"),
    "gains-nan": (_set("K_I", [0.1, 0.1, "nan", 0.1, 0.1, 0.1]),
                  f"K_I {JOINTS} must be finite positive values; entry [2] is nan"),
    "weights-short": (_set("R_atv", {"bryson": [1.0] * 7}), f"R_atv.bryson {JOINTS} must hold 6 values, got 7"),
    "qdd-zero": (_set("qdd_max", [0.0] * 6), f"qdd_max {JOINTS} must be finite positive values; entry [0] is 0.0"),
    "servo-negative": (_set("servo_period", -0.001), "servo_period (s) must lie in (0, 0.1], got -0.001"),
    "unknown-field": (_set("gain", 1), "unknown field 'gain'"),
    "no-model": (_set("model", "missing.xml"), "model 'missing.xml' not found"),
    "path-missing": (_set("path", "nowhere.csv"), "path file 'nowhere.csv' not found"),
    "comparison-bad": (_set("comparison", "table-9"), "comparison must name a file in"),
    # issue 40: the published rows carry their units, the printed gains their shape; one line names file and field
    "comparison-no-unit": (_beside("comparison", "comparison.json", {
        "experiment": "Table 5.1", "tables": {"Table 5.1": {"tcp_unit": "m", "rows": {"pid": [1e-3] * 9}}}}),
        "comparison.json: tables.Table 5.1.joint_unit is missing"),
    "comparison-short-row": (_beside("comparison", "comparison.json", {
        "experiment": "Table 5.1", "tables": {"Table 5.1": {"joint_unit": "joint rad", "tcp_unit": "m",
                                                            "rows": {"pid": [1e-3] * 4}}}}),
        "comparison.json: tables.Table 5.1.rows.pid must hold 6 joint entries and x, y, z"),
    "comparison-no-experiment": (_beside("comparison", "comparison.json", {"tables": {}}),
                                 "comparison.json: field 'experiment' is missing"),
    "arm-joints-bad": (_set("arm_joints", 9), "arm_joints must be a joint count in 1..6"),
    "plant-bad-field": (_set("plant", {"stiff": True}), "plant has no field 'stiff'"),
    "plant-bad-value": (_set("plant", {"payload_rel": 2.0}), "payload_rel"),
    "not-json": (lambda d, data: (d / "robot.json").write_text("{not json"), "cannot read robot defaults"),
    "not-object": (lambda d, data: (d / "robot.json").write_text("[1, 2]"), "must be a JSON object"),
    # issue 40: a robot's numbers live in its folder; "thesis" names none of them (issue 41: no borrowing)
    "thesis-field": (_set("K_I", "thesis"), "K_I must be a value (its source in the file's notes) or 'rule'"),
    "thesis-gains": (_set("K_P", "thesis"), "K_P must be a value (its source in the file's notes) or 'rule'"),
    "thesis-comparison": (_set("comparison", "thesis"), "comparison must name a file in"),
    "thesis-path": (_set("path", "thesis"), "path 'thesis' (the Sec. 2.5 path family) needs path_shape"),
    "model-elsewhere": (_set("model", str(ROOT / "models" / "toy_2dof" / "toy_2dof.xml")), "lies outside the folder"),
    "plant-delay-negative": (_set("plant", {"delay": -1}), "delay must lie in [0, 1], got"),
    "plant-mass-factor": (_set("plant", {"payload_rel": -1.0}), "payload_rel must be a number in (-0.5, 1.5)"),
}
for name, (_, needle) in ROBOT_FOLDERS.items():
    for cmd in (["info"], ["plan"], ["compare"]):
        CLI_CASES.append(([*cmd, "--robot", f"{{robot:{name}}}"], needle))
# identify fits a folder's printed gains: refused before any work where they are missing or malformed
PRINTED = {"atv_k0": [{"eta": 25.0, "K1": [[1.0] * 6] * 5, "K2": [[1.0] * 6] * 6}],
           "pwa_k1": {"eta": 5.0, "K_pos": [[1.0] * 6] * 6, "K_vel": [[1.0] * 6] * 6}}
ROBOT_FOLDERS["printed-shape"] = (_beside("printed_gains", "printed_gains.json", PRINTED),
                                  "printed_gains.json: atv_k0[0].K1 (a 6 x 6 matrix: the robot has 6 joints) must "
                                  "have shape (6 x 6), got (5, 6)")
CLI_CASES += [(["identify", "--robot", "{robot:printed-shape}"], ROBOT_FOLDERS["printed-shape"][1]),
              (["identify", "--robot", "puma560"], "has no printed gains to identify from")]

for name, (_, needle) in MODELS.items():
    CLI_CASES.append((["info", "--model", f"{{model:{name}}}"], needle))
for name in ("payload-mass-negative", "payload-mass-nan", "spring1-stiffness-zero", "u1-limit-zero", "truncated"):
    for cmd in (["simulate"], ["export-urdf", "--out", "{tmp}/m.urdf"], ["plan"], ["compare", "--rrd", "{tmp}/c.rrd"]):
        CLI_CASES.append(([*cmd, "--model", f"{{model:{name}}}"], MODELS[name][1]))
CLI_CASES += [
    (["info", "--model", "/nonexistent.xml"], "model file not found"),
    (["info", "--model", "{tmp}"], "model file not found"),
    (["info", "--robot", "nosuchrobot"], "unknown robot 'nosuchrobot'"),
    (["compare", "--robot", "puma560", "--model", "models/m16ib/m16ib.xml"], "give --robot or --model"),
    (["plan", "--model", "models/puma560/puma560.xml", "--robot", "toy_2dof"], "give --robot or --model"),
    (["compare", "--model", "{bare:puma560}"], "has no default path"),
    (["plan", "--model", "{bare:toy_2dof}"], "has no default path"),
    (["simulate", "--model", "{bare:puma560}", "--controller", "pid"], "has no default path"),
    (["identify", "--model", "/nonexistent.xml"], "model file not found"),
    (["identify", "--model", "{model:payload-mass-negative}"], "mass='-18.37'"),
    (["identify", "--jobs", "0"], "the count must be an integer >= 1"),
    (["identify", "--prior", "/nonexistent.json"], "prior file not found"),
    # plan
    (["plan", "--variant", "fast"], "invalid choice 'fast'"),
    (["plan", "--lam", "abc"], "lam must be a number"),
    (["plan", "--lam", "-1"], "non-negative"),
    (["plan", "--lam", "nan"], "lam must be finite"),
    (["plan", "--lam", "inf"], "lam"),
    (["plan", "--grid-points", "5"], "grid points N must be an integer >= 50"),
    (["plan", "--n", "5"], "grid points N must be an integer >= 50"),  # the deprecated alias
    (["plan", "--grid-points", "49"], ">= 50"),
    (["plan", "--grid-points", "-3"], ">= 50"),
    (["plan", "--grid-points", "1000000000"], "GiB"),
    (["plan", "--grid-points", "200000"], "above N_MAX = 8000"),
    (["plan", "--grid-points", "10000"], "above N_MAX = 8000"),  # issue 55: 64 s of work, then refused
    (["plan", "--grid-points", "20000"], "above N_MAX = 8000"),  # issue 55: no progress, over 150 s
    (["plan", "--grid-points", "x"], "invalid int value: 'x'"),
    (["plan", "--grid-points", "12.5"], "invalid int value: '12.5'"),
    (["plan", "--variant", "accel", "--lam", "0.5"], "jerk variant only"),
    (["plan", "--out", "{tmp}/p.txt"], "ending in .npz"),
    (["plan", "--out", "/nonexistent/dir/p.npz"], "does not exist"),
    (["plan", "--out", "{tmp}"], "is a directory"),
    (["plan", "--tcp-speed", "-1"], "--tcp-speed (m/s): v_max must be a finite positive number, got -1.0"),
    (["plan", "--tcp-speed", "nan"], "--tcp-speed (m/s): v_max must be finite, got nan"),
    (["plan", "--tcp-speed", "fast"], "must be a number, got 'fast'"),
    (["simulate", "--tcp-speed", "0"], "--tcp-speed (m/s): v_max must be a finite positive number, got 0.0"),
    (["plan", "--path", "/nonexistent.csv"], "path file not found"),
    (["plan", "--path", "{path:words}"], "{path:words}"),
    (["plan", "--path", "{path:five}"], "5 joint values, the robot has 6"),
    (["plan", "--path", "{path:nan}"], "not finite"),
    (["plan", "--path", "{path:one}"], "at least 4 waypoints, got 1"),
    (["plan", "--path", "{path:still}"], "waypoints 1 and 2 are equal"),
    (["plan", "--path", "{path:range}"], "range"),
    (["plan", "--path", "{path:ext}"], ".csv or .npz"),
    # simulate: options, plant fields, controllers, recording
    (["simulate", "--controller", "lqg"], "unknown controller(s) 'lqg'"),
    (["simulate", "--controller", "nomodule_xyz:Ctl"], "nomodule_xyz"),
    (["simulate", "--controller", "/nonexistent/ctl.py:Ctl"], "/nonexistent/ctl.py"),
    (["simulate", "--controller", "{py:empty}:Missing"], "Missing"),
    (["simulate", "--controller", "{py:notcontroller}:Thing"], "Thing"),
    (["simulate", "--seed", "-1"], "seed must be a non-negative integer, got -1"),
    (["simulate", "--seed", "abc"], "seed must be an integer, got 'abc'"),
    (["simulate", "--seed", "1.5"], "seed must be an integer, got '1.5'"),
    (["simulate", "--rrd", ""], "empty path"),
    (["simulate", "--rrd", "/nonexistent/dir/x.rrd"], "does not exist"),
    (["simulate", "--rrd", "x.txt"], "ending in .rrd"),
    (["simulate", "--rrd", "{tmp}"], "is a directory"),
    (["simulate", "--spawn"], "it needs --rrd PATH"),
    (["simulate", "--reference", "wobbly"], "invalid choice: 'wobbly'"),
    (["simulate", "--variant", "warp"], "invalid choice 'warp'"),
    (["simulate", "--lam", "-1"], "non-negative"),
    (["simulate", "--grid-points", "5"], ">= 50"),
    (["simulate", "-o", "pid.K_P=[1,2]"], "K_P must be 6"),
    (["simulate", "-o", "pid.K_P=1,2"], "K_P must be 6"),
    (["simulate", "-o", "pid.K_P=abc"], "K_P"),
    (["simulate", "-o", "pid.K_P=[-1,1,1,1,1,1]"], "non-negative"),
    (["simulate", "-o", "pid.K_P=nan,1,1,1,1,1"], "K_P"),
    (["simulate", "-o", "pid.K_P=[1,1,1,1,1"], "K_P"),
    (["simulate", "-o", "pid.anti_windup=maybe"], "anti_windup"),
    (["simulate", "-o", "pid.anti_windup=2"], "anti_windup"),
    (["simulate", "-o", "pid.feedforward=late"], "feedforward"),
    (["simulate", "-o", "pid.velocity=warp"], "velocity"),
    (["simulate", "-o", "pid.bogus=1"], "bogus"),
    (["simulate", "-o", "pid.K_P"], "CTL.FIELD=VALUE"),
    (["simulate", "-o", "K_P=1"], "CTL.FIELD=VALUE"),
    (["simulate", "-o", "bogus.x=1"], "unknown controller"),
    (["simulate", "--controller", "atv", "-o", "atv.coupling=foo"], "coupling must be one of"),
    (["simulate", "--controller", "atv", "-o", "atv.eta=-1"], "eta"),
    (["simulate", "--controller", "atv", "-o", "atv.eta=abc"], "eta"),
    (["simulate", "--controller", "atv", "-o", "atv.R=[1,1]"], "R"),
    (["simulate", "--controller", "atv", "-o", "atv.Qf_pos_scale=-1"], "Qf_pos_scale"),
    (["simulate", "--controller", "atv", "-o", "atv.discretization=rk9"], "discretization"),
    (["simulate", "--controller", "pwa", "-o", "pwa.window=-2"], "window"),
    (["simulate", "--controller", "pwa", "-o", "pwa.window=1.5"], "window"),
    (["simulate", "--controller", "pwa", "-o", "pwa.criterion=-0.1"], "criterion"),
    (["simulate", "--controller", "pwa", "-o", "pwa.gains=q"], "gains"),
    (["simulate", "--controller", "tvlqr", "-o", "tvlqr.feedforward=late"], "feedforward"),
    (["simulate", "--controller", "tvlqr", "-o", "tvlqr.rtol=-1"], "rtol"),
    (["simulate", "--plant", "payload_rel=2"], "payload_rel"),
    (["simulate", "--plant", "payload_rel=-0.7"], "payload_rel"),
    (["simulate", "--plant", "payload_rel=abc"], "payload_rel"),
    (["simulate", "--plant", "payload_rel"], "FIELD=V"),
    (["simulate", "--plant", "encoder_bits=4"], "encoder_bits"),
    (["simulate", "--plant", "delay=5"], "delay"),
    (["simulate", "--plant", "velocity=warp"], "velocity"),
    (["simulate", "--plant", "coulomb=x"], "coulomb"),
    (["simulate", "--plant", "bogus=1"], "bogus"),
    (["simulate", "--plant", "rigid=maybe"], "rigid"),
    (["simulate", "--plant", "perturb=yes please"], "perturb"),
    (["simulate", "--plant", "joint_stiffness=[1,2]"], "joint_stiffness"),
    (["simulate", "--plant", "joint_stiffness=-1,1,1,1,1,1"], "joint_stiffness"),
    (["simulate", "--plant", "seed=-1"], "seed"),
    # compare
    (["compare", "--controllers", "pid,pid"], "listed twice"),
    (["compare", "--controllers", "pid,lqg"], "unknown controller"),
    (["compare", "--controllers", ""], "controllers"),
    (["compare", "--seeds", "abc"], "seeds"),
    (["compare", "--seeds", "3-1", "--out", "{tmp}/c"], "is empty"),
    (["compare", "--seeds", "-1", "--out", "{tmp}/c"], "seeds"),
    (["compare", "--seeds", "2", "--seed", "5", "--out", "{tmp}/c"], "drop --seed"),
    (["compare", "--seeds", "2", "--rrd", "r.rrd", "--out", "{tmp}/c"], "drop --seed, --rrd"),
    (["compare", "--seeds", "0-1", "--out", "{file}"], "not a directory"),
    (["compare", "--rrd", ""], "empty path"),
    (["compare", "--rrd", "c.mp4"], "ending in .rrd"),
    (["compare", "--jobs", "0"], "the count must be an integer >= 1"),
    (["compare", "--jobs", "-1"], "the count must be an integer >= 1"),
    (["compare", "--jobs", "abc"], "the count must be an integer, got 'abc'"),
    (["compare", "--ensemble", "0"], "--ensemble"),
    (["compare", "--ensemble", "-1"], "--ensemble"),
    (["compare", "--ensemble", "abc"], "--ensemble"),
    (["compare", "--ensemble", "1.5"], "--ensemble"),
    (["compare", "--ensemble", "4", "--seeds", "0-1"], "--ensemble"),
    (["compare", "--address", "auto"], "it needs --backend ray"),
    (["compare", "--backend", "mars"], "invalid choice: 'mars'"),
    (["compare", "-o", "pid.K_P=abc"], "K_P"),
    (["compare", "--plant", "payload_rel=3"], "payload_rel"),
    # budget
    (["budget", "--png", "b.jpg"], "ending in .png"),
    (["budget", "--png", "/nonexistent/b.png"], "does not exist"),
    (["budget", "--controllers", "lqg"], "unknown controller"),
    (["budget", "--seed", "-1"], "seed must be a non-negative integer, got -1"),
    (["budget", "--jobs", "0"], "the count must be an integer >= 1"),
    (["budget", "-o", "pid.K_V=[1]"], "K_V"),
    # campaign
    (["campaign", "--controllers", "pid", "--seeds", "3-1", "--out", "{tmp}/c"], "is empty"),
    (["campaign", "--controllers", "pid", "--seeds", "a-b", "--out", "{tmp}/c"], "seeds"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "delay=5", "--out", "{tmp}/c"],
     "delay must lie in [0, 1], got 5"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "payload_rel=abc", "--out", "{tmp}/c"],
     "payload_rel"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "bogus=1", "--out", "{tmp}/c"], "bogus"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "payload_rel", "--out", "{tmp}/c"], "FIELD=V1,V2"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "rigid=maybe", "--out", "{tmp}/c"], "rigid"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--grid", "velocity=warp", "--out", "{tmp}/c"], "velocity"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--batch", "0", "--out", "{tmp}/c"],
     "the count must be an integer >= 1"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--jobs", "0", "--out", "{tmp}/c"],
     "the count must be an integer >= 1"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--out", "{file}"], "not a directory"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--address", "auto", "--out", "{tmp}/c"],
     "it needs --backend ray"),
    (["campaign", "--summarize", "{tmp}/none"], "no campaign rows"),
    (["campaign", "--summarize", "{tmp}", "--controllers", "pid"], "--summarize"),
    (["campaign", "--controllers", "pid"], "needs --controllers, --seeds and --out"),
    (["campaign", "--controllers", "lqg", "--seeds", "1", "--out", "{tmp}/c"], "unknown controller"),
    # sweep, export-urdf
    (["sweep", "lambda", "--png", "s.xyz"], "ending in .png"),
    (["sweep", "lambda", "--png", "/nonexistent/s.png"], "does not exist"),
    (["sweep", "lambda", "--grid-points", "5"], ">= 50"),
    (["sweep", "gamma"], "invalid choice: 'gamma'"),
    (["export-urdf", "--out", "/nonexistent/x.urdf"], "does not exist"),
    (["export-urdf", "--out", "{tmp}"], "is a directory"),
    (["export-urdf", "--out", "{tmp}/x.txt"], "ending in .urdf"),
]

# a user's code that raises or returns nonsense: one line naming the class, the phase (and tick), the message
USER_CODE = {
    "raisesinit": "from controllers.pid import PID\n\n\nclass C(PID):\n    def __init__(self, robot, reference, "
                  "config):\n        raise RuntimeError('synthesis refused')\n",
    "raisestick": "from controllers.pid import PID\n\n\nclass C(PID):\n    def __call__(self, k, theta, dtheta):\n"
                  "        if k == 3:\n            raise ZeroDivisionError('tick three')\n"
                  "        return super().__call__(k, theta, dtheta)\n",
    "shape": "import numpy as np\nfrom controllers.pid import PID\n\n\nclass C(PID):\n    def __call__(self, k, "
             "theta, dtheta):\n        return np.zeros(3)\n",
    "nantorque": "import numpy as np\nfrom controllers.pid import PID\n\n\nclass C(PID):\n    def __call__(self, "
                 "k, theta, dtheta):\n        u = super().__call__(k, theta, dtheta)\n"
                 "        return u * np.nan if k >= 4 else u\n",
    "raisesreset": "from controllers.pid import PID\n\n\nclass C(PID):\n    def reset(self):\n"
                   "        raise ValueError('no reset')\n",
    "sysexit": "from controllers.pid import PID\n\n\nclass C(PID):\n    def __init__(self, robot, reference, config):\n"
               "        raise SystemExit(3)\n",
    "badgains": "import numpy as np\nfrom controllers.pid import PID\n\n\nclass C(PID):\n    def gains(self):\n"
                "        return np.zeros((1, 3, 3)), np.zeros((1, 3, 3))\n",
    "raisesplan": "from dataclasses import dataclass\n\nfrom planners import Planner\n\n\n@dataclass(frozen=True)\n"
                  "class Cfg:\n    N: int = 100\n\n\nclass P(Planner):\n    Config = Cfg\n    variant = 'p'\n\n"
                  "    def plan(self, path, robot):\n        raise KeyError('no plan')\n",
}
USER_CASES = []
for cmd, prefix in ((["simulate", "--controller"], ""), (["compare", "--controllers"], "pid,")):
    for mod, needle in (("raisesinit", "raised in synthesis in C.__init__: RuntimeError: synthesis refused"),
                        ("raisestick", "raised in tick 3 (t = 0.003 s) in C.__call__: ZeroDivisionError: tick three"),
                        ("shape", "expected shape (6,)"), ("nantorque", "diverged at tick 4")):
        USER_CASES.append(([*cmd, prefix + "{py:" + mod + "}:C"], needle))
for cmd, prefix in ((["simulate", "--controller"], ""), (["compare", "--controllers"], "pid,")):
    USER_CASES += [([*cmd, prefix + "{py:raisesreset}:C"], "in C.reset: ValueError: no reset"),
                   ([*cmd, prefix + "{py:sysexit}:C"], "raised in synthesis in C.__init__: SystemExit: 3")]
USER_CASES += [
    (["compare", "--controllers", "pid,{py:badgains}:C"],
     "gains() returned position gains that must have shape (any x 6 x 6), got (1, 3, 3)"),
    # issue 41: answers before the work, in the user's terms
    (["plan", "--tcp-speed", "0.001"], "the TCP limit 0.001 m/s makes the plan at least"),
    (["simulate", "--tcp-speed", "0.001"], "over the travel-time budget"),
    (["plan", "--lam", "1e6"], "lambda 1e+06 is outside the range where the solver is accurate, [0, 10]"),
    (["simulate", "--lam", "50"], "lambda 50 is outside the range"),
    (["simulate", "--duration", "1e6"], "duration 1e+06 s needs about"),
    (["compare", "--duration", "1e5"], "for its 1 kHz reference alone"),
    (["compare", "--controllers", "pid,,atv"], "empty controller name in 'pid,,atv'"),
    (["compare", "--seeds", "1,1,1"], "seed 1 is given twice"),
    (["compare", "--seeds", "-3-2"], "starts with a minus"),
    (["campaign", "--controllers", "pid", "--seeds", "2,0-4", "--out", "{tmp}/c"], "seed 2 is given twice"),
    (["simulate", "--plan", "{plan:negt}"], "field 't' must start at 0 or later and increase strictly"),
    (["compare", "--plan", "{plan:negt}"], "field 't' must start at 0"),
    (["simulate", "--plan", "{plan:nan}"], "field 'tau' holds non-finite"),
    (["compare", "--plan", "{plan:nan}"], "field 'tau' holds non-finite"),
    (["simulate", "--plan", "{plan:text}"], "is not a plan file: a plan file is the .npz archive"),
    (["compare", "--plan", "{plan:csv}"], "is not a plan file"),
    (["simulate", "--path", "{plan:text}"], "is not an .npz archive: a path file is"),
    (["simulate", "--plan", "{plan:good}", "--path", "{path:one}"], "--path is not used"),
    (["plan", "--variant", "{py:raisesplan}:P"], "planner '"),
    (["simulate", "--variant", "{py:raisesplan}:P"], "raised in planning in P.plan: KeyError: 'no plan'"),
    (["simulate", "--variant", "time-optimal", "--lam", "0.5"], "--lam applies to the jerk variant only"),
    (["certify", "--variant", "accel", "--lam", "0.1"], "--lam applies to the jerk variant only"),
    (["simulate", "--duration", "1.0"], "shorter than the plan's travel time"),
    (["simulate", "--duration", "-3"], "duration (a travel time in s) must be a finite positive number, got -3.0"),
    (["simulate", "--duration", "soon"], "duration must be"),
    (["compare", "--seeds", "1-2", "--duration", "1.0", "--out", "{tmp}/s"], "shorter than the plan's travel time"),
    (["compare", "--ensemble", "2", "--plan", "{plan:halft}", "--out", "{tmp}/e"], "field 't' is not the time law"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--path", "/nonexistent.csv", "--out", "{tmp}/c"],
     "path file not found"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--plan", "{plan:halft}", "--out", "{tmp}/c"],
     "field 't' is not the time law"),
    (["campaign", "--controllers", "pid", "--seeds", "1", "--plan", "{plan:good}", "--path", "{path:one}", "--out",
      "{tmp}/c"], "--path is not used with --plan"),
    (["compare", "--seeds", "1", "--path", "{path:five}", "--out", "{tmp}/s"], "5 joint values, the robot has 6"),
    # review: a saved plan runs as saved, so a grid over the planner beside it would label identical runs
    (["campaign", "--controllers", "pid", "--seeds", "1", "--plan", "{plan:good}", "--grid", "lam=0.01,0.1", "--out",
      "{tmp}/c"], "study field(s) lam would plan anew, but a saved plan"),
    (["compare", "--time-budget", "10"], "--time-budget"),
    (["compare", "--seeds", "0-100000", "--out", "{tmp}/s"], "time budget"),
    (["compare", "--ensemble", "5000", "--out", "{tmp}/e"], "time budget"),
    (["campaign", "--controllers", "pid,pwa", "--seeds", "0-5000", "--out", "{tmp}/c"], "time budget"),
    (["campaign", "--controllers", "pid", "--seeds", "0-9", "--time-budget", "1", "--out", "{tmp}/c"],
     "over the time budget of 1 s"),
    (["campaign", "--controllers", "pid", "--seeds", "0-100000000", "--out", "{tmp}/c"], "more than 1000000"),
    (["compare", "--allow-failures"], "--allow-failures"),
    # issue 55: a plan file edited or cut, a path beside a plan, empty paths
    (["compare", "--plan", "{plan:tf}"], "its travel time t_f = 2 s is not the last grid time"),
    (["simulate", "--plan", "{plan:tf}"], "is not the last grid time"),
    (["simulate", "--plan", "{plan:halft}"], "field 't' is not the time law of its grid"),
    (["compare", "--plan", "{plan:halft}"], "field 't' is not the time law of its grid"),
    (["simulate", "--controller", "pid", "--plan", "{plan:shortc}"], "field 'path_c' (the path spline's coeffic"),
    (["compare", "--plan", "{plan:good}", "--path", "{path:one}"], "--path is not used with --plan"),
    (["plan", "--out", ""], "--out: empty path"),
    (["info", "--model", ""], "--model: empty path"),
    (["compare", "--cache", ""], "--cache: empty path"),
    (["sweep", "--png", ""], "--png: empty path"),
    (["export-urdf", "--out", ""], "--out: empty path"),
    # issue 55: a folder that names identified values its model lacks runs on nothing silently
    *[([*cmd, "--robot", "{m16ib:nooverlay}"], "K_I is 'identified', but the model m16ib.xml carries no identified "
       "values (m16ib.identified.json is missing beside it)") for cmd in (["info"], ["plan"], ["compare"],
                                                                        ["simulate"], ["budget"], ["certify"])],
    # issue 55: the user's waypoint named, numbers without numpy's reprs
    (["plan", "--path", "{tcp:far}"], "waypoint 3 at TCP"),
    (["plan", "--path", "{npz:repeats}"], "s must increase strictly: s[1] = 0.5 >= s[2] = 0.5"),
]
for name, value in (("delta_payload", "-0.7"), ("delta_links", "1.5"), ("delta_friction", "nan"),
                    ("delta_payload_lo", "0.9"), ("damping_ratio_lo", "-1"), ("stiffness_hi", "1 1 1 1 1 1")):
    USER_CASES.append((["info", "--model", "{numeric:" + name + "=" + value + "}"], name))


def _fill(tmp_path: Path, arg: str) -> str:
    """Expand ``{tmp}``, ``{file}``, ``{model:NAME}``, ``{path:NAME}`` and ``{py:NAME}`` in one argument,
    writing the file the placeholder names into ``tmp_path/inputs``."""
    inputs = tmp_path / "inputs"
    inputs.mkdir(exist_ok=True)

    def model(m: re.Match) -> str:
        f = inputs / f"{m.group(1)}.xml"
        f.write_text(MODELS[m.group(1)][0](MODEL))
        m16ib_defaults(inputs)
        return str(f)

    def path(m: re.Match) -> str:
        rows = {"words": "a,b,c,d,e,f\n1,2,3,4,5,6\n", "five": "0,0,0,0,0\n0.1,0.1,0.1,0.1,0.1\n",
                "nan": "0,0,0,0,0,0\n0.1,0,0,0,0,0\nnan,0,0,0,0,0\n0.3,0,0,0,0,0\n", "one": "0,0,0,0,0,0\n",
                "still": "0,0,0,0,0,0\n" * 5,
                "range": "0,0,0,0,0,0\n1,0,0,0,0,0\n5,0,0,0,0,0\n9,0,0,0,0,0\n", "ext": "0,0,0,0,0,0\n"}[m.group(1)]
        f = inputs / (f"{m.group(1)}.csv" if m.group(1) != "ext" else "ext.json")
        f.write_text(rows)
        return str(f)

    def py(m: re.Match) -> str:
        f = inputs / f"{m.group(1)}.py"
        f.write_text({"empty": "X = 1\n", "notcontroller": "class Thing:\n    pass\n", **USER_CODE}[m.group(1)])
        return str(f)

    def numeric(m: re.Match) -> str:
        name, value = m.group(1), m.group(2)
        f = inputs / f"numeric-{name}.xml"
        text, count = re.subn(rf'<numeric name="{name}" data="[^"]*"', f'<numeric name="{name}" data="{value}"', MODEL)
        assert count == 1, name
        f.write_text(text)
        m16ib_defaults(inputs)
        return str(f)

    def robot(m: re.Match) -> str:
        """A copy of the PUMA 560's folder with one piece of its robot.json broken (ROBOT_FOLDERS)."""
        d = inputs / f"robot-{m.group(1)}"
        d.mkdir(exist_ok=True)
        src = ROOT / "models" / "puma560"
        for f in ("puma560.xml", "path.csv"):
            (d / f).write_bytes((src / f).read_bytes())
        data = json.loads((src / "robot.json").read_text())
        ROBOT_FOLDERS[m.group(1)][0](d, data)
        return str(d)

    def plan(m: re.Match) -> str:
        """A plan file of the default robot (``good``), or one broken: ``negt`` (its times negated), ``nan`` (a NaN
        torque), ``tf`` (its t_f edited), ``halft`` (its grid times halved), ``shortc`` (its path spline cut),
        ``text`` / ``csv`` (not an archive at all)."""
        f = inputs / f"{m.group(1)}.npz"
        kind = m.group(1)
        if kind == "text":
            f.write_text("this is not a plan\n")
        elif kind == "csv":
            f.write_text("t,q1\n0,0\n0.1,0.1\n")
        else:
            good = _saved_plan()
            with np.load(good, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
            if kind == "negt":
                arrays["t"] = -arrays["t"]
            elif kind == "tf":  # issue 55: the stored travel time edited
                meta = json.loads(str(arrays["meta"]))
                meta["t_f"] = 2.0
                arrays["meta"] = np.array(json.dumps(meta))
            elif kind == "halft":  # issue 55: the grid times halved
                arrays["t"] = arrays["t"] / 2
            elif kind == "shortc":  # issue 55: the path spline cut to part of its pieces
                arrays["path_c"] = arrays["path_c"][:, : arrays["path_c"].shape[1] // 2]
            elif kind == "nan":
                arrays["tau"] = arrays["tau"].copy()
                arrays["tau"][len(arrays["tau"]) // 2, 0] = np.nan
            np.savez(f, **arrays)
        return str(f)

    def bare(m: re.Match) -> str:
        """A shipped robot's MJCF alone, without its folder's robot.json."""
        f = inputs / f"{m.group(1)}.xml"
        f.write_bytes((ROOT / "models" / m.group(1) / f"{m.group(1)}.xml").read_bytes())
        return str(f)

    def m16ib(m: re.Match) -> str:
        """A copy of the M-16iB's folder; ``nooverlay``: without its identified values (m16ib.identified.json)."""
        d = inputs / f"m16ib-{m.group(1)}"
        d.mkdir(exist_ok=True)
        for f in (ROOT / "models" / "m16ib").iterdir():
            if f.is_file() and not (m.group(1) == "nooverlay" and f.name.endswith(".identified.json")):
                (d / f.name).write_bytes(f.read_bytes())
        return str(d)

    def tcp(m: re.Match) -> str:
        """TCP waypoints (x,y,z, m) from the home TCP; ``far``: waypoint 3 five metres out."""
        home = _robot().rigid.frame_pose(_robot().home_q, "tcp")[0]
        steps = {"far": [0.0, 0.03, 5.0, 0.06, 0.09]}[m.group(1)]
        f = inputs / f"tcp-{m.group(1)}.csv"
        f.write_text("x,y,z\n" + "".join(f"{home[0] + dx},{home[1]},{home[2]}\n" for dx in steps))
        return str(f)

    def npz(m: re.Match) -> str:
        """A joint-waypoint .npz; ``repeats``: its s holds 0.5 twice."""
        f = inputs / f"npz-{m.group(1)}.npz"
        q = _robot().home_q[None] + np.linspace(0.0, 0.3, 4)[:, None]
        np.savez(f, q=q, s=np.array([0.0, 0.5, 0.5, 1.0]))
        return str(f)

    (tmp_path / "afile").write_text("x")
    arg = arg.replace("{tmp}", str(tmp_path)).replace("{file}", str(tmp_path / "afile"))
    arg = re.sub(r"\{model:([\w-]+)\}", model, arg)
    arg = re.sub(r"\{robot:([\w-]+)\}", robot, arg)
    arg = re.sub(r"\{bare:([\w-]+)\}", bare, arg)
    arg = re.sub(r"\{plan:(\w+)\}", plan, arg)
    arg = re.sub(r"\{m16ib:(\w+)\}", m16ib, arg)
    arg = re.sub(r"\{tcp:(\w+)\}", tcp, arg)
    arg = re.sub(r"\{npz:(\w+)\}", npz, arg)
    arg = re.sub(r"\{path:(\w+)\}", path, arg)
    arg = re.sub(r"\{numeric:(\w+)=([^}]*)\}", numeric, arg)
    return re.sub(r"\{py:(\w+)\}", py, arg)


@lru_cache(maxsize=1)
def _saved_plan() -> Path:
    """A small plan of the default study's robot and path, saved once per process (Plan.save)."""
    import tempfile

    from testbed.defaults import path_of, robot_of

    robot = robot_of(None)
    plan = planners.make("time-optimal", N=60, servo_period=None, grid_check=False).plan(path_of(None), robot)
    f = Path(tempfile.mkdtemp(prefix="saved-plan-")) / "plan.npz"
    plan.save(f)
    return f


SKIP = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache"}


def _listing(d: Path) -> list[tuple[str, int]]:
    """Every file under ``d`` with its modification time, and every folder (virtual environments and caches
    pruned). A folder's own time is left out: it changes when a cache folder appears in it (``__pycache__``,
    written by a parallel test worker's first import), which is no output of the command under test."""
    out = []
    for root, dirs, files in os.walk(d):
        dirs[:] = [x for x in dirs if x not in SKIP and not x.endswith(".egg-info")]
        out += [(str((Path(root) / name).relative_to(d)), 0) for name in dirs]
        out += [(str((Path(root) / name).relative_to(d)), (Path(root) / name).stat().st_mtime_ns) for name in files]
    return sorted(out)


def test_catalogue_has_at_least_300_cases():
    # issue 55: 352 before this round's cases (the catalogue of issue 41), 375 with them; 380 with issue 53's
    assert len(CLI_CASES) + len(USER_CASES) + len(API_CASES) >= 380, len(CLI_CASES) + len(USER_CASES) + len(API_CASES)


@pytest.mark.parametrize("args, needle", USER_CASES, ids=[" ".join(a) for a, _ in USER_CASES])
def test_user_code_and_refused_requests_end_in_one_line(tmp_path, capsys, monkeypatch, args, needle):
    """A user's code that raises or returns nonsense, and a request the tool cannot honour: the progress lines
    before it (planning, synthesizing) stand, the error is the last line, one line, no traceback, exit 2."""
    from testbed.cli import main

    argv = [_fill(tmp_path, a) for a in args]
    before, root_before = _listing(tmp_path), _listing(ROOT)
    monkeypatch.chdir(ROOT)
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, (code, err[-3:])
    assert err and err[-1].startswith("testbed: error:") and needle in err[-1], err[-3:]
    assert not any("Traceback" in e or e.startswith("  File ") for e in err), err
    assert sum(e.startswith("testbed: error:") for e in err) == 1
    assert _listing(tmp_path) == before and _listing(ROOT) == root_before


@pytest.mark.parametrize("args, needle", CLI_CASES, ids=[" ".join(a) for a, _ in CLI_CASES])
def test_cli_bad_input(tmp_path, capsys, monkeypatch, args, needle):
    from testbed.cli import main

    argv = [_fill(tmp_path, a) for a in args]
    needle = _fill(tmp_path, needle)
    before, root_before = _listing(tmp_path), _listing(ROOT)
    monkeypatch.chdir(ROOT)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2, (code, err[-3:])
    assert err and err[-1].startswith("testbed: error:"), err[-3:]
    assert needle in err[-1], err[-1]
    assert [e for e in err if not e.startswith("testbed: warning:")] == [err[-1]]  # one line
    assert _listing(tmp_path) == before  # nothing half-written, nothing changed
    assert _listing(ROOT) == root_before  # no stray file (MUJOCO_LOG.TXT) in the working directory


@pytest.mark.parametrize("args, needle", [
    (["info", "--model", "{model:payload-mass-negative}"], "mass='-18.37'"),
    (["simulate", "-o", "pid.K_P=abc"], "K_P"),
    (["compare", "--ensemble", "0"], "--ensemble"),
    (["plan", "--n", "x"], "invalid int value"),
])
def test_cli_bad_input_as_a_process(tmp_path, args, needle):
    """The console script itself: exit code 2, one line, no traceback, nothing left in the working directory."""
    argv = [_fill(tmp_path, a) for a in args]
    before = sorted(os.listdir(tmp_path))
    r = cli(*argv, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-500:]
    assert r.stderr.strip().splitlines()[-1].startswith("testbed: error:") and needle in r.stderr
    assert sorted(os.listdir(tmp_path)) == before


def _setup():
    from testbed.defaults import setup

    return setup()


def _robot():
    from testbed.model.robot import Robot

    return Robot.load()


def _five_joint_path():
    from testbed.path import JointPath

    return JointPath.from_samples(np.linspace(0, 1, 5), np.linspace(0, 0.3, 5)[:, None] * np.ones(5))


class _FiveOut(controllers.Controller):
    """A controller that returns 5 torques on a 6-joint robot."""

    def __init__(self) -> None:
        pass

    def reset(self) -> None:
        pass

    def __call__(self, k, theta, dtheta):  # noqa: ANN001, ANN204
        return np.zeros(5)


def _run_five():
    from testbed import sim
    from testbed.model.plant import Plant

    st = _setup()
    return sim.run(Plant(st.robot), _FiveOut(), st.reference)


def _run_plan():
    from testbed import sim
    from testbed.model.plant import Plant

    st = _setup()
    return sim.run(Plant(st.robot), controllers.make("pid", st.robot, st.reference), st.plan)


def _plant(**kw):
    from testbed.model.plant import Plant, PlantConfig

    return Plant(_robot(), PlantConfig(**kw))


API_CASES = [
    (lambda: planners.make("jerk", lam=-1), ConfigError, "lam"),
    (lambda: planners.make("accel", servo_period=0.0), ConfigError, "servo_period"),
    (lambda: planners.make("accel", servo_period="1ms"), ConfigError, "servo_period"),
    (lambda: planners.make("jerk", N=3), ConfigError, "grid points N must be"),
    (lambda: planners.make("warp"), ConfigError, "unknown planner variant"),
    (lambda: planners.make("jerk", foo=1), ConfigError, "foo"),
    (lambda: planners.make("accel", qdd_max=(1.0, -1.0)), ConfigError, "qdd_max"),
    (lambda: planners.make("jerk", N=8001), ConfigError, "above N_MAX = 8000"),  # issue 55
    (lambda: planners.make("jerk", N=4000, time_budget=1.0), ConfigError, "over the time budget of 1 s"),
    (lambda: planners.make("time-optimal", tau_max=(1.0,) * 5).plan(_setup().path, _robot()), ConfigError, "tau_max"),
    (lambda: planners.make("jerk").plan(_five_joint_path(), _robot()), PathError, "5 joints"),
    (lambda: controllers.make("pid", None, None), TestbedError, None),
    (lambda: controllers.make("nope", None, None), ConfigError, "unknown controller"),
    (lambda: controllers.make("atv", None, None, coupling="x"), ConfigError, "coupling"),
    (lambda: controllers.make("pwa", None, None, window="x"), ConfigError, "window"),
    (lambda: controllers.make("pwa", None, None, gains="q"), ConfigError, "gains"),
    (lambda: controllers.make("tvlqr", None, None, feedforward="late"), ConfigError, "feedforward"),
    (lambda: controllers.make("pid", None, None, anti_windup="no"), ConfigError, "anti_windup"),
    (lambda: controllers.check_options("pid", {"K_P": (1.0, 2.0)}, 6), ConfigError, "K_P must be 6 values"),
    (lambda: controllers.make("atv", None, None, eta=float("nan")), ConfigError, "eta"),
    (lambda: _setup().plan.sample(_robot(), hold=-1), TrajectoryError, "hold"),
    (lambda: _run_plan(), TrajectoryError, "Reference"),
    (lambda: _run_five(), TestbedError, "5"),
    (lambda: _plant(seed=-1), ConfigError, "seed"),
    (lambda: _plant(seed=1.5), ConfigError, "seed"),
    (lambda: _plant(payload_rel=1.5), ConfigError, "payload_rel"),
    (lambda: _plant(encoder_bits=3), ConfigError, "encoder_bits"),
    (lambda: _plant(joint_stiffness=(-1.0,) * 6), ConfigError, "joint_stiffness"),
]


@pytest.mark.parametrize("fn, err, needle", API_CASES, ids=[str(i) for i in range(len(API_CASES))])
def test_api_bad_input(fn, err, needle):
    with pytest.raises(err) as exc:
        fn()
    msg = str(exc.value)
    assert "\n" not in msg
    if needle:
        assert needle in msg, msg


def test_api_bad_paths_and_references(robot):
    from dataclasses import replace

    from testbed.path import JointPath

    with pytest.raises(PathError):
        JointPath.from_samples(np.array(["a", "b", "c"]), np.zeros((3, 6)))
    with pytest.raises(PathError):
        JointPath.from_samples(np.linspace(0, 1, 4), np.full((4, 6), np.nan))
    ref = _setup().reference
    with pytest.raises(TrajectoryError,
                       match=r"reference u_d \(ticks x joints\) must be finite values; entry \[0, 0\] is nan"):
        replace(ref, u_d=np.full_like(ref.u_d, np.nan))
    with pytest.raises(TrajectoryError):
        ref.__class__(Ts=-1.0, t=ref.t, theta_d=ref.theta_d, dtheta_d=ref.dtheta_d, ddtheta_d=ref.ddtheta_d,
                      u_d=ref.u_d, u_hold=ref.u_hold, q_d=ref.q_d, H=ref.H)
    with pytest.raises(ModelError, match="not found"):
        robot.load("/nonexistent.xml")


def test_output_paths_never_replace_special_files(tmp_path):
    """A FIFO is refused, not replaced; a symlink's target is written through."""
    from testbed import artifacts

    fifo = tmp_path / "f.rrd"
    os.mkfifo(fifo)
    with pytest.raises(TestbedError, match="not a regular file"):
        artifacts.check_writable(fifo, "recording", (".rrd",))
    assert Path(fifo).is_fifo()
    target = tmp_path / "real.urdf"
    target.write_text("old")
    link = tmp_path / "link.urdf"
    link.symlink_to(target)
    artifacts.write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    old = os.umask(0o027)
    try:
        p = artifacts.write_text(tmp_path / "fresh.txt", "x")
    finally:
        os.umask(old)
    assert (p.stat().st_mode & 0o777) == 0o640
