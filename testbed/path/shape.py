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

Issue 51 widens the family so that joint 1's load can lead: three offsets in metres, each zero on the path
above (its terms under the envelope ``env = sin(pi s)^2``, zero with zero slope at home):

- ``out``: the loop's centre moved out along the home TCP's x (away from the base: a longer lever for joint 1,
  more of the payload's weight on joints 2 and 3), ``out env(s)``;
- ``height``: the loop's centre moved up (down where negative), ``height env(s)``;
- ``wiggle``: a second swing term in y, ``wiggle sin(10 pi s) sin(pi s)``: joint 1 turns back ten more times.
  More reversals at the same travel time are lower joint speeds: a bang-bang leg of length ``d`` takes
  ``2 sqrt(d / qdd)`` at a peak speed ``sqrt(d qdd)``, so ``n`` legs in a time ``T`` peak at ``T qdd / (2 n)``;
  and the jerk plans' times grow with the path's acceleration changes, which grow with ``n`` faster than its
  speeds do.

All ones and zero offsets is the default path of earlier rounds, bit for bit. A shape file is JSON with these
fields (``scenarios.path_fit`` writes the fitted one beside the robot's model); a file of the five scales alone
(earlier rounds') reads the offsets as zero.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from testbed.config import Bound, require
from testbed.errors import ConfigError

SHAPE_BOUNDS = (0.3, 3.0)  # each scale's allowed range (beyond it the loop leaves the M-16iB's workspace)
# each offset's allowed range, m: the M-16iB/20 reaches 1.885 m (FANUC's data sheet; the home TCP sits 1.10 m out
# and 1.26 m up), so the loop's centre stays within about half a metre of home, the wiggle within the swing's
OFFSET_BOUNDS = {"out": (-0.4, 0.6), "height": (-0.8, 0.4), "wiggle": (-0.6, 0.6)}
# ``wiggle``'s term in y, (a, b, k, windowed) as in FAMILY_POSITION: five periods, six or seven of the 33 control
# points each (a slower wiggle, three periods, left the fit's travel times 22-30 % short at the rated speeds)
WIGGLE_TERM = (0.0, 1.0, 10, True)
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
    out: float = 0.0
    height: float = 0.0
    wiggle: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            require(getattr(self, f.name), f"path shape field {f.name!r}", Bound(*bounds_of(f.name)))

    def as_tuple(self) -> tuple[float, ...]:
        """``(swing, reach, lift, turn, ends, out, height, wiggle)``."""
        return tuple(getattr(self, f.name) for f in fields(self))


NAMES = tuple(f.name for f in fields(PathShape))
OFFSETS = tuple(OFFSET_BOUNDS)  # the fields in metres (zero: the earlier family); the rest are scales
LEGACY = tuple(k for k in NAMES if k not in OFFSETS)  # an earlier round's file holds these alone


def bounds_of(name: str) -> tuple[float, float]:
    """The allowed range of the shape field ``name``: :data:`ENDS_BOUNDS` for ``ends``, an offset's
    :data:`OFFSET_BOUNDS`, else :data:`SHAPE_BOUNDS`."""
    if name in OFFSET_BOUNDS:
        return OFFSET_BOUNDS[name]
    return ENDS_BOUNDS if name == "ends" else SHAPE_BOUNDS


def parameter_of(u: np.ndarray, ends: float) -> np.ndarray:
    """The family's parameter ``s`` at the control points' ``u`` (module doc), same shape; ``ends = 1``: ``u``."""
    return u - (1.0 - ends) * np.sin(2.0 * np.pi * u) / (2.0 * np.pi)


def load_shape(path: str | Path) -> PathShape:
    """A :class:`PathShape` from a JSON file with its fields (a ``"shape"`` object, or the fields at the top; the
    offsets may be left out: zero).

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
    missing = [k for k in LEGACY if k not in data]
    if missing:
        raise ConfigError(f"path shape file {p}: field {missing[0]!r} is missing (fields: {', '.join(NAMES)})")
    unknown = [k for k in data if k not in NAMES]
    if unknown:
        raise ConfigError(f"path shape file {p}: unknown field {unknown[0]!r} (fields: {', '.join(NAMES)})")
    try:
        return PathShape(**{k: data[k] for k in NAMES if k in data})
    except ConfigError as exc:
        raise ConfigError(f"path shape file {p}: {exc}") from None


def folder_shape(path_shape: str | Path | None) -> PathShape:
    """The shape a robot folder names (``robot.json``'s ``path_shape``: :func:`load_shape`), or the typed shape
    where it names none."""
    return PathShape() if path_shape is None else load_shape(path_shape)


def shape_json(shape: PathShape) -> dict[str, float]:
    """The fields of ``shape``, for a shape file."""
    return asdict(shape)
