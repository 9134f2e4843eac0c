"""A robot's defaults: servo period, PID gains, LQ torque weights, acceleration limits, the arm's joints,
default path, published comparison rows and printed gains.

A robot folder (``models/<name>/``) holds them in ``robot.json`` beside its MJCF, each number with its source
in the file's ``notes``; each field is a value or ``"rule"``; the published rows and printed gains are files
beside it (:mod:`testbed.model.published`). A bare MJCF (no ``robot.json`` beside it) gets every field by the
written rules below; a field that no rule can give (the default path) is refused with one line naming what is
missing, never borrowed from another robot.

The rules (motor side, joint ``i``; ``J_i = M_ii(home) / G_i^2`` the rotor inertia plus the reflected link
inertia of the rigid twin at home, ``Ts`` the servo period):

- **PID** (:func:`pid_rule`): a critically damped pole pair at ``w_i`` on the joint's own inertia,
  ``K_P = J_i w_i^2``, ``K_V = 2 J_i w_i``, ``K_I = 2 K_P`` (the integral corner at 2 rad/s).
  ``w_i = min(W_PID, w_floor_i, w_mode / 3)``: :data:`W_PID` near the thesis's PD corners (its
  ``K_P / K_V`` is 10-23 rad/s), the sampled speed loop's stability floor ``K_V <= J_m / Ts`` (half of its
  limit ``2 J_m / Ts``, so ``w_floor = J_m / (2 J_i Ts)``), and a third of the lowest locked-rotor mode.
- **LQ torque weights** (:func:`bryson_rule`): Bryson's rule with the PID's torque at a 1 rad motor error as the
  acceptable torque, ``R_i = 1 / K_P,i^2``: with the unit position weight the LQ position gain of a decoupled
  joint is then ``K_P`` (the comparability of thesis eq. 5.27; the thesis's own Bryson torques are 1.0-1.5x
  its ``K_P``). Bryson's rule on the torque limit instead (``1 / u_max^2``) measured LQ gains 4-24x PID's
  on the PUMA 560 (``testbed compare --robot puma560``), no comparison of controllers.
- **Acceleration limit** (:func:`qdd_rule`): half the acceleration the rated link torque gives the joint's
  own home inertia, ``qdd_max_i = tau_max_i / (2 M_ii(home))``.
- **Servo period**: :data:`TS_RULE` (1 kHz, the thesis's and most industrial servos' rate).
- **Arm joints** (``coupling="blocks"``): the first :data:`ARM_RULE` joints (at most n) are the arm, the rest
  the wrist.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from testbed.config import POSITIVE, Bound, require, require_array
from testbed.errors import ModelError
from testbed.model.published import Comparison, load_comparison, read_object
from testbed.study_defaults import DEFAULT_RAMP, RAMPS

Robot = Any  # a testbed.model.robot.Robot (that module imports this one: the annotation names it only)

DEFAULTS_FILE = "robot.json"
RULE = "rule"
IDENTIFIED = "identified"  # K_I: the rule at the scale ``testbed identify`` fitted (the model's numeric ki_scale)
UNIDENTIFIED = "identified, but the model carries no identified values"  # source of K_I without them (the rule)
KI_NUMERIC = "ki_scale"  # that scale's numeric in the model (testbed.identify.stage2), with _lo and _hi
FAMILY = "thesis"  # the path value naming the Sec. 2.5 path family (testbed/path/shape.py), with a shape file
ARM_RULE = 3  # joints before the wrist (a 6-axis arm's 3), where robot.json gives no arm_joints
W_PID = 20.0  # rad/s, PID pole pair of the rule (the thesis's PD corners K_P / K_V: 10-23 rad/s)
TS_RULE = 1e-3  # s, servo period of the rule
FIELDS = ("servo_period", "K_P", "K_V", "K_I", "R_atv", "R_pwa", "qdd_max", "arm_joints", "path", "path_shape",
          "speed_limits", "ramp", "comparison", "printed_gains", "plant")
VECTORS = ("K_P", "K_V", "K_I", "R_atv", "R_pwa", "qdd_max")


@dataclass(frozen=True)
class RobotDefaults:
    """What a study takes from the robot when the user gives nothing.

    Attributes
    ----------
    servo_period : float
        s.
    K_P, K_V, K_I : ndarray, shape (n,)
        PID gains, motor side: Nm/rad, Nm s/rad, Nm/(rad s).
    R_atv, R_pwa : ndarray, shape (n,)
        Diagonals of the LQ torque weights of the ATV / TV-LQR trackers and of the PWA regions, 1/Nm^2.
    qdd_max : ndarray, shape (n,)
        Mid-path joint acceleration limit of the accel and jerk planners, rad/s^2.
    path : str or None
        ``"thesis"`` (the Sec. 2.5 path family of :mod:`testbed.path.shape`, at the folder's ``path_shape``), a
        path file (absolute), or None (no default path: the user names one).
    path_shape : str or None
        With ``path = "thesis"``: the shape file (absolute) of the path family's scales
        (:mod:`testbed.path.shape`), fitted to the published travel times by ``scenarios.path_fit``.
    speed_limits : bool
        Whether the default study's plan keeps the rated joint speeds (``planners`` ``speed_limits``). The
        thesis plans with the torque limits alone (Sec. 2.5, 3.1, 3.2): the M-16iB's folder says false.
    ramp : str
        The acceleration ramps of the default study's accel and jerk plans (``planners`` ``ramp``:
        ``"cbrt"``, the default, or ``"linear"``, the literal profile of Fig. 3.1, whose travel time is the
        grid's: the M-16iB's folder says linear, the thesis's problem at its N = 1200).
    comparison : Comparison or None
        The robot's published rows and travel times (its folder's ``comparison.json``), None where it has none.
    printed_gains : str or None
        The file (absolute) of the gains its source printed, which ``testbed identify`` fits, None where none.
    arm_joints : int
        How many joints, from the base, form the arm (``coupling="blocks"`` keeps arm and wrist apart).
    plant : dict
        :class:`~testbed.model.plant.PlantConfig` fields of the robot's default plant (the toy arms: rigid).
    source : dict of str to str
        Per field, ``"rule"`` or where the value came from.
    """

    servo_period: float
    K_P: np.ndarray
    K_V: np.ndarray
    K_I: np.ndarray
    R_atv: np.ndarray
    R_pwa: np.ndarray
    qdd_max: np.ndarray
    path: str | None
    comparison: Comparison | None
    source: dict[str, str]
    plant: dict[str, Any]
    path_shape: str | None = None
    speed_limits: bool = True
    ramp: str = DEFAULT_RAMP
    printed_gains: str | None = None
    arm_joints: int = ARM_RULE


def _home_inertia(robot: Robot) -> np.ndarray:
    """Diagonal of the rigid twin's ``M(home)`` (rotor armature included), (n,), kg m^2."""
    return np.diag(robot.rigid.M(robot.home_q)).copy()


def pid_rule(robot: Robot, Ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``K_P``, ``K_V``, ``K_I`` (n,) of the PID rule (module doc)."""
    G, J_m = robot.G, robot.J_m
    J = _home_inertia(robot) / G**2
    w = np.full(len(G), W_PID)
    w = np.minimum(w, J_m / (2.0 * J * Ts))
    if np.all(robot.drive.K > 0):
        w = np.minimum(w, 2 * np.pi * float(np.min(robot.locked_rotor_modes())) / 3.0)
    K_P = J * w**2
    return K_P, 2.0 * J * w, ki_rule(K_P)


def ki_rule(K_P: np.ndarray) -> np.ndarray:
    """``K_I`` (n,) of the rule, ``2 K_P`` (module doc; the thesis gives no K_I), Nm/(rad s)."""
    return 2.0 * np.asarray(K_P, float)


def bryson_rule(K_P: np.ndarray) -> np.ndarray:
    """``R`` (n,) of the LQ weight rule, ``1 / K_P^2`` (module doc), 1/Nm^2."""
    return 1.0 / np.asarray(K_P, float) ** 2


def qdd_rule(robot: Robot) -> np.ndarray:
    """``qdd_max`` (n,) of the acceleration rule, rad/s^2."""
    return np.asarray(robot.tau_max, float) / (2.0 * _home_inertia(robot))


def _vector(file: Path, key: str, value: Any, n: int) -> np.ndarray:
    if value is None:
        raise ModelError(f"{file}: {key} must be {n} numbers (the model has {n} joints), got None")
    return require_array(value, f"{file}: {key} ({n} values: the model has {n} joints)", POSITIVE, (n,),
                         error=ModelError)


def read_defaults(file: Path) -> dict[str, Any]:
    """The fields of a ``robot.json`` (an object of known fields), one line naming the file where it is not."""
    data = read_object(file, "robot defaults")
    unknown = sorted(set(data) - set(FIELDS) - {"model", "prior", "name", "notes"})
    if unknown:
        raise ModelError(f"{file}: unknown field {unknown[0]!r} (fields: {', '.join(FIELDS)})")
    return data


def defaults_file(model: Path) -> Path | None:
    """The ``robot.json`` beside model file ``model``, or None for a bare MJCF."""
    f = Path(model).resolve().parent / DEFAULTS_FILE
    return f if f.is_file() else None


def load_defaults(robot: Robot) -> RobotDefaults:
    """The defaults of ``robot``: its folder's ``robot.json`` where it has one, the rules otherwise."""
    file = defaults_file(robot.path)
    data = read_defaults(file) if file is not None else {}
    where = str(file) if file is not None else f"{robot.path} (no {DEFAULTS_FILE})"
    n = robot.n
    src: dict[str, str] = {}

    ki_identified = data.get("K_I") == IDENTIFIED
    if ki_identified:
        data = {k: v for k, v in data.items() if k != "K_I"}

    def given(key: str) -> Any:
        v = data.get(key, RULE)
        if isinstance(v, str) and v != RULE:
            raise ModelError(f"{where}: {key} must be a value (its source in the file's notes) or 'rule', got {v!r}")
        src[key] = RULE if (isinstance(v, str) and v == RULE) else str(file)
        return None if src[key] == RULE else v

    Ts = given("servo_period")
    if Ts is None:
        Ts = TS_RULE
    else:
        Ts = require(Ts, f"{where}: servo_period (s)", Bound(0.0, 0.1, lo_open=True), error=ModelError)
    vec = {k: given(k) for k in VECTORS}
    rule_pid = None
    if any(vec[k] is None for k in ("K_P", "K_V", "K_I")):
        rule_pid = pid_rule(robot, float(Ts))
    out: dict[str, np.ndarray] = {}
    for i, k in enumerate(("K_P", "K_V")):
        out[k] = rule_pid[i] if vec[k] is None else _vector(file, k, vec[k], n)
    out["K_I"] = ki_rule(out["K_P"]) if vec["K_I"] is None else _vector(file, "K_I", vec["K_I"], n)
    if ki_identified and robot.ki_scale is not None:  # the rule at the identified scale (none: the rule)
        out["K_I"] = out["K_I"] * require(robot.ki_scale, f"{robot.path}: numeric {KI_NUMERIC!r}", POSITIVE,
                                          error=ModelError)
        src["K_I"] = f"identified: the rule x {robot.ki_scale:.4g} (the model's numeric {KI_NUMERIC})"
    elif ki_identified:  # the folder says identified, the model carries no identified values: not a study's robot
        src["K_I"] = UNIDENTIFIED
    for k in ("R_atv", "R_pwa"):
        out[k] = bryson_rule(out["K_P"]) if vec[k] is None else _bryson(file, k, vec[k], n)
    out["qdd_max"] = qdd_rule(robot) if vec["qdd_max"] is None else _vector(file, "qdd_max", vec["qdd_max"], n)
    arm = data.get("arm_joints", RULE)
    if arm == RULE:
        arm = min(ARM_RULE, n)
    elif isinstance(arm, bool) or not isinstance(arm, int) or not 1 <= arm <= n:
        raise ModelError(f"{where}: arm_joints must be a joint count in 1..{n} or 'rule', got {arm!r}")
    path = data.get("path")
    src["path"] = str(file) if path is not None else "none"
    if path is not None:
        if not isinstance(path, str) or not path:
            raise ModelError(f"{where}: path must be 'thesis' or a path file's name, got {path!r}")
        if path != "thesis":
            p = (file.parent / path).resolve()
            if not p.is_file():
                raise ModelError(f"{where}: path file {path!r} not found in {file.parent}")
            path = str(p)
    shape = data.get("path_shape")
    if path == FAMILY and shape is None:
        raise ModelError(f"{where}: path 'thesis' (the Sec. 2.5 path family) needs path_shape, a shape file of its "
                         "scales in the folder (testbed/path/shape.py; scenarios.path_fit writes one)")
    if shape is not None:
        if path != FAMILY or not isinstance(shape, str) or not (file.parent / shape).is_file():
            raise ModelError(f"{where}: path_shape must name a shape file in {file.parent}, with path 'thesis'; got "
                             f"{shape!r} (path {data.get('path')!r})")
        shape = str((file.parent / shape).resolve())
    speed = data.get("speed_limits", True)
    if not isinstance(speed, bool):
        raise ModelError(f"{where}: speed_limits must be true or false, got {speed!r}")
    ramp = data.get("ramp", DEFAULT_RAMP)
    if ramp not in RAMPS:
        raise ModelError(f"{where}: ramp must be one of {', '.join(map(repr, RAMPS))}, got {ramp!r}")
    comparison = _beside(file, where, data, "comparison")
    src["comparison"] = comparison or "none"
    printed = _beside(file, where, data, "printed_gains")
    plant = data.get("plant", {})
    if not isinstance(plant, dict):
        raise ModelError(f"{where}: plant must be an object of PlantConfig fields, got {plant!r}")
    return RobotDefaults(float(Ts), out["K_P"], out["K_V"], out["K_I"], out["R_atv"], out["R_pwa"],
                         out["qdd_max"], path, None if comparison is None else load_comparison(Path(comparison), n),
                         src, dict(plant), shape, speed, ramp, printed, int(arm))


def require_identified(robot: Robot) -> None:
    """Raise :class:`ModelError` where the robot's folder names identified values (``K_I: "identified"``) that its
    model does not carry (no ``<name>.identified.json`` beside the model file, or one without ``ki_scale``): the
    study would run on the prior and say nothing (issue 55). ``testbed identify`` itself does not ask."""
    if robot.defaults.source.get("K_I") != UNIDENTIFIED:
        return
    from testbed.model.overlay import overlay_path

    ov = overlay_path(robot.path)
    why = f"{ov.name} is missing beside it" if not ov.is_file() else f"{ov.name} holds no {KI_NUMERIC!r}"
    raise ModelError(f"{defaults_file(robot.path)}: K_I is {IDENTIFIED!r}, but the model {robot.path.name} carries "
                     f"no identified values ({why}): identify it (testbed identify --write), or set K_I to a value "
                     "or 'rule'")


def _beside(file: Path | None, where: str, data: dict[str, Any], key: str) -> str | None:
    """The absolute path of the file that field ``key`` names beside ``file``, None where the field is null or
    absent; one line where it names no file there."""
    name = data.get(key)
    if name is None:
        return None
    assert file is not None  # a bare MJCF has no data
    if not isinstance(name, str) or not name or not (file.parent / name).is_file():
        raise ModelError(f"{where}: {key} must name a file in {file.parent} (or be null), got {name!r}")
    return str((file.parent / name).resolve())


def _bryson(file: Path, key: str, value: Any, n: int) -> np.ndarray:
    """``R = 1 / V^2`` of a file's Bryson torques ``V`` (``{"bryson": [...]}``) or ``R`` itself."""
    if isinstance(value, dict) and set(value) == {"bryson"}:
        V = _vector(file, f"{key}.bryson", value["bryson"], n)
        return np.array([1.0 / v**2 for v in V])
    return _vector(file, key, value, n)


def copy_defaults(model: str | Path, folder: str | Path) -> None:
    """Give model files written into ``folder`` the defaults of ``model``'s robot: copy its ``robot.json`` (and
    the path file it names) there. Nothing for a bare MJCF (its copies get the rules, as it does)."""
    src = defaults_file(Path(model))
    if src is None:
        return
    dest = Path(folder)
    dest.mkdir(parents=True, exist_ok=True)
    data = read_defaults(src)
    for key in ("path", "path_shape", "comparison", "printed_gains"):
        path = data.get(key)
        if isinstance(path, str) and path != FAMILY and (src.parent / path).is_file():
            (dest / Path(path).name).write_bytes((src.parent / path).read_bytes())
            data[key] = Path(path).name
    (dest / DEFAULTS_FILE).write_text(json.dumps(data, indent=2) + "\n")
