"""Planner strategies: convex near time-optimal TOPP (thesis Ch. 2-3).

``planners.make(name, **config)`` with ``name`` in :data:`REGISTRY`.
"""

from __future__ import annotations

from planners.convex import CONFIGS, ConvexTopp, full_model_torque, make_config, speed_ratio, validate_config

REGISTRY: tuple[str, ...] = tuple(CONFIGS)


def make(name: str, **config: object) -> ConvexTopp:
    """Planner for variant ``name`` (``time-optimal``, ``accel``, ``jerk``) with config fields.

    The config is validated here (ranges, grid size and its memory), not at ``.plan()``.
    """
    cfg = make_config(name, **config)
    validate_config(cfg)
    return ConvexTopp(name, cfg)


__all__ = ["REGISTRY", "ConvexTopp", "full_model_torque", "make", "make_config", "speed_ratio", "validate_config"]
