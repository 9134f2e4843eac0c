"""The ladder search (planners/ladder.py) on rows built here: where rest cannot be held at some points, the
motion it returns keeps every row (checked straight from the rows, not by its code), and where no motion exists
at all it finds none."""

from __future__ import annotations

import numpy as np

from planners import reach
from planners.ladder import LEVELS, ladder, ladder_motion

N = 41


def rows(g_mid: float, relief: float, m: float = 0.05, k: float = 0.1) -> reach.SegmentRows:
    """One row per segment end, ``m a - relief b + k sqrt(b) + g`` within [-1, 1], ``g`` = ``g_mid`` on
    s in [0.4, 0.6] (above 1: no rest there) and 0.3 elsewhere; ``relief``: the part of the load a speed takes
    (a centrifugal term's kind)."""
    s = np.linspace(0.0, 1.0, N)

    def end(pts: np.ndarray) -> list[np.ndarray]:
        g = np.where((pts >= 0.4) & (pts <= 0.6), g_mid, 0.3)[:, None]
        one = np.ones_like(g)
        return [m * one, -relief * one, k * one, g]

    return reach.SegmentRows(*end(s[:-1]), *end(s[1:]), h=0.5 / np.diff(s), bmax=np.full(N, np.inf))


def row_values(r: reach.SegmentRows, b: np.ndarray) -> np.ndarray:
    """Every row of every segment at the motion ``b`` (N,): (N-1, 2 R)."""
    a = np.diff(b) * r.h
    v0 = r.m0 * a[:, None] + r.c0 * b[:-1, None] + r.k0 * np.sqrt(b[:-1, None]) + r.g0
    v1 = r.m1 * a[:, None] + r.c1 * b[1:, None] + r.k1 * np.sqrt(b[1:, None]) + r.g1
    return np.hstack([v0, v1])


def test_a_motion_where_rest_cannot_be_held_keeps_every_row():
    r = rows(g_mid=1.2, relief=1.0)
    assert np.abs(r.g0).max() > 1.0  # the case: rest breaks the rows on s in [0.4, 0.6]
    b = ladder_motion(r)
    assert b is not None
    assert b[0] == 0.0 and b[-1] == 0.0 and np.all(b[1:-1] > 0.0)
    assert np.all(np.isin(b, ladder(r)))  # on the rungs
    assert np.all(np.abs(row_values(r, b)) <= 1.0 + 1e-12)
    s = np.linspace(0.0, 1.0, N)
    mid = (s >= 0.4) & (s <= 0.6)
    assert np.all(b[mid] >= 0.1)  # the load there needs speed: -b + 0.1 sqrt(b) + 1.2 <= 1 + |m a|


def test_no_motion_where_nothing_relieves_the_load():
    """Without the relief and the ``a`` term, a point whose load is above its limit admits no ``b`` at all."""
    assert ladder_motion(rows(g_mid=1.2, relief=0.0, m=0.0, k=0.0)) is None


def test_rows_that_admit_rest_give_a_motion_the_passes_also_find():
    """Where rest is feasible everywhere, the ladder's motion keeps the rows and is no faster than the passes'
    time-optimal one (its ``b`` under their maximum velocity curve, point by point)."""
    r = rows(g_mid=0.3, relief=1.0)
    b = ladder_motion(r)
    assert b is not None and np.all(np.abs(row_values(r, b)) <= 1.0 + 1e-12)
    opt = reach.Solver(r).b
    assert np.all(b <= opt * (1 + 1e-9) + 1e-12)
    assert len(ladder(r)) == LEVELS
