"""The default study set-up shared by the CLI, the scenarios and the tests.

One place builds the default path, plan, reference and plant so that ``testbed simulate`` and
``testbed compare`` (and every campaign) run on the same default plant.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import planners
from testbed.errors import ConfigError
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.path import JointPath, thesis_path
from testbed.reference import FLEX_MARGIN, Plan, Reference

DEFAULT_VARIANT = "jerk"
DEFAULT_LAM = 0.02
DEFAULT_N = 1200  # planner grid size (the planners' default, planners.convex.TimeOptimalConfig.n)
DEFAULT_SEED = 0
REFERENCES = ("rigid", "flexible")


def log(msg: str) -> None:
    """Progress line on stderr (stdout stays machine-readable)."""
    print(msg, file=sys.stderr, flush=True)


@lru_cache(maxsize=4)
def robot_of(model: str | None) -> Robot:
    """The arm of model file ``model`` (None: the shipped model), cached; refuses the toy models."""
    robot = Robot.load(model)
    robot.require_arm()
    return robot


@lru_cache(maxsize=8)
def path_of(model: str | None, path_file: str | None = None) -> JointPath:
    """The joint path of a study, cached: the thesis's path on :func:`robot_of` (IK at ``IK_SAMPLES``
    points), or a waypoint file (:func:`testbed.path.files.load_path`)."""
    if path_file is not None:
        from testbed.path.files import load_path

        return load_path(path_file, robot_of(model))
    return thesis_path(robot_of(model))


@dataclass
class Setup:
    """Robot, path, plan and 1 kHz reference of a study."""

    robot: Robot
    path: JointPath
    plan: Plan
    reference: Reference


def setup(model: str | Path | None = None, variant: str = DEFAULT_VARIANT, lam: float = DEFAULT_LAM,
          n: int = DEFAULT_N, viscous: bool = True, reference: str = "rigid", path: str | Path | None = None,
          **planner_options: Any) -> Setup:
    """Plan a path with ``variant`` and sample it at 1 kHz (cached robot and path).

    ``reference``: ``rigid`` (``theta_d = G q_d``) or ``flexible`` (:mod:`testbed.reference.flexible`);
    ``path``: a waypoint file (default: the thesis's path).
    """
    if reference not in REFERENCES:
        raise ConfigError(f"reference must be one of {REFERENCES}, got {reference!r}")
    key = None if model is None else str(model)
    robot = robot_of(key)
    jp = path_of(key, None if path is None else str(path))
    kw: dict[str, object] = {"n": n, "viscous": viscous, **planner_options}
    if reference == "flexible":  # keep the flexible feedforward within the motor limits
        kw["tau_max"] = tuple((1.0 - FLEX_MARGIN) * robot.tau_max)
    if variant == "jerk":
        kw["lam"] = lam
    if variant not in planners.BUILTIN:  # a user's planner gets the fields its config has
        from testbed.config import field_names

        kw["lam"] = lam
        own = set(field_names(planners.resolve(variant).Config))
        kw = {k: v for k, v in kw.items() if k in own or k == "constraints"}  # make() refuses constraints
    plan = planners.make(variant, **kw).plan(jp, robot)
    return Setup(robot, jp, plan, plan.sample(robot, flexible=reference == "flexible"))


def default_plant(robot: Robot, seed: int = DEFAULT_SEED, **overrides: object) -> Plant:
    """The default plant: flexible joints, seeded mismatch, 20-bit encoders (``overrides``: PlantConfig fields)."""
    return Plant(robot, PlantConfig(seed=seed), **overrides)
