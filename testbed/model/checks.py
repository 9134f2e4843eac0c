"""Physical checks of a model file's numbers, before MuJoCo compiles it (MuJoCo clamps a negative mass
to zero and accepts NaN in places where the rigid twin later fails without naming the input).

Every numeric attribute must be finite; masses, inertias, gear ratios and limits must have the sign
physics gives them; the drive data the compiled model yields (gears, torque limits, rated speeds,
spring stiffness) is checked again after compilation, by :func:`check_drive`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from testbed.config import FINITE, NEGATIVE, NON_NEGATIVE, POSITIVE, Bound
from testbed.errors import ModelError
from testbed.model.model_error import FACTOR_RANGE

MASS_MAX = 1e5  # kg: a heavier body is a unit error (the M-16iB's moving arm is about 200 kg)
NON_NUMERIC = {"name", "joint", "site", "objname", "objtype", "type", "model", "angle", "autolimits", "integrator",
               "contact", "file", "class", "childclass", "tendon", "body", "coordinate", "inertiafromgeom",
               "meshdir", "texturedir", "mesh", "material", "texture", "actuator", "sensor", "body1", "body2",
               "target", "mode", "limited", "ctrllimited", "forcelimited", "actuatorfrclimited", "actlimited",
               "group", "mocap", "euler", "eulerseq", "user", "gravcomp", "solver", "jacobian", "cone"}


_PARENT: dict[ET.Element, ET.Element] = {}


def _where(el: ET.Element, attr: str) -> str:
    """``<tag name='..'> attr``, with the enclosing body's name for an unnamed element (an inertial)."""
    name = el.get("name")
    if not name and el in _PARENT and _PARENT[el].get("name"):
        return f"body {_PARENT[el].get('name')!r} <{el.tag}> {attr}"
    return f"<{el.tag}{f' name={name!r}' if name else ''}> {attr}"


def _numbers(el: ET.Element, attr: str) -> list[float] | None:
    """The attribute's numbers, or None when it is not numeric text."""
    parts = el.get(attr, "").split()
    try:
        return [float(p) for p in parts]
    except ValueError:
        return None


def parse(path: Path) -> ET.Element:
    """Parse the XML, with the parser's own line and column in the error (MuJoCo's message may be empty)."""
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ModelError(f"cannot load model {path}: XML parse error: {exc}") from None
    except OSError as exc:
        raise ModelError(f"cannot read model {path}: {exc.strerror or exc}") from None


def check_values(path: Path, root: ET.Element | None = None) -> None:
    """Raise :class:`ModelError` naming the element, the attribute and the value for the first
    non-finite number or physically impossible value in the model file ``path`` (its element tree ``root``
    where given: the file with its identified values, :mod:`testbed.model.overlay`)."""
    root = parse(path) if root is None else root
    _PARENT.clear()
    _PARENT.update({c: p for p in root.iter() for c in p})
    for el in root.iter():
        for attr, text in el.attrib.items():
            if attr in NON_NUMERIC:
                continue
            vals = _numbers(el, attr)
            if vals is None:
                continue
            if not all(FINITE.holds(v) for v in vals):
                raise ModelError(f"model {path}: {_where(el, attr)}={text!r} is not finite")
        _check_element(path, el)
    _check_numerics(path, {e.get("name", ""): _numbers(e, "data") or [] for e in root.iter("numeric")})


# the identification's numerics: (name, lowest, upper bound excluded or None, whether the lowest is allowed);
# lo/hi pairs are checked too. Delta's factors: testbed.model.model_error.FACTOR_RANGE, open at both ends.
_F_LO, _F_HI = FACTOR_RANGE
BOUNDED_NUMERICS = (("delta_payload", _F_LO, _F_HI, False), ("delta_links", _F_LO, _F_HI, False),
                    ("delta_friction", _F_LO, _F_HI, False), ("ki_scale", 0.0, None, False),
                    ("damping_ratio", 0.0, None, True),
                    ("stiffness", 0.0, None, True))


def _check_numerics(path: Path, num: dict[str, list[float]]) -> None:
    """The ``<custom>`` numbers of the identification: model-error factors inside ``FACTOR_RANGE`` (a factor of -1
    is a 100 % error: no mass), damping ratios and stiffness intervals non-negative, every ``_lo`` <= value <=
    ``_hi``."""
    def bad(name: str, v: list[float], why: str) -> ModelError:
        shown = v[0] if len(v) == 1 else v
        return ModelError(f"model {path}: <numeric name={name!r}> data={shown!r} {why}")

    for base, low, high, closed in BOUNDED_NUMERICS:
        for name in (base, f"{base}_lo", f"{base}_hi"):
            v = num.get(name)
            if v is None:
                continue
            if not v:
                raise bad(name, v, "has no value")
            if (min(v) < low if closed else min(v) <= low) or (high is not None and max(v) >= high):
                rng = (f"{'[' if closed else '('}{low:g}, {high:g})" if high is not None else f">= {low:g}")
                raise bad(name, v, f"must lie in {rng}")
        lo, hi, v = num.get(f"{base}_lo"), num.get(f"{base}_hi"), num.get(base)
        if lo is not None and hi is not None:
            if len(lo) != len(hi) or any(a > b for a, b in zip(lo, hi)):
                raise bad(f"{base}_lo", lo, f"must not exceed {base}_hi = {hi if len(hi) > 1 else hi[0]!r}")
            if v is not None and len(v) == len(lo) and any(not a <= x <= b for a, x, b in zip(lo, v, hi)):
                raise bad(base, v, f"must lie in its interval [{base}_lo, {base}_hi] = [{lo[0]!r}, {hi[0]!r}]")


def _check_element(path: Path, el: ET.Element) -> None:
    def bad(attr: str, why: str) -> ModelError:
        return ModelError(f"model {path}: {_where(el, attr)}={el.get(attr)!r} {why}")

    tag = el.tag
    if tag == "inertial":
        mass = _numbers(el, "mass")
        if mass is not None and mass and not Bound(0.0, MASS_MAX, lo_open=True).holds(mass[0]):
            raise bad("mass", f"must be a positive mass up to {MASS_MAX:g} kg")
        d = _numbers(el, "diaginertia")
        if d:
            if len(d) != 3 or not all(POSITIVE.holds(x) for x in d):
                raise bad("diaginertia", "must be three positive principal moments (kg m^2)")
            if max(d) > sum(d) - max(d) + 1e-12 * sum(d):
                raise bad("diaginertia", "violates the triangle inequality (no rigid body has these moments)")
        f = _numbers(el, "fullinertia")
        if f:
            if len(f) != 6:
                raise bad("fullinertia", "must hold six numbers (Ixx Iyy Izz Ixy Ixz Iyz)")
            I = np.array([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]])
            w = np.linalg.eigvalsh(I)
            if not POSITIVE.holds(w.min()) or w.max() > w.sum() - w.max() + 1e-12 * w.sum():
                raise bad("fullinertia", "is not a physical inertia (positive definite, triangle inequality)")
    elif tag == "joint":
        for attr in ("armature", "damping", "frictionloss", "stiffness"):
            v = _numbers(el, attr)
            if v and not all(NON_NEGATIVE.holds(x) for x in v):
                raise bad(attr, "must be non-negative")
        r = _numbers(el, "range")
        if r and (len(r) != 2 or not r[0] < r[1]):
            raise bad("range", "must be two numbers, lower < upper")
    elif tag == "fixed":  # the joint springs are fixed tendons
        for attr in ("stiffness", "damping"):
            v = _numbers(el, attr)
            if v and not all(NON_NEGATIVE.holds(x) for x in v):
                raise bad(attr, "must be non-negative")
        if (el.get("name") or "").startswith("spring"):
            v = _numbers(el, "stiffness")
            if not v or not POSITIVE.holds(v[0]):
                raise ModelError(f"model {path}: {_where(el, 'stiffness')}={el.get('stiffness')!r} must be a "
                                 "positive joint stiffness (Nm/rad); the rigid limit is the plant option rigid=true")
    elif tag in ("motor", "general"):
        g = _numbers(el, "gear")
        if g and not POSITIVE.holds(g[0]):
            raise bad("gear", "must be positive")
        for attr in ("ctrlrange", "forcerange"):
            v = _numbers(el, attr)
            if v and (len(v) != 2 or not (NEGATIVE.holds(v[0]) and POSITIVE.holds(v[1]))):
                raise bad(attr, "must be two numbers, lower < 0 < upper (a torque limit)")
    elif tag == "option":
        ts = _numbers(el, "timestep")
        if ts and not POSITIVE.holds(ts[0]):
            raise bad("timestep", "must be positive")
    elif tag == "numeric" and el.get("name") == "max_speed":
        v = _numbers(el, "data")
        if not v or not all(POSITIVE.holds(x) for x in v):
            raise bad("data", "must be positive rated speeds (rad/s)")


def check_drive(path: Path | str, G: np.ndarray, u_max: np.ndarray, max_speed: np.ndarray, K: np.ndarray,
                n: int) -> None:
    """The compiled drive data: positive gears, torque limits and rated speeds (one per joint), stiffness >= 0."""
    for name, v, unit in (("gear ratio", G, ""), ("torque limit u_max", u_max, " Nm"),
                          ("rated speed", max_speed, " rad/s")):
        v = np.asarray(v, dtype=float)
        if v.shape != (n,):
            raise ModelError(f"model {path}: {name} has {v.size} values for {n} joints")
        bad = [i + 1 for i in range(n) if not POSITIVE.holds(v[i])]
        if bad:
            raise ModelError(f"model {path}: {name} of joint {bad[0]} is {v[bad[0] - 1]:g}{unit}; it must be positive")
    bad = [i + 1 for i in range(n) if not NON_NEGATIVE.holds(K[i])]
    if bad:
        raise ModelError(f"model {path}: joint {bad[0]} stiffness is {K[bad[0] - 1]:g} Nm/rad; it must be >= 0")
