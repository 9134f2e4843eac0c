"""The shape parameters of the study's Cartesian path family (issue 38), and their file.

The thesis prints no control points of its Sec. 2.5 path, only what it keeps: 33 control points, cubic splines in
position and ZYX Euler angles, home at both ends, a non-constant orientation, one IK branch away from singularities
inside the joint ranges. The family keeps all of it: the base terms :data:`FAMILY_POSITION` and
:data:`FAMILY_EULER` (ours: the thesis prints none) with each group of terms scaled by one number,

- ``swing``: the y excursion (joint 1's swing about the base), 0.80 m at 1;
- ``reach``: the x terms (in and out along the arm), -0.35 m and 0.20 m at 1;
- ``lift``: the z terms (joints 2 and 3 lifting), -0.45 m and 0.30 m at 1;
- ``turn``: every Euler term (the wrist's turning), up to 0.9 rad at 1;
- ``ends``: the path parameter's speed at home, ``ds/du`` at both ends of the control points' parameter ``u``
  (the terms are taken at ``s = u - (1 - ends) sin(2 pi u) / (2 pi)``, monotone for ``0 < ends < 2``): below 1
  the control points crowd near home, as a path designed to leave home gently has them. It matters to the
  planners through the acceleration ramps of Fig. 3.1, which are laid over the path parameter (``s_lo = 0.02``):
  the slower the joints move per unit of it at home, the less the ramps cost.

All ones is the default path of earlier rounds, bit for bit. A shape file is JSON with these five fields
(``scenarios.path_fit`` writes the fitted one beside the robot's model).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from testbed.config import Bound, require
from testbed.errors import ConfigError

SHAPE_BOUNDS = (0.3, 3.0)  # each scale's allowed range (beyond it the loop leaves the M-16iB's workspace)
ENDS_BOUNDS = (0.02, 1.5)  # ``ends``: above 0 (the parameter must leave home), below 2 (s(u) monotone), with margin
Q5_MARGIN = 0.15  # rad: least |q5| along a path (the wrist singularity of the M-16iB is q5 = 0)
# The family's base terms about the home pose: per axis of the TCP's position (x, y, z, m) and of its ZYX Euler
# angles about the home tool frame (yaw, pitch, roll, rad), ``(a, b, k, windowed)`` of ``a env(s) + b sin(k pi s)
# w(s)`` with ``env = sin(pi s)^2`` and the window ``w = sin(pi s)`` where ``windowed``: a 3-D loop of about
# 0.5 m in front of the robot (joint 1 swings, joints 2 and 3 reach and lift), the wrist turning up to 0.6 rad
# while joint 5 stays about 1 rad from its singularity q5 = 0 (testbed.path.cartesian.default_cartesian_path).
FAMILY_POSITION = ((-0.35, 0.20, 6, True), (0.0, 0.80, 2, False), (-0.45, 0.30, 4, True))
FAMILY_EULER = ((0.0, 0.90, 2, False), (0.35, 0.25, 6, True), (0.0, 0.50, 4, True))


@dataclass(frozen=True)
class PathShape:
    """Scales of the default path's terms and the parameter's speed at home (module doc); each in
    :func:`bounds_of` its field."""

    swing: float = 1.0
    reach: float = 1.0
    lift: float = 1.0
    turn: float = 1.0
    ends: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):
            require(getattr(self, f.name), f"path shape field {f.name!r}", Bound(*bounds_of(f.name)))

    def as_tuple(self) -> tuple[float, ...]:
        """``(swing, reach, lift, turn, ends)``."""
        return tuple(getattr(self, f.name) for f in fields(self))


NAMES = tuple(f.name for f in fields(PathShape))


def bounds_of(name: str) -> tuple[float, float]:
    """The allowed range of the shape field ``name``: :data:`ENDS_BOUNDS` for ``ends``, else
    :data:`SHAPE_BOUNDS`."""
    return ENDS_BOUNDS if name == "ends" else SHAPE_BOUNDS


def parameter_of(u: np.ndarray, ends: float) -> np.ndarray:
    """The family's parameter ``s`` at the control points' ``u`` (module doc), same shape; ``ends = 1``: ``u``."""
    return u - (1.0 - ends) * np.sin(2.0 * np.pi * u) / (2.0 * np.pi)


def load_shape(path: str | Path) -> PathShape:
    """A :class:`PathShape` from a JSON file with its five fields (a ``"shape"`` object, or the fields at the top).

    Raises
    ------
    ConfigError
        The file is missing or not JSON, or a field is missing, unknown, non-finite or out of range (the message
        names the file, the field and the value).
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(f"path shape file {p}: cannot read it as JSON ({exc})") from None
    data = data.get("shape", data) if isinstance(data, dict) else data
    if not isinstance(data, dict):
        raise ConfigError(f"path shape file {p}: expected an object with fields {', '.join(NAMES)}")
    missing = [k for k in NAMES if k not in data]
    if missing:
        raise ConfigError(f"path shape file {p}: field {missing[0]!r} is missing (fields: {', '.join(NAMES)})")
    unknown = [k for k in data if k not in NAMES]
    if unknown:
        raise ConfigError(f"path shape file {p}: unknown field {unknown[0]!r} (fields: {', '.join(NAMES)})")
    try:
        return PathShape(**{k: data[k] for k in NAMES})
    except ConfigError as exc:
        raise ConfigError(f"path shape file {p}: {exc}") from None


def shape_json(shape: PathShape) -> dict[str, float]:
    """The five fields of ``shape``, for a shape file."""
    return asdict(shape)
