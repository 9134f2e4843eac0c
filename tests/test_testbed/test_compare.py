"""Issue: the main job, PID vs ATV vs PWA on the flexible-joint plant (thesis Tables 4.1 / 5.1).

Assertions follow the thesis's qualitative findings where the simulated physics supports them;
see README "Findings" for the axes where it does not (joint 4 and 6 motor-side RMS).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import THESIS, cli
from testbed.experiment import Experiment
from testbed.metrics import record
from testbed.studies import compare


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    rrd = tmp_path_factory.mktemp("cmp") / "compare.rrd"
    data, human = compare.compare(Experiment(controllers=("pid", "atv", "pwa")), str(rrd))
    print(human)
    return data


def _wrist(r):
    return float(np.mean(r["rms_theta"][3:]))


@pytest.mark.xfail(strict=True, reason="measured on the plant identified jointly with the travel times on issue 51's "
                   "path (K_I a nuisance of stage 2): ATV/PID x, y, z 0.74 / 0.55 / 1.63, PWA/PID 0.87 / 0.67 / 1.76: "
                   "better on x and y, worse on z (README, the compare block)")
def test_mimo_controllers_beat_pid_in_cartesian_space(result):
    """The thesis's main claim on the default plant (identified model, seed 0): ATV and PWA track the TCP
    better than PID on every Cartesian axis (measured 0.52-0.77x). Per joint the answer is mixed (README
    Results and the ensemble's intervals), so no joint is pinned here."""
    c = result["controllers"]
    for name in ("atv", "pwa"):
        ratio = np.array(c[name]["rms_xyz"]) / np.array(c["pid"]["rms_xyz"])
        print(name, ratio.round(3))
        assert np.all(ratio < 1.0), (name, ratio)


def test_pwa_stores_far_fewer_gains_than_atv(result):
    c = result["controllers"]
    assert c["pwa"]["L"] < 0.2 * c["atv"]["H"]
    assert c["pwa"]["gain_matrices"] < 0.2 * c["atv"]["gain_matrices"]


def test_gain_magnitudes_comparable(result):
    """Eq. (5.27): sigma_max of the scheduled gains near sigma_max(THESIS.K_P), sigma_max(THESIS.K_V)."""
    c = result["controllers"]
    lo, hi = c["pwa"]["sigma_max_pos"]
    assert 0.8 * max(THESIS.K_P) < lo <= hi < 1.25 * max(THESIS.K_P)
    assert c["pwa"]["sigma_max_vel"][1] < 1.25 * max(THESIS.K_V)
    # ATV: comparable in the bulk, with the drop to ~0 at the horizon the thesis describes (Fig. 4.5)
    assert c["atv"]["sigma_max_pos"][1] < 3 * max(THESIS.K_P)


def test_json_fields_and_recording(result):
    for name in ("atv", "pwa"):  # ratios to PID, ours and the thesis's, per axis
        r = result["ratios_to_pid"][name]
        ours = np.r_[result["controllers"][name]["rms_theta"], result["controllers"][name]["rms_xyz"]]
        pid = np.r_[result["controllers"]["pid"]["rms_theta"], result["controllers"]["pid"]["rms_xyz"]]
        assert np.allclose(r["ours"], ours / pid) and len(r["thesis"]) == 9
        assert np.isclose(r["thesis"][4], THESIS.TABLE_5_1[name][4] / THESIS.TABLE_5_1["pid"][4])
    for name in ("pid", "atv", "pwa"):
        r = result["controllers"][name]
        assert len(r["rms_theta"]) == 6 and len(r["rms_xyz"]) == 3 and len(r["u_peak_ratio"]) == 6
    ents = record.read_entities(result["rrd"])
    assert all(f"/runs/{n}/error/theta" in ents for n in ("pid", "atv", "pwa"))


@pytest.mark.parametrize("args, needle", [
    (["compare", "--controllers", "pid,lqg"], "unknown controller"),
    (["compare", "--seeds", "3-1"], "is empty"),
    (["compare", "--seeds", "-3"], "a seed is a non-negative integer"),
    (["compare", "--rrd", "/nonexistent-dir/x.rrd"], "does not exist"),
])
def test_compare_bad_input_exit_2(args, needle):
    r = cli(*args)
    assert r.returncode == 2 and needle in r.stderr and "Traceback" not in r.stderr


@pytest.mark.slow
def test_compare_cli_json_fresh_process(tmp_path):
    r = cli("compare", "--json", "--rrd", str(tmp_path / "c.rrd"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    from testbed.cli.common import DEFAULT_CONTROLLERS

    assert set(d["controllers"]) == set(DEFAULT_CONTROLLERS)
    assert set(d["ratios_to_pid"]) == set(DEFAULT_CONTROLLERS) - {"pid"}
    assert (tmp_path / "c.rrd").stat().st_size > 0


@pytest.mark.slow
def test_robustness_study_small(tmp_path):
    data, human = compare.robustness(None, [1, 2, 3], 2, ["pid", "pwa"], out=str(tmp_path / "c"))
    print(human)
    assert data["seeds"] == [1, 2, 3] and data["computed"] == 6 and data["table"].endswith("runs.parquet")
    for name in ("pid", "pwa"):  # the summary is the mean of the per-seed rows
        th = np.array([data["per_seed"][str(s)][name]["rms_theta"] for s in (1, 2, 3)])
        assert np.allclose(data["stats"][name]["rms_theta_mean"], th.mean(0), rtol=1e-12)
        assert np.allclose(data["stats"][name]["rms_theta_std"], th.std(0), rtol=1e-12)
    for key in ("wrist", "cartesian", "all_joints"):  # each seed's winner, recomputed
        wins = {"pid": 0, "pwa": 0}
        for s in (1, 2, 3):
            r = data["per_seed"][str(s)]
            score = {n: (np.mean(r[n]["rms_theta"][3:]) if key == "wrist" else np.linalg.norm(r[n]["rms_xyz"])
                         if key == "cartesian" else np.mean(r[n]["rms_theta"])) for n in wins}
            wins[min(score, key=score.get)] += 1
        assert data["wins"][key] == wins


def test_verdict_counts_the_tables_own_ratios(result):
    """The verdict line of each controller is the count of axes whose ratio to PID (recomputed here from the
    RMS table) is below 1, beside the thesis's count from Table 5.1."""

    c = result["controllers"]
    pid = np.r_[c["pid"]["rms_theta"], c["pid"]["rms_xyz"]]
    th_pid = np.array(THESIS.TABLE_5_1["pid"])
    for name in ("atv", "pwa"):
        ours = np.r_[c[name]["rms_theta"], c[name]["rms_xyz"]] / pid
        v = result["verdict"][name]
        assert v["better_axes"] == int(np.sum(ours < 1)) and v["of"] == 9
        assert v["better"] == [bool(x) for x in ours < 1]
        assert v["thesis_better_axes"] == int(np.sum(np.array(THESIS.TABLE_5_1[name]) / th_pid < 1))
