"""Random joint paths for tests and benchmarks: smooth, home to home, on any robot.

Seven families, each a function of its seed alone; the one generator of the tests and the benchmarks:

- ``"sines"``: every joint a random half-sine wave (one to three half periods) of amplitude up to ``amp``
  (default 0.8 rad) plus an offset up to 0.3 rad, under a ``sin^2`` envelope (zero slope at both ends),
  41 samples;
- ``"waypoints"``: seven random waypoints within ``+-amp`` (default 0.6 rad) of home under a ``sin``
  envelope;
- ``"ends"``: every joint a phase-shifted sine wave of amplitude 0.2-0.9 rad (``amp`` refused) plus an
  offset up to 0.3 rad, 25 samples, under a ``sin^2`` envelope for even seeds (zero slope at both ends) and a
  ``sin`` envelope for odd ones (a path that starts and stops with a slope);
- ``"knots"``: 4-8 random knots within a random amplitude of 0.1-0.9 rad of home (``amp`` refused) under a
  ``sin`` or ``sin^2`` envelope, kept 0.05 rad inside the joint ranges: coarse paths with sharp turns;
- ``"wrist"``: a different character (issue 42's second generator): every joint one to three Gaussian
  bumps in s of random place, width (0.06-0.25) and sign, sampled at 33 points (the thesis's count), under a
  ``sin^2`` envelope; the arm joints (the first half) move 0.05-0.35 rad from home, the wrist joints (the
  rest) 0.6-1.6 rad, each shrunk to stay ``WRIST_MARGIN`` inside its range (``amp`` refused): light arm
  loads, wrist-dominated timing;
- ``"far"``: issue 54's spread in how far a path strays from home: an excursion to a random configuration
  (each joint a random share, up to ``FAR_SHARE``, of its room to the range's end on a random side, kept
  ``RANGE_MARGIN`` inside) and back, the way there and back at random speeds (a smoothstep of random
  exponent), with 9-17 knots and a small per-joint wiggle of its own amplitude on top;
- ``"dense"``: issue 54's spread in knot count and per-joint amplitude: 25-81 knots, each joint its own
  amplitude, log-uniform in 0.02-1.0 rad, and its own frequency (two to nine half periods), under a ``sin^2``
  envelope, kept ``RANGE_MARGIN`` inside the ranges.

Tests and benchmarks draw disjoint seeds (the benchmarks' paths are held out from the tests).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from testbed.errors import ConfigError
from testbed.path.joint import JointPath

if TYPE_CHECKING:
    from testbed.model.robot import Robot

STYLES = ("sines", "waypoints", "ends", "knots", "wrist", "far", "dense")


DEFAULT_AMP = {"sines": 0.8, "waypoints": 0.6}  # rad; "ends" and "knots" draw their own
RANGE_MARGIN = 0.05  # rad: "knots" keeps its knots this far inside the joint ranges
WRIST_MARGIN = 0.1  # rad: "wrist" keeps its samples this far inside the joint ranges
FAR_SHARE = 0.8  # "far": the largest share of a joint's room to its range's end that the excursion takes


def random_path(robot: Robot, seed: int, amp: float | None = None, style: str = "sines") -> JointPath:
    """A smooth random joint path of ``robot`` from home to home (module doc); ``amp`` in rad (None: the
    style's default)."""
    if style not in STYLES:
        raise ConfigError(f"random path style must be one of {STYLES}, got {style!r}")
    if amp is not None and style not in DEFAULT_AMP:
        raise ConfigError(f"random path style {style!r} draws its own amplitude: amp must be None, got {amp!r}")
    rng = np.random.default_rng(seed)
    n = len(robot.home_q)
    if style == "ends":
        s = np.linspace(0, 1, 25)
        env = np.sin(np.pi * s) ** (2 if seed % 2 == 0 else 1)
        wave = np.sin(np.pi * s[:, None] * rng.integers(1, 4, n)[None] + rng.uniform(0, np.pi, n)[None])
        q = robot.home_q[None] + env[:, None] * (rng.uniform(0.2, 0.9, n)[None] * wave
                                                 + rng.uniform(-0.3, 0.3, n)[None])
        return JointPath.from_samples(s, q)
    if style == "knots":
        m = int(rng.integers(4, 9))
        s = np.linspace(0, 1, m)
        amp = rng.uniform(0.1, 0.9)
        q = robot.home_q + rng.uniform(-amp, amp, (m, n)) * np.sin(np.pi * s)[:, None] ** int(rng.integers(1, 3))
        lo, hi = robot.q_range[:, 0] + RANGE_MARGIN, robot.q_range[:, 1] - RANGE_MARGIN
        return JointPath.from_samples(s, np.clip(q, lo, hi))
    if style == "wrist":
        s = np.linspace(0, 1, 33)
        arm = n // 2 if n > 1 else n
        amp = np.concatenate([rng.uniform(0.05, 0.35, arm), rng.uniform(0.6, 1.6, n - arm)])
        k = int(rng.integers(1, 4))  # bumps per joint, at random places and widths
        mid, width = rng.uniform(0.15, 0.85, (k, n)), rng.uniform(0.06, 0.25, (k, n))
        bumps = np.sum(rng.uniform(-1, 1, (k, n))[None] * np.exp(-0.5 * ((s[:, None, None] - mid[None])
                                                                         / width[None]) ** 2), axis=1)
        dq = amp * (bumps / np.maximum(np.max(np.abs(bumps), axis=0), 1e-12)) * (np.sin(np.pi * s) ** 2)[:, None]
        room = np.where(dq > 0, robot.q_range[:, 1] - WRIST_MARGIN - robot.home_q,
                        robot.home_q - robot.q_range[:, 0] - WRIST_MARGIN)
        shrink = np.min(np.where(np.abs(dq) > 0, np.clip(room / np.maximum(np.abs(dq), 1e-12), 0, 1), 1.0), axis=0)
        return JointPath.from_samples(s, robot.home_q + dq * shrink)
    lo, hi = robot.q_range[:, 0] + RANGE_MARGIN, robot.q_range[:, 1] - RANGE_MARGIN
    if style == "far":
        m = int(rng.integers(9, 18))
        s = np.linspace(0, 1, m)
        side = rng.random(n) < 0.5
        room = np.where(side, hi - robot.home_q, robot.home_q - lo)
        target = robot.home_q + np.where(side, 1.0, -1.0) * rng.uniform(0.2, FAR_SHARE, n) * np.maximum(room, 0.0)
        x = np.minimum(s, 1 - s) * 2  # 0 at home, 1 at the far point (mid-path)
        reach = x ** rng.uniform(0.6, 2.0)
        reach = reach**2 * (3 - 2 * reach)  # smoothstep: zero slope at home and at the far point
        wiggle = rng.uniform(0.0, 0.15, n)[None] * np.sin(np.pi * s[:, None] * rng.integers(2, 6, n)[None])
        q = robot.home_q + reach[:, None] * (target - robot.home_q) + wiggle * np.sin(np.pi * s)[:, None] ** 2
        return JointPath.from_samples(s, np.clip(q, lo, hi))
    if style == "dense":
        m = int(rng.integers(25, 82))
        s = np.linspace(0, 1, m)
        amps = np.exp(rng.uniform(np.log(0.02), np.log(1.0), n))
        wave = np.sin(np.pi * s[:, None] * rng.integers(2, 10, n)[None] + rng.uniform(0, np.pi, n)[None])
        q = robot.home_q + (np.sin(np.pi * s) ** 2)[:, None] * amps[None] * wave
        return JointPath.from_samples(s, np.clip(q, lo, hi))
    amp = DEFAULT_AMP[style] if amp is None else float(amp)
    if style == "waypoints":
        s = np.linspace(0, 1, 7)
        q = robot.home_q + rng.uniform(-amp, amp, (7, n)) * np.sin(np.pi * s)[:, None]
        return JointPath.from_samples(s, q)
    s = np.linspace(0, 1, 41)
    env = np.sin(np.pi * s) ** 2
    q = robot.home_q[None] + env[:, None] * (
        amp * rng.uniform(-1, 1, n)[None] * np.sin(np.pi * s[:, None] * rng.integers(1, 4, n)[None])
        + 0.3 * rng.uniform(-1, 1, n)[None])
    return JointPath.from_samples(s, q)
