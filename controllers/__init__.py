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


def make(name: str, robot: Robot, reference: Reference, **config: Any) -> Any:
    """Build controller ``name`` (synthesis happens here) with config fields ``config``."""
    if name not in REGISTRY:
        raise ConfigError(f"unknown controller {name!r}; choose from {', '.join(REGISTRY)}")
    cls, cfg_cls = REGISTRY[name]
    bad = sorted(set(config) - set(cfg_cls.__dataclass_fields__))
    if bad:
        raise ConfigError(f"controller {name!r} has no option(s) {', '.join(bad)}")
    return cls(robot, reference, replace(cfg_cls(), **config))


__all__ = ["REGISTRY", "make"]
