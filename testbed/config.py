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
    return typing.get_type_hints(cls)


def _kind(tp: Any) -> tuple[Any, bool]:
    """The base type of an annotation and whether it admits ``None``."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else tp), type(None) in args
    return tp, False


def field_kind(cls: type, name: str) -> tuple[Any, bool]:
    """``(base type, optional)`` of field ``name`` of dataclass ``cls``."""
    hints = _hints(cls)
    if name not in hints:
        raise ConfigError(f"{cls.__name__} has no field {name!r}")
    return _kind(hints[name])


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


def _number_bound(cfg: Any, names: tuple[str, ...], ok: Any, what: str) -> None:
    import numpy as np

    for name in names:
        v = getattr(cfg, name)
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not (
                math.isfinite(v) and ok(v)):
            raise ConfigError(f"{name} must be a finite {what} number, got {v!r}")


def check_positive(cfg: Any, names: tuple[str, ...]) -> None:
    """Raise :class:`ConfigError` unless each named field of ``cfg`` is a finite positive number."""
    _number_bound(cfg, names, lambda v: v > 0, "positive")


def check_nonnegative(cfg: Any, names: tuple[str, ...]) -> None:
    """Raise :class:`ConfigError` unless each named field of ``cfg`` is a finite non-negative number."""
    _number_bound(cfg, names, lambda v: v >= 0, "non-negative")
