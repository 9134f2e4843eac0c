"""The planner protocol: a strategy that turns a joint path into a :class:`~testbed.reference.Plan`."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

if TYPE_CHECKING:
    from testbed.model.robot import Robot
    from testbed.path import JointPath
    from testbed.reference import Plan


class Planner(ABC):
    """A path-parameterization strategy.

    Subclasses set ``Config`` (a frozen dataclass of their options) and implement :meth:`plan`,
    which returns a complete :class:`~testbed.reference.Plan` (grid ``s``, ``a``, ``b``, ``c``, ``d``,
    torques, times, status) or raises :class:`testbed.errors.PlanningError` naming the cause.
    Register one with :func:`planners.register`.
    """

    Config: ClassVar[type]

    def __init__(self, config: Any = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def plan(self, path: JointPath, robot: Robot) -> Plan:
        """The plan of ``path`` for ``robot``."""
