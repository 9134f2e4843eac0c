"""The rotor bounds of the catalogue experiment (issue 52 item 4, ``scenarios.rotor_catalogue``): from the servomotor
catalogue beside the prior (``models/m16ib/rotor_catalogue.json``), per joint the lightest rotor among the motors
whose peak torque reaches the joint's motor torque limit (the MJCF's ctrlrange); only the rotors' lower bounds
change."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scenarios.rotor_catalogue import catalogue_bounds, catalogue_prior, motors
from testbed.identify.prior import DEFAULT_PRIOR


def test_each_bound_is_the_lightest_catalogue_rotor_that_reaches_the_joints_torque(robot) -> None:
    cat = motors()
    u_max = robot.mj_model.actuator_ctrlrange[:, 1]
    lo = catalogue_bounds(cat, u_max)
    for u, J in zip(u_max, lo):
        chosen = [m for m in cat if m["J_m"] == J]
        assert any(m["peak_Nm"] >= u for m in chosen)
        assert not any(m["J_m"] < J and m["peak_Nm"] >= u for m in cat)
    # the M-16iB's wrist (1.58 Nm at joints 5-6) takes a 1.91 Nm motor's rotor, a tenth of the prior's 1e-4
    assert lo[4] == lo[5] == pytest.approx(1.06e-5)
    # a joint with a larger torque limit never gets a lighter rotor
    order = np.argsort(u_max)
    assert np.all(np.diff(lo[order]) >= 0)


def test_a_torque_no_catalogue_motor_reaches_is_refused_by_joint() -> None:
    with pytest.raises(ValueError, match="joint 2's torque limit of 50 Nm"):
        catalogue_bounds([{"peak_Nm": 10.0, "J_m": 1e-4}], [5.0, 50.0])


def test_only_the_rotors_lower_bounds_change(robot) -> None:
    base = json.loads(DEFAULT_PRIOR.read_text())
    new = catalogue_prior(DEFAULT_PRIOR, robot.mj_model.actuator_ctrlrange[:, 1])
    for a, b in zip(base["parameters"], new["parameters"]):
        changed = {k for k in a if a[k] != b[k]}
        assert changed <= ({"lo"} if a["name"].endswith(".J_m") else set()), a["name"]


def test_the_docs_prose_follows_from_the_committed_catalogue_study() -> None:
    """docs/identification.md's "Rotors by the catalogue" reads its claims off
    benchmarks/results/rotor_catalogue.json: the printed gains fit better with the catalogue's bounds, joints 4 and
    5 leave their bounds, and stage 2's plant diverges near its answer at the 1 ms step only (a finer step holds),
    where the shipped plant holds every probe run."""
    from scenarios.rotor_catalogue import RESULT

    d = json.loads(RESULT.read_text())
    sh, ca = d["shipped"], d["catalogue"]
    assert ca["stage1"]["cost"] < 0.85 * sh["stage1"]["cost"]
    assert sh["rotors"]["theta4.J_m"]["at_bound"] and sh["rotors"]["theta5.J_m"]["at_bound"]
    assert not ca["rotors"]["theta4.J_m"]["at_bound"] and not ca["rotors"]["theta5.J_m"]["at_bound"]
    assert ca["stage2"]["singular_values"][0] > 100 * sh["stage2"]["singular_values"][0]
    assert not any(m["error"] for m in sh["margin"])
    bad = [m for m in ca["margin"] if m["error"]]
    assert bad and all(f["step"] < 1e-3 and not f["error"] for m in bad for f in m["finer"])
