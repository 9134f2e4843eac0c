"""m16ib-testbed: time-optimal planning and tracking control of a FANUC M-16iB/20."""

from __future__ import annotations

from testbed import metrics, path, record, sim
from testbed.errors import TestbedError
from testbed.path import JointPath
from testbed.plant import Plant, PlantConfig
from testbed.robot import Robot

__all__ = ["JointPath", "Plant", "PlantConfig", "Robot", "TestbedError", "metrics", "path", "record", "sim"]
