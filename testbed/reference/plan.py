"""The planner's result: the s-grid solution ``Plan`` with its time law, sampled into a Reference."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from testbed.config import FINITE, NON_NEGATIVE, POSITIVE, require, require_array
from testbed.errors import TrajectoryError
from testbed.reference.flexible import flexible_reference
from testbed.reference.sampling import reference_from_trajectory
from testbed.reference.ticks import HOLD_S, TS_DEFAULT, Reference, check_sampling, read_npz
from testbed.reference.timing import time_law

# modules that held a built-in planner config in earlier releases, and where it lives now
MOVED = {"planners.config": "planners.options"}

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path import JointPath


@dataclass(frozen=True)
class Plan:
    """The s-grid solution of a convex TOPP problem.

    Attributes
    ----------
    path : JointPath
    s, a, b, c, d : ndarray, shape (N,)
        Grid, pseudo-acceleration, squared pseudo-speed, pseudo-speed, slack ``d >= 1/c``.
    tau : ndarray, shape (N, n)
        Link torques with the real pseudo-speed ``sqrt(b)``, Nm (the plan's model).
    t : ndarray, shape (N,)
        Time at the grid points, s.
    t_f : float
        Travel time, s, from the segment times.
    status, solve_s, compile_s, iterations, restorations, gap_c_sqrt_b, feas_residual, torque_ratio
        Solver status and timings (s), Clarabel iterations, tightness restorations,
        ``max(sqrt(b) - c)`` (the relaxation gap), ``max |tau - RNEA(q, dq, ddq)|`` (Nm), ``max |tau / tau_max|``.
    sizes : dict
        Scalar variables and equality / inequality / cone constraints of the last solve.
    repairs : int
        Solves repeated because the sampled reference broke a limit (servo-rate repairs).
    grid_error : float
        Relative error estimate of ``t_f`` from a plan on half the points (grids coarser than
        ``planners.convex.GRID_CHECK_N``; NaN where not estimated).
    time_scale : float
        ``alpha`` of a plan run slower than solved (:meth:`time_scaled`); 1 for the planner's own.
    servo_check : dict or None
        What its servo-rate torque checks did (:func:`planners.samples.check_summary`): samples checked,
        samples by RNEA, the interpolation's largest error bound and stride residual (fractions of the limit).
    reading : {"quadratic", "linear"}
        How ``b`` runs between grid points. ``"quadratic"`` (the SOCP, eq. 2.21): ``a``
        linear and ``b`` quadratic in ``s`` (end segments linear, see
        :func:`linear_segments`). ``"linear"`` (reachability): constant pseudo-acceleration
        per segment, ``a[k]`` the value on ``[s_k, s_{k+1})`` (``a[N-1]`` the last segment's),
        and ``tau[k]`` the torque with that ``a[k]``.

    A Plan is immutable and built complete by the planner.
    """

    path: JointPath
    variant: str
    config: Any
    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    tau: np.ndarray
    t: np.ndarray
    t_f: float
    status: str
    solve_s: float
    compile_s: float
    iterations: int
    restorations: int
    gap_c_sqrt_b: float
    feas_residual: float
    torque_ratio: float
    sizes: dict[str, int] | None = None
    repairs: int = 0
    reading: str = "quadratic"
    grid_error: float = float("nan")
    time_scale: float = 1.0
    servo_check: dict[str, Any] | None = None

    @property
    def N(self) -> int:
        """Grid size N."""
        return len(self.s)

    @property
    def q(self) -> np.ndarray:
        """``h(s_k)``, shape (N, n)."""
        return self.path.h(self.s)

    @property
    def dq(self) -> np.ndarray:
        """``h'(s) sqrt(b)``, shape (N, n)."""
        return self.path.dh(self.s) * np.sqrt(self.b)[:, None]

    @property
    def ddq(self) -> np.ndarray:
        """``h''(s) b + h'(s) a``, shape (N, n)."""
        return self.path.ddh(self.s) * self.b[:, None] + self.path.dh(self.s) * self.a[:, None]

    def s_of_t(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Path parameter, pseudo-speed and pseudo-acceleration at times ``t``, each (m,).

        See :func:`time_law`.
        """
        return time_law(self.s, self.a, self.b, t, self.t, self.reading == "linear")

    def sample(self, robot: Robot, Ts: float = TS_DEFAULT, hold: float = HOLD_S, flexible: bool = False) -> Reference:
        """Sample the plan at the servo period, motor side, then hold the end pose.

        ``flexible=True``: the flexible-joint-aware reference (:mod:`testbed.reference.flexible`), whose
        motor angles lead the links by the planned spring deflection.

        ``u_d`` is the rigid model's inverse dynamics (full friction, whatever the
        plan modelled) at each sample, so the reference is exactly dynamically
        feasible with respect to the controllers' model. Coulomb friction follows
        the plan's convention ``sign(h'(s))`` (at rest, static friction is set-valued).

        Parameters
        ----------
        Ts : float
            Servo period, s.
        hold : float
            Extra time holding the final pose, s.
        """
        check_sampling(Ts, hold)
        if flexible:
            return flexible_reference(robot, self.motion, self.t_f, Ts, hold)
        return reference_from_trajectory(robot, self.motion, self.t_f, Ts, hold)

    def time_scaled(self, t_f: float, robot: Robot) -> Plan:
        """The same path motion run slower, in ``t_f`` s: ``s(t) -> s(t / alpha)``, ``alpha = t_f / self.t_f``.

        A uniform time scaling keeps the path and the shape of the time law: ``b`` and ``a`` scale by
        ``1 / alpha^2``, the grid times by ``alpha``; the torques are the rigid model's inverse dynamics
        of the slower motion (so they shrink towards gravity and friction and stay within the limits).
        Only a slower motion is admitted: a faster one would leave the limits the plan was solved for.

        Parameters
        ----------
        t_f : float
            The new travel time, s (``>= self.t_f``).
        robot : Robot
            The model of the torques (the plan's).

        Raises
        ------
        TrajectoryError
            ``t_f`` not finite, or shorter than the plan's own travel time.
        """
        from dataclasses import replace

        t_f = require(t_f, "duration (s)", FINITE, error=TrajectoryError)
        if t_f < self.t_f * (1 - 1e-12):
            raise TrajectoryError(f"duration {t_f!r} s is shorter than the plan's travel time {self.t_f:.4f} s: "
                                  "a time scaling may only slow the motion down")
        alpha = t_f / self.t_f
        a, b = self.a / alpha**2, self.b / alpha**2
        tau = self._torques(robot, a, b)
        return replace(self, a=a, b=b, c=self.c / alpha, d=self.d * alpha, tau=tau, t=self.t * alpha, t_f=t_f,
                       time_scale=self.time_scale * alpha,
                       status=f"{self.status}; time-scaled x{alpha:.6g} to t_f = {t_f:g} s",
                       torque_ratio=float(np.max(np.abs(tau) / robot.tau_max)))

    def on_robot(self, robot: Robot) -> Plan:
        """The same motion (path and time law) with ``robot``'s torques: its rigid model's inverse dynamics along
        the plan's grid. For a robot whose inertias differ from the plan's (an ensemble member running a saved
        plan): the motion is kept, so ``torque_ratio`` may pass 1 where that robot is heavier."""
        from dataclasses import replace

        tau = self._torques(robot, self.a, self.b)
        return replace(self, tau=tau, status=f"{self.status}; torques of {robot.path.name}",
                       torque_ratio=float(np.max(np.abs(tau) / robot.tau_max)))

    def _torques(self, robot: Robot, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The rigid model's inverse dynamics (N, n) Nm along the grid for the time law ``a``, ``b``."""
        from testbed.model.dynamics import inverse_dynamics

        dh = self.path.dh(self.s)
        q = self.path.h(self.s)
        dq = dh * np.sqrt(b)[:, None]
        ddq = self.path.ddh(self.s) * b[:, None] + dh * a[:, None]
        viscous = bool(getattr(self.config, "viscous", True))
        return inverse_dynamics(robot, q, dq, ddq, np.sign(dh), viscous=viscous)

    def motion(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """``q, dq, ddq`` (rad, rad/s, rad/s^2) at times ``t`` and the Coulomb sign ``sign(h'(s))``."""
        s_k, sd_k, sdd_k = self.s_of_t(t)
        h, dh, ddh = self.path.h(s_k), self.path.dh(s_k), self.path.ddh(s_k)
        return h, dh * sd_k[:, None], ddh * (sd_k**2)[:, None] + dh * sdd_k[:, None], np.sign(dh)

    # ---- files -------------------------------------------------------------------------
    # the file layout's version: 1, the files of earlier releases (no version field); 2 adds the field itself;
    # 3 names the grid size N (the thesis's notation; it was n).
    # A reader takes every version up to its own and refuses a newer one, naming it.
    VERSION = 3
    TIME_RTOL = 1e-9  # of t_f: a saved t against grid_times(s, a, b), t_f against t[-1] (bit-equal as written)
    ARRAYS = ("s", "a", "b", "c", "d", "tau", "t")
    SCALARS = ("variant", "status", "solve_s", "compile_s", "iterations", "restorations", "gap_c_sqrt_b",
               "feas_residual", "torque_ratio", "repairs", "reading", "t_f", "grid_error", "time_scale")

    def save(self, path: str | Path) -> Path:
        """Write the plan to ``path`` (``.npz``, no pickle; atomically); returns the file.

        The path spline's breakpoints and coefficients, the grid arrays, the scalars and the
        config (its class and fields, JSON) are stored, so :meth:`load` gives the same plan bit for bit.
        """
        from dataclasses import asdict

        from testbed.artifacts import atomic_path, check_writable

        target = check_writable(path, "plan file", (".npz",))
        cfg_cls = type(self.config)
        meta = {k: getattr(self, k) for k in self.SCALARS}
        meta["version"] = self.VERSION
        meta["config_class"] = f"{cfg_cls.__module__}:{cfg_cls.__qualname__}"
        meta["config"] = asdict(self.config)
        meta["sizes"] = self.sizes
        meta["servo_check"] = self.servo_check
        arrays = {k: np.asarray(getattr(self, k)) for k in self.ARRAYS}
        arrays["path_x"] = self.path.spline.x
        arrays["path_c"] = self.path.spline.c
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
        return target

    @staticmethod
    def _check_shapes(path: str | Path, data: dict[str, np.ndarray]) -> None:
        """The arrays of a plan file agree in shape: the grid's N for ``s, a, b, c, d, t`` and ``tau`` (N, n), the
        path spline's coefficients (4, pieces, n) on its ``pieces + 1`` breakpoints, strictly increasing."""
        N = len(data["s"])
        for k in ("a", "b", "c", "d", "t"):
            if data[k].shape != (N,):
                raise TrajectoryError(f"plan file {path}: field {k!r} has shape {data[k].shape}, the grid 's' "
                                      f"({N},)")
        x, c = data["path_x"], data["path_c"]
        if x.ndim != 1 or len(x) < 2 or not all(map(POSITIVE.holds, np.diff(x))):
            raise TrajectoryError(f"plan file {path}: field 'path_x' (the path spline's breakpoints) must be "
                                  f"increasing values, got shape {x.shape}")
        if c.ndim != 3 or c.shape[:2] != (4, len(x) - 1) or c.shape[2] < 1:
            raise TrajectoryError(f"plan file {path}: field 'path_c' (the path spline's coefficients) has shape "
                                  f"{c.shape}; its {len(x)} breakpoints need (4, {len(x) - 1}, joints)")
        if data["tau"].shape != (N, c.shape[2]):
            raise TrajectoryError(f"plan file {path}: field 'tau' has shape {data['tau'].shape}; the grid and the "
                                  f"path need ({N}, {c.shape[2]})")

    @staticmethod
    def _check_times(path: str | Path, data: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
        """The times of a plan file follow from its grid: ``t`` is :func:`grid_times` of ``s, a, b`` and ``t_f``
        its last value, each to TIME_RTOL of ``t_f`` (an edited ``t`` or ``t_f`` would run another motion than
        the file's torques were planned for, under a header with the wrong travel time)."""
        from testbed.reference.timing import grid_times

        reading = meta.get("reading", "quadratic")
        if reading not in ("quadratic", "linear"):
            raise TrajectoryError(f"plan file {path}: field 'reading' must be 'quadratic' or 'linear', got "
                                  f"{reading!r}")
        t, t_f = data["t"], meta.get("t_f")
        if isinstance(t_f, bool) or not isinstance(t_f, int | float):
            raise TrajectoryError(f"plan file {path}: field 't_f' must be a travel time in s, got {t_f!r}")
        t_f = require(t_f, f"plan file {path}: field 't_f' (a travel time in s)", POSITIVE, error=TrajectoryError)
        tg = grid_times(data["s"], data["a"], data["b"], reading == "linear")
        off = float(np.max(np.abs(tg - t)))
        if not off <= Plan.TIME_RTOL * t_f:
            k = int(np.argmax(np.abs(tg - t)))
            raise TrajectoryError(f"plan file {path}: field 't' is not the time law of its grid (s, a, b): "
                                  f"t[{k}] = {t[k]:g} s where the grid gives {tg[k]:g} s (an edited file: plan it "
                                  "again)")
        if abs(t_f - t[-1]) > Plan.TIME_RTOL * t_f:
            raise TrajectoryError(f"plan file {path}: its travel time t_f = {t_f:g} s is not the last grid time "
                                  f"t[-1] = {t[-1]:g} s (an edited file: plan it again)")

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Read a plan written by :meth:`save`; raises :class:`TrajectoryError` naming what is wrong."""
        import importlib

        from scipy.interpolate import CubicSpline

        from testbed.path import JointPath

        data = read_npz(path, ("meta", "path_x", "path_c", *cls.ARRAYS), "plan")
        for k in ("path_x", "path_c", *cls.ARRAYS):
            # d (the jerk planner's auxiliary variable) is NaN where a variant has none: numeric, not finite
            if data[k].dtype.kind not in "fiu":
                raise TrajectoryError(f"plan file {path}: field {k!r} holds non-numeric values")
            if k != "d":
                require_array(data[k], f"plan file {path}: field {k!r} holds non-finite values:", error=TrajectoryError)
        for k in ("s", "t"):
            v = data[k]
            if v.ndim != 1 or len(v) < 2 or not NON_NEGATIVE.holds(v[0]) or not all(map(POSITIVE.holds, np.diff(v))):
                raise TrajectoryError(f"plan file {path}: field {k!r} must start at 0 or later and increase "
                                      f"strictly (got {v[:3].tolist()} ... {v[-1:].tolist()})")
        cls._check_shapes(path, data)
        try:
            meta = json.loads(str(data["meta"]))
        except ValueError:
            raise TrajectoryError(f"plan file {path}: field 'meta' is not the JSON Plan.save() writes") from None
        if not isinstance(meta, dict):
            raise TrajectoryError(f"plan file {path}: field 'meta' is not the JSON Plan.save() writes")
        cls._check_times(path, data, meta)
        version = meta.pop("version", 1)  # files of earlier releases carry none: version 1
        if isinstance(version, bool) or not isinstance(version, int) or not 1 <= version <= cls.VERSION:
            raise TrajectoryError(f"plan file {path} has version {version!r}; this testbed reads plan files of "
                                  f"versions 1 to {cls.VERSION} (a newer release wrote it: plan it again here)")
        mod, _, name = str(meta.pop("config_class")).partition(":")
        mod = MOVED.get(mod, mod)  # a built-in config's module of an earlier release
        try:
            cfg_cls = getattr(importlib.import_module(mod), name)
        except (ImportError, AttributeError):
            raise TrajectoryError(f"plan file {path}: its planner config {mod}:{name} cannot be imported") from None
        fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in meta.pop("config").items()}
        if version < 3 and mod == "planners.options" and "n" in fields:  # the grid size was ``n`` before version 3
            fields["N"] = fields.pop("n")
        spline = CubicSpline.construct_fast(data["path_c"], data["path_x"], axis=0)
        return cls(path=JointPath(spline), config=cfg_cls(**fields), sizes=meta.pop("sizes"),
                   servo_check=meta.pop("servo_check", None),
                   **{k: data[k] for k in cls.ARRAYS}, **meta)
