"""The robot: MJCF plant data, drive data, and the rigid link-side twin (pinocchio).

One source of truth: every physical number is read from the robot's MJCF (``models/<name>/<name>.xml``;
the M-16iB's ``models/m16ib/m16ib.xml``), its defaults from ``robot.json`` beside it
(:mod:`testbed.model.robot_defaults`).
The rigid controller model is thesis eq. (2.5) with rotor inertia and motor
friction reflected through the gears (eq. 1.6 and the note after it):

.. math::
    (M(q) + G^2 J_m)\\ddot q + C(q,\\dot q)\\dot q + g(q) + D_v \\dot q + F_C\\,\\mathrm{sign}(\\dot q) = \\tau

with :math:`D_v = D_{link} + G^2 D_m` and :math:`F_C = F_{link} + G F_m`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from testbed.errors import ModelError
from testbed.model.checks import check_drive, check_values, parse
from testbed.model.drive import DriveData, drive_data, joint_count
from testbed.model.mjutil import full_inertia, names_of
from testbed.model.overlay import model_root
from testbed.model.robot_defaults import KI_NUMERIC, RobotDefaults, load_defaults
from testbed.model.urdf import urdf_from_mjcf
from testbed.util import dsatur, satur

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
DEFAULT_ROBOT = "m16ib"
DEFAULT_MODEL = MODELS_DIR / DEFAULT_ROBOT / f"{DEFAULT_ROBOT}.xml"

# Model error of the default plant: ``<numeric name="delta_<part>">`` in the MJCF (the payload's one factor, the
# links' and the friction's one per joint; 0 where a model has none: the toy arms).
DELTA_NUMERICS = {"payload_rel": "delta_payload", "links_rel": "delta_links", "friction_rel": "delta_friction"}

def _required(n: int) -> dict[str, list[str]]:
    """Elements every plant must have; the M-16iB adds a payload body, an IMU and a flange."""
    r = range(1, n + 1)
    return {
        "joint": [f"q{i}" for i in r] + [f"theta{i}" for i in r],
        "tendon": [f"spring{i}" for i in r],
        "actuator": [f"u{i}" for i in r],
        "sensor": [f"enc_pos{i}" for i in r] + [f"enc_vel{i}" for i in r] + ["tcp_pos"],
        "site": ["tcp"],
        "body": [f"link{i}" for i in r],
        "key": ["home"],
    }


def compile_model(path: str | Path) -> mujoco.MjModel:
    """Compile an MJCF file with its identified values (:mod:`testbed.model.overlay`, where the file has an
    overlay beside it), turning every failure into a one-line :class:`ModelError`."""
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"model file not found: {p}")
    root, overlaid = model_root(p, parse)
    check_values(p, root)
    log = Path("MUJOCO_LOG.TXT")
    had_log = log.exists()
    try:
        if overlaid:
            return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
        return mujoco.MjModel.from_xml_path(str(p))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ModelError(f"cannot load model {p}: {first}") from None
    finally:
        if not had_log and log.exists():  # MuJoCo's error log: the message is in ours
            log.unlink(missing_ok=True)


def check_required(m: mujoco.MjModel, path: str | Path) -> None:
    """Raise :class:`ModelError` listing every required element the model lacks."""
    n = joint_count(m)
    if n == 0:
        raise ModelError(f"model {path} lacks required elements: joint 'q1' (link joints q1..qn)")
    missing = []
    for kind, names in _required(n).items():
        have = names_of(m, kind)
        missing += [f"{kind} '{n}'" for n in names if n not in have]
    if missing:
        raise ModelError(f"model {path} lacks required elements: {', '.join(missing)}")


class RigidModel:
    """Rigid link-side model in pinocchio: eq. (2.5) with reflected rotor inertia.

    Built once per :class:`Robot`; holds one ``pinocchio.Data`` for its own calls
    (not thread-safe; processes each load their own robot).

    Parameters
    ----------
    urdf : str
        Link-side URDF text.
    drive : DriveData
    """

    def __init__(self, urdf: str, drive: DriveData) -> None:
        self.model = pin.buildModelFromXML(urdf)
        self.model.armature[:] = drive.G**2 * drive.J_m
        self.drive = drive
        self.D_v = drive.D_v
        self.F_C = drive.F_C
        self.G = drive.G
        self.data = self.model.createData()
        self.n = self.model.nv
        self.tcp_frame = self.model.getFrameId("tcp")
        self.imu_frame = self.model.getFrameId("imu") if self.model.existFrame("imu") else None

    def new_data(self) -> pin.Data:
        """A fresh ``pinocchio.Data`` for independent use."""
        return self.model.createData()

    # ---- link-side dynamics -------------------------------------------------
    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix ``M(q) + G^2 J_m``, shape (n, n), kg m^2."""
        Mu = pin.crba(self.model, self.data, np.asarray(q, float))
        return np.triu(Mu) + np.triu(Mu, 1).T

    def Cdq(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal torques ``C(q, dq) dq``, shape (n,), Nm."""
        return pin.rnea(self.model, self.data, q, dq, np.zeros(self.n)) - self.g(q)

    def g(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques ``g(q)``, shape (n,), Nm."""
        return pin.computeGeneralizedGravity(self.model, self.data, np.asarray(q, float)).copy()

    def friction(self, dq: np.ndarray, eta: float | None = None) -> np.ndarray:
        """Friction ``D_v dq + F_C sign(dq)`` (``satur`` of eq. 4.24 when ``eta`` is given).

        ``eta`` acts on the motor-side speed ``G dq``, as in eq. (4.25).
        """
        dq = np.asarray(dq, float)
        s = np.sign(dq) if eta is None else satur(self.G * dq, eta)
        return self.D_v * dq + self.F_C * s

    def rnea(
        self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, friction: bool = True
    ) -> np.ndarray:
        """Inverse dynamics ``tau(q, dq, ddq)``, shape (n,), Nm.

        Parameters
        ----------
        q, dq, ddq : ndarray, shape (n,)
            Link-side position (rad), velocity (rad/s), acceleration (rad/s^2).
        friction : bool
            Include viscous and Coulomb friction; ``False`` gives rigid-body terms only.
        """
        tau = pin.rnea(self.model, self.data, np.asarray(q, float), np.asarray(dq, float),
                       np.asarray(ddq, float)).copy()
        return tau + self.friction(dq) if friction else tau

    def rnea_batch(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Rigid-body inverse dynamics (rotor armature included, no friction) of m samples, (m, n), Nm.

        Parameters
        ----------
        q, dq, ddq : ndarray, shape (m, n)
        """
        out = np.empty(np.shape(q))
        rnea, model, data = pin.rnea, self.model, self.data
        for k in range(len(q)):
            out[k] = rnea(model, data, q[k], dq[k], ddq[k])
        return out

    def g_batch(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques of m configurations ``q`` (m, n), shape (m, n), Nm (:meth:`g` per row)."""
        q = np.asarray(q, float)
        out = np.empty(q.shape)
        grav, model, data = pin.computeGeneralizedGravity, self.model, self.data
        for k in range(len(q)):
            out[k] = grav(model, data, q[k])
        return out

    def aba(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray, eta: float | None = None) -> np.ndarray:
        """Forward dynamics ``ddq`` under link torque ``tau`` with friction, shape (n,)."""
        return pin.aba(self.model, self.data, q, dq, tau - self.friction(dq, eta)).copy()

    # ---- motor-side state space (eq. 4.4 / 5.4) ----------------------------
    def f(self, x: np.ndarray, u: np.ndarray, eta: float | None = 5.0) -> np.ndarray:
        """Motor-side vector field ``dx/dt = f(x, u)``, ``x = (theta, dtheta)``, shape (2n,).

        Coulomb friction uses ``satur`` with ``eta`` (``None``: exact sign).
        """
        G, n = self.G, self.n
        q, dq = x[:n] / G, x[n:] / G
        ddq = self.aba(q, dq, G * u, eta)
        return np.concatenate([x[n:], G * ddq])

    def jacobians(
        self, x: np.ndarray, u: np.ndarray, eta: float = 5.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact Jacobians of :meth:`f` from pinocchio's ABA derivatives.

        Returns
        -------
        f : ndarray, shape (2n,)
        A : ndarray, shape (2n, 2n)
            ``df/dx``.
        B : ndarray, shape (2n, n)
            ``df/du``.
        """
        G, n = self.G, self.n
        q, dq = x[:n] / G, x[n:] / G
        tau = G * u - self.friction(dq, eta)
        ddq_dq, ddq_dv, Minv = pin.computeABADerivatives(self.model, self.data, q, dq, tau)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        ddq = self.data.ddq.copy()
        dfric = self.D_v + self.F_C * dsatur(G * dq, eta) * G
        ddq_dv_tot = ddq_dv - Minv * dfric[None, :]
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = G[:, None] * ddq_dq / G[None, :]
        A[n:, n:] = G[:, None] * ddq_dv_tot / G[None, :]
        B = np.zeros((2 * n, n))
        B[n:, :] = G[:, None] * Minv * G[None, :]
        return np.concatenate([x[n:], G * ddq]), A, B

    # ---- kinematics -----------------------------------------------------------
    def frame_pose(self, q: np.ndarray, frame: str = "tcp") -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation (3, 3) of a frame (``tcp``, ``flange``, ``imu``)."""
        fid = self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        T = self.data.oMf[fid]
        return T.translation.copy(), T.rotation.copy()

    def frame_speed(self, q: np.ndarray, dq: np.ndarray, frame: str = "tcp") -> np.ndarray:
        """Speed of a frame's origin, ``|J_p(q_k) dq_k|`` (world axes), of m samples, (m,) m/s.

        ``q``, ``dq``: (m, n) link-side positions (rad) and speeds (rad/s), or per unit of any path
        parameter (then the result is per unit of it).
        """
        fid = self.model.getFrameId(frame)
        data = self.new_data()
        q, dq = np.atleast_2d(np.asarray(q, float)), np.atleast_2d(np.asarray(dq, float))
        out = np.empty(len(q))
        for k in range(len(q)):
            J = pin.computeFrameJacobian(self.model, data, q[k], fid, pin.LOCAL_WORLD_ALIGNED)
            out[k] = np.linalg.norm(J[:3] @ dq[k])
        return out

    def tcp(self, q: np.ndarray) -> np.ndarray:
        """TCP world position, shape (3,), m."""
        return self.frame_pose(q, "tcp")[0]


class Robot:
    """A robot: compiled MuJoCo plant, drive data, rigid twin and defaults.

    Use :meth:`load` (a model file) or :func:`testbed.model.robots.load` (a robot folder's name). Attributes
    ``n`` (joints), ``G``, ``u_max``, ``tau_max`` (n,), ``home_q`` (n,),
    ``rigid`` (:class:`RigidModel`), ``mj_model``, ``urdf`` (str).
    """

    def __init__(self, mj_model: mujoco.MjModel, path: Path) -> None:
        self.path = path
        self.mj_model = mj_model
        self._defaults: RobotDefaults | None = None
        self.drive = drive_data(mj_model)
        self.G = self.drive.G
        self.u_max = self.drive.u_max
        self.tau_max = self.drive.tau_max
        self.J_m = self.drive.J_m
        self.n = n = len(self.G)
        check_drive(path, self.G, self.u_max, self.drive.max_speed, self.drive.K, n)
        jq = [mj_model.joint(f"q{i}").id for i in range(1, n + 1)]
        jt = [mj_model.joint(f"theta{i}").id for i in range(1, n + 1)]
        self.q_adr, self.q_dof = mj_model.jnt_qposadr[jq].copy(), mj_model.jnt_dofadr[jq].copy()
        self.theta_adr, self.theta_dof = mj_model.jnt_qposadr[jt].copy(), mj_model.jnt_dofadr[jt].copy()
        key = mj_model.key("home").id
        self.home_q = mj_model.key_qpos[key][self.q_adr].copy()
        self.q_range = np.where(mj_model.jnt_limited[jq, None] > 0, mj_model.jnt_range[jq], [-np.inf, np.inf])
        self.urdf = urdf_from_mjcf(mj_model, self.tau_max, self.drive.max_speed, drive=self.drive)
        try:
            self.rigid = RigidModel(self.urdf, self.drive)
        except Exception as exc:  # pragma: no cover - pinocchio message
            raise ModelError(f"cannot build rigid model from {path}: {exc}") from None

    ARM_FRAMES = ("flange", "imu", "tcp")  # what the studies (path, accelerometer, TCP tracker) use

    def require_arm(self) -> None:
        """Raise :class:`ModelError` unless the model has the frames the studies need (any joint count)."""
        missing = [f for f in self.ARM_FRAMES if not self.rigid.model.existFrame(f)]
        if missing:
            raise ModelError(f"model {self.path} has no frame {', '.join(missing)}: the testbed's studies need the "
                             f"sites {', '.join(self.ARM_FRAMES)} (like models/m16ib/m16ib.xml)")

    @property
    def defaults(self) -> RobotDefaults:
        """The robot's defaults (gains, weights, limits, path): its folder's ``robot.json``, or the rules of
        :mod:`testbed.model.robot_defaults` for a bare MJCF. Read once."""
        if self._defaults is None:
            self._defaults = load_defaults(self)
        return self._defaults

    @property
    def name(self) -> str:
        """The robot's name: its folder's for a robot folder, the file's stem otherwise."""
        return self.path.stem

    @classmethod
    def load(cls, path: str | Path | None = None) -> Robot:
        """Load the MJCF (default ``models/m16ib/m16ib.xml``) and derive the rigid twin."""
        p = Path(path) if path is not None else DEFAULT_MODEL
        m = compile_model(p)
        check_required(m, p)
        return cls(m, p)

    # ---- the one place for motor/link conversions -----------------------------
    def to_motor(self, q: np.ndarray) -> np.ndarray:
        """Link angle (rad) to motor angle: ``theta = G q``. Works on (..., n)."""
        return np.asarray(q) * self.G

    def to_link(self, theta: np.ndarray) -> np.ndarray:
        """Motor angle to link angle: ``q = theta / G``."""
        return np.asarray(theta) / self.G

    def tau_to_u(self, tau: np.ndarray) -> np.ndarray:
        """Link torque to motor torque: ``u = tau / G``."""
        return np.asarray(tau) / self.G

    def u_to_tau(self, u: np.ndarray) -> np.ndarray:
        """Motor torque to link torque: ``tau = G u``."""
        return np.asarray(u) * self.G

    # ---- facts ------------------------------------------------------------------
    def _numeric(self, name: str) -> np.ndarray | None:
        try:
            return self.mj_model.numeric(name).data.copy()
        except KeyError:
            return None

    @property
    def ki_scale(self) -> float | None:
        """The identified scale of the PID rule's ``K_I`` (the model's numeric ``ki_scale``), None where the model
        has none."""
        v = self._numeric(KI_NUMERIC)
        return None if v is None else float(v[0])

    @property
    def plant_defaults(self) -> dict[str, float | tuple[float, ...]]:
        """The default plant's model error ``Delta``: ``payload_rel`` (one signed factor), ``links_rel`` and
        ``friction_rel`` (one per joint, tuples of n), read from the model's ``delta_*`` numerics (a numeric of
        one value holds for every joint; 0 where the model has none: a model that was not identified is its own
        plant)."""
        from testbed.model.model_error import check_factor

        out: dict[str, float | tuple[float, ...]] = {}
        for key, name in DELTA_NUMERICS.items():
            v = self._numeric(name)
            out[key] = check_factor(name, self._delta_value(key, 0.0 if v is None else v), key == "payload_rel",
                                    where=f"{self.path} (numeric {name})")
        return out

    def _delta_value(self, key: str, v: float | np.ndarray) -> float | tuple[float, ...]:
        a = np.atleast_1d(np.asarray(v, float))
        if key == "payload_rel":
            return float(a[0])
        return tuple(float(x) for x in np.broadcast_to(a, (self.n,)))

    @property
    def delta_intervals(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The identified interval of each factor of ``Delta`` (``delta_*_lo``, ``delta_*_hi``; the factor
        itself where the model has none): per key, its lower and upper bounds (shape () or (n,))."""
        out = {}
        for key, name in DELTA_NUMERICS.items():
            lo, hi = self._numeric(f"{name}_lo"), self._numeric(f"{name}_hi")
            v = np.asarray(self.plant_defaults[key], float)
            out[key] = (v if lo is None else np.asarray(self._delta_value(key, lo)),
                        v if hi is None else np.asarray(self._delta_value(key, hi)))
        return out

    @property
    def stiffness_interval(self) -> np.ndarray | None:
        """The identified interval of the joint stiffness, (n, 2) Nm/rad (None where the model has none)."""
        lo, hi = self._numeric("stiffness_lo"), self._numeric("stiffness_hi")
        if lo is None or hi is None:
            return None
        return np.column_stack([lo, hi])

    @property
    def payload_mass(self) -> float:
        """Payload mass, kg."""
        m = self.mj_model
        names = names_of(m, "body")
        return float(m.body_mass[m.body("payload").id]) if "payload" in names else 0.0

    @property
    def arm_mass(self) -> float:
        """Moving arm mass (links and rotors, payload excluded), kg."""
        m = self.mj_model
        return float(m.body_mass[1:].sum() - self.payload_mass)

    def link_inertia(self, q: np.ndarray | None = None) -> np.ndarray:
        """The plant's link-side inertia matrix (MuJoCo, no rotor armature) at ``q`` (default home),
        (n, n), kg m^2."""
        m = self.mj_model
        d = mujoco.MjData(m)
        qq = self.home_q if q is None else np.asarray(q)
        d.qpos[self.q_adr] = qq
        d.qpos[self.theta_adr] = self.G * qq
        mujoco.mj_forward(m, d)
        return full_inertia(m, d)[np.ix_(self.q_dof, self.q_dof)]

    def damping_ratios(self, q: np.ndarray | None = None) -> np.ndarray:
        """Damping ratio of each joint spring on its own link, ``D_k / (2 sqrt(K I_link))``, (n,), at ``q``
        (default home); ``I_link`` the diagonal of :meth:`link_inertia` (rotor locked)."""
        I = np.diag(self.link_inertia(q))
        K = self.drive.K
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(K > 0, self.drive.D_k / (2 * np.sqrt(np.maximum(K * I, 1e-300))), np.nan)

    def locked_rotor_modes(self, q: np.ndarray | None = None) -> np.ndarray:
        """Vibration frequencies (Hz) of the links on their joint springs with rotors locked.

        Undamped generalized eigenproblem ``K v = w^2 M_link(q) v`` with the plant's
        link-side inertia (MuJoCo, no rotor armature) at ``q`` (default home).
        """
        # numpy, not scipy.linalg.eigh: scipy.linalg is 0.2 s of every command's import, for this alone. With
        # M_link = L L^T (Cholesky), K v = w^2 M v is the symmetric problem (L^-1 K L^-T) u = w^2 u.
        L_inv = np.linalg.inv(np.linalg.cholesky(self.link_inertia(q)))
        w2 = np.linalg.eigvalsh(L_inv @ np.diag(self.drive.K) @ L_inv.T)
        return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
