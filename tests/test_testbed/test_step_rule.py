"""The physics step's accuracy rule (models/m16ib/README.md): the model's integrator and step keep every RMS axis of
every built-in controller within 1 % of RK4 at 0.1 ms; a model that breaks it still loads and is measured."""

from __future__ import annotations

import json
import re

import pytest

from conftest import cli, m16ib_defaults, m16ib_text
from testbed.studies.step_rule import BUILTIN, REFERENCE_STEP, RULE, check_step


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["m16ib", "puma560"])
def test_the_models_step_passes_the_accuracy_rule(robot):
    """On every shipped arm (measured: M-16iB 6.7e-4, PUMA 560 3.9e-4 at RK4 1 ms)."""
    from testbed.model import robots

    res = check_step(None if robot == "m16ib" else str(robots.model_of(robot)))
    print("largest RMS change", res["largest"], res["change"])
    assert set(res["change"]) == set(BUILTIN)
    assert res["reference"] == {"integrator": "RK4", "timestep": REFERENCE_STEP}
    assert res["largest"] <= RULE, res


def test_a_step_that_fails_the_rule_still_loads_and_is_reported(tmp_path):
    """Euler at 1 ms (measured: an RMS axis off by 1.6x the rule on this round's plant, by a factor 2-3 on the
    earlier one) is the user's plant: ``info`` loads it, and ``info --check-step`` says the rule fails, with the
    change, exit 0."""
    text = m16ib_text()
    text = re.sub(r'integrator="RK4"', 'integrator="Euler"', text, count=1)
    model = tmp_path / "euler.xml"
    model.write_text(text)
    m16ib_defaults(tmp_path)
    res = check_step(str(model), names=("pid",))
    assert not res["passes"] and res["largest"] > RULE, res
    r = cli("info", "--model", str(model), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["integrator"] == "Euler"
