"""Issue 39: stage 2's unknowns and rows beyond the springs and Delta: K_I (the thesis does not print it) as a
nuisance, its scale in the model, how the robot's defaults read it, its prior row, the refusal of a bad one; and
the one-sided row on PID's commanded torque."""

from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import m16ib_defaults, m16ib_text
from testbed.errors import ModelError
from testbed.model.robot import Robot
from testbed.model.robot_defaults import KI_NUMERIC, UNIDENTIFIED, ki_rule, require_identified


def _with_scale(tmp_path, value: str | None):
    text = re.sub(rf'<numeric name="{KI_NUMERIC}(_lo|_hi)?" data="[^"]*" ?/>', "", m16ib_text())
    if value is not None:
        text = text.replace("<custom>", f'<custom><numeric name="{KI_NUMERIC}" data="{value}"/>', 1)
    p = tmp_path / "m.xml"
    p.write_text(text)
    m16ib_defaults(tmp_path)
    return Robot.load(p)


def test_an_identified_k_i_is_the_rule_at_the_model_s_scale(tmp_path):
    """robot.json "K_I": "identified": ``K_I = 2 K_P x ki_scale``; a model without the numeric gets the rule."""
    r = _with_scale(tmp_path, "0.37")
    assert r.ki_scale == 0.37
    np.testing.assert_array_equal(r.defaults.K_I, ki_rule(r.defaults.K_P) * 0.37)
    np.testing.assert_array_equal(ki_rule(r.defaults.K_P), 2.0 * np.asarray(r.defaults.K_P))
    assert "identified" in r.defaults.source["K_I"] and "0.37" in r.defaults.source["K_I"]
    bare = _with_scale(tmp_path, None)
    assert bare.ki_scale is None
    np.testing.assert_array_equal(bare.defaults.K_I, ki_rule(bare.defaults.K_P))
    # issue 55: the folder says identified and the model is not: the rule's values, a source that says so, and a
    # study refuses the robot (testbed identify, which makes the values, does not ask)
    assert bare.defaults.source["K_I"] == UNIDENTIFIED
    with pytest.raises(ModelError, match="K_I is 'identified', but the model m.xml carries no identified values"):
        require_identified(bare)
    require_identified(r)


@pytest.mark.parametrize("value", ["-1", "0"])
def test_a_scale_that_is_not_positive_is_refused_naming_the_file_and_the_numeric(tmp_path, value):
    with pytest.raises(ModelError, match=rf"m\.xml.*{KI_NUMERIC}"):
        _with_scale(tmp_path, value)


def test_the_k_i_prior_row_and_the_fit_s_order():
    """The last unknown is log of K_I's scale, pulled to the rule over KI_PRIOR; the other prior rows as before."""
    from testbed.identify.stage2 import KI_PRIOR, KI_RANGE, prior_rows, prior_scales, unknown_steps

    n = 6
    x_prior = np.log(np.full(n, 1e6))
    x = np.r_[x_prior + 0.1, np.linspace(-0.2, 0.2, 2 * n + 1), np.log(0.5)]
    rows = prior_rows(x, x_prior, np.full(n, 0.5))
    assert rows.shape == (3 * n + 2,)
    assert rows[-1] == pytest.approx(np.log(0.5) / KI_PRIOR, rel=1e-15)
    np.testing.assert_allclose(rows[n:3 * n + 1], x[n:3 * n + 1] / prior_scales(n), rtol=1e-15)
    assert unknown_steps(n, 1.0, 2.0, 3.0).tolist() == [1.0] * n + [2.0] * (2 * n + 1) + [3.0]
    assert KI_RANGE[0] < 0.0 < KI_RANGE[1]


def test_the_saturation_row_is_one_sided_in_the_log_of_the_seeds_mean_peak():
    """Zero at or below SAT_LIMIT; above it log(mean peak / limit) / SIGMA_SAT (hand values); a failed run reads as a
    peak of 100."""
    from testbed.identify.stage2 import SAT_LIMIT, SIGMA_SAT, saturation_row

    assert saturation_row(np.array([0.5, 0.9])) == 0.0 and saturation_row(np.array([SAT_LIMIT])) == 0.0
    assert saturation_row(np.array([1.02, 1.0])) == pytest.approx(np.log(1.01 / SAT_LIMIT) / SIGMA_SAT, rel=1e-12)
    assert saturation_row(np.array([np.inf])) == pytest.approx(np.log(100.0 / SAT_LIMIT) / SIGMA_SAT, rel=1e-12)


def test_the_intervals_hold_only_the_starts_the_data_do_not_reject():
    """A start's answer widens stage 2's intervals only where its cost is within chi2(1)'s 90 % quantile over two
    of the least (scipy's quantile; the likelihood-ratio interval of one unknown); a converged start above it and a
    start that did not converge are reported, not held; with none converged the least cost is the answer alone."""
    from scipy.stats import chi2

    from testbed.identify.stage2 import COST_90, StartResult, held_starts

    assert COST_90 == pytest.approx(chi2.ppf(0.90, 1) / 2, rel=1e-7)

    def start(cost: float, converged: bool = True) -> StartResult:
        return StartResult(np.zeros(1), np.zeros(1), np.zeros(1), converged, [], 1, 1, np.zeros((1, 1)), np.zeros(1),
                           cost=cost)

    rs = [start(75.2), start(67.7), start(67.7 + 0.99 * COST_90), start(67.7 + 1.01 * COST_90), start(1.0, False)]
    held = held_starts(rs)
    assert [r.cost for r in held] == [67.7, 67.7 + 0.99 * COST_90]
    assert [r.consistent for r in rs] == [False, True, True, False, False]
    none = [start(3.0, False), start(2.0, False)]
    assert [r.cost for r in held_starts(none)] == [2.0] and not any(r.consistent for r in none)
