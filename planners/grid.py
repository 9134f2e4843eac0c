"""What stays fixed across the solves of one plan: the grid on s, the path's dynamics coefficients
(eq. 2.9) there, the limits, and each constraint's data on the grid; and the checks of a path
against the robot that come before any plan."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from planners.socp import END_TAU
from testbed.errors import ConfigError, PathError

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path import JointPath

def path_coefficients(
    path: JointPath, robot: Robot, s: np.ndarray, viscous: bool = True, coulomb: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients ``a1..a4`` of eq. (2.9) at ``s``, each shape (N, n), Nm.

    ``a1 = M h'``, ``a2 = M h'' + C(h, h') h'``, ``a3 = D_v h'``,
    ``a4 = F_C sign(h') + g`` (rotor inertia and friction reflected, see Robot).
    """
    return coefficients_and_gravity(path, robot, s, viscous, coulomb)[0]


def coefficients_and_gravity(
    path: JointPath, robot: Robot, s: np.ndarray, viscous: bool = True, coulomb: bool = True
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
    """:func:`path_coefficients` and the gravity torques ``g(h(s))`` (N, n), Nm, they were made with (the grid
    keeps them for the servo-rate check's path dynamics, :func:`planners.samples.path_dynamics`)."""
    rm = robot.rigid
    h, dh, ddh = path.h(s), path.dh(s), path.ddh(s)
    N, n = h.shape
    if n != len(robot.G):
        raise PathError(f"path has {n} joints, the robot {len(robot.G)}")
    g = rm.g_batch(h)
    A1 = rm.rnea_batch(h, np.zeros((N, n)), dh) - g
    A2 = rm.rnea_batch(h, dh, ddh) - g
    A3 = rm.D_v * dh if viscous else np.zeros_like(dh)
    A4 = g + (rm.F_C * np.sign(dh) if coulomb else 0.0)
    return (A1, A2, A3, A4), g


@dataclass(frozen=True)
class Grid:
    """What stays fixed across the solves of one plan: grid, path coefficients, limits, constraint data.

    Attributes
    ----------
    s : ndarray, shape (N,)
        Grid on the path parameter, from 0 to 1.
    A : tuple of 4 ndarray, each (N, n)
        ``a1..a4`` of eq. (2.9) at the grid, Nm (the plan's friction switches).
    end : tuple of 6 ndarray, each (2, T, n)
        ``a1..a4``, ``h'``, ``h''`` at the fractions ``END_TAU`` of the first and the last segment.
    dh, ddh : ndarray, shape (N, n)
        ``h'(s)``, ``h''(s)``, rad.
    tm : ndarray, shape (n,)
        Link-side torque limits, Nm.
    constraints : tuple of planners.constraints.Constraint
        The plan's constraints, in assembly order.
    data : dict
        Each constraint's data on this grid (its ``on_grid``), by ``id``.
    b_max : ndarray, shape (N,), or None
        Upper bound of ``b`` per point, the smallest of every speed bound's (``bounds_b``), (1/s)^2.
    prof : ndarray, shape (N,), or None
        Acceleration profile per point (Fig. 3.1), the data of the ``accel`` constraint.
    gravity : ndarray, shape (N, n), or None
        ``g(h(s))``, Nm, that ``A`` was made with (the servo-rate check's path dynamics reuse it).
    """

    s: np.ndarray
    A: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    end: tuple[np.ndarray, ...]
    dh: np.ndarray
    ddh: np.ndarray
    tm: np.ndarray
    constraints: tuple[Any, ...] = ()
    data: dict[int, Any] | None = None
    b_max: np.ndarray | None = None
    prof: np.ndarray | None = None
    gravity: np.ndarray | None = None

    def of(self, c: object) -> Any:
        """The data of constraint ``c`` on this grid (what its ``on_grid`` returned)."""
        return None if self.data is None else self.data.get(id(c))

    @property
    def rest(self) -> np.ndarray:
        """Torque each point needs at rest (gravity and Coulomb), fraction of ``tau_max``, (N, n)."""
        return np.abs(self.A[3]) / self.tm


def make_grid(path: JointPath, robot: Robot, s: np.ndarray, constraints: tuple[Any, ...],
              viscous: bool = True, coulomb: bool = True) -> Grid:
    """The :class:`Grid` of ``path`` on the points ``s`` (N,), with each constraint's data.

    ``constraints``: :class:`planners.constraints.Constraint` objects, each carrying its numbers; their
    ``on_grid`` data is kept, speed bounds (``bounds_b``) combine into ``b_max``, the ``accel`` constraint's is
    ``prof`` and the ``torque`` constraint's ``tau_max`` is :attr:`Grid.tm`.
    """
    torque = [c for c in constraints if c.kind == "torque"]
    if len(torque) != 1:
        raise ConfigError(f"a plan's grid needs one torque limit among its constraints, got {len(torque)}")
    tau_max = np.asarray(torque[0].tau_max, float)
    A, gravity = coefficients_and_gravity(path, robot, s, viscous, coulomb)
    frac = np.asarray(END_TAU)
    s_end = np.concatenate([s[0] + (s[1] - s[0]) * frac, s[-1] - (s[-1] - s[-2]) * frac])
    Ae = path_coefficients(path, robot, s_end, viscous, coulomb)
    end = tuple(v.reshape(2, len(frac), -1) for v in (*Ae, path.dh(s_end), path.ddh(s_end)))
    data = {id(c): c.on_grid(path, robot, s) for c in constraints}
    bounds = [data[id(c)] for c in constraints if c.bounds_b]
    b_max = None if not bounds else bounds[0] if len(bounds) == 1 else np.min(np.vstack(bounds), axis=0)
    prof = next((data[id(c)] for c in constraints if c.kind == "accel"), None)
    return Grid(s, A, end, path.dh(s), path.ddh(s), tau_max, tuple(constraints), data, b_max, prof, gravity)


def window_of(s: np.ndarray, points: np.ndarray, half: float) -> np.ndarray:
    """Grid points within ``half`` (in s) of any of ``points`` (indices), (N,) bool."""
    N = len(s)
    cover = np.zeros(N + 1, int)
    np.add.at(cover, np.searchsorted(s, s[points] - half, side="left"), 1)
    np.add.at(cover, np.searchsorted(s, s[points] + half, side="right"), -1)
    return np.cumsum(cover)[:N] > 0


GRADE_RATIO = 1.25  # growth of the segments of a graded end
GRADE_SEGMENTS = 24  # graded segments at each end (at most N / 20): the first is 1.25^-24 = 0.5 % of the rest


def graded_grid(N: int) -> np.ndarray:
    """``N`` points on [0, 1], uniform inside, with ends graded geometrically towards rest, (N,).

    Near rest the acceleration-limited motion follows the cube-root ramp of the profile (``s ~ t^3``);
    a constant pseudo-acceleration on a first segment of length ``ds`` misses it by about
    ``ds^(1/3)`` in time, so t_f would converge like ``N^(-1/3)`` on a uniform grid. Segments shrinking
    by ``GRADE_RATIO`` towards each end make that error ``GRADE_RATIO^(-GRADE_SEGMENTS / 3)`` (20x) smaller.
    """
    m = min(GRADE_SEGMENTS, N // 20)
    w = GRADE_RATIO ** -np.arange(m, 0, -1.0)  # graded lengths in units of the inner spacing, smallest first
    n_in = N - 1 - 2 * m
    ds = 1.0 / (n_in + 2 * w.sum())
    lengths = np.concatenate([w, np.ones(n_in), w[::-1]]) * ds
    s = np.concatenate([[0.0], np.cumsum(lengths)])
    s[-1] = 1.0
    return s



def check_path(path: JointPath, robot: Robot, s: np.ndarray) -> None:
    """Raise :class:`PathError` for a path that does not move or leaves the model's joint ranges."""
    if path.n_joints != robot.n:
        raise PathError(f"the path has {path.n_joints} joints and the model {robot.path} has {robot.n}")
    dense = np.linspace(0.0, 1.0, max(4 * len(s), 2000))
    q = path.h(dense)
    if np.max(np.abs(q - q[0])) < 1e-9:
        raise PathError("the path does not move (every joint stays within 1e-9 rad of its start)")
    lo, hi = robot.q_range[:, 0], robot.q_range[:, 1]
    out = (q < lo - 1e-12) | (q > hi + 1e-12)
    if out.any():
        k, j = (int(v) for v in np.argwhere(out)[0])
        lim = lo[j] if q[k, j] < lo[j] else hi[j]
        raise PathError(f"the path leaves joint {j + 1}'s range at s = {dense[k]:.4f}: q{j + 1} = {q[k, j]:.4f} rad, "
                        f"limit {lim:.4f} rad")

