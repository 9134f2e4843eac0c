"""Planner configs of the convex TOPP (thesis Ch. 2-3): one frozen dataclass per variant, their checks,
and the cost estimates that guard a request before any work (grid size, memory, planning time)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Annotated

import numpy as np

from testbed.config import FRACTION, NON_NEGATIVE, POSITIVE, check_fields
from testbed.errors import ConfigError
from testbed.reference import TS_DEFAULT
from testbed.study_defaults import DEFAULT_LAM, DEFAULT_N, DEFAULT_RAMP, MIN_N, RAMPS, check_grid_points

# acceptance of a plan (planners.convex) and of its samples at the servo rate (planners.servo)
GAP_TOL = 1e-6  # max sqrt(b) - c: restores a point, and accepts a plan (one criterion); and the cone's c^2 - b
EQ_TOL = 1e-8  # max residual of eq. (2.21), relative to max(1, max b)
TORQUE_TOL = 1e-6  # relative torque overrun accepted (solver feasibility tolerance)
SERVO_TOL = 5e-7  # overrun that triggers a repair: a margin under the guaranteed 1 + TORQUE_TOL
# planning time per grid point at N = 1200, s, measured on 2 cores (benchmarks.planner; the slowest method
# of a variant), and the growth exponent of the time per point beyond that
SECONDS_PER_POINT = {"reach": 2.0e-4, "socp": 5.0e-4}
# growth above N = 1200: `testbed plan` (the jerk SOCP, default path, 2 cores) took 1.2 / 1.5 / 2.9 / 10.6 / 16.1 s
# at N = 1200 / 2400 / 4800 / 6000 / 8000 (servo-rate repairs from 6000 on), measured 2026-12-24; 0.8 keeps the
# estimate above each of them from 6000 on (0.35 gave 10.5 s at N = 10000, where 38-64 s were measured)
TIME_GROWTH = 0.8
MAX_TRAVEL_S = 600.0  # s: the longest travel time a constraint may force (a 1 kHz run of it: 600 000 ticks)
# lambda's range where Clarabel solves eq. (3.13) to its tolerances on the default path: at lambda 1e6 the jerk
# term swamps t_f by 7 decades and the solver stops at AlmostSolved (issue 41); Table 3.1 goes to 1.
LAM_MAX = 10.0


@dataclass(frozen=True)
class TimeOptimalConfig:
    """Config of the pure time-optimal variant, eq. (2.23).

    Attributes
    ----------
    N : int
        Grid size, the thesis's N (>= :data:`MIN_N`).
    viscous, coulomb : bool
        Model viscous / Coulomb friction in the plan.
    tau_max : tuple of float or None
        Link-side torque limits, Nm (default: the robot's).
    alpha : float
        Position of ``0+`` / ``1-`` inside the end segments, eq. (2.22). The thesis
        leaves it open ("small"); 0.5 places them mid-segment.
    speed_limits : bool
        Enforce the rated link speeds ``robot.drive.max_speed`` (default on: a real M-16iB cannot
        run faster): ``b <= (max_speed / |h'|)^2``, with ``|h'|`` the largest over the point's two
        adjacent segments (so the bound holds between grid points too).
    grid_check : bool
        On a grid coarser than :data:`planners.convex.GRID_CHECK_N`, plan again on half the points and report
        the difference of the travel times as the grid's error estimate (``Plan.grid_error``), with a
        :class:`testbed.errors.TestbedWarning` above :data:`planners.convex.GRID_WARN`.
    time_budget : float
        Refuse (before any work) a grid whose estimated planning time exceeds this, s.
    servo_period : float or None
        Servo period (s) at which the sampled reference must keep the limits
        (:meth:`planners.convex.ConvexTopp.plan`); None plans on the grid alone (the thesis's problem, as
        toppra does), whose reference may exceed the limits between grid points.
    method : {"reach", "socp"}
        ``reach``: exact reachability (:mod:`planners.reach`; constant pseudo-acceleration per
        segment, limits at both ends of every segment, viscous friction exact), falling back
        to the SOCP where a step finds no feasible set; ``socp``: the convex problem (2.23) /
        (3.5) with Clarabel. The jerk variant needs ``socp``.
    """

    N: int = DEFAULT_N
    viscous: bool = True
    coulomb: bool = True
    tau_max: Annotated[tuple[float, ...], POSITIVE] | None = None
    alpha: Annotated[float, FRACTION] = 0.5
    speed_limits: bool = True
    servo_period: Annotated[float, POSITIVE] | None = TS_DEFAULT
    method: str = "reach"
    grid_check: bool = True
    time_budget: Annotated[float, POSITIVE] = 120.0

    def __post_init__(self) -> None:
        # the types and declared bounds of every field (testbed.config); what depends on several fields or on
        # the machine (grid size, memory, time budget): validate_config, at make()
        check_fields(self)


@dataclass(frozen=True)
class AccelConfig(TimeOptimalConfig):
    """Adds the acceleration-limit profile of Fig. 3.1, eq. (3.5).

    Attributes
    ----------
    qdd_max : tuple of float or None
        Mid-path acceleration limit per joint, rad/s^2; None: the robot's (``robot.defaults.qdd_max``; the
        M-16iB's: thesis Sec. 3.1.2).
    s_lo, s_hi : float
        Ends of the ramps.
    ramp : {"cbrt", "linear"}
        ``cbrt``: the bound grows like ``(s / s_lo)^(1/3)`` from exactly zero at
        ``s = 0`` (and mirrored at ``s = 1``): zero acceleration at the ends, a
        finite-time start (``s ~ t^3``) and a t_f that converges with N.
        ``linear``: the literal ramp of Fig. 3.1, held at the grid points as eq. (3.4) holds it (the M-16iB's
        study: its ``robot.json`` ``ramp``); near rest it forces ``s_dot ~ s``, so t_f grows with N (measured:
        docs/planner.md).
    """

    qdd_max: Annotated[tuple[float, ...], POSITIVE] | None = None
    s_lo: Annotated[float, FRACTION] = 0.02
    s_hi: Annotated[float, FRACTION] = 0.98
    ramp: str = DEFAULT_RAMP


@dataclass(frozen=True)
class JerkConfig(AccelConfig):
    """Adds the total-jerk penalty with weight ``lam``, eq. (3.13) (an SOCP: ``method`` is ``socp``)."""

    lam: Annotated[float, NON_NEGATIVE] = DEFAULT_LAM
    method: str = "socp"


METHODS = ("reach", "socp")
CONFIGS: dict[str, type[TimeOptimalConfig]] = {
    "time-optimal": TimeOptimalConfig,
    "accel": AccelConfig,
    "jerk": JerkConfig,
}

def time_estimate(cfg: TimeOptimalConfig) -> float:
    """Rough planning time of ``cfg`` on this class of machine, s (:data:`SECONDS_PER_POINT`)."""
    N = float(cfg.N)
    per = SECONDS_PER_POINT.get(cfg.method, max(SECONDS_PER_POINT.values()))
    return per * N * max(1.0, N / 1200.0) ** TIME_GROWTH


def _per_joint(name: str, v: tuple[float, ...], n_joints: int | None) -> None:
    if n_joints is not None and len(v) != n_joints:
        raise ConfigError(f"{name} must be {n_joints} values (one per joint), got {len(v)}: {v!r}")


def validate_config(cfg: TimeOptimalConfig, n_joints: int | None = None) -> None:
    """Check a planner config; ``n_joints`` also checks the per-joint lengths (at plan time)."""
    check_grid_points(int(cfg.N) if isinstance(cfg.N, np.integer) else cfg.N)
    b = cfg.time_budget
    est = time_estimate(cfg)
    if est > b:
        N_ok = int(cfg.N)
        while N_ok > MIN_N and time_estimate(replace(cfg, N=N_ok)) > b:
            N_ok = int(N_ok * 0.9)
        raise ConfigError(f"grid points N = {cfg.N} would take about {est:.0f} s to plan, over the time budget of "
                          f"{b:g} s; use N <= {N_ok} or raise time_budget")
    if cfg.method not in METHODS:
        raise ConfigError(f"method must be one of {', '.join(METHODS)}, got {cfg.method!r}")
    if isinstance(cfg, JerkConfig) and cfg.method != "socp":
        raise ConfigError(f"the jerk variant is an SOCP: method must be 'socp', got {cfg.method!r}")
    if cfg.tau_max is not None:
        _per_joint("tau_max", cfg.tau_max, n_joints)
    if isinstance(cfg, AccelConfig):
        if cfg.qdd_max is not None:
            _per_joint("qdd_max", cfg.qdd_max, n_joints)
        if not cfg.s_lo < cfg.s_hi:
            raise ConfigError(f"need 0 < s_lo < s_hi < 1, got s_lo={cfg.s_lo!r}, s_hi={cfg.s_hi!r}")
        if cfg.ramp not in RAMPS:
            raise ConfigError(f"ramp must be one of {', '.join(map(repr, RAMPS))}, got {cfg.ramp!r}")
    if isinstance(cfg, JerkConfig):
        if cfg.lam > LAM_MAX:
            raise ConfigError(f"lambda {cfg.lam:g} is outside the range where the solver is accurate, [0, {LAM_MAX:g}] "
                              "(planners.options.LAM_MAX; Table 3.1's largest is 1)")


def make_config(variant: str, **kwargs: object) -> TimeOptimalConfig:
    """Build the config of ``variant`` from keyword fields, with clear errors."""
    if variant not in CONFIGS:
        raise ConfigError(f"unknown planner variant {variant!r}; choose from {', '.join(CONFIGS)}")
    cls = CONFIGS[variant]
    fields = set(cls.__dataclass_fields__)
    bad = sorted(set(kwargs) - fields)
    if bad:
        raise ConfigError(f"planner variant {variant!r} has no option(s) {', '.join(bad)}")
    if "tau_max" in kwargs and kwargs["tau_max"] is not None:
        kwargs["tau_max"] = tuple(float(v) for v in kwargs["tau_max"])  # type: ignore[union-attr]
    return replace(cls(), **kwargs)
