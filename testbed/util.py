"""Small numeric helpers shared by planners, controllers and the plant."""

from __future__ import annotations

import numpy as np

from testbed.config import POSITIVE, Bound, require_array
from testbed.errors import ConfigError


def satur(x: np.ndarray, eta: float) -> np.ndarray:
    r"""Smooth sign, thesis eq. (4.24).

    .. math:: \mathrm{satur}(x) = (\tan^{-1}(\eta x) - \tan^{-1}(-\eta x)) / \pi
    """
    return 2.0 / np.pi * np.arctan(eta * np.asarray(x))


def dsatur(x: np.ndarray, eta: float) -> np.ndarray:
    """Derivative of :func:`satur` with respect to ``x``."""
    x = np.asarray(x)
    return 2.0 / np.pi * eta / (1.0 + (eta * x) ** 2)


def check_psd(name: str, W: np.ndarray, strict: bool = False) -> np.ndarray:
    """Check that ``W`` is a symmetric positive (semi)definite matrix.

    Parameters
    ----------
    name : str
        Used in the error message.
    W : ndarray, shape (n, n)
    strict : bool
        Require positive definite instead of semidefinite.
    """
    W = require_array(W, name)
    if W.ndim != 2 or W.shape[0] != W.shape[1]:
        raise ConfigError(f"{name} must be a square matrix, got shape {W.shape}")
    if not np.allclose(W, W.T, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise ConfigError(f"{name} is not symmetric")
    lam = np.linalg.eigvalsh(W).min()
    floor = POSITIVE if strict else Bound(-1e-12 * max(1.0, np.abs(W).max()))  # rounding of a PSD matrix
    if not floor.holds(lam):
        kind = "positive definite" if strict else "positive semidefinite"
        raise ConfigError(f"{name} is not {kind}: smallest eigenvalue {lam:.3g}")
    return W


def jsonable(obj: object) -> object:
    """``obj`` with numpy arrays and scalars turned into lists and Python numbers (for JSON)."""
    if isinstance(obj, dict):
        return {k: jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    return obj
