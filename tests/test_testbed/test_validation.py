"""One validation path (issue 40, item 2): bounds declared with the field, one checker.

A finite/positive/non-negative test written by hand outside :mod:`testbed.config` is found by
:func:`hand_written_checks`: an ``if`` that raises and whose test calls ``isfinite``/``isnan``/``isinf`` or
orders a value against the constant 0, directly or through a name assigned from such an expression in the
same function (``bad = [i for i in ... if v[i] <= 0]; if bad: raise``). The checks go through
:class:`testbed.config.Bound` (``require``, ``require_array``, ``Annotated`` fields) instead.
"""

from __future__ import annotations

import ast
import math
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import pytest

from conftest import ROOT
from testbed import config
from testbed.config import COUNT, FRACTION, NON_NEGATIVE, POSITIVE, Bound, require, require_array
from testbed.errors import ConfigError

PACKAGES = ("testbed", "controllers", "planners", "scenarios", "benchmarks")
CHECKER = Path("testbed") / "config.py"  # the one place a bound is written out
FINITE_CALLS = ("isfinite", "isnan", "isinf")


def _is_check(expr: ast.AST) -> bool:
    for n in ast.walk(expr):
        if isinstance(n, ast.Call):
            f = n.func
            if (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")) in FINITE_CALLS:
                return True
        if isinstance(n, ast.Compare) and not any(
                isinstance(op, (ast.Eq, ast.NotEq, ast.Is, ast.IsNot, ast.In, ast.NotIn)) for op in n.ops):
            if any(isinstance(c, ast.Constant) and type(c.value) in (int, float) and c.value == 0
                   for c in (n.left, *n.comparators)):
                return True
    return False


def _raises(body: list[ast.stmt]) -> bool:
    return any(isinstance(n, ast.Raise) for s in body for n in ast.walk(s))


SCOPES = (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)


def _own(scope: ast.AST) -> list[ast.AST]:
    """The nodes of ``scope`` outside the functions and classes nested in it."""
    out, todo = [], list(ast.iter_child_nodes(scope))
    while todo:
        n = todo.pop()
        out.append(n)
        if not isinstance(n, SCOPES):
            todo.extend(ast.iter_child_nodes(n))
    return out


def hand_written_checks(source: str) -> list[int]:
    """Line numbers of the hand-written finite/sign checks in ``source`` that raise."""
    tree = ast.parse(source)
    found = set()
    for scope in ast.walk(tree):
        if not isinstance(scope, SCOPES):
            continue
        own = _own(scope)
        tainted = {t.id for n in own if isinstance(n, ast.Assign) and _is_check(n.value)
                   for t in n.targets if isinstance(t, ast.Name)}
        for n in own:
            if isinstance(n, ast.If) and _raises(n.body):
                names = {x.id for x in ast.walk(n.test) if isinstance(x, ast.Name)}
                if _is_check(n.test) or names & tainted:
                    found.add(n.lineno)
    return sorted(found)


def _scan(root: Path) -> list[str]:
    out = []
    for pkg in PACKAGES:
        for p in sorted((root / pkg).rglob("*.py")):
            if p.relative_to(root) == CHECKER:
                continue
            out += [f"{p.relative_to(root)}:{ln}" for ln in hand_written_checks(p.read_text())]
    return out


def test_no_hand_written_finite_or_sign_check_outside_the_checker():
    assert _scan(ROOT) == []


PLANTS = {
    "isfinite": "def f(x):\n    if not np.isfinite(x) or x <= 0:\n        raise ValueError(x)\n",
    "sign": "def f(x):\n    if x < 0:\n        raise ValueError(x)\n",
    "flow": ("def f(v):\n    bad = [i for i in range(3) if not v[i] > 0.0]\n    if bad:\n"
             "        raise ValueError(bad)\n"),
    "nested": ("class C:\n    def g(self):\n        if self.a > 0 and math.isnan(self.b):\n"
               "            raise ValueError\n"),
}


@pytest.mark.parametrize("package", ["controllers", "planners", "testbed", "scenarios"])
@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_a_planted_check_is_found(tmp_path, package, plant):
    """Each planted check is caught in a copy of each package (the checkout stays untouched)."""
    dst = tmp_path / package
    shutil.copytree(ROOT / package, dst, ignore=shutil.ignore_patterns("__pycache__"))
    victim = sorted(p for p in dst.rglob("*.py") if p.name != "__init__.py")[0]
    victim.write_text(victim.read_text() + "\n\n" + PLANTS[plant])
    for other in PACKAGES:
        if other != package and (ROOT / other).is_dir():
            (tmp_path / other).mkdir(exist_ok=True)
    hits = _scan(tmp_path)
    assert len(hits) == 1 and hits[0].startswith(str(victim.relative_to(tmp_path))), hits


def test_what_is_not_a_check_is_not_flagged():
    """Numerics that test finiteness without raising, comparisons for equality, and a check in a docstring."""
    src = ('"""if not np.isfinite(x): raise ValueError"""\n'
           "def f(x, j):\n    y = np.where(np.isfinite(x), x, 0.0)\n"
           "    if j != -1:\n        raise RuntimeError(j)\n    if x.size == 0:\n        raise ValueError\n"
           "    return y if y.min() > 0 else -y\n")
    assert hand_written_checks(src) == []


# ---- the checker itself, against cases written out here ------------------------------------------------
@pytest.mark.parametrize("bound, inside, outside", [
    (POSITIVE, [1e-300, 1.0, 1e300], [0.0, -1e-300, math.inf, math.nan]),
    (NON_NEGATIVE, [0.0, 2.0], [-1e-12, math.inf, math.nan]),
    (FRACTION, [1e-9, 0.5, 1 - 1e-9], [0.0, 1.0, 1.5]),
    (Bound(0.5, 1.0, lo_open=True), [0.5 + 1e-12, 1.0], [0.5, 1.0 + 1e-12]),
    (Bound(-1.0, 2.0), [-1.0, 2.0], [-1.0 - 1e-12, 2.0 + 1e-12]),
])
def test_bound_holds_exactly_at_its_ends(bound, inside, outside):
    assert all(bound.holds(x) for x in inside)
    assert not any(bound.holds(x) for x in outside)


def test_require_refuses_what_is_not_a_number_and_names_it():
    assert require(np.float32(2.5), "x", POSITIVE) == 2.5
    assert require(np.int64(3), "count", COUNT) == 3 and isinstance(require(3, "c", COUNT), int)
    for bad in (True, "1.0", None, [1.0], -1, 2.5):
        with pytest.raises(ConfigError, match=r"^count must be a non-negative integer, got "):
            require(bad, "count", COUNT)
    with pytest.raises(ConfigError, match=r"^x must be a finite positive number, got nan$"):
        require(math.nan, "x", POSITIVE)
    with pytest.raises(ConfigError, match=r"^beta must lie in \(0.5, 1\], got 0.5$"):
        require(0.5, "beta", Bound(0.5, 1.0, lo_open=True))


def test_require_array_names_the_first_bad_entry_and_the_shape():
    a = require_array([[1.0, 2.0], [3.0, 4.0]], "W", POSITIVE, (2, 2))
    assert a.dtype == float and a.shape == (2, 2)
    with pytest.raises(ConfigError, match=r"W must be finite positive values; entry \[1, 0\] is -3.0"):
        require_array([[1.0, 2.0], [-3.0, -4.0]], "W", POSITIVE)
    with pytest.raises(ConfigError, match=r"W must have shape \(any x 3\), got \(2, 2\)"):
        require_array(np.eye(2), "W", shape=(None, 3))
    with pytest.raises(ConfigError, match="must be an array of numbers"):
        require_array(["a", "b"], "W")


@dataclass(frozen=True)
class _Declared:
    gain: Annotated[float, POSITIVE] = 1.0
    weights: Annotated[tuple[float, ...], NON_NEGATIVE] = (0.0, 1.0)
    limit: Annotated[float, FRACTION] | None = None
    ticks: Annotated[int, COUNT] = 0

    def __post_init__(self) -> None:
        config.check_fields(self)


def test_bounds_declared_with_the_field_are_checked_and_parsed():
    assert config.field_bound(_Declared, "gain") is POSITIVE
    assert config.field_bound(_Declared, "limit") is FRACTION
    assert config.field_kind(_Declared, "limit") == (float, True)
    assert config.parse(_Declared, "weights", "1,2") == (1.0, 2.0)
    assert _Declared(weights=[np.float64(2.0), 3]).weights == (2.0, 3.0)
    for kw, needle in ((dict(gain=0.0), "gain must be a finite positive number"),
                       (dict(weights=(1.0, -1.0)), "weights must be finite non-negative values"),
                       (dict(limit=1.0), r"limit must lie in \(0, 1\)"),
                       (dict(ticks=-1), "ticks must be a non-negative integer")):
        with pytest.raises(ConfigError, match=needle):
            _Declared(**kw)
    assert _Declared(limit=None).limit is None


def test_the_shipped_configs_declare_their_bounds():
    """The configs' ranges are read from their annotations (not only checked by code)."""
    from controllers.pwa import PWAConfig
    from controllers.tvlqr import TVLQRConfig
    from planners.options import JerkConfig
    from testbed.model.plant import PlantConfig

    assert config.field_bound(PWAConfig, "beta") == Bound(0.5, 1.0, lo_open=True)
    assert config.field_bound(PWAConfig, "eta") is POSITIVE
    assert config.field_bound(TVLQRConfig, "rtol") is FRACTION
    assert config.field_bound(JerkConfig, "lam") is NON_NEGATIVE
    assert config.field_bound(JerkConfig, "tau_max") is POSITIVE
    assert config.field_bound(PlantConfig, "seed") is COUNT
