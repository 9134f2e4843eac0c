"""Shared pieces of the controller strategies: thesis PD gains, config checks."""

from __future__ import annotations

import numpy as np

from testbed.errors import ConfigError
from testbed.reference.trajectory import Reference

# Thesis eq. (2.25) / Sec. 4.3: decentralized PD gains, motor side.
K_P = (4.4717, 4.0786, 0.8297, 1.4449, 0.0399, 0.1415)  # Nm/rad
K_V = (0.4255, 0.3910, 0.0810, 0.0622, 0.0025, 0.0069)  # Nm s/rad


def check_reference(ref: Reference, name: str, n: int) -> None:
    """A controller needs at least two ticks of an n-joint reference."""
    if len(ref) < 2:
        raise ConfigError(f"{name}: reference shorter than 2 ticks ({len(ref)})")
    if ref.theta_d.shape[1] != n:
        raise ConfigError(f"{name}: reference has {ref.theta_d.shape[1]} joints, the robot {n}")


def diag_gain(name: str, value: tuple[float, ...], n: int = 6) -> np.ndarray:
    """A diagonal gain as a vector, checked finite, non-negative and of length ``n``."""
    v = np.asarray(value, dtype=float)
    if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ConfigError(f"{name} must be {n} finite non-negative values, got {value!r}")
    return v


def check_choices(cfg: object, choices: dict[str, tuple]) -> None:
    """Raise :class:`ConfigError` if a field of ``cfg`` is not one of its allowed values."""
    for name, allowed in choices.items():
        v = getattr(cfg, name)
        if v not in allowed:
            raise ConfigError(f"{name} must be one of {allowed}, got {v!r}")


def check_positive(cfg: object, names: tuple[str, ...]) -> None:
    """Raise :class:`ConfigError` unless each named field of ``cfg`` is a finite positive number."""
    for name in names:
        v = getattr(cfg, name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not (
                np.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a finite positive number, got {v!r}")


FEEDFORWARD = ("hold", "sample")


def feedforward(ref: Reference, kind: str) -> np.ndarray:
    """Feedforward torques, shape (K, 6): ``hold`` (mid-tick, default) or ``sample`` (``u_d``)."""
    if kind not in FEEDFORWARD:
        raise ConfigError(f"feedforward must be one of {FEEDFORWARD}, got {kind!r}")
    return ref.u_hold if kind == "hold" else ref.u_d


VELOCITY = ("difference", "exact")


def velocity_reference(ref: Reference, kind: str) -> np.ndarray:
    """Reference speed matching the servo's speed signal, shape (K, 6), rad/s.

    ``difference``: encoder backward difference (default plant), compared with
    :attr:`Reference.dtheta_diff`; ``exact``: true speed, compared with ``dtheta_d``.
    """
    if kind not in VELOCITY:
        raise ConfigError(f"velocity must be one of {VELOCITY}, got {kind!r}")
    return ref.dtheta_diff if kind == "difference" else ref.dtheta_d


COUPLING = ("full", "diagonal", "blocks")
GAINS = ("sigma", "diagonal")
# the enumerated options every MIMO tracker's config shares
MIMO_CHOICES = {"coupling": COUPLING, "gains": GAINS, "feedforward": FEEDFORWARD, "velocity": VELOCITY}
ARM = 3  # joints 1..3 form the arm, 4..n the wrist (coupling="blocks")


def coupling_mask(kind: str, n: int) -> np.ndarray:
    """Which entries of an (n, n) gain block are applied, as 0/1, shape (n, n).

    ``full``: all; ``diagonal``: each joint's own error only; ``blocks``: arm (joints 1-3)
    and wrist (4-n) apart, no gain from one to the other.
    """
    if kind not in COUPLING:
        raise ConfigError(f"coupling must be one of {COUPLING}, got {kind!r}")
    if kind == "full":
        return np.ones((n, n))
    if kind == "diagonal":
        return np.eye(n)
    m = np.zeros((n, n))
    m[:ARM, :ARM] = 1.0
    m[ARM:, ARM:] = 1.0
    return m


Q2_FLOOR = 1e-12  # lower limit of a speed weight (diagonal gains): the gain's own floor is reached


def diagonal_weights(A: np.ndarray, B: np.ndarray, R: np.ndarray, K_P: np.ndarray, K_V: np.ndarray,
                     iterations: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Bryson state weights whose continuous LQR at ``(A, B)`` has PID's diagonal gains.

    With the torque weight ``R`` (n,) fixed, the position and speed weights are updated by
    ``Q1_i <- Q1_i (K_P,i / K_pos,ii)^2``, ``Q2_i <- Q2_i (K_V,i / K_vel,ii)^2`` (the gains grow
    like the square root of their weight) until the diagonals match to 1e-7. An LQR's speed
    gain has a floor for a given position gain (about ``sqrt(2 J K_pos)`` for a double
    integrator of inertia ``J``); where PID's ``K_V`` lies below it, the speed weight stops at
    :data:`Q2_FLOOR` and that joint's speed gain stays at the floor, above ``K_V``.

    Returns
    -------
    Q1, Q2 : ndarray, shape (n,)
    """
    from scipy.linalg import solve_continuous_are

    n = len(K_P)
    Q1 = R * K_P**2  # the decoupled double integrator's k_pos = sqrt(q1 / r)
    Q2 = np.maximum(R * K_V**2, Q2_FLOOR)
    for _ in range(iterations):
        P = solve_continuous_are(A, B, np.diag(np.r_[Q1, Q2]), np.diag(R))
        K = (B.T @ P) / R[:, None]
        kp, kv = np.diag(K[:, :n]), np.diag(K[:, n:])
        at_floor = (Q2 <= Q2_FLOOR) & (kv > K_V)
        if np.all(np.abs(kp / K_P - 1) < 1e-7) and np.all((np.abs(kv / np.maximum(K_V, 1e-300) - 1) < 1e-7)
                                                          | at_floor):
            break
        Q1 = Q1 * (K_P / kp) ** 2
        Q2 = np.maximum(Q2 * (K_V / np.maximum(kv, 1e-300)) ** 2, Q2_FLOOR)
    return Q1, Q2
