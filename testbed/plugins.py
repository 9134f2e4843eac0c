"""The one registry of named things (:class:`Registry`: controllers and planners, classes; robots, folders) and
the loading of a user's object from ``module:Name`` or ``path/to/file.py:Name``."""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from typing import Any

from testbed.errors import ConfigError


def import_target(target: str, what: str = "controller") -> type:
    """``module:Class`` or ``file.py:Class`` to the class, with one-line errors."""
    mod_name, _, cls_name = target.rpartition(":")
    if not mod_name or not cls_name:
        raise ConfigError(f"{what} {target!r}: expected a registered name or module:Class")
    try:
        if mod_name.endswith(".py"):
            path = Path(mod_name).resolve()
            if not path.is_file():
                raise ConfigError(f"{what} {target!r}: no file {path}")
            spec = importlib.util.spec_from_file_location(f"testbed_user_{path.stem}", path)
            module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
            sys.modules[spec.name] = module  # type: ignore[union-attr]
            spec.loader.exec_module(module)  # type: ignore[union-attr]
        else:
            if "" not in sys.path and str(Path.cwd()) not in sys.path:
                sys.path.insert(0, str(Path.cwd()))  # like `python -m`: modules in the working folder
            module = importlib.import_module(mod_name)
    except ConfigError:
        raise
    except ImportError as exc:
        raise ConfigError(f"{what} {target!r}: cannot import {mod_name!r} ({exc})") from None
    except Exception as exc:  # the user's module failed while loading
        raise ConfigError(f"{what} {target!r}: importing {mod_name!r} raised {type(exc).__name__}: {exc}") from None
    cls = getattr(module, cls_name, None)
    if cls is None:
        raise ConfigError(f"{what} {target!r}: module {mod_name!r} has no {cls_name!r}")
    return cls


class Registry:
    """One registry of named things (controllers' and planners' classes, robots' folders): built-ins (name to
    target, loaded on first use), things added with :meth:`register`, entry points of an installed package's
    group, and ``module:Name`` / ``file.py:Name`` for a one-off, resolved in that order.

    Parameters
    ----------
    what : str
        What the names are, in messages ("controller", "planner variant").
    builtin : dict of str to str
        Built-in names to their ``module:Class`` targets.
    group : str
        The entry-point group.
    check : callable ``(cls, name) -> None``
        Raises :class:`ConfigError` unless ``cls`` is a valid class of this registry.
    forbidden : str
        Characters a registered name may not hold (``:`` always).
    load_builtin : callable ``(target) -> object``
        What a built-in's target becomes (default :func:`import_target`: a ``module:Class``; the robots' are
        folders).
    form : str
        The one-off form named in the unknown-name message.
    """

    def __init__(self, what: str, builtin: dict[str, str], group: str, check: Any, forbidden: str = "",
                 load_builtin: Any = None, form: str = "module:Class") -> None:
        self.what, self.builtin, self.group, self.check = what, dict(builtin), group, check
        self.forbidden = ":" + forbidden
        self.load_builtin = load_builtin or (lambda target: import_target(target, what.split()[0]))
        self.form = form
        self.registered: dict[str, tuple[type, dict[str, Any]]] = {}
        self.loaded: dict[str, type] = {}

    def register(self, name: str, cls: type, extra: dict[str, Any] | None = None, replace: bool = False) -> None:
        """Add ``cls`` as ``name`` (``extra``: what the registry keeps beside it, e.g. a controller's presets)."""
        if not isinstance(name, str) or not name or any(c in name for c in self.forbidden):
            chars = " or ".join(repr(c) for c in self.forbidden)
            raise ConfigError(f"a {self.what.split()[0]} name must be a non-empty string without {chars}, got "
                              f"{name!r}")
        if (name in self.builtin or name in self.registered) and not replace:
            raise ConfigError(f"{self.what.split()[0]} name {name!r} is taken; pass replace=True to replace it")
        self.check(cls, name)
        self.registered[name] = (cls, dict(extra or {}))

    def entry_points(self) -> dict[str, Any]:
        """The installed packages' entry points of this registry's group, by name."""
        from importlib.metadata import entry_points

        return {ep.name: ep for ep in entry_points(group=self.group)}

    def names(self) -> list[str]:
        """Every name :meth:`resolve` accepts without the ``module:Class`` form."""
        return list(self.builtin) + [n for n in self.registered if n not in self.builtin] + [
            n for n in self.entry_points() if n not in self.builtin and n not in self.registered]

    def resolve(self, name: str) -> tuple[type, dict[str, Any]]:
        """The class of ``name`` and the extra it was registered with (``{}`` for the others)."""
        if not isinstance(name, str):
            raise ConfigError(f"a {self.what.split()[0]} name must be a string, got {name!r}")
        if name in self.builtin:
            cls = self.loaded.get(name) or self.load_builtin(self.builtin[name])
            self.loaded[name] = cls
            return cls, {}
        if name in self.registered:
            cls, extra = self.registered[name]
            return cls, dict(extra)
        eps = self.entry_points() if ":" not in name else {}
        if name in eps:
            try:
                cls = eps[name].load()
            except Exception as exc:
                raise ConfigError(f"{self.what} {name!r}: its entry point failed to load: {exc}") from None
        elif ":" in name:
            cls = self.loaded.get(name) or import_target(name, self.what.split()[0])
        else:
            raise ConfigError(f"unknown {self.what} {name!r}; choose from {', '.join(self.names())} or give "
                              f"{self.form}")
        self.check(cls, name)
        self.loaded[name] = cls
        return cls, {}
