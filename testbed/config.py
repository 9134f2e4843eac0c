"""The one parser and checker of configuration values (CLI ``-o``, ``--grid``, ``--plant`` and the API).

Every strategy and plant option is a field of a frozen dataclass whose type annotation says what
it takes: ``bool``, ``int``, ``float``, ``str``, ``tuple[float, ...]`` or ``tuple[int, ...]``,
each optionally ``| None``. :func:`check_fields` checks a config instance against them (the
configs call it in ``__post_init__``: the controllers', the planners', the plant's, the campaign's), and
:func:`parse` reads command-line text for one field:

- booleans: ``true/false``, ``on/off``, ``yes/no``, ``1/0`` (any case);
- vectors: ``1,2,3`` or ``[1, 2, 3]``; a single number gives a one-element vector;
- ``none`` / ``null`` for a field that may be unset.

Anything else is refused with one line naming the field and the text.

Bounds are declared once, with the field: ``eta: Annotated[float, POSITIVE] = 5.0``, or
``Annotated[tuple[float, ...], NON_NEGATIVE]`` for a vector (each entry). :class:`Bound` is the one
range check; :func:`require` and :func:`require_array` apply it to values that are not config fields
(a function's argument, a number read from a file), so no module writes its own finite/positive test.
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from functools import cache
from typing import Any

from testbed.errors import ConfigError

TRUE = ("true", "on", "yes", "1")
FALSE = ("false", "off", "no", "0")
NONE = ("none", "null")


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls, include_extras=True)


@dataclasses.dataclass(frozen=True)
class Bound:
    """The interval a finite number must lie in, open or closed at each end.

    Attributes
    ----------
    lo, hi : float
        The ends (``-inf``/``inf`` for none).
    lo_open, hi_open : bool
        Whether the end itself is excluded.
    integer : bool
        Whether the number must also be an integer.
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def holds(self, x: float) -> bool:
        """Whether ``x`` is finite and inside the interval."""
        if not math.isfinite(x):
            return False
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def holds_all(self, a: Any) -> Any:
        """:meth:`holds` of every entry of the float array ``a``, as a bool array of its shape (numpy's comparisons:
        the same answer per entry, without a Python call per entry)."""
        import numpy as np

        with np.errstate(invalid="ignore"):
            above = a > self.lo if self.lo_open else a >= self.lo
            below = a < self.hi if self.hi_open else a <= self.hi
        return np.isfinite(a) & above & below

    def admits(self, x: Any) -> bool:
        """Whether ``x`` is a number (an integer where :attr:`integer`; not a bool or a string) inside the bound."""
        if self.integer:
            import numpy as np

            return isinstance(x, (int, np.integer)) and not isinstance(x, bool) and self.holds(float(x))
        return _is_number(x) and self.holds(float(x))

    def phrase(self, plural: bool = False) -> str:
        """What the bound asks, for an error line: ``be a finite positive number``, ``lie in (0, 1]``."""
        kind = ("integers" if plural else "an integer") if self.integer else ("values" if plural else "a number")
        finite = "finite " if not self.integer else ""
        if self.hi == math.inf and self.lo == 0:
            word = "positive" if self.lo_open else "non-negative"
            return f"be {finite}{word} {kind}" if plural else f"be a {finite}{word} {kind.split()[-1]}"
        if self.lo == -math.inf and self.hi == math.inf:
            return f"be finite {kind}" if plural else f"be a finite {kind.split()[-1]}"
        if self.hi == math.inf:
            return f"be {'>' if self.lo_open else '>='} {self.lo:g}" if not self.integer else \
                f"be an integer {'>' if self.lo_open else '>='} {self.lo:g}"
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        return f"lie in {left}{self.lo:g}, {self.hi:g}{right}"


FINITE = Bound()
POSITIVE = Bound(0.0, lo_open=True)
NEGATIVE = Bound(hi=0.0, hi_open=True)
NON_NEGATIVE = Bound(0.0)
FRACTION = Bound(0.0, 1.0, lo_open=True, hi_open=True)  # (0, 1)
COUNT = Bound(0.0, integer=True)  # 0, 1, 2, ...


def _bound_of(tp: Any) -> Bound | None:
    """The :class:`Bound` in an ``Annotated`` annotation's metadata, or None."""
    if typing.get_origin(tp) is typing.Annotated:
        return next((m for m in tp.__metadata__ if isinstance(m, Bound)), None)
    return None


def _plain(tp: Any) -> Any:
    return typing.get_args(tp)[0] if typing.get_origin(tp) is typing.Annotated else tp


def _is_number(x: Any) -> bool:
    return hasattr(x, "__float__") and not isinstance(x, (bool, str, bytes)) and not hasattr(x, "__len__")


def require(value: Any, what: str, bound: Bound = FINITE, error: type[Exception] = ConfigError) -> float:
    """``value`` as a float, checked to be a number inside ``bound``.

    Raises ``error`` (a :class:`testbed.errors.TestbedError`) in one line naming ``what`` and the value.
    """
    if not bound.admits(value):
        raise error(f"{what} must {bound.phrase()}, got {value!r}")
    return int(value) if bound.integer else float(value)


def require_array(value: Any, what: str, bound: Bound = FINITE, shape: tuple[int | None, ...] | None = None,
                  error: type[Exception] = ConfigError, axes: tuple[str, ...] | None = None) -> Any:
    """``value`` as a float array, checked to have ``shape`` (None: any length on that axis) and every entry
    inside ``bound``.

    Raises ``error`` in one line naming ``what``, and the first bad entry: its 0-based index, or with ``axes``
    (one name per axis, e.g. ``("waypoint", "joint")``) its 1-based position (``waypoint 3, joint 2``).
    """
    import numpy as np

    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise error(f"{what} must be an array of numbers, got {value!r}") from None
    if shape is not None and (a.ndim != len(shape) or any(w is not None and a.shape[i] != w
                                                          for i, w in enumerate(shape))):
        if len(shape) == 1 and shape[0] is not None and a.ndim == 1:
            raise error(f"{what} must hold {shape[0]} values, got {a.shape[0]}")
        want = " x ".join("any" if w is None else str(w) for w in shape)
        raise error(f"{what} must have shape ({want}), got {a.shape}")
    flat = a.ravel()
    bad = np.flatnonzero(~bound.holds_all(flat))
    if bad.size:
        idx = tuple(int(i) for i in np.unravel_index(bad[0], a.shape)) if a.ndim > 1 else (int(bad[0]),)
        if axes is not None and len(axes) == len(idx):
            where = ", ".join(f"{name} {i + 1}" for name, i in zip(axes, idx))
            x = float(flat[bad[0]])
            raise error(f"{what}: {where} is {x!r}" + (": not finite" if not math.isfinite(x) else
                                                       f"; it must {bound.phrase()}"))
        where = ", ".join(map(str, idx)) if a.ndim else ""
        raise error(f"{what} must {bound.phrase(plural=True)}; entry [{where}] is {float(flat[bad[0]])!r}")
    return a


def _kind(tp: Any) -> tuple[Any, bool]:
    """The base type of an annotation and whether it admits ``None``."""
    tp = _plain(tp)
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        rest = [_plain(a) for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else tp), type(None) in args
    return tp, False


def field_kind(cls: type, name: str) -> tuple[Any, bool]:
    """``(base type, optional)`` of field ``name`` of dataclass ``cls``."""
    hints = _hints(cls)
    if name not in hints:
        raise ConfigError(f"{cls.__name__} has no field {name!r}")
    return _kind(hints[name])


def field_bound(cls: type, name: str) -> Bound | None:
    """The :class:`Bound` declared with field ``name`` of ``cls`` (``Annotated[...]``), or None."""
    tp = _hints(cls)[name]
    if typing.get_origin(tp) in (typing.Union, types.UnionType):  # Annotated[...] | None
        return next((b for b in map(_bound_of, typing.get_args(tp)) if b is not None), None)
    return _bound_of(tp)


def _is_vector(tp: Any) -> bool:
    return typing.get_origin(tp) is tuple


def _element(tp: Any) -> Any:
    args = typing.get_args(tp)
    return args[0] if args else float


def _number(text: str, kind: type, what: str) -> float | int:
    t = text.strip()
    try:
        v = int(t) if kind is int else float(t)
    except ValueError:
        raise ConfigError(f"{what} must be {'an integer' if kind is int else 'a number'}, got {text!r}") from None
    return v


def parse(cls: type, name: str, text: str, what: str | None = None) -> Any:
    """The value of field ``name`` of ``cls`` written as ``text`` on a command line.

    Raises :class:`ConfigError` naming ``what`` (default ``name``) and the text.
    """
    what = what or name
    tp, optional = field_kind(cls, name)
    t = str(text).strip()
    if optional and t.lower() in NONE:
        return None
    if tp is bool:
        if t.lower() in TRUE:
            return True
        if t.lower() in FALSE:
            return False
        raise ConfigError(f"{what} must be true/false (or on/off, yes/no, 1/0), got {text!r}")
    if tp in (int, float):
        return _number(t, tp, what)
    if tp is str:
        return t
    if _is_vector(tp):
        el = _element(tp)
        body = t
        if body.startswith("["):
            try:
                items = json.loads(body)
            except json.JSONDecodeError:
                raise ConfigError(f"{what} must be a list of numbers like 1,2,3 or [1, 2, 3], got {text!r}") from None
            if not isinstance(items, list):
                raise ConfigError(f"{what} must be a list of numbers, got {text!r}")
            parts = [str(v) for v in items]
        else:
            parts = [p for p in body.split(",")]
        if not parts or any(not p.strip() for p in parts):
            raise ConfigError(f"{what} must be a list of numbers like 1,2,3 or [1, 2, 3], got {text!r}")
        return tuple(_number(p, el if el in (int, float) else float, what) for p in parts)
    raise ConfigError(f"{what}: fields of type {tp} cannot be set from text")  # pragma: no cover


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` at the commas outside brackets (a vector value is ``[a, b, ...]``)."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        if ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [v.strip() for v in out if v.strip()]


def _ok(value: Any, tp: Any) -> bool:
    if tp is bool:
        return isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is str:
        return isinstance(value, str)
    if _is_vector(tp):
        el = _element(tp)
        return isinstance(value, tuple) and all(_ok(v, el) for v in value)
    return True


def _describe(tp: Any) -> str:
    if _is_vector(tp):
        return f"a tuple of {_describe(_element(tp))}s"
    return {bool: "true or false", int: "an integer", float: "a number", str: "a string"}.get(tp, str(tp))


def check_fields(cfg: Any) -> None:
    """Check every field of a dataclass instance against its annotation; lists become tuples.

    Numbers must be finite; booleans must be ``bool`` (a string such as ``'no'`` is refused, not
    read as true). Raises :class:`ConfigError` naming the field and the value.
    """
    cls = type(cfg)
    for f in dataclasses.fields(cfg):
        v = getattr(cfg, f.name)
        tp, optional = field_kind(cls, f.name)
        if v is None and optional:
            continue
        if _is_vector(tp) and isinstance(v, list):
            v = tuple(v)
            object.__setattr__(cfg, f.name, v)
        if _is_vector(tp) and isinstance(v, tuple) and _element(tp) is float:
            # numpy scalars count as numbers; strings and booleans do not
            if all(hasattr(x, "__float__") and not isinstance(x, (bool, str)) for x in v):
                v = tuple(float(x) for x in v)
                object.__setattr__(cfg, f.name, v)
        elif tp is float and hasattr(v, "dtype") and not isinstance(v, bool):
            v = float(v)
            object.__setattr__(cfg, f.name, v)
        elif tp is int and hasattr(v, "dtype") and getattr(v.dtype, "kind", "") in "iu" and not isinstance(v, bool):
            v = int(v)  # a numpy integer is an integer
            object.__setattr__(cfg, f.name, v)
        if not _ok(v, tp):
            raise ConfigError(f"{f.name} must be {_describe(tp)}{' or None' if optional else ''}, got {v!r}")
        vals = v if isinstance(v, tuple) else (v,)
        if any(isinstance(x, float) and not math.isfinite(x) for x in vals):
            raise ConfigError(f"{f.name} must be finite, got {v!r}")
        bound = field_bound(cls, f.name)
        if bound is not None and not all(bound.holds(float(x)) for x in vals):
            raise ConfigError(f"{f.name} must {bound.phrase(plural=isinstance(v, tuple))}, got {v!r}")


def field_names(cls: type) -> list[str]:
    """Names of the fields of dataclass ``cls``."""
    return [f.name for f in dataclasses.fields(cls)]


def build(cls: type, values: dict[str, Any], what: str) -> Any:
    """``cls(**values)`` with unknown fields refused in one line naming ``what``."""
    bad = sorted(set(values) - set(field_names(cls)))
    if bad:
        raise ConfigError(f"{what} has no option(s) {', '.join(bad)}; it has {', '.join(field_names(cls)) or 'none'}")
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(f"{what}: {exc}") from None
