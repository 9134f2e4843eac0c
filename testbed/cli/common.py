"""What the subcommands share: the parser class, output, the option groups and their argument types.

Nothing heavy is imported here: building the parser (``testbed --help``) loads no solver, model or
simulator.
"""

from __future__ import annotations

import argparse
import json
from typing import Any, NoReturn

from testbed.artifacts import RUNS_FILE  # noqa: F401 - the subcommands' help texts name it
from testbed.progress import log  # the subcommands' progress and messages (one shared line state)
from testbed.study_defaults import DEFAULT_CONTROLLERS, DEFAULT_LAM, DEFAULT_N, DEFAULT_SEED, DEFAULT_VARIANT, N_MAX  # noqa: F401

DEFAULT_MODEL = "models/m16ib/m16ib.xml"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        log(f"testbed: error: {message}")
        raise SystemExit(2)


def emit(args: argparse.Namespace, data: dict, human: str) -> None:
    """Print ``data`` as one JSON object (``--json``) or the human text."""
    from testbed.util import jsonable

    if args.json:
        print(json.dumps(jsonable(data)))
    else:
        print(human)


def fmt(v: Any, digits: int = 4) -> str:
    """Numbers as text, ``digits`` significant figures, space separated."""
    import numpy as np

    return " ".join(f"{x:.{digits}g}" for x in np.atleast_1d(v))


def model_of(args: argparse.Namespace, identified: bool = True) -> str | None:
    """The ``--robot`` folder's or the ``--model`` file's MJCF, or None for the shipped default robot (also when
    run outside the repository). ``identified``: refuse a folder that names identified values its model lacks
    (:func:`~testbed.model.robot_defaults.require_identified`; off for ``testbed identify``, which makes them)."""
    robot = getattr(args, "robot", None)
    if robot is not None:
        from testbed.errors import ConfigError

        if args.model is not None:
            raise ConfigError(f"give --robot or --model, not both (--robot {robot}, --model {args.model})")
        from testbed.model import robots

        return checked(str(robots.model_of(robot)), identified)
    return checked(args.model, identified)


def checked(model: str | None, identified: bool = True) -> str | None:
    """``model`` after its robot loaded with its defaults (a malformed robot folder: one line before any work)."""
    from testbed.defaults import robot_of
    from testbed.model.robot_defaults import require_identified

    robot = robot_of(model)
    _ = robot.defaults
    if identified:
        require_identified(robot)
    return model


def flag_of(parser: argparse.ArgumentParser, dest: str) -> str:
    """The flag a user types for the option stored as ``dest`` (its longest option string: ``--path`` for
    ``path_file``)."""
    for action in parser._actions:
        if action.dest == dest and action.option_strings:
            return max(action.option_strings, key=len)
    return "--" + dest.replace("_", "-")


def refuse_unused(args: argparse.Namespace, parser: argparse.ArgumentParser, when: str, names: tuple[str, ...]) -> None:
    """Raise a one-line error for options given that ``when`` ignores (compared with their defaults)."""
    from testbed.errors import ConfigError

    given = [n for n in names if getattr(args, n, None) != parser.get_default(n)]
    if given:
        flags = ", ".join(flag_of(parser, n) for n in given)
        raise ConfigError(f"{flags} {'is' if len(given) == 1 else 'are'} not used {when}; drop "
                          f"{'it' if len(given) == 1 else 'them'}")


# ---- argument types -------------------------------------------------------------------------
def _field_arg(module: str, cls: str, name: str, what: str) -> Any:
    """An argparse type that reads the text as field ``name`` of config ``module.cls`` (:func:`testbed.config.parse`);
    its range is the config's own check, made when the config is built, before any work: nothing checked twice."""

    def parse(value: str) -> Any:
        import importlib

        from testbed import config
        from testbed.errors import ConfigError

        try:
            return config.parse(getattr(importlib.import_module(module), cls), name, value, what)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = name  # argparse names the type in its own messages
    return parse


lam_arg = _field_arg("planners.options", "JerkConfig", "lam", "lam")
tcp_speed_arg = _field_arg("planners.constraints", "TcpSpeedLimit", "v_max", "the TCP speed limit (--tcp-speed, m/s)")


def planner_constraints(args: argparse.Namespace) -> dict[str, Any]:
    """The constraint objects the planning options ask for, as ``planners.make`` keywords (``{}``: none).

    Refuses first an option the chosen variant ignores: ``--lam`` with a built-in variant other than jerk.
    """
    import planners
    from testbed.errors import ConfigError

    variant = getattr(args, "variant", None)
    if variant in planners.BUILTIN and variant != "jerk" and getattr(args, "lam", DEFAULT_LAM) != DEFAULT_LAM:
        raise ConfigError(f"--lam applies to the jerk variant only, not {variant!r}")
    v = getattr(args, "tcp_speed", None)
    if v is None:
        return {}
    from planners.constraints import TcpSpeedLimit

    try:
        return {"constraints": (TcpSpeedLimit(v),)}
    except ConfigError as exc:
        raise ConfigError(f"--tcp-speed (m/s): {exc}") from None


def _integer_arg(value: str, what: str, bound: Any) -> int:
    from testbed.config import require

    try:
        v = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{what} must be an integer, got {value!r}") from None
    return int(require(v, what, bound, error=argparse.ArgumentTypeError))


def seed_arg(value: str) -> int:
    """A seed: an integer >= 0."""
    from testbed.config import COUNT

    return _integer_arg(value, "seed", COUNT)


def non_negative_int(value: str) -> int:
    """A count that may be zero."""
    from testbed.config import COUNT

    return _integer_arg(value, "the count", COUNT)


def positive_int(value: str) -> int:
    """A count of at least one."""
    from testbed.config import Bound

    return _integer_arg(value, "the count", Bound(1.0, integer=True))


def controllers_arg(value: str) -> list[str]:
    """A comma list of controller names or ``module:Class`` (resolved later, with the work)."""
    import controllers

    names = [v.strip() for v in value.split(",")]
    if any(not n for n in names):
        raise argparse.ArgumentTypeError(f"empty controller name in {value!r} (a comma list of names, none empty)")
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"controller listed twice in {value!r}")
    known = controllers.names()
    bad = [n for n in names if n not in known and ":" not in n]
    if bad or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller(s) {', '.join(bad) or value!r}; choose from {', '.join(known)} or give module:Class")
    return names


def controller_arg(value: str) -> str:
    names = controllers_arg(value)
    if len(names) != 1:
        raise argparse.ArgumentTypeError(f"one controller, got {value!r}")
    return names[0]


def variant_arg(value: str) -> str:
    import planners

    if value not in planners.names() and ":" not in value:
        raise argparse.ArgumentTypeError(f"invalid choice {value!r}; choose from {', '.join(planners.names())} or "
                                         "give module:Class")
    return value


# ---- option groups --------------------------------------------------------------------------
def common(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--robot", metavar="NAME", help="a robot folder: a shipped robot's name (models/<NAME>/: m16ib, "
                    "puma560, toy_1dof, toy_2dof) or a folder with a robot.json; its model, gains, limits and path "
                    "(default: the M-16iB)")
    sp.add_argument("--model", help="MJCF plant file, a bare model: its gains and limits by the written rules "
                    "(testbed/model/robot_defaults.py), or its robot folder's where it lies in one; default "
                    f"{DEFAULT_MODEL}")
    sp.add_argument("--json", action="store_true", help="print one JSON object on stdout (default off: a table)")
    sp.add_argument("--debug", action="store_true",
                    help="after an error's one line, print its traceback, a user's code's included (default off; "
                    "or TESTBED_DEBUG=1)")


def reference(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--reference", choices=["rigid", "flexible"], default="rigid",
                    help="motor-side reference: rigid theta = G q, or flexible (theta = G (q + delta), the "
                    "planned spring deflection delta, rad); default %(default)s")


def option(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("-o", dest="option", action="append", metavar="CTL.FIELD=VALUE",
                    help="controller config field in the field's own unit (repeatable), e.g. -o pwa.gamma=8, "
                    "-o pid.K_P=4,4,1,1,0.04,0.1 (vectors: comma list or [a, b, ...]; booleans: true/false, "
                    "on/off); default: none, the thesis's values")


class DeprecatedAlias(argparse.Action):
    """An old option name kept for one release: it sets its new option's value and says, in one line on
    stderr, which name to use."""

    def __init__(self, *args: Any, new: str, **kwargs: Any) -> None:
        self.new = new
        super().__init__(*args, **kwargs)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        log(f"testbed: warning: {option_string} is deprecated and goes in the next release; use {self.new}")
        setattr(namespace, self.dest, values)


def grid(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--grid-points", "--N", dest="N", type=grid_points_arg, default=DEFAULT_N, metavar="N",
                    help=f"planner grid points N (default {DEFAULT_N}): the points on s in [0, 1] where "
                    "the dynamics are enforced; at least 50, coarser than 1200 the plan also reports its grid "
                    f"error; at most {N_MAX}, the finest grid measured to solve exactly. Time and memory grow about "
                    "linearly to N = 1200 and faster above (docs/benchmarks.md)")
    sp.add_argument("--n", dest="N", type=grid_points_arg, action=DeprecatedAlias, new="--grid-points",
                    help=argparse.SUPPRESS)


def path_file(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--path", dest="path_file", metavar="FILE",
                    help="your own path: joint waypoints, .csv (rows of n joint angles, rad; a header line is "
                    "allowed) or .npz (q (N, n) rad, optional s (N,) in [0, 1]), splined like JointPath.from_samples; "
                    "or TCP waypoints through the IK, .csv with the header x,y,z (m; the tool keeps its home "
                    "orientation) or x,y,z,psi,theta,phi (plus ZYX Euler angles, rad, world frame) or .npz (p (N, 3) "
                    "m, optional euler (N, 3) rad, s (N,)) (default: the robot's own path, robot.json; the "
                    "M-16iB's: the thesis's Cartesian path through the IK)")


def plan_file(sp: argparse.ArgumentParser) -> None:
    """``--plan FILE``; its help names the planning options of ``sp`` (added before it) that it refuses."""
    dests = {a.dest for a in sp._actions}
    flags = [flag_of(sp, n) for n in PLANNING_OPTIONS if n in dests]
    refused = ", ".join(flags[:-1]) + f" or {flags[-1]}" if len(flags) > 1 else "".join(flags)
    sp.add_argument("--plan", dest="plan_file", metavar="FILE",
                    help="run a plan saved by testbed plan --out FILE (.npz) instead of planning: its path and "
                    "timing as saved (--duration T rescales it to T s)" + (f"; refused with {refused}" if refused
                                                                          else "")
                    + " (default: plan the default study)")


CACHE_DIR = ".testbed-cache"  # testbed compare's cache folder, beside its recording (testbed.cache)
PLANNING_OPTIONS = ("variant", "lam", "N", "path_file", "tcp_speed")


def refuse_planning_with_plan(args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """``--plan FILE`` runs a saved plan: the options that would make a new one are refused."""
    if getattr(args, "plan_file", None) is not None:
        refuse_unused(args, parser, "with --plan (the saved plan is run as saved)",
                      tuple(n for n in PLANNING_OPTIONS if hasattr(args, n)))


def study_fields(args: argparse.Namespace, model: str | None) -> dict[str, Any]:
    """The study fields of a campaign (``--path``, ``--plan``, ``--duration``: :data:`testbed.campaign.STUDY_FIELDS`),
    each checked before any run: the path file loads on the robot, the plan file is one of this robot, the
    travel time is one; ``--path`` with ``--plan`` is refused (the saved plan has its path)."""
    from testbed.errors import ConfigError
    from testbed.experiment import Experiment, check, realize
    from testbed.study_defaults import DEFAULT_DURATION

    path, plan, duration = getattr(args, "path_file", None), getattr(args, "plan_file", None), args.duration
    if path is not None and plan is not None:
        raise ConfigError("--path is not used with --plan (the saved plan is run on its own path); drop it")
    exp = Experiment(robot=model, path=path, plan=plan, duration=duration)
    check(exp)  # the path file loads on the robot
    if plan is not None or duration != DEFAULT_DURATION:  # a plan of this robot; a time no shorter than the plan's
        realize(exp)
    return {"path": path, "plan": plan, "duration": duration}


def planning(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--variant", type=variant_arg, default=DEFAULT_VARIANT,
                    help="planner variant: time-optimal, accel, jerk, a registered planner or module:Class "
                    "(default %(default)s)")
    sp.add_argument("--lam", type=lam_arg, default=DEFAULT_LAM,
                    help="jerk weight lambda, s: the time the objective trades for one unit of total jerk, "
                    "the sum of |change of ddq / qdd_max| between grid points, eq. (3.13) (jerk variant only; "
                    "default %(default)s)")
    sp.add_argument("--tcp-speed", type=tcp_speed_arg, metavar="V",
                    help="also keep the TCP's speed under V m/s (planners.constraints.TcpSpeedLimit; built-in "
                    "variants only; default: no Cartesian limit, the rated joint speeds only)")
    grid(sp)
    path_file(sp)


def grid_points_arg(value: str) -> int:
    """``--grid-points``'s type: :func:`testbed.study_defaults.check_grid_points`, refused by argparse before any
    work."""
    from testbed.errors import ConfigError
    from testbed.study_defaults import check_grid_points

    try:
        N = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {value!r} (grid points N must be an integer)") from None
    try:
        return check_grid_points(N)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def duration_arg(value: str) -> float | str:
    """``--duration``'s type: :func:`testbed.study_defaults.parse_duration`, refused by argparse before any work."""
    from testbed.errors import ConfigError
    from testbed.study_defaults import parse_duration

    try:
        return parse_duration(value)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def duration(sp: argparse.ArgumentParser) -> None:
    from testbed.study_defaults import DEFAULT_DURATION  # not testbed.defaults: --help loads no plant (issue 54)

    sp.add_argument("--duration", type=duration_arg, default=DEFAULT_DURATION, metavar="T",
                    help="travel time the plan is run at: 'planned' (as the planner solved it: on the M-16iB's path "
                    "fitted to the thesis's travel times under the rated speeds, a few percent off them, "
                    "docs/study.md), 'thesis' (for the jerk variant "
                    "on the thesis's path, the thesis's own at that lambda, Table 3.1, by a uniform time scaling where "
                    "that is slower than the plan; the other variants as planned) or a time in s no shorter than the "
                    "plan's (default %(default)s)")


def time_budget(sp: argparse.ArgumentParser) -> None:
    from testbed.time_budget import RUN_ESTIMATE_S, TIME_BUDGET_S

    sp.add_argument("--time-budget", type=float, default=None, metavar="S",
                    help=f"refuse, before any run, a campaign estimated over S s ({RUN_ESTIMATE_S:g} s per run on one "
                    f"process; default {TIME_BUDGET_S:g})")


SEED_HELP = "plant seed (0: the identified model error; k >= 1: a draw from its intervals)"


def seed(sp: argparse.ArgumentParser, what: str = SEED_HELP, unset: bool = False) -> None:
    # unset: None by default, so that a study can refuse --seed together with --seeds
    sp.add_argument("--seed", type=seed_arg, default=None if unset else DEFAULT_SEED,
                    help=f"{what}, an integer >= 0 (default {DEFAULT_SEED})")


def jobs(sp: argparse.ArgumentParser, what: str) -> None:
    sp.add_argument("--jobs", type=positive_int, default=2, help=f"{what} (default %(default)s)")


def plant(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--plant", dest="plant_field", action="append", metavar="FIELD=V",
                    help="plant field (repeatable), the PlantConfig fields of campaign --grid: the model "
                    "error's sizes payload_rel, links_rel, friction_rel (fractions), encoder_bits, velocity, delay "
                    "(ticks), rigid, perturb, draw_stiffness, coulomb, joint_stiffness (Nm/rad), joint_damping "
                    "(Nm s/rad); default: the default plant")


def backend(sp: argparse.ArgumentParser, what: str) -> None:
    sp.add_argument("--backend", choices=["local", "ray"], default="local",
                    help=f"engine for {what}: a local process pool or Ray tasks (default %(default)s)")
    sp.add_argument("--address", help="Ray cluster HOST:PORT or auto, with --backend ray (default: a local cluster "
                    "of --jobs CPUs)")


def check_backend(args: argparse.Namespace) -> None:
    """``--address`` needs ``--backend ray``."""
    from testbed.errors import ConfigError

    if getattr(args, "address", None) and args.backend != "ray":
        raise ConfigError("--address names a Ray cluster: it needs --backend ray")
