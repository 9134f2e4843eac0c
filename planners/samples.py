"""The plan at the servo rate as the checks read it, and its torque there without RNEA per sample.

Along the path the rigid torque is ``M(s) ddq + c(s) s_dot^2 + g(s)``, with ``M(s) = M(h(s))``,
``c(s) = C(h, h') h'`` and ``g(s) = g(h(s))`` smooth in ``s`` (``h`` and ``h'`` are, where ``h''`` of a
spline path has kinks: so ``a2 = M h'' + c`` of eq. 2.9 is interpolated in parts, ``h''`` exactly).
:func:`torque_ratio` computes them once per plan on the grid, interpolates them linearly to each sample's
``s`` and adds the sample's exact ``ddq`` and friction. Its error bound per segment is ``CHECK_SAFETY``
times the linear interpolation error ``h^2 / 8 |f''|`` with ``|f''|`` the largest divided second difference
of the segment's points and their neighbours, plus a rounding floor. A sample
whose interpolated ratio plus that bound could pass the limit gets RNEA (so every sample the check calls
over the limit, and its ratio, is exact: the repairs, and hence the plans, are the RNEA check's); so does
every ``CHECK_STRIDE``-th sample, and if one of those misses the interpolation by more than the bound, the
whole check falls back to RNEA and says so (its statistics, :attr:`testbed.reference.Plan.servo_check`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from planners.options import SERVO_TOL
from testbed.model.dynamics import inverse_dynamics

if TYPE_CHECKING:
    from planners.grid import Grid
    from testbed.model.robot import Robot
    from testbed.path import JointPath

CHECK_SAFETY = 4.0  # the error bound: 4x the linear-interpolation error the divided differences predict
CHECK_STRIDE = 16  # every 16th sample also by RNEA: the bound's certificate
CHECK_FLOOR = 1e-9  # rounding floor of the bound, fraction of tau_max (a term that is zero up to rounding)


@dataclass(frozen=True)
class ServoSamples:
    """The plan sampled at the servo ticks and mid-ticks (``m`` ticks first), what the checks read.

    Attributes
    ----------
    robot : Robot
    s : ndarray, shape (T,)
        Path parameter at each sample.
    seg : ndarray, shape (T,)
        Grid segment of each sample.
    q, dh, dq, ddq : ndarray, shape (T, n)
        ``h(s)`` (rad), ``h'(s)`` (rad), joint speed (rad/s) and acceleration (rad/s^2).
    m : int
        Number of ticks (the first ``m`` samples; the others are mid-ticks).
    sd, sdd : ndarray, shape (T,), or None
        Pseudo-speed ``s_dot`` (1/s) and pseudo-acceleration ``s_ddot`` (1/s^2) at each sample.
    """

    robot: Robot
    s: np.ndarray
    seg: np.ndarray
    q: np.ndarray
    dh: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    m: int
    sd: np.ndarray | None = None
    sdd: np.ndarray | None = None


def interpolation_bound(s: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Bound of the linear interpolation error of ``f`` (N, n) on each segment of the grid ``s`` (N,),
    (N - 1, n): ``CHECK_SAFETY h^2 / 8`` times the largest divided second difference ``|f''|`` at the
    segment's two points and their outer neighbours."""
    h = np.diff(s)
    slope = np.diff(f, axis=0) / h[:, None]
    curv = 2.0 * np.abs(np.diff(slope, axis=0)) / (h[1:] + h[:-1])[:, None]  # at the inner points 1..N-2
    at = np.vstack([curv[:1], curv, curv[-1:]])  # every point (the ends take their neighbour's)
    N = len(s)
    j = np.arange(N - 1)
    worst = np.maximum.reduce([at[np.maximum(j - 1, 0)], at[j], at[j + 1], at[np.minimum(j + 2, N - 1)]])
    return CHECK_SAFETY * (h**2 / 8.0)[:, None] * worst


def path_dynamics(path: JointPath, robot: Robot, s: np.ndarray,
                  gravity: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``M(h(s))`` (N, n, n), kg m^2, ``c(s) = C(h, h') h'`` (N, n) and ``g(h(s))`` (N, n), Nm, on ``s`` (N,)
    (rotor inertia reflected, no friction). ``gravity``: ``g(h(s))`` where the caller has it (the grid's, made
    by the same call on the same points), else computed."""
    import pinocchio as pin

    rm = robot.rigid
    h, dh = path.h(s), path.dh(s)
    N, n = h.shape
    g = rm.g_batch(h) if gravity is None else gravity
    M, c = np.empty((N, n, n)), np.empty((N, n))
    crba, nle, model, data = pin.crba, pin.nonLinearEffects, rm.model, rm.data
    for k in range(N):
        M[k] = crba(model, data, h[k])  # its upper triangle (the lower one is filled below)
        c[k] = nle(model, data, h[k], dh[k])  # C(h, h') h' + g: RNEA at zero acceleration, half its cost
    c -= g
    lo = np.tril_indices(n, -1)
    M[:, lo[0], lo[1]] = M[:, lo[1], lo[0]]
    return M, c, g


def torque_ratio(g: Grid, smp: ServoSamples, viscous: bool, coulomb: bool,
                 data: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
    """``|tau| / tau_max`` at the samples (T, n), exact (RNEA, :func:`inverse_dynamics`) wherever the limit
    is in doubt (module doc), and the check's statistics: ``samples``, ``exact`` (samples by RNEA),
    ``bound`` (largest error bound, fraction of ``tau_max``), ``residual`` (largest stride residual, the
    same unit), ``fallback`` (the bound failed: every sample by RNEA). ``data``: the torque constraint's
    grid data (its ``path``; the path's dynamics and their bounds are kept there between the checks of
    one plan); without it, RNEA everywhere."""
    T = len(smp.s)
    stats: dict[str, Any] = {"samples": T, "exact": T, "bound": 0.0, "residual": 0.0, "fallback": False}
    exact = lambda rows: inverse_dynamics(smp.robot, smp.q[rows], smp.dq[rows], smp.ddq[rows],  # noqa: E731
                                          np.sign(smp.dh[rows]), viscous, coulomb)
    if data is None or data.get("path") is None or smp.sd is None or len(g.s) < 4:
        return np.abs(exact(slice(None))) / g.tm, stats
    if "dynamics" not in data:
        terms = path_dynamics(data["path"], smp.robot, g.s, g.gravity)
        N, n = terms[2].shape
        bounds = tuple(interpolation_bound(g.s, f.reshape(N, -1)) for f in terms)
        data["dynamics"] = terms, (bounds[0].reshape(N - 1, n, n), bounds[1], bounds[2])
    (M, c, grav), (bM, bc, bg) = data["dynamics"]
    seg = smp.seg
    w = (smp.s - g.s[seg]) / (g.s[seg + 1] - g.s[seg])
    lin = lambda f: f[seg] + w.reshape((-1,) + (1,) * (f.ndim - 1)) * (f[seg + 1] - f[seg])  # noqa: E731
    sd2 = (smp.sd**2)[:, None]
    rm = smp.robot.rigid
    tau = np.einsum("tij,tj->ti", lin(M), smp.ddq) + lin(c) * sd2 + lin(grav)
    if viscous:
        tau = tau + rm.D_v * smp.dq
    if coulomb:
        tau = tau + rm.F_C * np.sign(smp.dh)
    err = np.einsum("tij,tj->ti", bM[seg], np.abs(smp.ddq)) + bc[seg] * sd2 + bg[seg] + CHECK_FLOOR * g.tm
    r = np.abs(tau) / g.tm
    doubt = np.nonzero(np.any(r + err / g.tm > 1 + SERVO_TOL, axis=1))[0]
    stride = np.arange(0, T, CHECK_STRIDE)
    rows = np.union1d(doubt, stride)
    tau_rows = exact(rows)
    res = np.abs(tau_rows - tau[rows])
    on_stride = np.isin(rows, stride)
    stats.update(exact=int(len(rows)), bound=float(np.max(err / g.tm)),
                 residual=float(np.max(res[on_stride] / g.tm)))
    if np.any(res[on_stride] > err[rows[on_stride]]):  # the bound failed here: trust no interpolated sample
        stats.update(fallback=True, exact=T)
        return np.abs(exact(slice(None))) / g.tm, stats
    r[rows] = np.abs(tau_rows) / g.tm
    return r, stats


def check_summary(g: Grid) -> dict[str, Any] | None:
    """The servo-rate torque checks of one plan, summed (:func:`torque_ratio`'s statistics): ``checks``,
    ``samples``, ``exact``, ``fallbacks``, and the largest ``bound`` and ``residual`` (fraction of
    ``tau_max``); None where no check ran."""
    runs = [s for c in g.constraints if isinstance(d := g.of(c), dict) for s in d.get("checks", ())]
    if not runs:
        return None
    return {"checks": len(runs), "samples": sum(s["samples"] for s in runs), "exact": sum(s["exact"] for s in runs),
            "fallbacks": sum(bool(s["fallback"]) for s in runs), "bound": max(s["bound"] for s in runs),
            "residual": max(s["residual"] for s in runs)}
