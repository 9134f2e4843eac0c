"""The default study set-up shared by the CLI, the scenarios and the tests.

One place builds the default path, plan, reference and plant so that ``testbed simulate`` and
``testbed compare`` (and every campaign) run on the same default plant.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

import planners
from testbed.errors import ConfigError
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.path import JointPath, thesis_path
from testbed.reference import FLEX_MARGIN, TS_DEFAULT, Plan, Reference
from testbed.study_defaults import (
    DEFAULT_DURATION,
    DEFAULT_LAM,
    DEFAULT_N,
    DEFAULT_SEED,
    DEFAULT_VARIANT,
    REFERENCES,
    parse_duration,
)

REFERENCE_ROWS = 4  # float64 arrays per joint and tick of a 1 kHz reference (q_d, dq_d, ddq_d, tau_d)
SAVED_PLAN_TOL = 1e-6  # of the largest torque limit: a saved plan's torques against the robot's inverse dynamics


@lru_cache(maxsize=4)
def robot_of(model: str | None) -> Robot:
    """The arm of model file ``model`` (None: the shipped model), cached; refuses the toy models."""
    from testbed.model.plant import check_plant_defaults

    robot = Robot.load(model)
    robot.require_arm()
    check_plant_defaults(robot)
    return robot


@lru_cache(maxsize=8)
def path_of(model: Robot | str | None, path_file: str | None = None) -> JointPath:
    """The joint path of a study, cached: a waypoint file (:func:`testbed.path.files.load_path`), or else the
    robot's default path (``robot.defaults.path``: the thesis's path through the IK at ``IK_SAMPLES`` points,
    or its folder's path file). A robot without a default path is refused: no rule derives one. ``model``: the
    robot itself, or its model file (None: the shipped model)."""
    from testbed.path.files import load_path

    robot = model if isinstance(model, Robot) else robot_of(model)
    if path_file is not None:
        return load_path(path_file, robot)
    return default_path(robot)


def default_path(robot: Robot) -> JointPath:
    """The robot's own default path (``robot.defaults.path``): the thesis's path family of its folder's shape
    (``path_shape``; the typed shape without one), or its folder's path file. Not cached (:func:`path_of` is)."""
    from testbed.path.files import load_path
    from testbed.path.shape import load_shape

    default = robot.defaults.path
    if default is None:
        raise ConfigError(f"robot {robot.path} has no default path (no robot.json beside it names one, and no rule "
                          "derives one): give --path FILE (joint or TCP waypoints)")
    if default != "thesis":
        return load_path(default, robot)
    shape = robot.defaults.path_shape
    return thesis_path(robot, shape=None if shape is None else load_shape(shape))


def path_name(robot: Robot, path_file: str | Path | None) -> str:
    """What a study's path is, in words: the waypoint file's name, or the robot's default (``thesis``: the
    thesis's path; else the robot's own path file)."""
    if path_file is not None:
        return str(path_file)
    default = robot.defaults.path
    return "none" if default is None else default if default == "thesis" else f"{robot.name} default ({default})"


@dataclass
class Setup:
    """Robot, path, plan and 1 kHz reference of a study."""

    robot: Robot
    path: JointPath
    plan: Plan
    reference: Reference


def duration_of(duration: float | str | None, variant: str, lam: float, path: str | Path | None,
                robot: Robot | None = None) -> float | None:
    """The travel time a study runs its plan at, s (None: as planned).

    ``"thesis"``: for the jerk variant on the robot's path family, its source's travel time at that lambda
    (its folder's ``comparison.json``; the M-16iB's: Table 3.1, 4.238 s for the experiment of Tables 4.1, 5.1):
    our model plans it faster, and the
    experiment ran at the thesis's; None otherwise (the time-optimal and acceleration-limited plans show
    the limits, so they run as planned, and a user's path or lambda has no thesis time).
    ``"planned"`` or None: the plan's own; a number: that many seconds.
    """
    if duration is None or duration == "planned":
        return None
    if duration == "thesis":
        published = None if robot is None else robot.defaults.comparison
        own = published is not None and robot.defaults.path == "thesis"
        return None if path is not None or variant != "jerk" or not own else published.travel_time(variant, lam)
    t = float(parse_duration(duration))
    from planners.options import MAX_TRAVEL_S

    if t > MAX_TRAVEL_S:  # an answer before the work: the 1 kHz reference alone would need this much memory
        n = robot.n if robot is not None else Robot.load().n  # the default robot's joints
        gb = t / TS_DEFAULT * REFERENCE_ROWS * n * 8 / 1e9
        raise ConfigError(f"duration {t:g} s needs about {gb:.1f} GB for its 1 kHz reference alone: over the "
                          f"travel-time budget of {MAX_TRAVEL_S:g} s (planners.options.MAX_TRAVEL_S)")
    return t


def robot_plan_options(robot: Robot, variant: str) -> dict[str, Any]:
    """The planner options a built-in ``variant`` takes from the robot's folder (``robot.json``): its
    ``speed_limits``, and for the accel and jerk variants its ``ramp``. With the linear ramp (the thesis's grid)
    the time-optimal and accel plans are the SOCPs (``method="socp"``): the thesis's problems (2.23) and (3.5)
    on its grid (the trapezoid ``b_{j+1} - b_j = ds (a_j + a_{j+1})``, torque rows at the points), which the
    reachability passes do not share (their rows hold ``a`` constant per segment and bind at both of its ends:
    0.3-1.3 % slower, ``tests/test_planners/test_time_optimal_property.py``), and that ramp's travel time is
    its grid's."""
    d = robot.defaults
    kw: dict[str, Any] = {"speed_limits": d.speed_limits}
    if variant in ("accel", "jerk"):
        kw["ramp"] = d.ramp
    if variant in ("time-optimal", "accel") and d.ramp == "linear":
        kw["method"] = "socp"
    return kw


def setup(model: Robot | str | Path | None = None, variant: str = DEFAULT_VARIANT, lam: float = DEFAULT_LAM,
          N: int = DEFAULT_N, viscous: bool = True, reference: str = "rigid", path: str | Path | None = None,
          duration: float | str | None = DEFAULT_DURATION, plan_file: str | Path | None = None,
          **planner_options: Any) -> Setup:
    """Plan a path with ``variant``, run it at ``duration`` and sample it at 1 kHz (cached robot and path).

    ``model``: the robot (a :class:`Robot`, used as it is), or its model file (None: the shipped model; loaded
    once per process, :func:`robot_of`).

    ``reference``: ``rigid`` (``theta_d = G q_d``) or ``flexible`` (:mod:`testbed.reference.flexible`);
    ``path``: a waypoint file (default: the thesis's path); ``duration``: see :func:`duration_of` (the
    default runs the thesis's plans at the thesis's travel times, slower than planned: a uniform time
    scaling, :meth:`Plan.time_scaled`; a plan slower than the thesis's is run as planned).
    """
    if reference not in REFERENCES:
        raise ConfigError(f"reference must be one of {REFERENCES}, got {reference!r}")
    robot = model if isinstance(model, Robot) else robot_of(None if model is None else str(model))
    if plan_file is not None:
        return saved_setup(robot, plan_file, reference, duration)
    jp = path_of(robot, None if path is None else str(path))
    kw: dict[str, object] = {"N": N, "viscous": viscous, **robot_plan_options(robot, variant), **planner_options}
    if reference == "flexible":  # keep the flexible feedforward within the motor limits
        kw["tau_max"] = tuple((1.0 - FLEX_MARGIN) * robot.tau_max)
    if variant == "jerk":
        kw["lam"] = lam
    if variant not in planners.BUILTIN:  # a user's planner gets the fields its config has
        from testbed.config import field_names

        kw["lam"] = lam
        own = set(field_names(planners.resolve(variant).Config))
        kw = {k: v for k, v in kw.items() if k in own or k == "constraints"}  # make() refuses constraints
    from testbed.errors import user_call

    t_f = duration_of(duration, variant, lam, path, robot)  # refused before the planning where it must be
    planner = user_call(f"planner {variant!r}", "its set-up", planners.make, variant, **kw)
    plan = user_call(f"planner {variant!r}", "planning", planner.plan, jp, robot)
    if t_f is not None and (duration != "thesis" or t_f > plan.t_f):  # "thesis" only ever slows a plan
        plan = plan.time_scaled(t_f, robot)
    return Setup(robot, jp, plan, plan.sample(robot, robot.defaults.servo_period, flexible=reference == "flexible"))


def saved_setup(robot: Robot, plan_file: str | Path, reference: str = "rigid",
                duration: float | str | None = DEFAULT_DURATION) -> Setup:
    """The set-up of a plan saved by ``testbed plan --out FILE`` (:meth:`Plan.save`): its path and plan as
    saved, run at ``duration`` when that is a number of seconds (``thesis`` and ``planned``: as saved),
    sampled at 1 kHz. Refused, naming the file, when it is no plan or its joint count is not the robot's."""
    from testbed.errors import TrajectoryError

    p = Path(plan_file)
    if not p.is_file():
        raise ConfigError(f"--plan: no plan file {p}")
    try:
        plan = Plan.load(p)
    except TrajectoryError:
        raise
    except Exception as exc:  # a file numpy cannot read as a plan
        raise ConfigError(f"--plan: {p} is not a plan written by testbed plan --out ({type(exc).__name__}: "
                          f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
    n = np.asarray(plan.path.h(np.array([0.0]))).shape[-1]
    if n != robot.n:
        raise ConfigError(f"--plan: {p} has {n} joints, the robot {robot.path} {robot.n}")
    from planners.measures import feasibility_residual

    # a plan of another robot with as many joints: its torques are not this robot's inverse dynamics
    off = feasibility_residual(plan, robot)
    if not off <= SAVED_PLAN_TOL * float(np.max(robot.tau_max)):
        raise ConfigError(f"--plan: {p} was not planned for the robot {robot.path}: its torques differ from this "
                          f"robot's inverse dynamics by up to {off:.3g} Nm")
    if duration not in (None, "thesis", "planned"):
        t_f = duration_of(duration, plan.variant, 0.0, p, robot)
        if t_f is not None:
            plan = plan.time_scaled(t_f, robot)
    return Setup(robot, plan.path, plan, plan.sample(robot, robot.defaults.servo_period,
                                                     flexible=reference == "flexible"))


def default_plant(robot: Robot, seed: int = DEFAULT_SEED, **overrides: object) -> Plant:
    """The default plant: flexible joints, the model error of ``seed`` (0: the identified one), 20-bit encoders,
    with the robot's own plant fields (``robot.defaults.plant``: the toy arms are rigid) and then ``overrides``
    (PlantConfig fields)."""
    from dataclasses import replace

    from testbed.model.plant import check_loop

    cfg = replace(PlantConfig(seed=seed, **robot.defaults.plant), **overrides)
    check_loop(robot, cfg, f"the plant of {robot.path}")
    return Plant(robot, cfg)
