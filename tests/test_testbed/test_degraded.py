"""A scheduled controller that runs on its PD fallback for more than DEGRADED_SHARE of the ticks is marked as
degraded in the table's row, with its share (issue 41), and a user's gains of the wrong shape are refused."""

from __future__ import annotations

import numpy as np
import pytest

from testbed.errors import ConfigError
from testbed.studies import compare


def _result(fallback: float | None) -> dict:
    r = {"rms_theta": [1e-3] * 6, "rms_xyz": [1e-3] * 3}
    if fallback is not None:
        r |= {"fallback_fraction": fallback, "degraded": fallback > compare.DEGRADED_SHARE}
    return r


def test_a_row_is_marked_degraded_only_above_the_share():
    text = compare.table({"pid": _result(None), "pwa": _result(0.7), "pwa-ok": _result(0.01)}, "t", published=None)
    rows = {ln.split()[0]: ln for ln in text.splitlines()[2:]}
    assert "degraded: PD on 70 % of the ticks" in rows["pwa"]
    assert "degraded" not in rows["pwa-ok"] and "degraded" not in rows["pid"]


class _Gains:
    name = "mine"
    robot = None

    def __init__(self, shape):
        self.shape = shape

    def gains(self):
        return np.zeros(self.shape), np.zeros(self.shape)


@pytest.mark.parametrize("shape", [(1, 3, 3), (6, 6), (0, 6, 6)])
def test_gains_of_the_wrong_shape_are_refused_in_one_line(shape, robot):
    g = _Gains(shape)
    g.robot = robot
    with pytest.raises(ConfigError, match=r"controller 'mine': gains\(\) returned position gains of shape"):
        compare.gain_info(g)
    g.shape = (2, 6, 6)
    assert compare.gain_info(g)["gain_matrices"] == 4
