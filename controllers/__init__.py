"""Controller strategies: ``controllers.make(name, robot, reference, **config)``."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from controllers.atv import ATV, THESIS_VARIANT, ATVConfig
from controllers.pid import PID, PIDConfig
from controllers.pwa import PWA, PWAConfig
from controllers.tvlqr import TVLQR, TVLQRConfig
from testbed.errors import ConfigError
from testbed.model.robot import Robot
from testbed.reference.trajectory import Reference

REGISTRY: dict[str, tuple[type, type]] = {
    "pid": (PID, PIDConfig),
    "atv": (ATV, ATVConfig),
    "atv-thesis": (ATV, ATVConfig),
    "pwa": (PWA, PWAConfig),
    "pwa-thesis": (PWA, PWAConfig),
    "tvlqr": (TVLQR, TVLQRConfig),
}
# preset config fields of a registry name: the thesis's literal variants (ATV: forward Euler, alpha
# without alpha_1, full coupling; PWA: full coupling)
PRESETS: dict[str, dict[str, Any]] = {"atv-thesis": dict(THESIS_VARIANT), "pwa-thesis": {"coupling": "full"}}
# the thesis table row each controller is compared with
THESIS_ROW = {"pid": "pid", "atv": "atv", "atv-thesis": "atv", "pwa": "pwa", "pwa-thesis": "pwa", "tvlqr": "atv"}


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
        return replace(cfg_cls(), **{**PRESETS.get(name, {}), **config})
    except TypeError as exc:
        raise ConfigError(f"controller {name!r}: {exc}") from None


def make(name: str, robot: Robot, reference: Reference, **config: Any) -> Any:
    """Build controller ``name`` (synthesis happens here) with config fields ``config``."""
    cfg = check_options(name, config)
    if not isinstance(robot, Robot):
        raise ConfigError(f"controller {name!r} needs a Robot (testbed.Robot.load()), got {type(robot).__name__}")
    if not isinstance(reference, Reference):
        raise ConfigError(f"controller {name!r} needs a Reference (plan.sample(robot)), got "
                          f"{type(reference).__name__}")
    ctl = REGISTRY[name][0](robot, reference, cfg)
    ctl.name = name
    return ctl


__all__ = ["PRESETS", "REGISTRY", "THESIS_ROW", "check_options", "make"]
