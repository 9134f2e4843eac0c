"""The factors of the plant's model error ``Delta`` (:class:`testbed.model.plant.Delta`): their names, their
allowed range and their check, shared by the plant's config and the model file's ``delta_*`` numerics."""

from __future__ import annotations

import numpy as np

from testbed.config import Bound
from testbed.errors import ConfigError

DELTA_FIELDS = ("payload_rel", "links_rel", "friction_rel")  # the model error's factors (PlantConfig, model file)
FACTOR_RANGE = (-0.5, 1.5)  # a factor of Delta keeps its parameter within 0.5x..2.5x of the synthesis model's
FACTOR = Bound(*FACTOR_RANGE, lo_open=True, hi_open=True)


def check_factor(name: str, v: object, scalar: bool = False, where: str = "") -> float | tuple[float, ...]:
    """A factor of ``Delta`` (a number, or for the per-joint ones a sequence of numbers) each finite inside
    :data:`FACTOR_RANGE`; one line naming ``where``, the field and the value otherwise."""
    pre = f"{where}: " if where else ""
    lo, hi = FACTOR_RANGE
    vals = [v] if scalar or np.ndim(v) == 0 else list(np.asarray(v, dtype=object).ravel())
    for x in vals:
        if not FACTOR.admits(x):
            raise ConfigError(f"{pre}{name} must be {'a number' if scalar else 'a number or one per joint'} in "
                              f"({lo:g}, {hi:g}) (a relative error: {100 * lo:+.0f} % .. {100 * hi:+.0f} %), got {v!r}")
    return float(vals[0]) if scalar or np.ndim(v) == 0 else tuple(float(x) for x in vals)
