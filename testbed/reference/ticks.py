"""The 1 kHz motor-side reference the controllers track (``Reference``), saved and loaded as ``.npz``."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from testbed.config import NON_NEGATIVE, POSITIVE, Bound, require, require_array
from testbed.errors import TrajectoryError

TS_DEFAULT = 1e-3  # servo period, s (thesis: 1 kHz)
HOLD_S = 0.5  # hold after t_f, s (thesis experiments: brakes engage 0.5 s later)


def _frozen(v: np.ndarray) -> np.ndarray:
    """A read-only float copy of ``v`` (callers keep their own arrays writable)."""
    out = np.array(v, dtype=float)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class Reference:
    """A reference uniformly sampled at ``Ts``, motor side.

    Attributes
    ----------
    Ts : float
        Servo period, s.
    t : ndarray, shape (n_ticks,)
        Sample times, s.
    theta_d, dtheta_d, ddtheta_d : ndarray, shape (n_ticks, n)
        Motor angle (rad), speed (rad/s), acceleration (rad/s^2).
    u_d : ndarray, shape (n_ticks, n)
        Motor torque at the sample times, Nm: the rigid model's inverse dynamics of
        ``(theta_d, dtheta_d, ddtheta_d)`` with full friction, so the reference is exactly
        dynamically consistent with the controllers' model.

    What is guaranteed. For a reference sampled from a :class:`Plan` whose planner had
    ``servo_period = Ts`` (the default) and modelled full friction (the default):
    ``|u_d|`` and ``|u_hold|`` stay within ``(1 + 1e-6) u_max`` at every moving tick, the
    final partial tick included (the planner checks these very samples and repairs the
    plan until they do), and for the acceleration variants ``|ddq|`` at every tick stays
    within ``qdd_max`` times the larger profile value of the grid segment it falls in. With
    ``servo_period=None`` the limits hold at the grid points only (for a plan of reading
    ``"linear"``, by reachability: on both sides of each grid point, with the pseudo-acceleration
    of the segment on that side); with a plan that
    models less friction, ``u_d`` (full friction) may exceed them. The hold samples carry
    the gravity torque of the final pose.
    u_hold : ndarray, shape (n_ticks, n)
        Feedforward to hold over tick k, Nm: the same inverse dynamics at mid-tick
        ``t_k + Ts/2``. A servo holds its torque for the whole period, so commanding
        ``u_d(t_k)`` lags the plan by half a tick; the mid-tick value is the
        period's torque to second order. On the exact rigid plant it cuts the PID
        tracking error about 40-fold (tests/test_testbed/test_sim.py).
    q_d : ndarray, shape (n_ticks, n)
        Link-side reference, rad.
    H : int
        Number of samples that belong to the moving trajectory (``t < t_f``);
        samples ``H..K-1`` hold the final pose.
    """

    Ts: float
    t: np.ndarray
    theta_d: np.ndarray
    dtheta_d: np.ndarray
    ddtheta_d: np.ndarray
    u_d: np.ndarray
    u_hold: np.ndarray
    q_d: np.ndarray
    H: int

    def __post_init__(self) -> None:
        K = len(self.t)
        if K < 2:
            raise TrajectoryError(f"a reference needs at least 2 ticks, got {K}")
        require(self.Ts, "servo period Ts (s)", POSITIVE, error=TrajectoryError)
        object.__setattr__(self, "t", _frozen(self.t))
        for name in ("theta_d", "dtheta_d", "ddtheta_d", "u_d", "u_hold", "q_d"):
            v = np.asarray(getattr(self, name))
            if v.ndim != 2 or v.shape[0] != K:
                raise TrajectoryError(f"reference {name} must have shape ({K}, n), got {v.shape}")
            require_array(v, f"reference {name} (ticks x joints)", error=TrajectoryError)
            # a reference is shared by the controllers built on it: its arrays are read-only copies
            object.__setattr__(self, name, _frozen(v))
        require(self.H, "H (ticks of the motion)", Bound(1.0, K, integer=True), error=TrajectoryError)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def dtheta_diff(self) -> np.ndarray:
        """Reference speed as the servo forms it: ``(theta_d[k] - theta_d[k-1]) / Ts``, (n_ticks, n).

        The encoder speed of a real servo is a backward difference, which estimates the
        speed half a tick earlier; comparing it with this difference of position
        commands (the usual velocity feed-forward of industrial drives) removes the
        half-tick bias ``Ts/2 * ddtheta_d`` that ``dtheta_d`` would leave in the error.
        """
        out = np.zeros_like(self.theta_d)
        out[1:] = np.diff(self.theta_d, axis=0) / self.Ts
        return out

    @property
    def x_d(self) -> np.ndarray:
        """State reference ``(theta_d, dtheta_d)``, shape (n_ticks, 12)."""
        return np.hstack([self.theta_d, self.dtheta_d])

    # ---- files -------------------------------------------------------------------------
    ARRAYS = ("t", "theta_d", "dtheta_d", "ddtheta_d", "u_d", "u_hold", "q_d")

    def save(self, path: str | Path) -> Path:
        """Write the reference to ``path`` (``.npz``, no pickle; atomically); returns the file."""
        from testbed.artifacts import atomic_path, check_writable

        target = check_writable(path, "reference file", (".npz",))
        meta = json.dumps({"Ts": self.Ts, "H": int(self.H)})
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, meta=np.array(meta), **{k: getattr(self, k) for k in self.ARRAYS})
        return target

    @classmethod
    def load(cls, path: str | Path) -> Reference:
        """Read a reference written by :meth:`save` (checked like any new reference)."""
        data = read_npz(path, ("meta", *cls.ARRAYS), "reference")
        meta = json.loads(str(data.pop("meta")))
        return cls(Ts=float(meta["Ts"]), H=int(meta["H"]), **data)


def check_sampling(Ts: float, hold: float) -> None:
    """Raise :class:`TrajectoryError` unless the servo period is positive and the hold non-negative, s."""
    require(Ts, "servo period Ts (a time in s)", POSITIVE, error=TrajectoryError)
    require(hold, "hold (a time in s)", NON_NEGATIVE, error=TrajectoryError)


def read_npz(path: str | Path, keys: tuple[str, ...], what: str) -> dict[str, np.ndarray]:
    """The arrays ``keys`` of an ``.npz`` file (no pickle), or a :class:`TrajectoryError`."""
    p = Path(path)
    if not p.is_file():
        raise TrajectoryError(f"{what} file not found: {p}")
    with open(p, "rb") as fh:
        magic = fh.read(4)
    if magic != b"PK\x03\x04":  # an .npz is a zip archive of .npy arrays
        raise TrajectoryError(f"{p} is not a {what} file: a {what} file is the .npz archive that {what}.save() "
                              f"writes ({'testbed plan --out FILE.npz' if what == 'plan' else 'numpy arrays'}), "
                              "not a text, CSV or pickle file")
    try:
        with np.load(p, allow_pickle=False) as z:
            missing = [k for k in keys if k not in z.files]
            if missing:
                raise TrajectoryError(f"{what} file {p} lacks {', '.join(missing)}: not written by {what}.save()")
            return {k: z[k] for k in keys}
    except (OSError, ValueError) as exc:
        raise TrajectoryError(f"cannot read {what} file {p}: {exc}") from None

