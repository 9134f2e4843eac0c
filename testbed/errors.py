"""Exception types. Every user-facing failure is a :class:`TestbedError`.

The CLI prints ``str(err)`` on one line and exits with code 2.
"""

from __future__ import annotations


class TestbedError(ValueError):
    """Base class for errors caused by bad input or an infeasible request."""

    __test__ = False  # not a pytest test class


class TestbedWarning(UserWarning):
    """A result that stands but deserves a look (coarse grid, saturated run, ...); the CLI prints it
    on stderr as ``testbed: warning: ...``."""


class ModelError(TestbedError):
    """The MJCF model is missing, malformed or lacks required elements."""


class PathError(TestbedError):
    """A path is malformed (NaN, non-monotone s, too few points) or unreachable."""


class PlanningError(TestbedError):
    """The planner could not produce an exactly feasible plan."""


class ConfigError(TestbedError):
    """A strategy configuration value is out of range."""


class TrajectoryError(TestbedError):
    """A reference trajectory has the wrong shape or contains NaN."""


class SimulationDiverged(TestbedError):
    """The closed loop diverged; ``run`` holds what was recorded up to the failure."""

    def __init__(self, message: str, run: object | None = None) -> None:
        super().__init__(message)
        self.run = run


class UserCodeError(TestbedError):
    """A user's code (a controller, planner or constraint) raised: the message names the class, the phase, the
    tick where there is one, and the exception; the original is chained (``--debug`` shows its traceback)."""


def _origin(exc: BaseException) -> str | None:
    """``Class.method`` of the innermost frame of ``exc``'s traceback that has a ``self`` (None: none has)."""
    tb, found = exc.__traceback__, None
    while tb is not None:
        obj = tb.tb_frame.f_locals.get("self")
        if obj is not None:
            found = f"{type(obj).__qualname__}.{tb.tb_frame.f_code.co_name}"
        tb = tb.tb_next
    return found


def user_code_error(what: str, phase: str, exc: BaseException) -> UserCodeError:
    """The one-line error of ``exc`` raised by ``what`` (e.g. ``controller 'my:Ctl'``) in ``phase``."""
    where = _origin(exc)
    at = f" in {where}" if where else ""
    return UserCodeError(f"{what} raised in {phase}{at}: {type(exc).__name__}: {exc}")


def user_call(what: str, phase: str, fn, *args, **kwargs):  # noqa: ANN001, ANN201 - any callable
    """``fn(*args, **kwargs)``, with any exception that is not a :class:`TestbedError` turned into a
    :class:`UserCodeError` naming ``what``, ``phase`` and where it raised."""
    try:
        return fn(*args, **kwargs)
    except TestbedError:
        raise
    except SystemExit as exc:  # a user's sys.exit(): reported as theirs, in one line, not as the testbed's exit
        raise user_code_error(what, phase, exc) from exc
    except Exception as exc:
        raise user_code_error(what, phase, exc) from exc
