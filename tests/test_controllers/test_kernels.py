"""The compiled servo ticks (controllers/tick_kernels.py) against the numpy formulas they replace.

The reference is each controller's law written out in numpy once (``benchmarks/tick.py``, also the tick
benchmark's baseline), on states the tests draw (random offsets of the reference, random gains, saturating
commands), on the default robot and on the 1-joint toy."""

from __future__ import annotations

import numpy as np
import pytest

import controllers
from benchmarks.tick import numpy_law, region_of
from testbed.model import robots

TICKS = 300


def _states(ref, rng, scale=0.05):
    """Measured states near the reference at ``TICKS`` ticks spread over trajectory and hold."""
    ks = np.sort(rng.choice(len(ref), TICKS, replace=False))
    n = ref.theta_d.shape[1]
    return ks, ref.theta_d[ks] + scale * rng.standard_normal((TICKS, n)), scale * 20 * rng.standard_normal((TICKS, n))


@pytest.fixture(scope="module", params=["m16ib", "toy_1dof"])
def case(request, plan_of):
    r = robots.load(request.param)
    if request.param == "m16ib":
        ref = plan_of("jerk").sample(r)
    else:
        import planners
        from testbed.defaults.setup import path_of

        ref = planners.make("time-optimal").plan(path_of(str(r.path)), r).sample(r)
    return r, ref


def test_pid_tick_is_numpy_bit_for_bit(case):
    """PID with its anti-windup, on saturating and free ticks: the same bits as the numpy law."""
    r, ref = case
    rng = np.random.default_rng(11)
    ctl = controllers.make("pid", r, ref)
    ctl.u_max[:] = ctl.u_max * 0.02  # many saturated ticks, so the anti-windup branch is exercised
    ctl.reset()
    law = numpy_law(ctl)
    saturated = 0
    for k, th, dth in zip(*_states(ref, rng)):
        want = law(int(k), th, dth)
        saturated += int((np.abs(want) > ctl.u_max).any())
        got = ctl(int(k), th, dth)
        assert np.array_equal(got, want), (k, got - want)
        integral = law.state["integral"]
        assert np.array_equal(ctl.integral, integral) and np.array_equal(ctl.diagnostics["integral"][k], integral)
    assert saturated > TICKS // 10


@pytest.mark.parametrize("name", ["atv", "tvlqr"])
def test_time_varying_ticks_match_numpy(case, name):
    """ATV and TV-LQR: ``u_ff - alpha + K_pos e + K_vel de`` on the trajectory, PD in the hold."""
    r, ref = case
    rng = np.random.default_rng(12)
    ctl = controllers.make(name, r, ref)
    law = numpy_law(ctl)
    hold = 0
    for k, th, dth in zip(*_states(ref, rng)):
        want = law(int(k), th, dth)
        hold += int(k >= ctl.H)
        got = ctl(int(k), th, dth)
        # the gain products sum in index order, BLAS may not: the last bits only
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
    assert 0 < hold < TICKS


def test_pwa_tick_matches_numpy(case):
    """PWA: the scheduler's region (exactly), its LQR or the PD fallback (to the last bits), on states inside
    and outside the ellipsoids."""
    r, ref = case
    rng = np.random.default_rng(13)
    ctl = controllers.make("pwa", r, ref)
    seen = {"region": 0, "fallback": 0, "hold": 0}
    for scale in (1e-4, 0.05, 1.0):  # near the reference (inside a region) and far (fallback)
        ctl.reset()
        law = numpy_law(ctl)
        for k, th, dth in zip(*_states(ref, rng, scale)):
            i = region_of(ctl.S, ctl.s, np.r_[th, dth], ctl.region, int(ctl.config.window))
            what = "region" if k < ref.H and i >= 0 else "fallback" if k < ref.H else "hold"
            want = law(int(k), th, dth)
            got = ctl(int(k), th, dth)
            seen[what] += 1
            assert ctl.region == law.state["region"]
            assert ctl.find_region(np.r_[th, dth]) == region_of(ctl.S, ctl.s, np.r_[th, dth], ctl.region,
                                                                 int(ctl.config.window))
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())
            if what == "region":
                assert ctl.diagnostics["region"][k] == i
            if what == "fallback":
                assert ctl.diagnostics["fallback"][k]
    assert min(seen.values()) > 0, seen


def test_loop_and_encoder_kernels_are_numpy_bit_for_bit():
    """The loop's saturation, records and divergence test, and the encoder, against their numpy formulas, on
    random values with NaN, infinities and saturating commands mixed in."""
    from testbed.model.encoder import encoder
    from testbed.sim import loop_kernels as loop

    rng = np.random.default_rng(14)
    n, K = 6, 40
    u_max = rng.uniform(1, 50, n)
    quantum = 2 * np.pi / 2**20
    prev = rng.normal(size=n)
    rec = [np.zeros((K, n)) for _ in range(4)]
    for k in range(K):
        u = rng.normal(scale=60, size=n)
        if k % 7 == 3:
            u[rng.integers(n)] = (np.nan, np.inf, -np.inf)[k % 3]
        u_prev = rng.normal(size=n)
        th_m, dth_m = rng.normal(size=n), rng.normal(size=n)
        for delay in (False, True):
            u_sat, u_apply, finite = loop.command(k, u, u_max, u_prev, delay, th_m, dth_m, *rec)
            want = np.minimum(np.maximum(u, -u_max), u_max)
            assert np.array_equal(u_sat, want, equal_nan=True)
            assert np.array_equal(u_apply, u_prev if delay else want, equal_nan=True)
            assert finite == bool(np.isfinite(u).all())
            for got, row in zip(rec, (th_m, dth_m, u, u_apply)):
                assert np.array_equal(got[k], row, equal_nan=True)
        qvel = rng.normal(scale=100, size=3 * n)
        if k % 5 == 2:
            qvel[rng.integers(3 * n)] = np.nan
        dofs = rng.choice(3 * n, n, replace=False).astype(np.int32)
        scale = rng.uniform(0.5, 2, n)
        want = np.abs(qvel[dofs] * scale).max()
        counters = np.zeros((7, 2), np.int32)
        counters[:, 0] = rng.integers(0, 5, 7)
        got, total = loop.peak_speed(qvel, dofs, scale, counters[:, 0])  # a strided view, as MjData's
        assert (np.isnan(got) and np.isnan(want)) or got == want
        assert total == counters[:, 0].sum()
        qpos = rng.normal(size=3 * n)
        qpos[dofs[0]], qpos[dofs[1]] = 2.5 * quantum, -3.5 * quantum  # ties: half to even, as np.round
        for q in (quantum, 0.0):
            th, dth = encoder(qpos, dofs, q, prev, 1e-3)
            th_np = np.round(qpos[dofs] / q) * q if q else qpos[dofs]
            assert np.array_equal(th, th_np) and np.array_equal(dth, (th_np - prev) / 1e-3)
