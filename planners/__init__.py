"""Planner strategies and their registry: ``planners.make(name, **config).plan(path, robot) -> Plan``.

Built-in (:data:`BUILTIN`): the convex near time-optimal TOPP of thesis Ch. 2-3 in three variants,
``time-optimal``, ``accel`` and ``jerk`` (:mod:`planners.convex`). Names also resolve to classes
added with :func:`register`, to entry points of the group ``testbed.planners``, and to
``module:Class`` / ``file.py:Class``. A planner is a :class:`planners.protocol.Planner` subclass whose
``Config`` is the frozen dataclass of its options. A limit of one's own joins the built-in variants'
as a :class:`planners.constraints.Constraint` (``make(variant, constraints=(...))``). Importing this
package loads no solver.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from testbed import config as config_fields
from testbed.errors import ConfigError
from testbed.plugins import Registry

if TYPE_CHECKING:
    from planners.protocol import Planner

BUILTIN: tuple[str, ...] = ("time-optimal", "accel", "jerk")  # the thesis's order
ENTRY_POINT_GROUP = "testbed.planners"


def check_class(cls: object, name: str) -> None:
    """Raise unless ``cls`` is a :class:`~planners.protocol.Planner` subclass with a dataclass ``Config``."""
    import dataclasses

    from planners.protocol import Planner

    if not (isinstance(cls, type) and issubclass(cls, Planner)) or not dataclasses.is_dataclass(
            getattr(cls, "Config", None)):
        raise ConfigError(f"planner {name!r}: {cls!r} must subclass planners.protocol.Planner and have a dataclass "
                          "Config")


# every built-in variant is the convex TOPP with that variant's options (planners.convex.CONFIGS[name])
REGISTRY = Registry("planner variant", dict.fromkeys(BUILTIN, "planners.convex:ConvexTopp"), ENTRY_POINT_GROUP,
                    check_class)


def register(name: str, cls: type, replace: bool = False) -> None:
    """Add planner class ``cls`` (a :class:`~planners.protocol.Planner` with a dataclass ``Config``) as ``name``."""
    REGISTRY.register(name, cls, None, replace)


def names() -> list[str]:
    """Every name :func:`make` accepts without the ``module:Class`` form."""
    return REGISTRY.names()


def resolve(name: str) -> type:
    """The planner class of a name: a built-in variant's :class:`~planners.convex.ConvexTopp` (its options:
    ``planners.convex.CONFIGS[name]``), a registered one, an entry point, or ``module:Class``."""
    return REGISTRY.resolve(name)[0]


def make(name: str, constraints: tuple[Any, ...] = (), **config: Any) -> Planner:
    """Planner ``name`` with config fields ``config``, validated here (ranges, grid size, its memory
    and time), not at ``.plan()``.

    ``constraints``: a user's :class:`planners.constraints.Constraint` objects, added to a built-in
    variant's own limits (e.g. ``TcpSpeedLimit(v_max=1.0)``); other planners take none.
    """
    if name in BUILTIN:
        from planners.constraints import check_constraints
        from planners.convex import ConvexTopp, make_config, validate_config

        cfg = make_config(name, **config)
        validate_config(cfg)
        if not isinstance(constraints, (tuple, list)):
            raise ConfigError(f"constraints must be a tuple of planners.constraints.Constraint objects, got "
                              f"{constraints!r}")
        extra = tuple(constraints)
        check_constraints(extra)  # their types now
        return ConvexTopp(name, cfg, extra)
    if constraints:
        raise ConfigError(f"planner {name!r} takes no constraint objects (only the built-in {', '.join(BUILTIN)} do)")
    cls = resolve(name)
    return cls(config_fields.build(cls.Config, dict(config), f"planner {name!r}"))


def __getattr__(attr: str) -> Any:
    """The convex planner's public helpers, loaded on first use (``planners.speed_ratio`` ...)."""
    if attr == "Planner":  # the base class a user's planner derives from
        from planners.protocol import Planner

        return Planner
    lazy = ("ConvexTopp", "full_model_torque", "make_config", "speed_ratio", "validate_config", "CONFIGS")
    if attr in lazy:
        from planners import convex

        return getattr(convex, attr)
    raise AttributeError(f"module 'planners' has no attribute {attr!r}")


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "REGISTRY", "Planner", "make", "names", "register", "resolve"]
