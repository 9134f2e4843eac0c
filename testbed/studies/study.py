"""The default study set-up shared by the CLI, the scenarios and the tests.

One place builds the default path, plan, reference and plant so that
``testbed simulate`` and ``testbed compare`` run on the same default plant.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import planners
from planners.convex import TimeOptimalConfig
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.path import JointPath, thesis_path
from testbed.reference.trajectory import Plan, Reference

DEFAULT_VARIANT = "jerk"
DEFAULT_LAM = 0.02
DEFAULT_N = TimeOptimalConfig.n  # planner grid size
DEFAULT_SEED = 0


def log(msg: str) -> None:
    """Progress line on stderr (stdout stays machine-readable)."""
    print(msg, file=sys.stderr, flush=True)


@lru_cache(maxsize=4)
def robot_of(model: str | None) -> Robot:
    """The arm of model file ``model`` (None: the shipped model), cached; refuses the toy models."""
    robot = Robot.load(model)
    robot.require_arm()
    return robot


@lru_cache(maxsize=4)
def path_of(model: str | None) -> JointPath:
    """The default joint path of :func:`robot_of` (IK at ``IK_SAMPLES`` points), cached."""
    return thesis_path(robot_of(model))


@dataclass
class Setup:
    """Robot, default path, plan and 1 kHz reference."""

    robot: Robot
    path: JointPath
    plan: Plan
    reference: Reference


REFERENCES = ("rigid", "flexible")


def setup(model: str | Path | None = None, variant: str = DEFAULT_VARIANT, lam: float = DEFAULT_LAM,
          n: int = DEFAULT_N, viscous: bool = True, reference: str = "rigid") -> Setup:
    """Plan the default path with ``variant`` and sample it at 1 kHz (cached robot/path).

    ``reference``: ``rigid`` (``theta_d = G q_d``) or ``flexible`` (:mod:`testbed.reference.flexible`).
    """
    if reference not in REFERENCES:
        from testbed.errors import ConfigError

        raise ConfigError(f"reference must be one of {REFERENCES}, got {reference!r}")
    key = None if model is None else str(model)
    robot = robot_of(key)
    path = path_of(key)
    kw: dict[str, object] = {"n": n, "viscous": viscous}
    if reference == "flexible":  # keep the flexible feedforward within the motor limits
        from testbed.reference.flexible import FLEX_MARGIN

        kw["tau_max"] = tuple((1.0 - FLEX_MARGIN) * robot.tau_max)
    if variant == "jerk":
        kw["lam"] = lam
    plan = planners.make(variant, **kw).plan(path, robot)
    return Setup(robot, path, plan, plan.sample(robot, flexible=reference == "flexible"))


def default_plant(robot: Robot, seed: int = DEFAULT_SEED, **overrides: object) -> Plant:
    """The default plant: flexible joints, seeded mismatch, 20-bit encoders."""
    return Plant(robot, PlantConfig(seed=seed), **overrides)
