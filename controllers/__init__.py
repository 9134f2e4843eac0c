"""Controller strategies: ``controllers.make(name, robot, reference, **config)``."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from controllers.atv import ATV, ATVConfig
from controllers.pid import PID, PIDConfig
from controllers.pwa import PWA, PWAConfig
from testbed.errors import ConfigError
from testbed.robot import Robot
from testbed.trajectory import Reference

REGISTRY: dict[str, tuple[type, type]] = {
    "pid": (PID, PIDConfig),
    "atv": (ATV, ATVConfig),
    "pwa": (PWA, PWAConfig),
}


def check_options(name: str, config: dict[str, Any]) -> Any:
    """The config of controller ``name`` with ``config`` applied; raises :class:`ConfigError` for an
    unknown controller or option."""
    if name not in REGISTRY:
        raise ConfigError(f"unknown controller {name!r}; choose from {', '.join(REGISTRY)}")
    cls, cfg_cls = REGISTRY[name]
    bad = sorted(set(config) - set(cfg_cls.__dataclass_fields__))
    if bad:
        raise ConfigError(f"controller {name!r} has no option(s) {', '.join(bad)}; it has "
                          f"{', '.join(cfg_cls.__dataclass_fields__)}")
    try:
        return replace(cfg_cls(), **config)
    except TypeError as exc:
        raise ConfigError(f"controller {name!r}: {exc}") from None


def make(name: str, robot: Robot, reference: Reference, **config: Any) -> Any:
    """Build controller ``name`` (synthesis happens here) with config fields ``config``."""
    cfg = check_options(name, config)
    return REGISTRY[name][0](robot, reference, cfg)


__all__ = ["REGISTRY", "check_options", "make"]
