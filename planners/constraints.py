"""Constraint objects of the convex TOPP: each limit emits its own rows for both methods.

A constraint on the motion along the path is written in the plan's variables: ``a`` (pseudo-
acceleration), ``b = s_dot^2`` and ``c = sqrt(b)`` at every grid point. The built-in ones are
the limits of thesis Ch. 2-3:

- :class:`TorqueLimit`: ``|a1 a + a2 b + a3 sqrt(b) + a4| <= tau_max``, eq. (2.10);
- :class:`JointSpeedLimit`: the rated link speeds, ``b <= (max_speed / |h'|)^2``;
- :class:`AccelLimit`: ``|h' a + h'' b| <= qdd_max`` times the profile of Fig. 3.1, eq. (3.5);
- :class:`JerkPenalty`: ``lam * sum(e)`` with ``e >= |jerk|`` per segment and joint, eq. (3.13);

and :class:`TcpSpeedLimit`, a Cartesian speed limit the thesis does not have, written the way a
user adds one: subclass :class:`Constraint` (or :class:`SpeedBound` for an upper bound of ``b``)
and pass it with ``planners.make(variant, constraints=(...))``.

Each object gives

- ``reach_rows``: rows ``|m a + c b + k sqrt(b) + g| <= limit`` at both ends of every segment for
  the exact reachability passes (:mod:`planners.reach`), or None where it has no such form (the
  plan then falls back to the SOCP);
- ``conic_rows`` / ``end_rows``: its rows of the SOCP in Clarabel's form (:mod:`planners.socp`), on
  the grid and in the end segments' constant-``s_ddot`` reading;
- ``servo_overrun``: where the plan sampled at the servo period breaks it (the repairs tighten
  the limit of its ``kind`` there).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import numpy as np
import scipy.sparse as sp

from planners import socp
from planners.options import MAX_TRAVEL_S, SERVO_TOL, TORQUE_TOL
from planners.samples import ServoSamples, torque_ratio
from planners.socp import END_TAU
from testbed.config import FRACTION, NON_NEGATIVE, POSITIVE, check_fields
from testbed.errors import ConfigError
from testbed.study_defaults import DEFAULT_LAM, DEFAULT_RAMP

if TYPE_CHECKING:
    from planners.grid import Grid
    from planners.options import TimeOptimalConfig
    from testbed.model.robot import Robot
    from testbed.path import JointPath

# rows of one kind for the reachability passes: ("point", (m, c, k, g, limit)), each (N, n), or
# ("segment", (m, c, k, g, limit0, limit1)) with limits (N-1, n) at the two ends of each segment
ReachRows = list[tuple[str, tuple[np.ndarray, ...]]]
# a servo-rate overrun: (kind, segment, joint, ratio), each (m,)
Overrun = tuple[str, np.ndarray, np.ndarray, np.ndarray]
SPEED_SAMPLES = 9  # samples per segment of the speed bounds' |h'| (and |J h'|)
# the largest b a speed bound returns, (1/s)^2: above it a bound cannot bind on a robot's plan (s_dot = 1000 /s runs
# the whole path within one 1 kHz servo tick), where the path stands still and where a limit is far above the plain
# plan's speeds. It was 1e12: --tcp-speed 1e5 m/s put b <= 1e9 rows into the SOCP, and Clarabel stopped at
# AlmostSolved after 6-12 s with a travel time of 2.8e298 s (issue 55; b <= 1e7 still solved, measured). The joint
# speed bounds of the shipped robots' paths stay below 17 (1/s)^2 at every N: the cap moves none of them.
B_CAP = 1e6


class Constraint(ABC):
    """One limit (or penalty) of the convex TOPP, in both the reachability and the conic form.

    Subclasses are frozen dataclasses of their parameters. ``kind`` names the limit a servo-rate
    repair tightens where :meth:`servo_overrun` finds it broken; its per-point fraction of the
    limit (``scale``, (N, n), 1 before any repair) is what :meth:`reach_rows`, :meth:`conic_rows`
    and :meth:`end_rows` receive (None for a constraint without a kind).
    """

    kind: ClassVar[str] = ""
    bounds_b: ClassVar[bool] = False  # an upper bound of b per point (SpeedBound): its on_grid data

    def on_grid(self, path: JointPath, robot: Robot, s: np.ndarray) -> Any:
        """Data of this constraint on the grid ``s`` (N,), computed once per plan (:meth:`planners.grid.Grid.of`)."""
        return None

    def n_extra(self, N: int, n: int) -> int:
        """Decision variables it adds after ``a, b, c, d`` (a multiple of ``N - 1``: per segment)."""
        return 0

    def cost(self, N: int, n: int) -> np.ndarray | None:
        """Objective weights of its extra variables, (n_extra,), or None."""
        return None

    def reach_rows(self, g: Grid, scale: np.ndarray | None) -> ReachRows | None:
        """Its rows for :mod:`planners.reach`; None: no reachability form (the SOCP plans)."""
        return None

    @abstractmethod
    def conic_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, col: int) -> list[socp.Rows]:
        """Its inequality rows on the grid.

        Each :class:`planners.socp.Rows` reads ``M x + gamma sqrt(b_k) <= r`` with ``x = [a, b, c, d,
        extras]`` of length ``nvar`` (``a`` in columns 0..N-1, ``b`` N..2N-1); ``col`` is the column of
        this constraint's first extra variable.
        """

    def end_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, side: int) -> list[socp.Rows]:
        """Its rows in the first (``side`` 0) or last (1) segment's constant-``s_ddot`` reading."""
        return []

    def servo_overrun(self, g: Grid, smp: ServoSamples) -> Overrun | None:
        """Samples of the plan at the servo period that break it: ``(kind, segment, joint, ratio)``."""
        return None


def _end_segment(g: Grid, side: int) -> tuple[int, int, float, float, np.ndarray]:
    """First (0) or last (1) segment: inner point, rest point, sign of ``s_ddot``, length, ``frac`` (T, 1).

    First segment: ``b = b_1 frac``, ``s_ddot = b_1 / (2 ds)``; last: ``b = b_{N-2} frac``,
    ``s_ddot = -b_{N-2} / (2 ds)``, with ``frac`` the fraction from the rest end (``END_TAU``).
    """
    N = len(g.s)
    k_in, k_rest, sgn = ((1, 0, 1.0), (N - 2, N - 1, -1.0))[side]
    return k_in, k_rest, sgn, abs(g.s[k_in] - g.s[k_rest]), np.asarray(END_TAU)[:, None]


@dataclass(frozen=True)
class TorqueLimit(Constraint):
    """Link-side torque limits along the path, eq. (2.10): ``|a1 a + a2 b + a3 sqrt(b) + a4| <= tau_max``.

    The coefficients ``a1..a4`` (eq. 2.9, :attr:`planners.grid.Grid.A`) carry the plan's friction model;
    ``viscous`` and ``coulomb`` are the same switches for the servo-rate check's inverse dynamics.
    Rows are scaled by ``tau_max`` (n,) Nm, which the grid carries as :attr:`planners.grid.Grid.tm`.
    """

    kind: ClassVar[str] = "torque"
    tau_max: Annotated[tuple[float, ...], POSITIVE] = ()
    viscous: bool = True
    coulomb: bool = True

    def __post_init__(self) -> None:
        check_fields(self)

    def reach_rows(self, g: Grid, scale: np.ndarray | None) -> ReachRows:
        A1, A2, A3, A4 = g.A
        return [("point", (A1, A2, A3, A4, g.tm * scale))]

    def conic_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, col: int) -> list[socp.Rows]:
        N, n = g.A[0].shape
        A1, A2, A3, A4 = g.A
        L = g.tm * scale  # (N, n) torque limit per point
        K = np.repeat(np.arange(N), n)
        return [socp.Rows(socp.point_rows(A1 / L, 0, nvar) + socp.point_rows(A2 / L, N, nvar),
                          (A3 / L).ravel(), K, (1 - A4 / L).ravel()),
                socp.Rows(-socp.point_rows(A1 / L, 0, nvar) - socp.point_rows(A2 / L, N, nvar),
                          (-A3 / L).ravel(), K, (1 + A4 / L).ravel())]

    def end_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, side: int) -> list[socp.Rows]:
        N = len(g.s)
        k_in, k_rest, sgn, ds, frac = _end_segment(g, side)
        A1, A2, A3, A4 = (v[side] for v in g.end[:4])
        L = g.tm * np.minimum(scale[k_in], scale[k_rest])
        coef_b = (sgn * A1 / (2 * ds) + A2 * frac) / L  # (T, n)
        gam = (A3 * np.sqrt(frac)) / L
        T = coef_b.size
        Mb = sp.csr_matrix((coef_b.ravel(), (np.arange(T), np.full(T, N + k_in))), shape=(T, nvar))
        kk = np.full(T, k_in)
        return [socp.Rows(Mb, gam.ravel(), kk, (1 - A4 / L).ravel()),
                socp.Rows(-Mb, -gam.ravel(), kk, (1 + A4 / L).ravel())]

    def on_grid(self, path: JointPath, robot: Robot, s: np.ndarray) -> dict[str, Any]:
        # the path, for the servo-rate check's interpolated dynamics (made on its first check), and what
        # each check of this plan did (planners.samples.torque_ratio)
        return {"path": path, "checks": []}

    def servo_overrun(self, g: Grid, smp: ServoSamples) -> Overrun | None:
        # the reference's own inverse dynamics (Plan.sample), with the plan's friction switches: exact
        # (RNEA) wherever the path coefficients' interpolation could not decide (planners.servo.torque_ratio)
        data = g.of(self)
        r, stats = torque_ratio(g, smp, self.viscous, self.coulomb, data)
        if data is not None:
            data["checks"].append(stats)
        k, i = np.nonzero(r > 1 + SERVO_TOL)
        return ("torque", smp.seg[k], i, r[k, i]) if k.size else None


class SpeedBound(Constraint):
    """An upper bound of ``b`` per grid point, valid on both adjacent segments (a speed limit).

    Subclasses return the bound, (N,) in (1/s)^2, from :meth:`on_grid`. The reachability passes
    take the smallest of every speed bound (:attr:`planners.grid.Grid.b_max`); their ``b`` is linear between the
    points, so the bound holds on the whole segment. The SOCP's ``b`` is quadratic on a segment,
    ``b(u) = (1 - u) b_0 + u b_1 + ds (a_0 - a_1) u (1 - u)``, and it bounds ``b`` at the points and

    - ``between = "midpoint"``: at the segment midpoint, ``b(1/2)`` (the thesis-era rows; between the
      midpoint and the ends ``b`` may exceed the bound by up to ``ds |a_0 - a_1| / 16``);
    - ``between = "bump"``: ``b_0 + ds (a_0 - a_1) / 4`` and ``b_1 + ds (a_0 - a_1) / 4`` (the largest
      the quadratic can reach above its ends), so the bound holds everywhere on the segment.
    """

    bounds_b: ClassVar[bool] = True
    between: ClassVar[str] = "bump"

    def reach_rows(self, g: Grid, scale: np.ndarray | None) -> ReachRows:
        return []  # enters the passes as Grid.b_max

    def conic_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, col: int) -> list[socp.Rows]:
        b_max = g.of(self)
        s = g.s
        N = len(s)
        ds = np.diff(s)
        j = np.arange(N - 1)
        pts = sp.csr_matrix((np.ones(N), (np.arange(N), N + np.arange(N))), shape=(N, nvar))
        seg_max = np.minimum(b_max[1:], b_max[:-1])
        weights = ((0.5, 0.5),) if self.between == "midpoint" else ((1.0, 0.0), (0.0, 1.0))
        out = [socp.Rows(pts, np.zeros(N), np.zeros(N, int), b_max)]
        for w0, w1 in weights:
            mid = sp.csr_matrix((np.concatenate([np.full(N - 1, w0), np.full(N - 1, w1), ds / 4, -ds / 4]),
                                 (np.tile(j, 4), np.concatenate([N + j, N + j + 1, j, j + 1]))), shape=(N - 1, nvar))
            out.append(socp.Rows(mid, np.zeros(N - 1), np.zeros(N - 1, int), seg_max))
        return out


def _speed_b_max(s: np.ndarray, seg: np.ndarray, v_max: np.ndarray) -> np.ndarray:
    """``min((v_max / around)^2)`` per point, with ``around`` the larger of the adjacent segments' ``seg``.

    ``seg``: (N-1, k) the largest speed per unit ``s_dot`` on each segment of ``k`` quantities with
    limits ``v_max`` (k,). Returns (N,), capped at :data:`B_CAP`.
    """
    around = np.vstack([seg[:1], np.maximum(seg[:-1], seg[1:]), seg[-1:]])  # (N, k) per point
    with np.errstate(divide="ignore"):
        bound = np.min((v_max / np.maximum(around, 1e-300)) ** 2, axis=1)
    return np.minimum(bound, B_CAP)


def _segment_samples(s: np.ndarray) -> np.ndarray:
    """:data:`SPEED_SAMPLES` points on each segment, both ends included, (N-1, SPEED_SAMPLES)."""
    frac = np.linspace(0.0, 1.0, SPEED_SAMPLES)
    return s[:-1, None] + np.diff(s)[:, None] * frac[None, :]


def speed_bound(path: JointPath, robot: Robot, s: np.ndarray, v_max: np.ndarray | None = None) -> np.ndarray:
    """Upper bound of ``b`` at each grid point from joint speed limits, shape (N,), (1/s)^2.

    ``v_max``: link speed limit per joint, (n,) rad/s (default the rated ``robot.drive.max_speed``;
    ``inf`` leaves a joint free). ``|h'|`` is taken as its maximum over the two segments adjacent to
    the point (sampled at 9 points each, plus half their spacing times the segment's largest
    ``|h''|``), so that ``|dq| = |h'| sqrt(b) <= v_max`` holds everywhere between the points.
    """
    vmax = np.asarray(robot.drive.max_speed if v_max is None else v_max, float)
    fine = _segment_samples(s)
    shape = (len(s) - 1, SPEED_SAMPLES, -1)
    # between samples |h'| exceeds their maximum by at most half the spacing times max |h''| (h'' of the
    # cubic spline is piecewise linear: its samples bound it), so the bound holds everywhere on the segment
    slope = np.abs(path.ddh(fine.ravel())).reshape(shape).max(axis=1)
    seg = np.abs(path.dh(fine.ravel())).reshape(shape).max(axis=1) + (np.diff(s) / 16)[:, None] * slope
    return _speed_b_max(s, seg, vmax)


@dataclass(frozen=True)
class JointSpeedLimit(SpeedBound):
    """Link speed limits ``v_max`` (n,) rad/s, the robot's rated speeds ``robot.drive.max_speed`` in the
    built-in variants: ``|h'| sqrt(b) <= v_max`` (:func:`speed_bound`).

    Its SOCP rows bound ``b`` at the segment midpoints (``between = "midpoint"``): the plans every
    published number rests on were made so; the default (jerk) plan keeps the rated speeds at 1 kHz
    to ``1 + 1e-6`` (tests/test_testbed/test_silent.py).
    """

    between: ClassVar[str] = "midpoint"
    v_max: Annotated[tuple[float, ...], POSITIVE] = ()

    def __post_init__(self) -> None:
        check_fields(self)

    def on_grid(self, path: JointPath, robot: Robot, s: np.ndarray) -> np.ndarray:
        return speed_bound(path, robot, s, np.asarray(self.v_max, float))


@dataclass(frozen=True)
class TcpSpeedLimit(SpeedBound):
    """A Cartesian speed limit of a frame (default the TCP): ``|J_p(h) h'| sqrt(b) <= v_max``.

    ``J_p`` is the frame's translational Jacobian (world axes, pinocchio). The largest
    ``|J_p h'|`` of each segment is taken over :data:`SPEED_SAMPLES` samples of it, and each point
    takes the larger of its two segments, so the bound holds at the samples on both sides of a
    point; between samples the speed may exceed ``v_max`` by the change of ``|J_p h'|`` over one
    sample spacing (measured 1.4e-7 relative at N = 1200 on the default path; tests/test_planners/test_constraints.py
    holds it within 1e-6 on the default path and two random ones, both methods).

    Attributes
    ----------
    v_max : float
        Largest speed of the frame's origin, m/s.
    frame : str
        A frame of the rigid model (``tcp``, ``flange``, ``imu``).
    """

    v_max: Annotated[float, POSITIVE] = 1.0
    frame: str = "tcp"

    def __post_init__(self) -> None:
        check_fields(self)

    def on_grid(self, path: JointPath, robot: Robot, s: np.ndarray) -> np.ndarray:
        if not robot.rigid.model.existFrame(self.frame):
            raise ConfigError(f"TcpSpeedLimit: the model has no frame {self.frame!r}")
        fine = _segment_samples(s).ravel()
        v = robot.rigid.frame_speed(path.h(fine), path.dh(fine), self.frame)  # |J_p h'|: per unit s_dot
        seg = v.reshape(len(s) - 1, SPEED_SAMPLES).max(axis=1, keepdims=True)
        length = float(np.sum(v.reshape(len(s) - 1, SPEED_SAMPLES).mean(axis=1) * np.diff(s)))  # m, of the frame
        if length / self.v_max > MAX_TRAVEL_S:  # an answer before the solves: no plan can be shorter
            raise ConfigError(f"the TCP limit {self.v_max:g} m/s makes the plan at least {length / self.v_max:.0f} s "
                              f"long (the {self.frame} moves {length:.3f} m along the path): over the travel-time "
                              f"budget of {MAX_TRAVEL_S:g} s (planners.options.MAX_TRAVEL_S); raise the limit")
        return _speed_b_max(s, seg, np.array([float(self.v_max)]))


def accel_profile(s: np.ndarray, cfg: Any) -> np.ndarray:
    """Acceleration-bound profile in [0, 1] over ``s`` (Fig. 3.1), shape (N,).

    ``cfg``: anything with ``s_lo``, ``s_hi`` and ``ramp`` (an :class:`AccelLimit` or an ``AccelConfig``).
    """
    up = np.clip(s / cfg.s_lo, 0.0, 1.0)
    down = np.clip((1.0 - s) / (1.0 - cfg.s_hi), 0.0, 1.0)
    r = np.minimum(up, down)
    return np.cbrt(r) if cfg.ramp == "cbrt" else r


def normalized_accel(g: Grid, qdd_max: tuple[float, ...], nvar: int) -> sp.csr_matrix:
    """Rows of ``ddq / qdd_max = (h' a + h'' b) / qdd_max`` per point and joint, (N n, nvar)."""
    N = len(g.s)
    qm = np.asarray(qdd_max, float)
    return socp.point_rows(g.dh / qm, 0, nvar) + socp.point_rows(g.ddh / qm, N, nvar)


@dataclass(frozen=True)
class AccelLimit(Constraint):
    """Joint accelerations bounded by ``qdd_max`` times the profile of Fig. 3.1, eq. (3.5).

    ``ddq = h' a + h'' b``: ``|h' a + h'' b| <= profile(s) qdd_max``. Attributes as in
    :class:`~planners.options.AccelConfig` (``qdd_max`` in rad/s^2, ``s_lo``, ``s_hi``, ``ramp``).

    With ``ramp="linear"`` (the profile as drawn) the bound holds at the grid points, as eq. (3.4) states it,
    and not between them at the servo rate: the linear ramp is zero at the rest point, so read at the servo
    samples it admits no start in finite time (near rest ``s_ddot <= k s`` gives ``s ~ exp(k t)``), and the
    plan's t_f would be the servo period's, not the thesis's (measured on the default path: +3 % at 1 kHz).
    An acceleration ramp is a shaping choice, not a physical limit; the torque and speed limits keep the
    servo-rate check.
    """

    kind: ClassVar[str] = "accel"
    qdd_max: Annotated[tuple[float, ...], POSITIVE] = ()
    s_lo: Annotated[float, FRACTION] = 0.02
    s_hi: Annotated[float, FRACTION] = 0.98
    ramp: str = DEFAULT_RAMP

    def __post_init__(self) -> None:
        check_fields(self)

    def on_grid(self, path: JointPath, robot: Robot, s: np.ndarray) -> np.ndarray:
        return accel_profile(s, self)

    def reach_rows(self, g: Grid, scale: np.ndarray | None) -> ReachRows:
        # the profile at the segment's midpoint, at both ends (a is constant on the segment): within the
        # servo-rate guarantee (the segment's larger profile value), and a midpoint rule in s, so t_f
        # converges with N (the profile's cube-root ramp makes the values at the ends converge slowly)
        qm = np.asarray(self.qdd_max, float)
        s_mid = 0.5 * (g.s[:-1] + g.s[1:])
        lim = accel_profile(s_mid, self)[:, None] * qm
        z = np.zeros_like(g.dh)
        return [("segment", (g.dh, g.ddh, z, z, lim * scale[:-1], lim * scale[1:]))]

    def conic_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, col: int) -> list[socp.Rows]:
        N, n = g.dh.shape
        K = np.repeat(np.arange(N), n)
        Q = normalized_accel(g, self.qdd_max, nvar)
        bound = (g.of(self)[:, None] * scale).ravel()
        z = np.zeros(N * n)
        return [socp.Rows(Q, z, K, bound), socp.Rows(-Q, z, K, bound)]

    def end_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, side: int) -> list[socp.Rows]:
        if self.ramp == "linear":  # a grid constraint (class doc)
            return []
        N = len(g.s)
        k_in, k_rest, sgn, ds, frac = _end_segment(g, side)
        dh, ddh = g.end[4][side], g.end[5][side]
        prof = g.of(self)
        qm = np.asarray(self.qdd_max, float)
        bound = max(prof[k_in], prof[k_rest]) * np.minimum(scale[k_in], scale[k_rest])
        cq = (sgn * dh / (2 * ds) + ddh * frac) / qm
        T = cq.size
        Mq = sp.csr_matrix((cq.ravel(), (np.arange(T), np.full(T, N + k_in))), shape=(T, nvar))
        rb = np.broadcast_to(bound, cq.shape).ravel()
        z = np.zeros(T)
        kk = np.full(T, k_in)
        return [socp.Rows(Mq, z, kk, rb), socp.Rows(-Mq, z, kk, rb)]

    def servo_overrun(self, g: Grid, smp: ServoSamples) -> Overrun | None:
        if self.ramp == "linear":  # a grid constraint (class doc)
            return None
        m, seg = smp.m, smp.seg[:smp.m]
        prof = g.of(self)
        qm = np.asarray(self.qdd_max, float)
        bound = np.maximum(prof[seg], prof[seg + 1])[:, None] * qm
        acc = np.abs(smp.ddq[:m])
        ra = acc / np.maximum(bound, 1e-300)
        ra = np.where(acc <= TORQUE_TOL * qm, 0.0, ra)  # zero bound, zero acceleration
        k, i = np.nonzero(ra > 1 + SERVO_TOL)
        return ("accel", seg[k], i, ra[k, i]) if k.size else None


@dataclass(frozen=True)
class JerkPenalty(Constraint):
    """The total-jerk penalty of eq. (3.13): ``lam * sum(e)``, ``e >= |ddq_{k+1} - ddq_k| / qdd_max``.

    One ``e`` per segment and joint; the accelerations are normalized by ``qdd_max`` as in
    :class:`AccelLimit`. An SOCP term only (no reachability form).
    """

    lam: Annotated[float, NON_NEGATIVE] = DEFAULT_LAM
    qdd_max: Annotated[tuple[float, ...], POSITIVE] = ()

    def __post_init__(self) -> None:
        check_fields(self)

    def n_extra(self, N: int, n: int) -> int:
        return (N - 1) * n

    def cost(self, N: int, n: int) -> np.ndarray:
        return np.full((N - 1) * n, self.lam)

    def conic_rows(self, g: Grid, scale: np.ndarray | None, nvar: int, col: int) -> list[socp.Rows]:
        N, n = g.dh.shape
        m = (N - 1) * n
        Q = normalized_accel(g, self.qdd_max, nvar)
        blocks = [sp.csr_matrix((m, col)), sp.identity(m, format="csr")]
        if nvar > col + m:
            blocks.append(sp.csr_matrix((m, nvar - col - m)))
        E = sp.hstack(blocks).tocsr()
        J = (Q[n:] - Q[:-n]).tocsr()
        zj, kj = np.zeros(m), np.zeros(m, int)
        return [socp.Rows(J - E, zj, kj, zj), socp.Rows(-J - E, zj, kj, zj)]


def check_constraints(extra: tuple[Constraint, ...]) -> None:
    """Refuse anything in ``extra`` (a user's constraints) that is not a :class:`Constraint`."""
    for c in extra:
        if not isinstance(c, Constraint):
            raise ConfigError(f"a planner constraint must be a planners.constraints.Constraint, got {c!r}")


def constraints_of(cfg: TimeOptimalConfig, robot: Robot, extra: tuple[Constraint, ...] = ()) -> tuple[Constraint, ...]:
    """The constraints a config asks for, each built once with its numbers (the config's, else the robot's:
    ``tau_max``, the rated speeds, ``qdd_max``), in assembly order, then ``extra`` (a user's).

    The order (torque, speed, acceleration, jerk) is the order of the rows in the SOCP; it fixes
    Clarabel's answer to the last bit.
    """
    from planners.options import AccelConfig, JerkConfig

    check_constraints(extra)
    tau = tuple(float(v) for v in (robot.tau_max if cfg.tau_max is None else cfg.tau_max))
    out: list[Constraint] = [TorqueLimit(tau, cfg.viscous, cfg.coulomb)]
    if cfg.speed_limits:
        out.append(JointSpeedLimit(tuple(float(v) for v in robot.drive.max_speed)))
    qdd = tuple(float(v) for v in (robot.defaults.qdd_max if getattr(cfg, "qdd_max", None) is None else cfg.qdd_max))
    if isinstance(cfg, AccelConfig):
        out.append(AccelLimit(qdd, cfg.s_lo, cfg.s_hi, cfg.ramp))
    if isinstance(cfg, JerkConfig) and cfg.lam > 0:
        out.append(JerkPenalty(cfg.lam, qdd))
    return (*out, *extra)
