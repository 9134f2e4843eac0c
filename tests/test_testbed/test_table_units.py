"""Issue 38: the unit of Tables 4.1 and 5.1's joint entries, decided by the tables' own CompuGauge rows."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import THESIS
from scenarios import table_units
from testbed.model.published import PublishedTable


@pytest.fixture(scope="module")
def result():
    return table_units.study()


def test_the_adopted_reading_predicts_every_row_s_tcp_error_within_2x(result):
    """Through J(q_d) along the default reference, uncorrelated joints: each Table 5.1 row's joint entries, read in
    THESIS.JOINT_UNIT, give its own Cartesian entries within a factor of 2 on each axis."""
    assert THESIS.JOINT_UNIT == "joint rad"
    for name, row in result["tables"]["5.1"].items():
        r = np.array(row["readings"][THESIS.JOINT_UNIT]["tcp_ratio"])
        assert np.all((r > 0.5) & (r < 2.0)), (name, r)


def test_the_other_reading_misses_by_more_than_an_order_of_magnitude(result):
    """Read as motor radians, the same rows predict 0.008-0.03 of their TCP error: refuted."""
    for tname, rows in result["tables"].items():
        for name, row in rows.items():
            r = np.array(row["readings"]["motor rad"]["tcp_ratio"])
            assert np.all(r < 0.1), (tname, name, r)
    assert result["agrees"] == {"motor rad": False, "joint rad": True}


def test_the_jacobian_prediction_is_the_rms_of_j_times_the_errors():
    """predicted_tcp against a direct sum over random uncorrelated joint errors (the analytic variance)."""
    rng = np.random.default_rng(3)
    J = rng.normal(size=(40, 3, 6))
    e = rng.uniform(0.001, 0.01, 6)
    direct = np.sqrt(np.mean([[sum((J[k, i, j] * e[j]) ** 2 for j in range(6)) for i in range(3)]
                              for k in range(40)], axis=0))
    np.testing.assert_allclose(table_units.predicted_tcp(J, e), direct, rtol=1e-12)


def test_a_published_table_without_a_unit_is_refused():
    with pytest.raises(TypeError):
        PublishedTable("Table X", rows={"pid": (1e-3,) * 9})  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="joint_unit"):
        PublishedTable("Table X", "", "m", {"pid": (1e-3,) * 9})
    with pytest.raises(ValueError, match="joint_unit"):
        PublishedTable("Table X", "rad", "m", {"pid": (1e-3,) * 9})
    with pytest.raises(ValueError, match="tcp_unit"):
        PublishedTable("Table X", "joint rad", "mm", {"pid": (1e-3,) * 9})
    with pytest.raises(ValueError, match="row 'pid'"):
        PublishedTable("Table X", "joint rad", "m", {"pid": (1e-3, float("nan"), 1e-3, 1e-3)})


def test_motor_side_rows_follow_the_reading():
    G = np.arange(1.0, 7.0)
    v = THESIS.TABLE_5_1.motor_side("pid", G)
    np.testing.assert_allclose(v[:6], np.array(THESIS.TABLE_5_1["pid"][:6]) * G)
    np.testing.assert_allclose(v[6:], THESIS.TABLE_5_1["pid"][6:])
