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
    with pytest.raises(ConfigError, match=r"controller 'mine': gains\(\) returned (position gains that must have "
                                          r"shape \(any x 6 x 6\), got|no position gains)"):
        compare.gain_info(g)
    g.shape = (2, 6, 6)
    assert compare.gain_info(g)["gain_matrices"] == 4


@pytest.mark.parametrize("name", ["m16ib", "puma560", "toy_1dof", "toy_2dof"])
def test_every_shipped_robot_s_pwa_holds_its_reference_and_stays_under_the_share(name):
    """Issue 41: the regions adapt to the robot (controllers.pwa.cover_reference): every shipped robot's reference
    lies inside its regions, and on its default plant PWA runs on the PD fallback on less than DEGRADED_SHARE of
    the ticks (the PUMA 560 was at 19.9 % with the thesis's rule alone, measured, a sixth of its reference
    outside every region). The M-16iB's regions already held its reference: the rule adds no point there."""
    import controllers
    from controllers.pwa import covered
    from testbed import sim
    from testbed.defaults import default_plant, setup
    from testbed.model import robots

    st = setup(str(robots.model_of(name)))
    ref = st.reference
    ctl = controllers.make("pwa", st.robot, ref)
    assert covered(ref.x_d[:ref.H], ctl.S, ctl.s).all()
    if name == "m16ib":
        thesis_rule = controllers.make("pwa", st.robot, ref, cover=False)
        assert np.array_equal(thesis_rule.op_index, ctl.op_index)
    run = sim.run(default_plant(st.robot, 0), ctl, ref)
    share = float(np.mean(run.diagnostics["fallback"][:ref.H]))
    assert share < compare.DEGRADED_SHARE, share


def test_without_the_cover_rule_the_puma_s_reference_leaves_its_regions():
    """The rule's reason, kept measurable: the thesis's construction alone leaves part of the PUMA 560's own
    reference outside every region (measured 17 % of the ticks)."""
    import controllers
    from controllers.pwa import covered
    from testbed.defaults import setup
    from testbed.model import robots

    st = setup(str(robots.model_of("puma560")))
    ref = st.reference
    ctl = controllers.make("pwa", st.robot, ref, cover=False)
    assert 1.0 - covered(ref.x_d[:ref.H], ctl.S, ctl.s).mean() > 0.05
