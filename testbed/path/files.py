"""A user's path from a file: joint waypoints (rad), or TCP waypoints (m, rad) through the IK.

Joint waypoints, splined like :meth:`JointPath.from_samples`:

- ``.csv``: one row of n joint angles (link side, rad) per waypoint, comma separated; one header
  line (any text that is not numbers, and not a TCP header) is allowed. ``s`` is the normalized
  cumulative joint-space chord length (so waypoints far apart get more of the path).
- ``.npz``: ``q`` (N, n) rad and, optionally, ``s`` (N,) rising strictly from 0 to 1; no pickle.

TCP waypoints (the thesis's way, Sec. 2.5: a Cartesian path through the IK):

- ``.csv`` whose header line is ``x,y,z`` (positions in m, world frame; the tool keeps its home
  orientation) or ``x,y,z,psi,theta,phi`` (plus ZYX Euler angles in rad of the tool frame in the
  world frame, ``R = Rz(psi) Ry(theta) Rx(phi)``);
- ``.npz`` with ``p`` (N, 3) m and, optionally, ``euler`` (N, 3) rad and ``s`` (N,).

The waypoints are splined in Cartesian space (:class:`~testbed.path.cartesian.CartesianPath`;
``s`` by default the chord length of the positions plus :data:`ORIENTATION_LENGTH` per radian of
tool rotation), and the IK (:func:`~testbed.path.cartesian.solve_ik`, starting from the home
configuration, one branch kept by warm starts) is solved at :data:`IK_SAMPLES` points and at every
waypoint, so the joint path passes through each waypoint's IK solution exactly.

The path is checked against the robot: the joint count, the joint ranges (between the waypoints
too), that every TCP waypoint is reachable, and that it moves; what the planner then finds
infeasible it says itself.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from testbed.config import require_array
from testbed.errors import PathError
from testbed.path.joint import MIN_SAMPLES, JointPath

ORIENTATION_LENGTH = 0.1  # m of path per rad of tool rotation in a TCP file's default s (a 0.1 m lever)
TCP_HEADERS = (("x", "y", "z"), ("x", "y", "z", "psi", "theta", "phi"))

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path.cartesian import CartesianPath, Unreachable  # noqa: F401 - annotations

SUFFIXES = (".csv", ".npz")


def _read_csv(p: Path) -> tuple[np.ndarray, tuple[str, ...] | None]:
    """The rows of numbers of a CSV file, and its header's column names (lower case) if it has one."""
    header = None
    try:
        lines = [ln.strip() for ln in p.read_text().splitlines() if ln.strip()]
    except (OSError, UnicodeDecodeError) as exc:
        raise PathError(f"cannot read path file {p}: {exc}") from None
    rows = []
    for i, ln in enumerate(lines):
        parts = [x.strip() for x in ln.split(",")]
        try:
            rows.append([float(x) for x in parts])
        except ValueError:
            if i == 0 and not rows:
                header = tuple(x.lower() for x in parts)
                continue  # a header line
            raise PathError(f"path file {p}, line {i + 1}: not a row of numbers: {ln[:60]!r}") from None
    if not rows:
        raise PathError(f"path file {p} holds no waypoints")
    widths = {len(r) for r in rows}
    if len(widths) != 1:
        raise PathError(f"path file {p}: rows have different numbers of values ({sorted(widths)})")
    return np.array(rows, dtype=float), header


def _normalized_arc(d: np.ndarray, what: str, tol: float = 0.0) -> np.ndarray:
    """``s`` (N,) from the lengths ``d`` (N-1,) between successive waypoints; a length ``<= tol`` is refused."""
    if np.any(d <= tol):
        k = int(np.argmax(d <= tol))
        raise PathError(f"{what} {k + 1} and {k + 2} are equal: a path must move between waypoints")
    s = np.concatenate([[0.0], np.cumsum(d)])
    return s / s[-1]


def _check_finite(p: Path, v: np.ndarray, column: str) -> None:
    """Refuse the first non-finite entry of the waypoint table ``v`` (N, k), naming waypoint and ``column`` j."""
    require_array(v, f"path file {p}", error=PathError, axes=("waypoint", column))


def chord_s(q: np.ndarray) -> np.ndarray:
    """Normalized cumulative chord length of waypoints ``q`` (N, n) in joint space, (N,)."""
    return _normalized_arc(np.linalg.norm(np.diff(q, axis=0), axis=1), "waypoints")


def load_path(file: str | Path, robot: Robot) -> JointPath:
    """The joint path of a waypoint file (joint or TCP waypoints, see the module), checked against ``robot``.

    Raises
    ------
    PathError
        Missing or unreadable file, wrong suffix, NaN, wrong joint count, too few waypoints,
        repeated waypoints, a waypoint (or the spline between them) outside a joint's range, a TCP
        waypoint the IK cannot reach, a TCP header other than ``x,y,z[,psi,theta,phi]``.
    """
    p = Path(file)
    if p.suffix.lower() not in SUFFIXES:
        raise PathError(f"path file {p}: expected a .csv or .npz file")
    if not p.is_file():
        raise PathError(f"path file not found: {p}")
    s = None
    if p.suffix.lower() == ".csv":
        q, header = _read_csv(p)
        if header is not None and header[:3] == ("x", "y", "z"):
            if header not in TCP_HEADERS:
                raise PathError(f"path file {p}: a TCP file's header is x,y,z or x,y,z,psi,theta,phi, got "
                                f"{','.join(header)}")
            if q.shape[1] != len(header):
                raise PathError(f"path file {p}: the header names {len(header)} columns, the rows have {q.shape[1]}")
            return load_tcp(p, robot, q[:, :3], q[:, 3:] if q.shape[1] == len(TCP_HEADERS[1]) else None)
    else:
        with open(p, "rb") as fh:
            if fh.read(4) != b"PK\x03\x04":  # an .npz is a zip archive of .npy arrays
                raise PathError(f"path file {p} is not an .npz archive: a path file is a .csv table or an .npz "
                                "with 'q' (joint waypoints) or 'p' (TCP waypoints)")
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: np.asarray(z[k], dtype=float) for k in z.files if k in ("q", "s", "p", "euler")}
                files = z.files
        except (OSError, ValueError) as exc:
            raise PathError(f"cannot read path file {p}: {exc}") from None
        if "p" in arrays and "q" in arrays:
            raise PathError(f"path file {p} has both 'q' (joint waypoints) and 'p' (TCP waypoints): keep one")
        if "p" in arrays:
            return load_tcp(p, robot, arrays["p"], arrays.get("euler"), arrays.get("s"))
        if "q" not in arrays:
            raise PathError(f"path file {p} has no array 'q' (joint waypoints, (N, n) rad) or 'p' (TCP waypoints, "
                            f"(N, 3) m); it has {files}")
        q, s = arrays["q"], arrays.get("s")
    if q.ndim != 2:
        raise PathError(f"path file {p}: waypoints must be a table (N, n), got shape {q.shape}")
    if q.shape[1] != robot.n:
        raise PathError(f"path file {p}: waypoints have {q.shape[1]} joint values, the robot has {robot.n} joints")
    if len(q) < MIN_SAMPLES:
        raise PathError(f"path file {p}: a path needs at least {MIN_SAMPLES} waypoints, got {len(q)}")
    _check_finite(p, q, "joint")
    lo, hi = robot.q_range[:, 0], robot.q_range[:, 1]
    out = (q < lo) | (q > hi)
    if out.any():
        k, j = (int(v) for v in np.argwhere(out)[0])
        raise PathError(f"path file {p}: waypoint {k + 1} puts joint {j + 1} at {q[k, j]:.4f} rad, outside its range "
                        f"[{lo[j]:.4f}, {hi[j]:.4f}] rad")
    if s is None:
        s = chord_s(q)
    elif s.shape != (len(q),):
        raise PathError(f"path file {p}: s must have shape ({len(q)},), got {s.shape}")
    try:
        path = JointPath.from_samples(s, q)
    except PathError as exc:
        raise PathError(f"path file {p}: {exc}") from None
    dense = path.h(np.linspace(0.0, 1.0, 20 * len(q)))
    out = (dense < lo - 1e-12) | (dense > hi + 1e-12)
    if out.any():
        k, j = (int(v) for v in np.argwhere(out)[0])
        raise PathError(f"path file {p}: the spline through the waypoints overshoots joint {j + 1}'s range "
                        f"({dense[k, j]:.4f} rad, range [{lo[j]:.4f}, {hi[j]:.4f}]); add waypoints or move them "
                        "away from the limit")
    return path


def _finite_table(p: Path, name: str, v: np.ndarray, cols: int, unit: str) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if v.ndim != 2 or v.shape[1] != cols:
        raise PathError(f"path file {p}: {name} must be a table (N, {cols}) in {unit}, got shape {v.shape}")
    _check_finite(p, v, f"{name} column")
    return v


def tcp_chord_s(pos: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Default ``s`` of TCP waypoints: chord length of the positions plus :data:`ORIENTATION_LENGTH` per
    radian of rotation between successive tool frames, normalized, (N,)."""
    from scipy.spatial.transform import Rotation

    turn = Rotation.from_matrix(np.einsum("kji,kjl->kil", R[:-1], R[1:])).magnitude()  # R_k^T R_{k+1}
    d = np.linalg.norm(np.diff(pos, axis=0), axis=1) + ORIENTATION_LENGTH * turn
    # equal rotations give a product R_k^T R_{k+1} a rounding-noise angle (1e-16), not exactly 0
    return _normalized_arc(d, "TCP waypoints", tol=1e-12)


def load_tcp(file: str | Path, robot: Robot, pos: np.ndarray, euler: np.ndarray | None = None,
             s: np.ndarray | None = None) -> JointPath:
    """The joint path through the IK of TCP waypoints ``pos`` (N, 3) m and ZYX ``euler`` (N, 3) rad.

    Without ``euler`` the tool keeps its home orientation. The IK is solved at :data:`IK_SAMPLES`
    uniform values of ``s`` and at every waypoint (samples closer than a quarter spacing to a
    waypoint are dropped), so ``h(s_k)`` is the IK solution of waypoint ``k``.

    Raises
    ------
    PathError
        Wrong shapes, NaN, too few or repeated waypoints, ``s`` not rising from 0 to 1, a waypoint
        (or a point between them) the IK cannot reach or reaches outside the joint ranges.
    """
    from scipy.spatial.transform import Rotation

    from testbed.path.cartesian import IK_SAMPLES, CartesianPath, Unreachable, solve_ik

    p = Path(file)
    pos = _finite_table(p, "p", pos, 3, "m")
    if len(pos) < MIN_SAMPLES:
        raise PathError(f"path file {p}: a path needs at least {MIN_SAMPLES} waypoints, got {len(pos)}")
    if euler is None:
        R_base = robot.rigid.frame_pose(robot.home_q, "tcp")[1]
        euler = np.zeros_like(pos)
    else:
        R_base = np.eye(3)
        euler = _finite_table(p, "euler", euler, 3, "rad")
        big = np.abs(euler) > 2 * np.pi  # a ZYX angle needs no more than a turn: degrees, not radians
        if big.any():
            k, j = (int(x) for x in np.argwhere(big)[0])
            raise PathError(f"path file {p}: waypoint {k + 1}, euler column {j + 1} is {euler[k, j]:g}: the angles "
                            "are in rad (|angle| <= 2 pi); degrees?")
        euler = np.unwrap(euler, axis=0)
        if euler.shape != pos.shape:
            raise PathError(f"path file {p}: euler has {len(euler)} rows, p has {len(pos)}")
    R = R_base[None] @ Rotation.from_euler("ZYX", euler).as_matrix()
    if s is None:
        s = tcp_chord_s(pos, R)
    elif np.shape(s) != (len(pos),):
        raise PathError(f"path file {p}: s must have shape ({len(pos)},), got {np.shape(s)}")
    try:
        cart = CartesianPath(np.asarray(s, float), pos, euler, R_base)
        grid = np.linspace(0.0, 1.0, IK_SAMPLES)
        near = np.min(np.abs(grid[:, None] - cart.s_ctrl[None, :]), axis=1) < 0.25 / (IK_SAMPLES - 1)
        s_ik = np.union1d(grid[~near], cart.s_ctrl)
        pose_p, pose_R = cart.pose(s_ik)
    except PathError as exc:
        raise PathError(f"path file {p}: {exc}") from None
    try:
        q = solve_ik(robot, pose_p, pose_R, robot.home_q, s_ik)
    except Unreachable as exc:
        raise PathError(f"path file {p}: {unreached(robot, cart, s_ik, exc)}") from None
    try:
        path = JointPath.from_samples(s_ik, q)
    except PathError as exc:
        raise PathError(f"path file {p}: {exc}") from None
    return path


def unreached(robot: Robot, cart: CartesianPath, s_ik: np.ndarray, exc: Unreachable) -> str:
    """What the IK could not reach, in the user's terms: the first waypoint the IK cannot reach on its own
    (from home), else the waypoints between which the path leaves the reach (the sample's ``s`` named too)."""
    from testbed.path.cartesian import Unreachable, solve_ik

    pos, rot = cart.pose(cart.s_ctrl)
    for k in range(len(cart.s_ctrl)):
        try:
            solve_ik(robot, pos[k : k + 1], rot[k : k + 1], robot.home_q)
        except Unreachable as own:
            return (f"waypoint {k + 1} at TCP ({pos[k][0]:.3f}, {pos[k][1]:.3f}, {pos[k][2]:.3f}) m cannot be "
                    f"reached: {own.why}")
    s = float(s_ik[exc.k])
    j = int(np.clip(np.searchsorted(cart.s_ctrl, s, side="right"), 1, len(cart.s_ctrl) - 1))
    return f"between waypoints {j} and {j + 1}, the spline through them leaves the reach: {exc}"
