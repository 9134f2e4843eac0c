"""The controller protocol (:class:`Controller`) and the pieces the strategies share: the shared set-up
(the robot's default PD gains), config checks, feedforward and speed references, coupling masks, the synthesis report.

Conventions every controller follows (the plant and the metrics rely on them):

- **Motor side.** ``theta`` (rad) and ``dtheta`` (rad/s) are motor angles and speeds; the returned
  torque ``u`` (shape (n,), Nm) acts on the rotors and is saturated at ``robot.u_max`` by the plant.
- **The speed to compare with.** The default plant measures speed as the encoder's backward difference
  over one tick (``PlantConfig.velocity = "difference"``); compare it with
  ``reference.dtheta_diff``, the same difference of the position reference, not with
  ``reference.dtheta_d`` (half a tick earlier). A controller declares the signal it expects in its
  ``velocity`` attribute; :func:`testbed.sim.run` refuses a plant that measures the other one.
- **Ticks.** ``k`` runs over every sample of the reference; ticks ``k >= reference.H`` hold the final
  pose (``reference.u_hold[k]`` is the torque to hold over tick ``k``).
- **State between runs.** :meth:`Controller.reset` clears integrators, scheduling state and the
  diagnostics; :func:`testbed.sim.run` calls it before the first tick, so one object run twice gives
  the same run twice.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Annotated, Any, ClassVar

import numpy as np

from testbed.config import NON_NEGATIVE, POSITIVE, check_fields, require_array
from testbed.errors import ConfigError
from testbed.reference import Reference

if TYPE_CHECKING:
    from testbed.model.robot import Robot


@dataclass(frozen=True)
class NoConfig:
    """The config of a controller without options."""


@dataclass(frozen=True)
class SynthesisReport:
    """What a controller's synthesis produced, one shape for every controller.

    Attributes
    ----------
    gain_matrices : int
        Gain matrices stored (PID 2, ATV and TV-LQR 2 per tick, PWA 2 per region).
    sigma_max_pos, sigma_min_pos, sigma_max_vel, sigma_min_vel : ndarray, shape (m,)
        Largest and smallest singular values of each stored ``K_pos`` (Nm/rad) and ``K_vel``
        (Nm s/rad), ``m`` as in :meth:`Controller.gains`.
    regions : int or None
        Operating regions (PWA), None otherwise.
    extra : dict of str to ndarray
        Controller-specific results (ATV: ``alpha`` (H, n), ``v``, ``w``; PWA: ``op_index`` (L,), ``xc``).
    """

    gain_matrices: int
    sigma_max_pos: np.ndarray
    sigma_min_pos: np.ndarray
    sigma_max_vel: np.ndarray
    sigma_min_vel: np.ndarray
    regions: int | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def from_gains(cls, K_pos: np.ndarray, K_vel: np.ndarray, regions: int | None = None,
                   **extra: np.ndarray) -> SynthesisReport:
        """The report of stored gains ``K_pos``, ``K_vel`` (m, n, n)."""
        sp = np.linalg.svd(K_pos, compute_uv=False)
        sv = np.linalg.svd(K_vel, compute_uv=False)
        return cls(2 * len(K_pos), sp[:, 0], sp[:, -1], sv[:, 0], sv[:, -1], regions, dict(extra))


@dataclass(frozen=True)
class LinearFeedback:
    """A controller's feedback along a run, as a linear law per tick (:meth:`Controller.linear_feedback`):
    ``u[k] = u_0[k] + K_pos[k] e[k] + K_vel[k] de[k] + K_int[k] i[k]``, ``e = theta_d - theta``, ``de`` the speed
    error of the controller's speed signal, ``i[k+1] = i[k] + Ts e[k]`` where ``hold[k]`` is false.

    Attributes
    ----------
    K_pos : (H, n, n) Nm/rad
    K_vel : (H, n, n) Nm s/rad
    K_int : (H, n, n) Nm/(rad s)
    hold : (H, n) bool
        The integrator held on that tick (anti-windup).
    """

    K_pos: np.ndarray
    K_vel: np.ndarray
    K_int: np.ndarray
    hold: np.ndarray

    @classmethod
    def of(cls, K_pos: np.ndarray, K_vel: np.ndarray, K_int: np.ndarray | None = None,
           hold: np.ndarray | None = None) -> LinearFeedback:
        """The law of per-tick gains (H, n, n); no integrator where ``K_int`` is None."""
        H, n = K_pos.shape[:2]
        return cls(K_pos, K_vel, np.zeros((H, n, n)) if K_int is None else K_int,
                   np.zeros((H, n), bool) if hold is None else hold)


def scheduled_feedback(K_pos: np.ndarray, K_vel: np.ndarray, index: np.ndarray, K_P: np.ndarray,
                       K_V: np.ndarray) -> LinearFeedback:
    """The law of gains picked per tick: ``K_pos[index[k]]``, the PD law ``diag(K_P), diag(K_V)`` where
    ``index[k]`` is negative (a scheduled controller's fallback, or its hold after the trajectory).

    ``K_pos``, ``K_vel`` (m, n, n); ``index`` (H,) int."""
    index = np.asarray(index, int)
    on = index >= 0
    pos = np.where(on[:, None, None], K_pos[np.maximum(index, 0)], np.diag(K_P)[None])
    vel = np.where(on[:, None, None], K_vel[np.maximum(index, 0)], np.diag(K_V)[None])
    return LinearFeedback.of(pos, vel)


class Controller(ABC):
    """A tracking controller: synthesis in the constructor, then one call per servo tick.

    Subclasses set ``Config`` (a frozen dataclass of their options; :class:`NoConfig` for none),
    implement :meth:`reset` and :meth:`__call__`, and may override :meth:`gains`. Register one with
    :func:`controllers.register` or name it ``module:Class`` on the command line.

    Attributes
    ----------
    name : str
        Label in tables and JSON (set by :func:`controllers.make`).
    config : Config
    velocity : {"difference", "exact"}
        The speed signal the controller compares (see the module doc).
    u_ff : ndarray, shape (n_ticks, n), or None
        The feedforward it applies per tick (recorded next to the feedback torque), Nm.
    diagnostics : dict of str to ndarray
        Per-tick arrays (first axis: the K ticks of the reference) filled during a run.
    report : SynthesisReport or None
        What the synthesis produced.
    """

    Config: ClassVar[type] = NoConfig
    name: str = ""
    velocity: str = "difference"
    u_ff: np.ndarray | None = None
    report: SynthesisReport | None = None

    def __init__(self, robot: Robot, reference: Reference, config: Any = None) -> None:
        self.config = config if config is not None else self.Config()
        self.robot, self.ref = robot, reference
        self.diagnostics: dict[str, np.ndarray] = {}

    # the built-in controllers' compiled tick (a key of testbed.aot_kernels.KERNELS), held in ``_kernel`` by reset();
    # an extension module's function does not pickle, so it is left out of a pickle and fetched again on load
    tick_kernel: ClassVar[str | None] = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state.pop("_kernel", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self.tick_kernel is not None and "_tick" in state:
            from testbed.aot_kernels import kernel

            self._kernel = kernel(self.tick_kernel)

    @abstractmethod
    def reset(self) -> None:
        """Clear all state kept between ticks and the diagnostics (called before every run)."""

    @abstractmethod
    def __call__(self, k: int, theta: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
        """Motor torque ``u`` (n,), Nm, for tick ``k`` from the measured ``theta`` (rad), ``dtheta`` (rad/s)."""

    def gains(self) -> tuple[np.ndarray, np.ndarray]:
        """The position and speed gains applied, ``K_pos`` (Nm/rad) and ``K_vel`` (Nm s/rad), each of
        shape (m, n, n): m = 1 for constant gains, L for one pair per region, H for one per tick.

        A controller without gain matrices raises :class:`NotImplementedError` (the comparability
        table then shows n/a)."""
        raise NotImplementedError(f"{type(self).__name__} reports no gain matrices")

    def linear_feedback(self, run: Any) -> LinearFeedback:
        """The feedback this controller applied along ``run`` (a :class:`testbed.sim.Run` of it), as a linear law
        per trajectory tick (:class:`LinearFeedback`): what the bound study (``testbed bound``) linearizes.

        A controller without a linear form raises :class:`NotImplementedError` (the study refuses it, naming
        it, before any run)."""
        raise NotImplementedError(f"{type(self).__name__} gives no linear form of its feedback (linear_feedback)")

    def setup_tracking(self) -> None:
        """The set-up every built-in tracker shares: the reference's joint count, the PD gains ``K_P``,
        ``K_V`` (the config's, or the robot's defaults where it gives none), the feedforward ``u_ff`` and the
        speed reference of the config's ``velocity`` signal."""
        cfg, robot, ref = self.config, self.robot, self.ref
        n = self.n = robot.n
        check_reference(ref, self.name or type(self).__name__.lower(), n)
        self.K_P = diag_gain("K_P", robot_default(cfg.K_P, robot.defaults.K_P), n)
        self.K_V = diag_gain("K_V", robot_default(cfg.K_V, robot.defaults.K_V), n)
        self.u_ff = feedforward(ref, cfg.feedforward)
        self.velocity = cfg.velocity
        self.dtheta_ref = velocity_reference(ref, cfg.velocity)


def robot_default(value: tuple[float, ...] | None, default: np.ndarray) -> tuple[float, ...]:
    """A config's vector, or the robot's default (:attr:`testbed.model.robot.Robot.defaults`) where it is None."""
    return tuple(float(x) for x in default) if value is None else value


def check_reference(ref: Reference, name: str, n: int) -> None:
    """A controller needs at least two ticks of an n-joint reference."""
    if len(ref) < 2:
        raise ConfigError(f"{name}: reference shorter than 2 ticks ({len(ref)})")
    if ref.theta_d.shape[1] != n:
        raise ConfigError(f"{name}: reference has {ref.theta_d.shape[1]} joints, the robot {n}")


def diag_gain(name: str, value: tuple[float, ...], n: int) -> np.ndarray:
    """A diagonal gain as a vector, checked finite, non-negative and of length ``n``."""
    return require_array(value, name, NON_NEGATIVE, (n,))


def weight(name: str, value: tuple[float, ...] | None, n: int, default: float | None = None) -> np.ndarray:
    """A diagonal weight as a vector (n,): ``value`` (n entries, or one for all joints), or ``default``
    times ones where ``value`` is None; checked finite and non-negative."""
    if value is None:
        if default is None:
            raise ConfigError(f"{name} must be given ({n} values)")
        return np.full(n, float(default))
    v = np.asarray(value, dtype=float).ravel()
    if v.size == 1:
        v = np.full(n, float(v[0]))
    return require_array(v, f"{name} ({n} values, or one for all joints)", NON_NEGATIVE, (n,))


def check_choices(cfg: object, choices: dict[str, tuple]) -> None:
    """Raise :class:`ConfigError` if a field of ``cfg`` is not one of its allowed values."""
    for name, allowed in choices.items():
        v = getattr(cfg, name)
        if v not in allowed:
            raise ConfigError(f"{name} must be one of {allowed}, got {v!r}")


FEEDFORWARD = ("hold", "sample")


def feedforward(ref: Reference, kind: str) -> np.ndarray:
    """Feedforward torques, shape (n_ticks, n): ``hold`` (mid-tick, default) or ``sample`` (``u_d``)."""
    if kind not in FEEDFORWARD:
        raise ConfigError(f"feedforward must be one of {FEEDFORWARD}, got {kind!r}")
    return ref.u_hold if kind == "hold" else ref.u_d


VELOCITY = ("difference", "exact")


def velocity_reference(ref: Reference, kind: str) -> np.ndarray:
    """Reference speed matching the servo's speed signal, shape (n_ticks, n), rad/s.

    ``difference``: encoder backward difference (default plant), compared with
    :attr:`Reference.dtheta_diff`; ``exact``: true speed, compared with ``dtheta_d``.
    """
    if kind not in VELOCITY:
        raise ConfigError(f"velocity must be one of {VELOCITY}, got {kind!r}")
    return ref.dtheta_diff if kind == "difference" else ref.dtheta_d


COUPLING = ("full", "diagonal", "blocks")
GAINS = ("sigma", "diagonal")
# the enumerated options every MIMO tracker's config shares
MIMO_CHOICES = {"coupling": COUPLING, "gains": GAINS, "feedforward": FEEDFORWARD, "velocity": VELOCITY}


@dataclass(frozen=True)
class TrackingConfig:
    """Weights and options every MIMO tracker shares (ATV, TV-LQR, PWA), with the thesis's values.

    Attributes
    ----------
    Q_pos, Q_vel : tuple of float
        Diagonals of the position / speed weights (thesis ``Q1``, ``Q2``), n entries or one for every joint:
        ``I`` and ``0.01 I`` (Sec. 4.3; PWA's speed weight is Sec. 5.5.3's ``0.008 I``).
    R : tuple of float or None
        Diagonal of the torque weight, 1/Nm^2; None: the robot's (``R_atv`` / ``R_pwa`` of its folder: the
        thesis's Bryson values on the M-16iB).
    eta : float
        ``satur`` parameter of the linearization (thesis: 5; 25 gives spiky ATV gains, Fig. 4.4).
    coupling : {"blocks", "full", "diagonal"}
        Which entries of the gains are applied (:func:`controllers.base.coupling_mask`). Default ``blocks``:
        the wrist-to-arm gains carry the wrist's errors into the arm (``scenarios/coupling_ablation.py``);
        the thesis applied ``full``.
    gains : {"sigma", "diagonal"}
        ``sigma``: the thesis's Bryson weights (eq. 5.27 comparability); ``diagonal``: state weights chosen so
        that each joint's diagonal gains at home equal PID's ``K_P``, ``K_V``.
    feedforward, velocity : see :class:`controllers.pid.PIDConfig`.
    K_P, K_V : tuple of float or None
        PID's gains the ``diagonal`` weights match (None: the robot's).
    """

    BROADCAST: ClassVar[tuple[str, ...]] = ("Q_pos", "Q_vel", "R")  # one value may stand for every joint

    Q_pos: Annotated[tuple[float, ...], NON_NEGATIVE] = (1.0,)
    Q_vel: Annotated[tuple[float, ...], NON_NEGATIVE] = (0.01,)
    R: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    eta: Annotated[float, POSITIVE] = 5.0
    coupling: str = "blocks"
    gains: str = "sigma"
    feedforward: str = "hold"
    velocity: str = "difference"
    K_P: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None
    K_V: Annotated[tuple[float, ...], NON_NEGATIVE] | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        check_choices(self, MIMO_CHOICES)


def coupling_mask(kind: str, n: int, arm: int) -> np.ndarray:
    """Which entries of an (n, n) gain block are applied, as 0/1, shape (n, n).

    ``full``: all; ``diagonal``: each joint's own error only; ``blocks``: the arm (the first ``arm`` joints,
    the robot's ``arm_joints``) and the wrist (the rest) apart, no gain from one to the other.
    """
    if kind not in COUPLING:
        raise ConfigError(f"coupling must be one of {COUPLING}, got {kind!r}")
    if kind == "full":
        return np.ones((n, n))
    if kind == "diagonal":
        return np.eye(n)
    m = np.zeros((n, n))
    m[:arm, :arm] = 1.0
    m[arm:, arm:] = 1.0
    return m


Q2_FLOOR = 1e-12  # lower limit of a speed weight (diagonal gains): the gain's own floor is reached


def diagonal_weights(A: np.ndarray, B: np.ndarray, R: np.ndarray, K_P: np.ndarray, K_V: np.ndarray,
                     iterations: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Bryson state weights whose continuous LQR at ``(A, B)`` has PID's diagonal gains.

    With the torque weight ``R`` (n,) fixed, the position and speed weights are updated by
    ``Q1_i <- Q1_i (K_P,i / K_pos,ii)^2``, ``Q2_i <- Q2_i (K_V,i / K_vel,ii)^2`` (the gains grow
    like the square root of their weight) until the diagonals match to 1e-7. An LQR's speed
    gain has a floor for a given position gain (about ``sqrt(2 J K_pos)`` for a double
    integrator of inertia ``J``); where PID's ``K_V`` lies below it, the speed weight stops at
    :data:`Q2_FLOOR` and that joint's speed gain stays at the floor, above ``K_V``.

    Returns
    -------
    Q1, Q2 : ndarray, shape (n,)
    """
    from scipy.linalg import solve_continuous_are

    n = len(K_P)
    Q1 = R * K_P**2  # the decoupled double integrator's k_pos = sqrt(q1 / r)
    Q2 = np.maximum(R * K_V**2, Q2_FLOOR)
    for _ in range(iterations):
        P = solve_continuous_are(A, B, np.diag(np.r_[Q1, Q2]), np.diag(R))
        K = (B.T @ P) / R[:, None]
        kp, kv = np.diag(K[:, :n]), np.diag(K[:, n:])
        at_floor = (Q2 <= Q2_FLOOR) & (kv > K_V)
        if np.all(np.abs(kp / K_P - 1) < 1e-7) and np.all((np.abs(kv / np.maximum(K_V, 1e-300) - 1) < 1e-7)
                                                          | at_floor):
            break
        Q1 = Q1 * (K_P / kp) ** 2
        Q2 = np.maximum(Q2 * (K_V / np.maximum(kv, 1e-300)) ** 2, Q2_FLOOR)
    return Q1, Q2
