"""The identification's prior: ``models/m16ib/prior.json``, every identified parameter's round-1 estimate with
its physical bounds and their sources, read and checked here.

``identify`` starts from this file, never from the model file, so writing the model does not move
the prior, the start or the bounds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from testbed.config import NON_NEGATIVE, POSITIVE, Bound, require, require_array
from testbed.errors import ConfigError

DEFAULT_PRIOR = Path(__file__).resolve().parents[2] / "models" / "m16ib" / "prior.json"


@dataclass(frozen=True)
class PriorParam:
    """One parameter of the prior.

    Attributes
    ----------
    name : str
        ``link2.mass``, ``link2.com_x``, ``link2.sigma_x``, ``payload.yaw``, ``theta3.J_m``,
        ``q1.viscous``, ``q1.coulomb``, ``spring4.K``.
    value, lo, hi : float
        Prior value and bounds, in ``unit``.
    unit, source : str
    log : bool
        Fitted in log scale (a positive quantity).
    """

    name: str
    value: float
    lo: float
    hi: float
    unit: str
    source: str
    log: bool


@dataclass(frozen=True)
class Range:
    """A fixed value with its range and source (the damping ratio, the arm mass)."""

    value: float
    lo: float
    hi: float
    source: str


@dataclass(frozen=True)
class Prior:
    """The prior file: parameters, the spring damping ratio, the arm-mass range, the friction split."""

    path: Path
    params: tuple[PriorParam, ...]
    damping_ratio: Range
    arm_mass: Range
    link_share_viscous: np.ndarray
    link_share_coulomb: np.ndarray

    def __getitem__(self, name: str) -> PriorParam:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> list[str]:
        """Parameter names in the prior's order."""
        return [p.name for p in self.params]

    def values(self, names: list[str] | None = None) -> np.ndarray:
        """Prior values of ``names`` (default all), shape (P,)."""
        return np.array([self[n].value for n in (names or self.names)], dtype=float)


LINEAR = ("com_x", "com_y", "com_z", "yaw")  # parameters fitted in linear scale (they can be zero or negative)


def _number(v: object, what: str) -> float:
    return require(v, what)


def load_prior(path: str | Path | None = None) -> Prior:
    """Read and check a prior file (default ``models/m16ib/prior.json``).

    Raises :class:`ConfigError` in one line naming the entry for a missing file, a missing or empty
    source, a non-finite number, a bound that excludes the prior value, or a positive quantity
    with a bound at or below zero.
    """
    p = Path(path) if path is not None else DEFAULT_PRIOR
    if not p.is_file():
        raise ConfigError(f"prior file not found: {p}")
    try:
        data = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"cannot read prior file {p}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("parameters"), list):
        raise ConfigError(f"prior file {p} must hold an object with a 'parameters' list")
    params = []
    seen = set()
    for k, e in enumerate(data["parameters"]):
        if not isinstance(e, dict):
            raise ConfigError(f"prior file {p}: parameter {k + 1} is not an object")
        name = e.get("name")
        if not isinstance(name, str) or not name:
            raise ConfigError(f"prior file {p}: parameter {k + 1} has no name")
        if name in seen:
            raise ConfigError(f"prior file {p}: parameter {name} appears twice")
        seen.add(name)
        src = e.get("source")
        if not isinstance(src, str) or not src.strip():
            raise ConfigError(f"prior file {p}: parameter {name} has no source")
        v, lo, hi = (_number(e.get(f), f"prior {name}.{f}") for f in ("value", "lo", "hi"))
        if not lo <= v <= hi:
            raise ConfigError(f"prior file {p}: parameter {name}'s bounds [{lo:g}, {hi:g}] exclude its prior "
                              f"value {v:g}")
        log = not name.endswith(LINEAR)
        if log:  # a positive quantity, fitted in log scale
            require(lo, f"prior file {p}: parameter {name}'s lower bound (a positive quantity)", POSITIVE)
        params.append(PriorParam(name, v, lo, hi, str(e.get("unit", "")), src.strip(), log))
    ranges = {}
    for key in ("damping_ratio", "arm_mass"):
        e = data.get(key)
        if not isinstance(e, dict):
            raise ConfigError(f"prior file {p} lacks the entry {key!r}")
        src = e.get("source")
        if not isinstance(src, str) or not src.strip():
            raise ConfigError(f"prior file {p}: {key} has no source")
        lo, hi = _number(e.get("lo"), f"prior {key}.lo"), _number(e.get("hi"), f"prior {key}.hi")
        v = _number(e.get("value", 0.5 * (lo + hi)), f"prior {key}.value")
        require(lo, f"prior file {p}: {key}.lo", NON_NEGATIVE)
        if not lo <= v <= hi:
            raise ConfigError(f"prior file {p}: {key}'s range [{lo:g}, {hi:g}] must hold {v:g}")
        ranges[key] = Range(v, lo, hi, src.strip())
    share = data.get("friction_link_share")
    if not isinstance(share, dict) or not str(share.get("source", "")).strip():
        raise ConfigError(f"prior file {p}: friction_link_share needs 'viscous', 'coulomb' and a source")
    sv, sc = (require_array(share.get(k), f"prior file {p}: friction_link_share.{k} (per joint)", Bound(0.0, 1.0),
                            (None,)) for k in ("viscous", "coulomb"))
    if sv.shape != sc.shape:
        raise ConfigError(f"prior file {p}: friction_link_share's viscous and coulomb differ in length")
    return Prior(p, tuple(params), ranges["damping_ratio"], ranges["arm_mass"], sv, sc)
