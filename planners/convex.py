"""Convex near time-optimal path parameterization (thesis Ch. 2-3), solved with Clarabel.

Variants (``variant``):

- ``time-optimal``: SOCP (2.23).
- ``accel``: (3.5), joint accelerations bounded by the profile of Fig. 3.1.
- ``jerk``: (3.13), (3.5) plus the total-jerk penalty ``lam * sum(e)``.

Decision variables on the grid ``s_1 = 0 < ... < s_N = 1``: ``a`` (pseudo-acceleration),
``b`` (squared pseudo-speed), ``c`` (pseudo-speed), ``d >= 1/c`` and, for jerk, ``e``.
The torque ``tau = a1 a + a2 b + a3 c + a4`` (eq. 2.10) is an affine expression.
Each limit is a constraint object (:mod:`planners.constraints`) that emits its rows for both
methods; a user's constraint joins them with ``planners.make(variant, constraints=(...))``.
The layers below this driver: :mod:`planners.options` (options and their checks),
:mod:`planners.grid` (grid and path coefficients), :mod:`planners.reach` (reachability passes),
:mod:`planners.socp` (Clarabel's conic form; tests cross-check it against cvxpy),
:mod:`planners.servo` (the servo-rate check and repair), :mod:`planners.measures` (measures).

The jerk variant (the one only the SOCP plans) is solved with the rows a coarse plan predicts
can bind, adding any the answer breaks (the same optimum as with all rows), and re-solved after
a restoration or servo-rate repair only near the points it changed (:func:`planners.socp.solve_lazy`).
"""


from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from planners import fallback, ladder, reach, socp
from planners.constraints import Constraint, Overrun, accel_profile, constraints_of, speed_bound
from planners.fallback import (
    MAX_BACKOFFS,
    MAX_REPAIRS,
    RepairEmptied,
    RestorationEmptied,
    away_from,
    binding,
    diagnose_infeasible,
    servo_check,
    unchecked_note,
)
from planners.grid import Grid, check_path, graded_grid, make_grid, path_coefficients, window_of
from planners.measures import exactness, feasibility_residual, full_model_torque, speed_ratio
from planners.options import (
    CONFIGS,
    GAP_TOL,
    METHODS,
    MIN_N,
    TORQUE_TOL,
    AccelConfig,
    JerkConfig,
    TimeOptimalConfig,
    make_config,
    validate_config,
)
from planners.protocol import Planner
from planners.samples import check_summary
from planners.servo import tighten
from testbed.errors import ConfigError, PlanningError, TestbedWarning
from testbed.reference import Plan, grid_times

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path import JointPath

MAX_SOLVES = 12  # restorations plus servo-rate repairs
SCREEN_N = 150  # grid of the coarse SOCP plan that predicts which rows can bind (for plans of N >= 4 SCREEN_N)
SCREEN_MARGIN = 0.3  # rows whose slack in the coarse plan is within this (relative to max(1, |r|)) are solved with
WINDOW_S = 0.05  # half-width in s of a local re-solve around the points a repair changed (0.02 and 3 widenings:
# 24 % more time over 150 held-out plans, seeds 500-529 of another generator)
LOCAL_MARGIN = 1e-4  # fraction of the limits a local re-solve keeps free in its window
GRID_CHECK_N = 1200  # grids coarser than this estimate their error by a plan on half the points
GRID_WARN = 0.01  # relative grid-error estimate above which a plan warns
# re-exported: the names users and tests reach through planners.convex
__all__ = ["CONFIGS", "METHODS", "MIN_N", "AccelConfig", "ConvexTopp", "JerkConfig", "TimeOptimalConfig",
           "accel_profile", "check_path", "feasibility_residual", "full_model_torque", "graded_grid", "make_config",
           "path_coefficients", "speed_bound", "speed_ratio", "validate_config"]


@dataclass(frozen=True)
class ConvexTopp(Planner):
    """Planner strategy: ``ConvexTopp(variant, config, constraints).plan(path, robot) -> Plan``.

    Attributes
    ----------
    variant : str
        ``time-optimal``, ``accel`` or ``jerk``.
    config : TimeOptimalConfig
        The variant's options (:mod:`planners.options`); they name the built-in constraints.
    constraints : tuple of Constraint
        A user's constraints, added to the variant's own (:func:`planners.constraints.constraints_of`).
        A constraint without a reachability form makes ``method="reach"`` plan with the SOCP.
    """

    Config: ClassVar[type] = TimeOptimalConfig
    variant: str
    config: TimeOptimalConfig = field(default_factory=TimeOptimalConfig)
    constraints: tuple[Constraint, ...] = ()

    def constraints_for(self, robot: Robot) -> tuple[Constraint, ...]:
        """The variant's constraints built for ``robot`` (each carrying its numbers), then the user's, in assembly
        order."""
        return constraints_of(self.config, robot, self.constraints)

    def for_robot(self, robot: Robot) -> ConvexTopp:
        """This planner with the robot's defaults where its config has none (``qdd_max``: the robot's
        acceleration limits); :meth:`plan` calls it first."""
        if isinstance(self.config, AccelConfig) and self.config.qdd_max is None:
            qdd = tuple(float(v) for v in robot.defaults.qdd_max)
            return replace(self, config=replace(self.config, qdd_max=qdd))
        return self

    def plan(self, path: JointPath, robot: Robot) -> Plan:
        """Solve the SOCP on a uniform grid of ``config.N`` points, exactly feasible.

        One criterion decides both restoration and acceptance: a plan is accepted when
        ``sqrt(b_k) - c_k <= GAP_TOL`` at every point (the relaxation is tight), eq. (2.21)
        holds to ``EQ_TOL`` and the torque with ``s_dot = sqrt(b)`` is within
        ``1 + TORQUE_TOL`` of the limits; points that fail the first test get the tangent
        bound (restoration) and the problem is solved again. With ``servo_period`` set,
        the plan is then sampled at that period as :meth:`Plan.sample` does (the torque at
        the ticks and mid-ticks, the acceleration at the ticks): where a sample breaks a
        limit, the limits of the two grid points around it are tightened by the overrun
        and the problem is solved again (repair), until none does.

        For the jerk variant on ``N >= 4 SCREEN_N`` points, a coarse plan picks the rows that
        can bind and the others are added only where the answer breaks them (the optimum of
        all rows); re-solves after a restoration or repair free only the points within
        ``WINDOW_S`` of those it changed, ``LOCAL_MARGIN`` under the limits there (measured:
        objective within 3e-5 of re-solving the whole grid on the default path and two random
        ones, 2e-4 on 30 held-out paths with half the torque), and the whole grid where a
        window admits no motion or raises the objective by more than ``LOCAL_RISE``.

        Raises
        ------
        PathError
            The path does not move, or leaves the joint ranges.
        PlanningError
            Infeasible limits (naming joint and s), a solver failure, or a plan that is
            not exactly feasible after ``MAX_SOLVES`` solves (naming the measure).
        """
        self = self.for_robot(robot)  # noqa: PLW0642 (rebound, not recursed: warnings keep the caller's frame)
        validate_config(self.config, len(robot.G))
        plan = self._check_grid(path, robot, self._plan_unchecked(path, robot))
        if self.constraints:  # the config does not hold them: the status says what the plan kept (and Plan.save)
            plan = replace(plan, status=f"{plan.status}; constraints {', '.join(map(repr, self.constraints))}")
        return plan

    def _plan_unchecked(self, path: JointPath, robot: Robot) -> Plan:
        """:meth:`plan` without the config checks and the grid-error estimate."""
        cfg = self.config
        N = int(cfg.N)
        check_path(path, robot, np.linspace(0.0, 1.0, N))
        fallback = ""
        if cfg.method == "reach":
            try:
                # the acceleration ramp's cube root near rest: graded ends (see graded_grid)
                return self._plan_reach(path, robot, self._grid(path, robot, N, graded=isinstance(cfg, AccelConfig)))
            except reach.ReachFailure as exc:  # sets that are not intervals: the SOCP decides
                fallback = f" (SOCP after {exc})"
        plan = self._plan_socp(path, robot, self._grid(path, robot, N))
        return replace(plan, status=plan.status + fallback) if fallback else plan

    def _check_grid(self, path: JointPath, robot: Robot, plan: Plan) -> Plan:
        """On a coarse grid, the travel time's error estimate from a plan on half the points.

        The plans converge about like ``1/N`` (README, planner notes), so ``|t_f(N/2) - t_f(N)|``
        estimates the error of ``t_f(N)``; above :data:`GRID_WARN` it is said in a warning.
        """
        cfg = self.config
        if not cfg.grid_check or cfg.N >= GRID_CHECK_N:
            return plan
        half = max(int(cfg.N) // 2, 10)
        try:
            coarse = ConvexTopp(self.variant, replace(cfg, N=half, grid_check=False), self.constraints)
            t_half = coarse._plan_unchecked(path, robot).t_f
            err = abs(t_half - plan.t_f) / plan.t_f
        except (PlanningError, ConfigError):
            err = float("nan")
        if not err <= GRID_WARN:
            what = f"about {100 * err:.1f} %" if np.isfinite(err) else "unknown (the half grid has no plan)"
            warnings.warn(f"grid N = {cfg.N} is coarse: the travel time's grid error is {what} (t_f on "
                          f"{half} points against {cfg.N}); use N >= {GRID_CHECK_N} for results", TestbedWarning,
                          stacklevel=3)
        return replace(plan, grid_error=float(err))

    def _plan_reach(self, path: JointPath, robot: Robot, g: Grid) -> Plan:
        """Reachability passes, repeated with tightened limits until the sampled reference keeps them."""
        cfg = self.config
        N, n_j = g.A[0].shape
        scales = self._scales(g)
        solve_s = 0.0
        repairs = 0
        solver = None
        points = np.zeros(0, int)
        for _ in range(MAX_SOLVES):
            t0 = time.perf_counter()
            rows = self._reach_rows(g, scales)
            with reach.no_gc():
                if solver is None:
                    solver = reach.Solver(rows)
                    b = solver.b
                else:  # a repair: re-planned around the tightened points only
                    b = solver.update(rows, points)
            solve_s += time.perf_counter() - t0
            a = _segment_a(g.s, b)
            over, unchecked = servo_check(path, robot, g, cfg.servo_period, a, b, linear=True)
            if over is None:
                break
            points = tighten(scales, over, g.rest)
            if points.size == 0:  # every limit about the overruns is at its floor: no repair left to the passes
                raise reach.ReachFailure(-1, f"{len(over)} servo-rate overruns the repairs cannot reduce (limits "
                                             "at the torque a point needs at rest)")
            repairs += 1
        else:
            raise reach.ReachFailure(-1, f"limits broken at the servo rate after {MAX_SOLVES} passes")
        rb = np.sqrt(b)
        A1, A2, A3, A4 = g.A
        tau = A1 * a[:, None] + A2 * b[:, None] + A3 * rb[:, None] + A4  # a[k]: the segment after s_k
        left = A1[1:] * a[:-1, None] + A2[1:] * b[1:, None] + A3[1:] * rb[1:, None] + A4[1:]  # the one before
        ratio = float(max(np.max(np.abs(tau) / g.tm), np.max(np.abs(left) / g.tm)))
        if ratio > 1 + TORQUE_TOL:
            raise reach.ReachFailure(-1, f"torque ratio {ratio:.7f} over the limits")
        with np.errstate(divide="ignore"):
            d = np.where(rb > 0, 1.0 / np.maximum(rb, 1e-300), np.inf)
        t = grid_times(g.s, a, b, linear=True)
        plan = Plan(path=path, variant=self.variant, config=cfg, s=g.s, a=a, b=b, c=rb, d=d, tau=tau, t=t,
                    t_f=float(t[-1]), status="reach" + unchecked_note(unchecked), solve_s=solve_s, compile_s=0.0,
                    iterations=repairs + 1,
                    restorations=0, gap_c_sqrt_b=0.0, feas_residual=float("nan"), torque_ratio=ratio,
                    sizes={"points": N, "rows_per_segment": 4 * rows.m0.shape[1]},
                    repairs=repairs, reading="linear", servo_check=check_summary(g))
        return replace(plan, feas_residual=feasibility_residual(plan, robot))

    def _scales(self, g: Grid) -> dict[str, np.ndarray]:
        """Each constraint kind's limit per point, fraction of the limit (1: untouched; servo repairs), (N, n)."""
        kinds = dict.fromkeys(c.kind for c in g.constraints if c.kind)
        return {k: np.ones(g.A[0].shape) for k in kinds}

    def _reach_rows(self, g: Grid, scales: dict[str, np.ndarray]) -> reach.SegmentRows:
        """The constraints' rows at both ends of every segment (:mod:`planners.reach`)."""
        point: list[tuple[np.ndarray, ...]] = []
        seg: list[tuple[np.ndarray, ...]] = []
        for c in g.constraints:
            rows = c.reach_rows(g, scales.get(c.kind))
            if rows is None:
                raise reach.ReachFailure(-1, f"{type(c).__name__} has no reachability form")
            for form, r in rows:
                (point if form == "point" else seg).append(r)
        return reach.segment_rows(g.s, point, seg, g.b_max)

    def _plan_socp(self, path: JointPath, robot: Robot, g: Grid) -> Plan:
        """The SOCP, restored and repaired until exactly feasible (see :meth:`plan`).

        A repair that leaves no motion never makes the answer "infeasible": the plan is made again from the
        untightened limits with the careful repair (:meth:`_socp_loop`), and only a problem infeasible
        before any repair or restoration is called so.
        """
        try:
            return self._socp_loop(path, robot, g, careful=False)
        except RepairEmptied:
            pass
        try:
            plan = self._socp_loop(path, robot, g, careful=True)
            return replace(plan, status=f"{plan.status} (careful repair)")
        except RestorationEmptied:
            anchor, source = self._reach_anchor(path, robot, g)
        plan = self._socp_loop(path, robot, g, careful=True, anchor=anchor)
        return replace(plan, status=f"{plan.status} (restored about {source})")

    def _socp_loop(self, path: JointPath, robot: Robot, g: Grid, careful: bool,
                   anchor: np.ndarray | None = None) -> Plan:
        """The restore-and-repair loop of :meth:`_plan_socp`; ``careful`` and ``anchor``: :mod:`planners.fallback`.

        Raises
        ------
        RepairEmptied
            ``careful=False`` and a repaired or restored problem admits no motion.
        RestorationEmptied
            ``careful=True``, no ``anchor``, and the restorations themselves admit no motion.
        PlanningError
            The problem itself admits no motion (before any repair or restoration; naming the limit, the joint
            and the grid interval), a solver failure, or no exactly feasible plan after ``MAX_SOLVES`` solves.
        """
        cfg = self.config
        N, n_j = g.A[0].shape
        scales = self._scales(g)  # limits per point, fractions (servo repairs)
        restored = np.zeros(N, bool)
        b0 = np.zeros(N)
        if anchor is not None:  # restored about a feasible motion (planners.fallback)
            restored[1:-1], b0 = True, np.maximum(anchor, 1e-12)
        solve_s = 0.0
        iters = restorations = repairs = locals_ = 0
        statuses: list[str] = []
        refine = False  # Clarabel's iterative refinement: off (2x faster) until a solve fails the checks
        polished = 0
        keep: np.ndarray | None = None  # inequality rows solved with (the others are added when violated)
        # row screening and local re-solves for the jerk variant only (measured): a bang-bang plan binds rows a
        # coarse plan does not predict (lazy re-solves cost more than they save), slows down far ahead of a
        # tightened limit, and the kinks a fixed window boundary leaves in it break the limits anew
        smooth = isinstance(cfg, JerkConfig) and cfg.lam > 0
        changed: np.ndarray | None = None  # points a restoration or repair changed: a local re-solve around them
        x_prev = np.zeros(0)
        b = np.zeros(N)
        backoffs = 0
        last_ok: tuple[dict[str, np.ndarray], np.ndarray, np.ndarray] | None = None  # the last solvable limits
        accept = False  # overruns at the servo rate reported, no longer repaired (the fallbacks above)
        reported: list[Overrun] | None = None
        for _ in range(MAX_SOLVES + (MAX_BACKOFFS if careful else 0)):
            window = None if not smooth or changed is None else window_of(g.s, changed, WINDOW_S)
            if window is not None and window.all():
                window = None
            if window is not None:
                # a local re-solve bounds the viscous sqrt(b) by its tangent at the last solution everywhere: a
                # window pinned at its ends could otherwise buy room by lowering c under sqrt(b) (measured: 5-7
                # restorations and up to 3 % longer plans on held-out paths); and it keeps LOCAL_MARGIN below the
                # limits in the window, where its answer moves and would otherwise break them anew by a little
                keep_off = np.where(window[:, None], 1.0 - LOCAL_MARGIN, 1.0)
                prob, sizes = socp.assemble(cfg, g, {k: v * keep_off for k, v in scales.items()}, np.ones(N, bool),
                                             np.maximum(b, 1e-12))
            else:
                prob, sizes = socp.assemble(cfg, g, scales, restored, b0)
            if not x_prev.size and smooth:  # the first solve
                keep = self._screen(path, robot, g, prob)
            sol, local = socp.solve_lazy(N, prob, keep, refine, window, x_prev)
            x_prev = sol.x
            solve_s += sol.solve_s
            iters += sol.iterations
            locals_ += local
            statuses.append(sol.status)
            if sol.status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
                if not (repairs or restorations):  # the problem as posed: infeasible
                    why = diagnose_infeasible(g.s, g.A[0], g.A[3], g.tm, g.prof is not None)
                    raise PlanningError(f"{self.variant} plan infeasible: {why}")
                if not careful:
                    raise RepairEmptied
                if last_ok is None:  # the restorations of the first solves already leave no motion
                    if anchor is None:
                        raise RestorationEmptied
                    raise PlanningError(f"{self.variant} plan not found (N={N}): the reachability passes find a "
                                        "motion on the grid, but the SOCP restored about it admits none (Clarabel "
                                        f"status {sol.status}; method='reach' plans it)")
                ok_scales, ok_restored, ok_b0 = last_ok
                tightened = any(np.any(scales[k] != ok_scales[k]) for k in scales)
                if backoffs < MAX_BACKOFFS:
                    backoffs += 1
                    for k in scales:  # halve the last tightening (in log), keep the points it did not touch
                        scales[k] = np.sqrt(scales[k] * ok_scales[k])
                    new = restored & ~ok_restored  # points restored by the last step: tangent further down
                    b0 = np.where(new, 0.25 * b0, b0)
                elif tightened and not accept:  # the last limits that admitted motion, and the overrun reported
                    scales.update({k: v.copy() for k, v in ok_scales.items()})
                    restored, b0, accept = ok_restored.copy(), ok_b0.copy(), True
                elif anchor is None:  # the restorations themselves leave no motion: restore about a feasible one
                    raise RestorationEmptied
                else:
                    raise PlanningError(f"{self.variant} plan not found (N={N}): the reachability passes find a "
                                        f"motion on the grid, but {restorations} restorations about it admit none "
                                        f"(method='reach' plans it)")
                changed = None
                continue
            if sol.status not in socp.ANSWERED:
                if not refine:  # a numerical failure: the same problem once more with iterative refinement
                    refine, changed, polished = True, None, polished + 1
                    continue
                if anchor is not None and last_ok is not None and repairs and not accept:
                    # the last way's repairs failing numerically: the last limits that solved, the overrun reported
                    # (measured: a random robot that needs motion to hold the path, its sixth repair NumericalError)
                    scales.update({k: v.copy() for k, v in last_ok[0].items()})
                    restored, b0, accept, changed = last_ok[1].copy(), last_ok[2].copy(), True, None
                    continue
                fallback.numerical_failure(self.variant, sol.status, N, careful, anchor is not None)  # the next way
            last_ok = ({k: v.copy() for k, v in scales.items()}, restored.copy(), b0.copy())
            a, b, c, d = (sol.x[i * N:(i + 1) * N].copy() for i in range(4))
            b = np.maximum(b, 0.0)
            b[[0, -1]] = 0.0  # fixed by equality constraints; drop the solver's 1e-12 residue
            c[[0, -1]] = 0.0
            rb = np.sqrt(b)
            slack = (rb - c > GAP_TOL) & ~restored
            slack[[0, -1]] = False
            # the servo check uses the real torque (s_dot = sqrt(b)), valid on a slack solve too,
            # so a restoration and a repair share the next solve
            over, unchecked = servo_check(path, robot, g, cfg.servo_period, a, b)
            if careful and slack.any() and over is not None:  # over beside a slack point: the gap, not the rate
                over = away_from(over, slack)  # (the restoration closes it; a repair too counted it twice)
            if over is not None and (accept or repairs >= MAX_REPAIRS):  # repairs that do not converge: the plan
                accept = True  # keeps its limits on the grid, and its overrun at the servo rate is reported
            reported = over if accept else None
            over = None if accept else over
            if slack.any() or over is not None:
                changed = np.nonzero(slack)[0]
                if slack.any():
                    restored |= slack
                    restorations += 1
                if over is not None:
                    changed = np.union1d(changed, tighten(scales, over, g.rest, compound=not careful))
                    repairs += 1
                b0 = np.where(restored, np.maximum(b, 1e-12), 0.0)
                continue
            measures = exactness(g, a, b, c, restored)
            if measures["ok"]:
                break
            if not refine:  # polish: the same problem with iterative refinement, on the whole grid
                refine = True
                polished += 1
                changed = None
                continue
            if repairs and not (careful and anchor is not None):  # the repairs' solves left the solver inexact:
                fallback.numerical_failure(self.variant, sol.status, N, careful, anchor is not None)  # the next way
            raise PlanningError(
                f"{self.variant} plan not exactly feasible (Clarabel status {sol.status}, N={N}): "
                f"max sqrt(b) - c = {measures['gap']:.3g}, cone residual max c^2 - b = {measures['cone']:.3g}, "
                f"eq. (2.21) residual {measures['eq']:.3g}, "
                f"max |tau / tau_max| = {measures['ratio']:.7f}")
        else:
            raise PlanningError(f"{self.variant} plan not exactly feasible at the servo rate after {MAX_SOLVES} "
                                f"solves ({restorations} restorations, {repairs} repairs, N={N})")
        tau = measures["tau"]
        t = grid_times(g.s, a, b)
        status = statuses[-1] + (" (polished)" if polished else "") + unchecked_note(unchecked)
        if reported:
            why = (f"{self.variant} plan keeps its limits on the grid but not at the servo rate ({cfg.servo_period:g} "
                   f"s) after {repairs} repairs and {backoffs} back-offs: the {binding(reported, g.s)}")
            warnings.warn(f"{why}; servo_period=None plans on the grid alone", TestbedWarning, stacklevel=4)
            status += f"; servo-rate overrun: the {binding(reported, g.s)}"
        plan = Plan(path=path, variant=self.variant, config=cfg, s=g.s, a=a, b=b, c=c, d=d, tau=tau, t=t,
                    t_f=float(t[-1]), status=status,
                    solve_s=solve_s, compile_s=0.0, iterations=iters,
                    restorations=restorations, gap_c_sqrt_b=measures["gap"], feas_residual=float("nan"),
                    torque_ratio=measures["ratio"], sizes={**sizes, "local_resolves": locals_}, repairs=repairs,
                    servo_check=check_summary(g))
        return replace(plan, feas_residual=feasibility_residual(plan, robot))

    def _reach_anchor(self, path: JointPath, robot: Robot, g: Grid) -> tuple[np.ndarray, str]:
        """``b`` on ``g.s`` of a feasible motion of the same limits (grid only), (N,), and what it is, for an SOCP
        whose relaxation admits motion but whose restorations of ``c = sqrt(b)`` do not: the reachability passes'
        plan (exact in the viscous friction that the relaxation drops part of), or where they fail the ladder's
        motion or the verdict (:func:`planners.ladder.anchor_or_verdict`; PlanningError)."""
        cfg = self.config
        N = len(g.s)
        base = AccelConfig if isinstance(cfg, AccelConfig) else TimeOptimalConfig  # jerk's set is accel's
        kw = {f.name: getattr(cfg, f.name) for f in fields(base)}
        peer = ConvexTopp(self.variant, base(**{**kw, "servo_period": None, "method": "reach"}), self.constraints)
        gr = peer._grid(path, robot, N, graded=base is AccelConfig)
        try:
            plan = peer._plan_reach(path, robot, gr)
        except reach.ReachFailure as exc:
            def socp_rows() -> tuple[np.ndarray, reach.SegmentRows]:  # the SOCP's own grid (uniform)
                gu = peer._grid(path, robot, N)
                return gu.s, peer._reach_rows(gu, peer._scales(gu))

            s, b = ladder.anchor_or_verdict(self.variant, exc, gr, peer._reach_rows(gr, peer._scales(gr)), socp_rows)
            return np.interp(g.s, s, b), "a motion of the ladder search (planners.ladder)"
        return np.interp(g.s, plan.s, plan.b), "the reachability plan"

    def _screen(self, path: JointPath, robot: Robot, g: Grid, prob: socp.Problem) -> np.ndarray | None:
        """Inequality rows that can bind, predicted by a coarse plan: (m,) bool, or None (all rows).

        The coarse plan (``SCREEN_N`` points, same limits) is interpolated onto the grid; rows
        within ``SCREEN_MARGIN`` of binding there, and every jerk row, are kept. The rest are
        only a prediction: :func:`planners.socp.solve_lazy` adds any that the solution violates, so the
        plan is the optimum of the whole problem (an optimum of fewer rows that keeps all of
        them is one of all).
        """
        N = len(g.s)
        if N < 4 * SCREEN_N:
            return None
        coarse_cfg = replace(self.config, N=SCREEN_N, servo_period=None, method="socp")
        planner = ConvexTopp(self.variant, coarse_cfg, self.constraints)
        try:
            coarse = planner._plan_socp(path, robot, planner._grid(path, robot, SCREEN_N))
        except PlanningError:
            return None
        x = np.zeros(len(prob.q))
        b = np.maximum(np.interp(g.s, coarse.s, coarse.b), 0.0)
        x[:N], x[N:2 * N], x[2 * N:3 * N] = np.interp(g.s, coarse.s, coarse.a), b, np.sqrt(b)
        keep = (prob.r - prob.M @ x) <= SCREEN_MARGIN * np.maximum(np.abs(prob.r), 1.0)
        keep |= np.diff(prob.M[:, 4 * N:].tocsr().indptr) > 0  # the jerk rows: one of each pair binds
        return keep

    def _grid(self, path: JointPath, robot: Robot, N: int, graded: bool = False) -> Grid:
        """The :class:`~planners.grid.Grid` of ``N`` points (graded ends for the acceleration ramp)."""
        cfg = self.config
        s = graded_grid(N) if graded else np.linspace(0.0, 1.0, N)
        return make_grid(path, robot, s, self.constraints_for(robot), cfg.viscous, cfg.coulomb)



def _segment_a(s: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Point values of a linear-reading plan: ``a[k]`` of the segment after ``s_k``, the last repeated, (N,)."""
    abar = np.diff(b) / (2 * np.diff(s))
    return np.append(abar, abar[-1])

