"""m16ib-testbed: time-optimal planning and tracking control of a FANUC M-16iB/20.

The packages follow the data flow: ``model`` -> ``path`` -> plan (the top-level ``planners``) ->
``reference`` -> control (the top-level ``controllers``) -> ``sim`` (the run) -> ``metrics``
(metrics and recordings) -> ``studies`` -> ``cli``. ``errors``, ``util`` and ``artifacts`` serve
every layer.
"""

from __future__ import annotations

from testbed import metrics, path, sim
from testbed.errors import TestbedError
from testbed.metrics import record
from testbed.model.plant import Plant, PlantConfig
from testbed.model.robot import Robot
from testbed.path import JointPath

__all__ = ["JointPath", "Plant", "PlantConfig", "Robot", "TestbedError", "metrics", "path", "record", "sim"]
