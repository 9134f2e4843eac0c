"""The ensemble's verdict rule (issue 41): a direction is decided only where the 95 % Wilson interval of the
members' share clears the threshold, so that one member more or less on another machine cannot flip it."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import binomtest

from testbed.studies.ensemble import HELD, decide, held, members_needed, verdict, wilson


@pytest.mark.parametrize("k", [0, 1, 5, 16, 28, 29, 31, 32])
def test_wilson_matches_scipy_s_score_interval(k):
    """scipy's binomtest(...).proportion_ci(method='wilson') is an independent implementation."""
    ci = binomtest(k, 32).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson(k, 32)
    assert abs(float(lo) - ci.low) < 1e-9 and abs(float(hi) - ci.high) < 1e-9


def test_the_issue_s_shares_29_and_28_of_32_are_both_undecided_and_32_decides():
    k = np.array([29, 28, 32])
    words = decide(k, 32 - k, 32)
    assert words == ["undecided", "undecided", "better"]
    assert decide(32 - k, k, 32) == ["undecided", "undecided", "worse"]


def test_the_members_a_verdict_needs_is_the_least_count_whose_interval_clears_the_threshold():
    need = members_needed(32)
    assert need is not None
    assert wilson(need, 32)[0] >= HELD > wilson(need - 1, 32)[0]
    assert members_needed(3) is None  # 3 of 3 cannot clear it: the interval is too wide


def test_the_verdict_carries_its_intervals_and_the_thesis_side_uses_the_same_rule():
    rng = np.random.default_rng(7)
    R = np.where(rng.random((32, 9)) < np.linspace(0.0, 1.0, 9), 0.9, 1.1)  # share below 1 grows along the axes
    v = verdict(R, np.full(9, 0.5))
    kb = (R < 1).sum(0)
    assert np.allclose(v["share_better_ci95"], np.stack(wilson(kb, 32), 1))
    assert v["axes"] == decide(kb, 32 - kb, 32)
    frac, ok, ci = held(R, np.full(9, 0.5))
    assert np.allclose(frac, kb / 32) and list(ok) == [w == "better" for w in v["axes"]]
    assert v["members_needed"] == members_needed(32)
