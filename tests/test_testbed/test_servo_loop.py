"""The sampled velocity loop's stability floor with a computation delay (issue 39): the critical gain against
the analytic values and a direct simulation of the difference equations, and the refusals naming the joint."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import cli
from testbed.errors import ConfigError
from testbed.model.servo_loop import MARGIN, check_delay, kappa_critical, rotor_floor


def simulate(kappa: float, delay: int, ticks: int = 4000) -> float:
    """|speed| after ``ticks`` of the loop from a unit speed, stepped tick by tick (not through the matrix):
    J = Ts = 1, torque held over each tick, speed from the encoder difference, applied ``delay`` ticks late."""
    theta, w, theta_prev = 0.0, 1.0, -1.0
    waiting = [0.0] * delay
    for _ in range(ticks):
        u_now = -kappa * (theta - theta_prev)
        waiting.append(u_now)
        u = waiting.pop(0)
        theta_prev = theta
        theta, w = theta + w + 0.5 * u, w + u
    return abs(w)


@pytest.mark.parametrize("delay, exact", [(0, 2.0), (1, 2.0 * (np.sqrt(2.0) - 1.0))])
def test_the_critical_gain_is_the_analytic_one_and_the_simulation_agrees(delay, exact):
    k = kappa_critical(delay)
    assert k == pytest.approx(exact, abs=1e-9)
    assert simulate(0.97 * k, delay) < 1e-3  # decays
    assert simulate(1.03 * k, delay) > 1e3  # grows


def test_the_default_m16ib_plant_has_one_tick_and_its_rotors_keep_the_margin(robot):
    d = robot.defaults
    assert d.plant.get("delay") == 1
    floor = rotor_floor(d.K_V, d.servo_period, 1)
    assert np.all(robot.J_m >= floor * (1 - 1e-9)), (robot.J_m, floor)
    kappa = np.asarray(d.K_V) * d.servo_period / robot.J_m
    assert np.all(kappa <= kappa_critical(1) / MARGIN * (1 + 1e-9))


def test_a_delay_that_makes_a_loop_unstable_names_the_joint():
    J_m = np.array([1e-3, 2e-4, 1e-3])
    K_V = np.array([0.4, 0.4, 0.4])
    with pytest.raises(ConfigError, match=r"joint 2's velocity loop unstable .* K_V Ts / J_m = 2\.000, stable "
                                          r"below 0\.828"):
        check_delay(1, J_m, K_V, 1e-3, "here")
    check_delay(1, np.array([1e-3, 6e-4, 1e-3]), K_V, 1e-3, "here")  # 0.667 < 0.828: accepted
    check_delay(0, np.array([1e-3, 3e-4, 1e-3]), K_V, 1e-3, "here")  # 1.33 < 2 without the delay
    for bad in (-1, 2, 0.5, True):
        with pytest.raises(ConfigError, match="delay must be 0 or 1 tick"):
            check_delay(bad, J_m, K_V, 1e-3, "here")


@pytest.mark.parametrize("value", ["-1", "2"])
def test_a_bad_delay_on_the_command_line_is_one_line_and_exit_2(value):
    r = cli("simulate", "--plant", f"delay={value}")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "delay" in r.stderr, r.stderr
