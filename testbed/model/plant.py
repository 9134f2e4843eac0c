"""The simulated plant: MuJoCo flexible-joint M-16iB with model mismatch and encoders.

The default plant differs from the controllers' rigid model (the synthesis model ``theta_M``) by

- joint compliance (the tendon springs of ``models/m16ib/m16ib.xml``),
- the model error ``Delta`` (:class:`Delta`): signed relative factors of the payload's mass and inertia
  (one), of each link's mass and inertia (one per joint) and of each joint's viscous and Coulomb friction
  (one per joint), which the identification fits to the thesis's PID row (stage 2),
- a computation delay of ``delay`` ticks between the measurement and the torque it gives (the M-16iB's
  folder: one, ``models/m16ib/robot.json``), and
- encoder quantization, with velocity from encoder differences.

Seed 0 is the identified plant: ``Delta`` at its identified factors, the identified stiffness. A seed
``k >= 1`` draws from the identification's intervals: each factor uniform in its (signed) interval, each
stiffness log-uniform in its interval with the spring damping at the same damping ratio.

``PlantConfig(rigid=True, perturb=False, encoder_bits=None, velocity="exact")`` is the
rigid, exactly-modelled variant: rotors removed, rotor inertia as link armature
``G^2 J_m``, friction reflected, the motor acting through gear ``G``; it is
MuJoCo's version of the controllers' own model.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from typing import Annotated

import mujoco
import numpy as np

from testbed.config import COUNT, NON_NEGATIVE, POSITIVE, Bound, check_fields, require
from testbed.errors import ConfigError, ModelError, TestbedError
from testbed.model.mjutil import names_of, rotate_payload
from testbed.model.model_error import DELTA_FIELDS, FACTOR_RANGE, check_factor  # noqa: F401 (re-exported)
from testbed.model.robot import Robot


@dataclass(frozen=True)
class PlantConfig:
    """Plant options.

    Attributes
    ----------
    rigid : bool
        Use the rigid, exactly-modelled variant instead of the flexible joints.
    perturb : bool
        Apply the model error ``Delta`` (False: the plant is the synthesis model with its springs).
    seed : int
        Seed of the model error (0: the identified one).
    payload_rel : float or None
        Signed relative error of the payload's mass and inertia (its CoM kept), in :data:`FACTOR_RANGE`.
    links_rel, friction_rel : float, tuple of float or None
        Signed relative errors per joint (n values, or one for every joint), in :data:`FACTOR_RANGE`: link
        ``i``'s mass and inertia (gravity and inertia torques), joint ``i``'s viscous and Coulomb friction
        (link and rotor side). ``None`` (default): the model's identified ``delta_*`` numerics
        (``Robot.plant_defaults``). Seed 0 applies them as they are; a seed ``k >= 1`` draws each factor
        uniformly in the model's interval (``delta_*_lo``, ``delta_*_hi``; an explicit value is its own).
    draw_stiffness : bool
        Seeds ``k >= 1`` also draw the joint stiffness log-uniformly in the model's identified interval
        (``stiffness_lo``, ``stiffness_hi``), the spring damping following at the same damping ratio; a spring
        whose stiffness lies outside its interval (set by hand after the identification) keeps its own.
    encoder_bits : int or None
        Encoder resolution in bits per motor revolution (``None``: exact angle).
        Default 20 (about 1e6 counts/rev, like FANUC's alpha-i encoders).
    velocity : {"difference", "exact"}
        Controller speed from encoder differences over one tick, or the true speed.
    delay : int
        Ticks between the measurement and the torque computed from it being applied (0 or 1): the
        computation delay of a digital servo that outputs at the next sample (Franklin, Powell & Workman,
        Digital Control of Dynamic Systems, 3rd ed., 1998, Sec. 4.3.4). The M-16iB's folder sets 1 (the
        thesis's xPC Target computes at 1 kHz and writes the amplifiers' commands); a delay the robot's
        default velocity gains are unstable under is refused (:func:`testbed.model.servo_loop.check_delay`).
    joint_stiffness, joint_damping : tuple of float or None
        Spring stiffness (Nm/rad) and damping (Nm s/rad) per joint, replacing the model's
        before the model error (``None``: the model's; no stiffness draw then). Lets a campaign sweep them.
    coulomb : {"frictionloss", "sign"}
        Coulomb friction as MuJoCo's friction-loss constraint (stiction at rest, a soft
        transition through zero speed) or as the applied torque ``-F sign(speed)`` of
        the controllers' model, refreshed every physics step.
    payload_turn : float
        rad: the plant's payload mass turned about the flange axis against the model's (its geometry with it, the
        TCP and IMU sites kept): a cross-joint model error, its products of inertia and centre of mass moved
        (the sessions study's H3, :mod:`testbed.identify.sessions`); 0: none. Not drawn by a seed.
    """

    rigid: bool = False
    perturb: bool = True
    seed: Annotated[int, COUNT] = 0
    payload_rel: float | None = None
    links_rel: float | tuple[float, ...] | None = None
    friction_rel: float | tuple[float, ...] | None = None
    draw_stiffness: bool = True
    encoder_bits: Annotated[int, Bound(8.0, 40.0, integer=True)] | None = 20
    velocity: str = "difference"
    delay: Annotated[int, Bound(0.0, 1.0, integer=True)] = 0
    coulomb: str = "frictionloss"
    joint_stiffness: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    joint_damping: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    payload_turn: Annotated[float, Bound(-np.pi, np.pi)] = 0.0

    def __post_init__(self) -> None:
        check_fields(self)  # the types and declared bounds of every field (testbed.config)
        if self.coulomb not in ("frictionloss", "sign"):
            raise ConfigError(f"coulomb must be 'frictionloss' or 'sign', got {self.coulomb!r}")
        if self.velocity not in ("difference", "exact"):
            raise ConfigError(f"velocity must be 'difference' or 'exact', got {self.velocity!r}")
        for name in DELTA_FIELDS:
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, check_factor(name, v, scalar=name == "payload_rel"))


@dataclass(frozen=True)
class Delta:
    """The model error of a plant: signed relative changes against the synthesis model.

    Attributes
    ----------
    payload : float
        Payload mass and inertia factor minus 1 (its CoM kept).
    links : ndarray, shape (n,)
        Per link: mass and inertia factor minus 1 (rotors excluded).
    friction : ndarray, shape (n,)
        Per joint: viscous and Coulomb friction factor minus 1 (link and rotor side).
    stiffness : ndarray or None
        Joint stiffness factors (n,) (None: the model's stiffness).
    """

    payload: float = 0.0
    links: np.ndarray | float = 0.0
    friction: np.ndarray | float = 0.0
    stiffness: np.ndarray | None = None

    @classmethod
    def draw(cls, robot: Robot, cfg: PlantConfig) -> Delta:
        """The model error of ``cfg``'s seed (see the module doc)."""
        n = robot.n
        for f in DELTA_FIELDS:
            if f != "payload_rel" and np.ndim(getattr(cfg, f)) == 1 and len(getattr(cfg, f)) != n:
                raise ConfigError(f"{f} needs one value or {n} (one per joint), got {len(getattr(cfg, f))}")
        given = {f: np.broadcast_to(np.asarray(getattr(cfg, f), float), () if f == "payload_rel" else (n,))
                 for f in DELTA_FIELDS}
        if cfg.seed == 0:
            return cls(*(np.array(v) if np.ndim(v) else float(v) for v in given.values()))
        rng = np.random.default_rng(cfg.seed)
        iv = robot.delta_intervals
        defaults = robot.plant_defaults
        out = []
        for f in DELTA_FIELDS:
            own = np.array_equal(np.asarray(defaults[f], float), given[f])
            lo, hi = (np.broadcast_to(iv[f][0], given[f].shape), np.broadcast_to(iv[f][1], given[f].shape)) \
                if own else (given[f], given[f])
            v = rng.uniform(lo, hi)
            out.append(float(v) if np.ndim(v) == 0 else np.asarray(v))
        K = robot.stiffness_interval
        f_k = None
        if cfg.draw_stiffness and cfg.joint_stiffness is None and not cfg.rigid and K is not None:
            # a spring outside its interval was set by hand after the identification: the interval is not its own
            K0 = robot.drive.K
            own = (K0 >= K[:, 0] * (1 - 1e-9)) & (K0 <= K[:, 1] * (1 + 1e-9))
            f_k = np.where(own, np.exp(rng.uniform(np.log(K[:, 0]), np.log(K[:, 1]))) / K0, 1.0)
        return cls(*out, stiffness=f_k)


def body_names(m: mujoco.MjModel, n: int) -> list[str]:
    """Moving bodies that are recorded: ``link1..n`` and, if present, ``payload``."""
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(m.nbody)}
    return [f"link{i}" for i in range(1, n + 1)] + (["payload"] if "payload" in names else [])


def link_poses(m: mujoco.MjModel, q: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """World positions (n_ticks, nb, 3) and quaternions (n_ticks, nb, 4) of the bodies ``names`` of model ``m``
    at the link angles ``q`` (n_ticks, n) rad: the links' poses follow from their joints alone (the rotors carry
    none of them), so any variant of the robot's model gives them, the rigid and the flexible alike."""
    n = q.shape[1]
    adr = m.jnt_qposadr[[m.joint(f"q{i}").id for i in range(1, n + 1)]]
    bodies = np.array([m.body(b).id for b in names])
    d = mujoco.MjData(m)
    full = np.tile(d.qpos, (len(q), 1))  # the rotors at their reference positions: they move no link
    full[:, adr] = q
    pos, quat = np.empty((len(q), m.nbody, 3)), np.empty((len(q), m.nbody, 4))
    qpos, xpos, xquat, kinematics = d.qpos, d.xpos, d.xquat, mujoco.mj_kinematics
    for k in range(len(q)):  # whole-buffer copies per tick; the bodies are picked once, after the loop
        qpos[:] = full[k]
        kinematics(m, d)
        pos[k], quat[k] = xpos, xquat
    return pos[:, bodies], quat[:, bodies]


EXACT = PlantConfig(rigid=True, perturb=False, encoder_bits=None, velocity="exact", coulomb="sign")


def rigid_variant_xml(robot: Robot) -> str:
    """MJCF text of the rigid variant derived from the flexible model file (with its identified values,
    :mod:`testbed.model.overlay`)."""
    from testbed.model.checks import parse
    from testbed.model.overlay import model_root

    root, _ = model_root(robot.path, parse)  # load() already compiled it: no parse error here
    dr = robot.drive
    parents = {c: p for p in root.iter() for c in p}
    for body in list(root.iter("body")):
        if body.get("name", "").startswith("rotor"):
            parents[body].remove(body)
    for i in range(robot.n):
        j = next(e for e in root.iter("joint") if e.get("name") == f"q{i + 1}")
        j.set("armature", repr(float(dr.G[i] ** 2 * dr.J_m[i])))
        j.set("damping", repr(float(dr.D_v[i])))
        j.set("frictionloss", repr(float(dr.F_C[i])))
    for t in root.findall("tendon"):
        root.remove(t)
    for mot in root.iter("motor"):
        i = int(mot.get("name", "u0")[1:]) - 1
        mot.set("joint", f"q{i + 1}")
        mot.set("gear", repr(float(dr.G[i])))
    for tag in ("jointpos", "jointvel"):
        for sen in root.iter(tag):
            sen.set("joint", sen.get("joint", "").replace("theta", "q"))
    for key in root.iter("key"):
        key.set("qpos", " ".join(repr(float(v)) for v in robot.home_q))
    return ET.tostring(root, encoding="unicode")


def check_plant_defaults(robot: Robot) -> None:
    """Raise :class:`ModelError` naming the robot folder's file when its ``plant`` fields are no PlantConfig."""
    from testbed.config import field_names

    plant = robot.defaults.plant
    where = str(robot.path.parent / "robot.json")
    bad = sorted(set(plant) - set(field_names(PlantConfig)))
    if bad:
        raise ModelError(f"{where}: plant has no field {bad[0]!r} (PlantConfig fields: "
                         f"{', '.join(field_names(PlantConfig))})")
    try:
        PlantConfig(**plant)
    except TestbedError as exc:  # the config's own one-line check
        raise ModelError(f"{where}: plant: {exc}") from None


def check_loop(robot: Robot, cfg: PlantConfig, where: str) -> None:
    """Refuse a plant whose delay makes a rotor's velocity loop unstable at the robot's default gains
    (:func:`testbed.model.servo_loop.check_delay`; the rigid variant has no rotors of its own)."""
    from testbed.model.servo_loop import check_delay

    if not cfg.rigid:
        check_delay(cfg.delay, robot.J_m, robot.defaults.K_V, robot.defaults.servo_period, where)


class Plant:
    """A MuJoCo plant with motor-side torque input and encoder output.

    Parameters
    ----------
    robot : Robot
    config : PlantConfig, optional
    **overrides
        Fields of :class:`PlantConfig` to change.
    """

    def __init__(self, robot: Robot, config: PlantConfig | None = None, **overrides: object) -> None:
        cfg = replace(config or PlantConfig(), **overrides)  # type: ignore[arg-type]
        sizes = {k: v for k, v in robot.plant_defaults.items() if getattr(cfg, k) is None}
        cfg = replace(cfg, **sizes)
        self.robot = robot
        self.config = cfg
        if cfg.rigid:
            self.model = mujoco.MjModel.from_xml_string(rigid_variant_xml(robot))
        else:
            self.model = copy.deepcopy(robot.mj_model)
        m = self.model
        self.n = n = robot.n
        jq = [m.joint(f"q{i}").id for i in range(1, n + 1)]
        self.q_adr, self.q_dof = m.jnt_qposadr[jq].copy(), m.jnt_dofadr[jq].copy()
        if not cfg.rigid:
            jt = [m.joint(f"theta{i}").id for i in range(1, n + 1)]
            # int32 (MuJoCo's own address type): the compiled encoder's signature (testbed.aot_kernels)
            self.theta_adr = m.jnt_qposadr[jt].astype(np.int32)
            self.theta_dof = m.jnt_dofadr[jt].copy()
        for name, attr in (("joint_stiffness", "tendon_stiffness"), ("joint_damping", "tendon_damping")):
            v = getattr(cfg, name)
            if v is not None:
                if cfg.rigid or len(v) != n:
                    raise ConfigError(f"{name} needs the flexible plant and {n} values, got {len(v)}")
                getattr(m, attr)[:n] = v
        self.delta = Delta.draw(robot, cfg) if cfg.perturb else Delta()
        self._apply(self.delta)
        if cfg.payload_turn:
            if "payload" not in names_of(m, "body"):
                raise ConfigError(f"payload_turn = {cfg.payload_turn!r} rad: the model {robot.path} has no body "
                                  "named 'payload' to turn")
            rotate_payload(m, m.body("payload").id, float(cfg.payload_turn))
        self._coulomb = None
        if cfg.coulomb == "sign":
            self._coulomb = m.dof_frictionloss.copy()
            m.dof_frictionloss[:] = 0.0
        self.data = mujoco.MjData(m)
        # views of the buffers a tick reads and writes, fetched once (a property access per tick is not free)
        self._qpos, self._ctrl, self._sensordata = self.data.qpos, self.data.ctrl, self.data.sensordata
        sensors = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i) for i in range(m.nsensor)}
        self.acc_adr = int(m.sensor_adr[m.sensor("imu_acc").id]) if "imu_acc" in sensors else None
        self.tcp_adr = int(m.sensor_adr[m.sensor("tcp_pos").id])
        self.G = robot.G
        self.quantum = None if cfg.encoder_bits is None else 2 * np.pi / 2 ** int(cfg.encoder_bits)
        self._quantum = 0.0 if self.quantum is None else float(self.quantum)  # the encoder kernel's: 0 is none
        self._theta_prev: np.ndarray | None = None
        self.Ts: float | None = None
        self.substeps = 0
        self._exact_speed = True  # until a servo period is set, the speed is the true one

    # ---- set-up -------------------------------------------------------------------
    def _apply(self, delta: Delta) -> None:
        """Change the model by ``delta``: payload, links, friction and (if drawn) the springs."""
        m = self.model
        links = np.broadcast_to(np.asarray(delta.links, float), (self.n,))
        for name in body_names(m, self.n):
            f = 1 + delta.payload if name == "payload" else 1 + links[int(name[4:]) - 1]  # "link<i>"
            b = m.body(name).id
            m.body_mass[b] *= f
            m.body_inertia[b] *= f
        fr = 1 + np.broadcast_to(np.asarray(delta.friction, float), (self.n,))
        for dofs in (self.q_dof, None if self.config.rigid else self.theta_dof):
            if dofs is not None:
                m.dof_damping[dofs] *= fr
                m.dof_frictionloss[dofs] *= fr
        if delta.stiffness is not None:
            # the damping ratio is kept: D = 2 zeta sqrt(K I) moves with sqrt(K)
            m.tendon_stiffness[: self.n] *= delta.stiffness
            m.tendon_damping[: self.n] *= np.sqrt(delta.stiffness)

    def set_period(self, Ts: float) -> None:
        """Fix the servo period; it must be an integer multiple of the physics step."""
        h = float(self.model.opt.timestep)
        substeps = require(Ts, "servo period (s)", POSITIVE) / h
        if abs(substeps - round(substeps)) > 1e-9 * max(1.0, substeps) or round(substeps) < 1:
            raise ConfigError(
                f"servo period {Ts!r} s is not an integer multiple of the physics step {h!r} s"
            )
        self.Ts = float(Ts)
        self.substeps = int(round(substeps))
        self._exact_speed = self.config.velocity == "exact"
        from testbed.aot_kernels import kernel  # compiled: loaded by the runs only, not by every command

        self._encoder = kernel("encoder")

    def reset(self, theta0: np.ndarray) -> None:
        """Start at rest with rotors at ``theta0`` and links in static equilibrium.

        The links sag on their springs under gravity: ``q = theta0/G - g(q)/K``
        (fixed-point iteration on the plant's own gravity).
        """
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        q = theta0 / self.G
        d.qpos[self.q_adr] = q
        if not self.config.rigid:
            d.qpos[self.theta_adr] = theta0
            K = m.tendon_stiffness[: self.n]
            for _ in range(20):
                d.qpos[self.q_adr] = q
                mujoco.mj_forward(m, d)
                q_new = theta0 / self.G - d.qfrc_bias[self.q_dof] / K
                if np.max(np.abs(q_new - q)) < 1e-14:
                    break
                q = q_new
            d.qpos[self.q_adr] = q
        mujoco.mj_forward(m, d)
        self._theta_prev = None

    # ---- per tick -------------------------------------------------------------------
    def theta_true(self) -> np.ndarray:
        """True motor angles, rad."""
        if self.config.rigid:
            return self.G * self.data.qpos[self.q_adr]
        return self.data.qpos[self.theta_adr].copy()

    def dtheta_true(self) -> np.ndarray:
        """True motor speeds, rad/s."""
        if self.config.rigid:
            return self.G * self.data.qvel[self.q_dof]
        return self.data.qvel[self.theta_dof].copy()

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """Encoder angle and speed as the servo sees them (quantized, differenced)."""
        prev = self._theta_prev
        if prev is not None and not self._exact_speed and not self.config.rigid:  # every tick but the first
            th, dth = self._encoder(self._qpos, self.theta_adr, self._quantum, prev, self.Ts)
            self._theta_prev = th
            return th, dth
        th = self.theta_true()
        if self.quantum is not None:
            th = np.round(th / self.quantum) * self.quantum
        prev = self._theta_prev
        self._theta_prev = th
        if self._exact_speed:
            return th, self.dtheta_true()
        if prev is None:
            return th, np.zeros(self.n)
        return th, (th - prev) / self.Ts

    @property
    def speed_dofs(self) -> np.ndarray:
        """DOFs whose speed (times :attr:`speed_scale`) is the motor speed: the rotors, or the rigid links."""
        return self.q_dof if self.config.rigid else self.theta_dof

    @property
    def speed_scale(self) -> np.ndarray:
        """Factor from :attr:`speed_dofs`' speeds to motor speeds (``G`` for the rigid variant, else 1)."""
        return self.G if self.config.rigid else np.ones(self.n)

    def advance(self, u: np.ndarray, sensors: np.ndarray, k: int) -> None:
        """Apply the motor torques (already saturated) for one servo period and store the sensors.

        ``sensors[k]`` gets the sensor values at the start of the period with ``u`` applied: MuJoCo
        evaluates them in the first physics step (its forward pass precedes the integration).
        """
        d, m = self.data, self.model
        self._ctrl[:] = u
        if self._coulomb is not None:
            d.qfrc_applied[:] = -self._coulomb * np.sign(d.qvel)
        mujoco.mj_step(m, d)
        sensors[k] = self._sensordata
        for _ in range(self.substeps - 1):
            if self._coulomb is not None:
                d.qfrc_applied[:] = -self._coulomb * np.sign(d.qvel)
            mujoco.mj_step(m, d)

    def motor_state(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Motor angles and speeds (n_ticks, n) of recorded positions (n_ticks, nq) and speeds (n_ticks, nv)."""
        if self.config.rigid:
            return self.G * qpos[:, self.q_adr], self.G * qvel[:, self.q_dof]
        return qpos[:, self.theta_adr].copy(), qvel[:, self.theta_dof].copy()

    def accelerometer(self) -> np.ndarray:
        """Proper acceleration of the IMU site in its frame, m/s^2 (valid after ``mj_forward``).

        Zeros for a model without an ``imu_acc`` sensor.
        """
        if self.acc_adr is None:
            return np.zeros(3)
        return self.data.sensordata[self.acc_adr : self.acc_adr + 3].copy()

    def tcp(self) -> np.ndarray:
        """TCP world position, m (valid after ``mj_forward``)."""
        return self.data.sensordata[self.tcp_adr : self.tcp_adr + 3].copy()
