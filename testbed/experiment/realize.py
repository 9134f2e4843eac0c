"""An experiment made real: its robot, path, plan and 1 kHz reference (:class:`testbed.defaults.Setup`), cached by
the experiment's content (:mod:`testbed.cache`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from testbed.cache import Cache, code_digest, digest, robot_digest
from testbed.defaults import Setup, log, path_of, robot_of, setup
from testbed.experiment.value import Experiment
from testbed.model.robot import Robot


def robot_of_experiment(exp: Experiment) -> Robot:
    """The experiment's robot (its model file, loaded once per process)."""
    return robot_of(exp.robot)


def check(exp: Experiment) -> Robot:
    """Refuse, before any work, an experiment whose controllers or plant fields are not (:meth:`Experiment.check`),
    whose path file is bad or whose robot has no default path; returns its robot."""
    exp.check()
    robot = robot_of_experiment(exp)
    if exp.plan is None and (exp.path is not None or robot.defaults.path is None):
        path_of(robot, exp.path)  # a bad path file, or none: one line before any work
    return robot


def setup_key(exp: Experiment, robot: Robot) -> str:
    """The cache key of the experiment's set-up: the code, the robot as the planner sees it, the path by its
    source (a file's bytes, or the robot's default, which the robot's digest holds with its path file's bytes),
    the planner, the reference kind and the travel time. The plant and the controllers are not in it."""
    default = robot.defaults.path
    source: object = (Path(exp.plan).read_bytes() if exp.plan is not None else Path(exp.path).read_bytes()
                      if exp.path is not None else default if default in (None, "thesis")
                      else Path(default).read_bytes())
    return digest("setup", code_digest(), robot_digest(robot), source, exp.plan is not None, exp.path is not None,
                  exp.variant, exp.lam, exp.N, exp.reference, exp.duration,
                  *((exp.planner_options,) if exp.planner_options else ()))


def realize(exp: Experiment, cache: Cache | None = None, say: bool = False) -> Setup:
    """The experiment's set-up (:func:`testbed.defaults.setup`): plan ``exp.path`` (or run ``exp.plan``) at
    ``exp.duration`` and sample it at 1 kHz. With ``cache``, the path, the plan and its reference are reused
    where :func:`setup_key` is the same (``cache.setup_key`` is set; ``cache.said["setup"]`` says which).
    ``say``: a progress line on stderr before planning."""
    robot = robot_of_experiment(exp)

    def made() -> Setup:
        if exp.plan is None and say:
            what = f"{exp.variant}, lam = {exp.lam}" if exp.variant == "jerk" else exp.variant
            log(f"planning the near time-optimal trajectory ({what}; {exp.reference} reference) ...")
        return setup(robot, exp.variant, exp.lam, exp.N, reference=exp.reference, path=exp.path,
                     duration=exp.duration, plan_file=exp.plan, **dict(exp.planner_options))

    if cache is None or (exp.plan is not None and not Path(exp.plan).is_file()):
        return warn_speeds(made())  # (no plan file: refused there, in one line)
    cache.setup_key = setup_key(exp, robot)
    hit = cache.get("setup", cache.setup_key)
    if hit is not None:
        cache.said["setup"] = "reused"
        log(f"cache: the path, the plan and its reference reused ({cache.folder})")
        path, plan, reference, rho = hit  # (the key holds the code's digest: every entry read has this layout)
        return warn_speeds(Setup(robot, path, plan, reference), rho)
    st = made()
    rho = speed_ratios(st)  # kept with the set-up: a cached rerun then needs no planner import to warn
    cache.put("setup", cache.setup_key, (st.path, st.plan, st.reference, rho))
    cache.said["setup"] = "computed"
    return warn_speeds(st, rho)


def speed_ratios(st: Setup) -> np.ndarray | None:
    """Peak speed / rated speed per joint of ``st``'s plan as executed, (n,) (:func:`planners.measures.speed_ratio`);
    None where the plan was planned with the rated speeds (it keeps them)."""
    if getattr(st.plan.config, "speed_limits", True):
        return None
    from planners.measures import speed_ratio  # here: planners' imports hold scipy.sparse (0.2 s)

    return speed_ratio(st.plan, st.robot)


def warn_speeds(st: Setup, rho: np.ndarray | None = None) -> Setup:
    """``st``, after a :class:`~testbed.errors.TestbedWarning` where its plan, planned without the rated speeds
    (the robot folder's ``speed_limits`` false: the thesis's constraint set), runs a joint faster than its rated
    speed as executed (issue 51: a path the real robot could not follow), naming each such joint and its ratio.
    Not refused: the thesis plans with the torque limits alone. ``rho``: :func:`speed_ratios` of ``st`` where
    known (None: computed here)."""
    import warnings

    from testbed.errors import TestbedWarning

    rho = speed_ratios(st) if rho is None else rho
    if rho is None:
        return st
    over = [f"joint {j + 1} at {r:.2f}x" for j, r in enumerate(rho) if r > 1.0 + SPEED_SLACK]
    if over:
        warnings.warn(f"the plan, executed in {st.plan.t_f:.3f} s and planned without the rated speeds, runs "
                      f"{', '.join(over)} its rated speed: the robot's motors could not follow it", TestbedWarning,
                      stacklevel=2)
    return st


SPEED_SLACK = 1e-3  # a peak within 0.1 % of the rated speed is at it (the 1 kHz samples' rounding)
