"""Shared pieces of the controller strategies: thesis PD gains, config checks."""

from __future__ import annotations

import numpy as np

from testbed.errors import ConfigError
from testbed.trajectory import Reference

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
