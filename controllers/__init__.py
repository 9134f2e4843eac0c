"""Controller strategies and their registry: ``controllers.make(name, robot, reference, **options)``.

Names resolve, in this order, to

1. the built-in strategies (:data:`BUILTIN`: ``pid``, ``atv``, ``pwa``, ``tvlqr`` and the thesis's
   literal variants ``atv-thesis``, ``pwa-thesis``, which are presets of ATV and PWA);
2. classes added with :func:`register`;
3. entry points of the group ``testbed.controllers`` of installed packages (name = entry point
   name, value ``package.module:Class``);
4. ``module:Class`` (an importable module; the working folder is searched too) or
   ``path/to/file.py:Class``, for a one-off.

Every strategy is a :class:`controllers.base.Controller` subclass whose ``Config`` attribute is
the frozen dataclass of its options. Importing this package imports no strategy: the built-ins
load on first use, so the command line starts fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from controllers.presets import ENTRIES
from testbed import config as config_fields
from testbed.errors import ConfigError
from testbed.plugins import Registry

if TYPE_CHECKING:
    from controllers.base import Controller
    from testbed.model.robot import Robot
    from testbed.reference import Reference

BUILTIN: dict[str, str] = {name: e.target for name, e in ENTRIES.items()}  # the registry's built-in names
PRESETS: dict[str, dict[str, Any]] = {name: dict(e.presets) for name, e in ENTRIES.items() if e.presets}
ENTRY_POINT_GROUP = "testbed.controllers"


def check_class(cls: object, name: str) -> None:
    """Raise :class:`ConfigError` unless ``cls`` implements the controller protocol."""
    import dataclasses

    from controllers.base import Controller

    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise ConfigError(f"controller {name!r}: {cls!r} is not a subclass of controllers.base.Controller")
    if not dataclasses.is_dataclass(getattr(cls, "Config", None)):
        raise ConfigError(f"controller {name!r}: {cls.__name__}.Config must be a (frozen) dataclass of its options")


REGISTRY = Registry("controller", BUILTIN, ENTRY_POINT_GROUP, check_class, forbidden=",")


def register(name: str, cls: type, presets: dict[str, Any] | None = None, replace: bool = False) -> None:
    """Add strategy ``cls`` under ``name`` (``presets``: config fields it starts from).

    Raises :class:`ConfigError` if ``cls`` is not a :class:`~controllers.base.Controller` with a
    dataclass ``Config``, or ``name`` is taken (unless ``replace``).
    """
    before = REGISTRY.registered.get(name)
    REGISTRY.register(name, cls, None, replace)  # the name and the class first
    if presets:
        try:
            config_fields.build(cls.Config, dict(presets), f"controller {name!r}")
        except ConfigError:  # the registry as it was
            if before is None:
                del REGISTRY.registered[name]
            else:
                REGISTRY.registered[name] = before
            raise
        REGISTRY.registered[name] = (cls, dict(presets))


def names() -> list[str]:
    """Every name :func:`make` accepts without the ``module:Class`` form."""
    return REGISTRY.names()


def resolve(name: str) -> tuple[type, dict[str, Any]]:
    """The class and the preset config fields of controller ``name``."""
    cls, presets = REGISTRY.resolve(name)
    return cls, dict(PRESETS.get(name, {})) if name in BUILTIN else presets


def config_class(name: str) -> type:
    """The config dataclass of controller ``name``."""
    return resolve(name)[0].Config


def check_options(name: str, options: dict[str, Any], n_joints: int | None = None) -> Any:
    """The config of controller ``name`` with ``options`` applied over its presets; raises
    :class:`ConfigError` for an unknown controller, option or value, and with ``n_joints`` for a
    per-joint vector (a field typed ``tuple[float, ...]``) of another length."""
    import dataclasses

    cls, presets = resolve(name)
    cfg = config_fields.build(cls.Config, {**presets, **options}, f"controller {name!r}")
    if n_joints is not None:
        for f in dataclasses.fields(cfg):
            v = getattr(cfg, f.name)
            if "tuple[float, ...]" not in str(f.type) or v is None:
                continue
            if len(v) != n_joints and not (len(v) == 1 and f.name in getattr(cls.Config, "BROADCAST", ())):
                raise ConfigError(f"controller {name!r}: {f.name} must be {n_joints} values (one per joint), got "
                                  f"{len(v)}: {v!r}")
    return cfg


def make(name: str, robot: Robot, reference: Reference, **options: Any) -> Controller:
    """Build controller ``name`` (synthesis happens here) with config fields ``options``.

    Its ``name`` attribute (the label in tables and JSON) is ``name`` as given.
    """
    from testbed.model.robot import Robot
    from testbed.reference import Reference

    cfg = check_options(name, options)
    if not isinstance(robot, Robot):
        raise ConfigError(f"controller {name!r} needs a Robot (testbed.Robot.load()), got {type(robot).__name__}")
    if not isinstance(reference, Reference):
        raise ConfigError(f"controller {name!r} needs a Reference (plan.sample(robot)), got "
                          f"{type(reference).__name__}")
    from testbed.errors import user_call

    cls, _ = resolve(name)
    ctl = user_call(f"controller {name!r}", "synthesis", cls, robot, reference, cfg)
    ctl.name = name
    return ctl


def thesis_row(name: str) -> str | None:
    """The thesis table row controller ``name`` is compared with (None for a user's controller)."""
    e = ENTRIES.get(name)
    return None if e is None else e.row


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "PRESETS", "REGISTRY", "Controller", "LinearFeedback",
           "SynthesisReport",
           "check_class", "check_options", "config_class", "make", "names", "register", "resolve", "thesis_row"]


def __getattr__(name: str) -> Any:
    """``controllers.Controller``, ``controllers.SynthesisReport`` and ``controllers.LinearFeedback`` (the base
    classes), imported on first use."""
    if name in ("Controller", "SynthesisReport", "LinearFeedback"):
        from controllers import base

        return getattr(base, name)
    raise AttributeError(f"module 'controllers' has no attribute {name!r}")
