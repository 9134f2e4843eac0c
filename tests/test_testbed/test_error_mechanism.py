"""Issue 39's mechanism, checked on the default plant: PID's joint errors are trajectory-band motions that reach
the TCP (J x joint errors predicts the simulated TCP RMS, as Table 5.1's own rows do), not spring ringing; and the
band split itself against Parseval on signals of known content."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.error_mechanism import SPLIT_HZ, band_share, study


@pytest.mark.parametrize("n", [1000, 1001])
def test_band_share_is_the_mean_square_below_the_split(n):
    """Two sines of equal amplitude, one below and one above the split, and an offset: Parseval's shares."""
    Ts = 1e-3
    t = np.arange(n) * Ts
    f_lo, f_hi = 2.0, 20.0  # whole periods in 1 s: no leakage at n = 1000, a little at 1001
    e = np.column_stack([np.sin(2 * np.pi * f_lo * t) + np.sin(2 * np.pi * f_hi * t),
                         0.5 + np.sin(2 * np.pi * f_hi * t), np.sin(2 * np.pi * f_lo * t)])
    share = band_share(e, Ts, SPLIT_HZ)
    want = np.array([0.5, 0.25 / (0.25 + 0.5), 1.0])  # mean squares: 1/2 + 1/2; 0.25 + 1/2; 1/2
    assert np.allclose(share, want, atol=0.01), share


@pytest.fixture(scope="module")
def mechanism():
    return study()


def test_pid_s_joint_errors_predict_its_tcp_error_through_the_jacobian(mechanism):
    """Must show (issue 39): J x PID's joint errors within a factor of 1.5 of PID's simulated TCP RMS per axis."""
    r = mechanism["controllers"]["pid"]["predicted_over_simulated"]
    print("J e / simulated TCP:", np.round(r, 3))
    assert np.all((r >= 1 / 1.5) & (r <= 1.5)), r


def test_most_of_pid_s_joint_error_lies_in_the_trajectory_band(mechanism):
    """Must show (issue 39): most of each joint's error mean square at or below 5 Hz."""
    share = mechanism["controllers"]["pid"]["share_below"]
    print("share below 5 Hz:", np.round(share, 3))
    assert np.all(share > 0.5), share
