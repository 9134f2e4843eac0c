"""Numbers published in the thesis (Reynoso-Mora 2013), the one place they are typed in.

Gains are motor side (Nm/rad, Nm s/rad). RMS error tables carry their units (:class:`PublishedTable`): the
joint entries in :data:`JOINT_UNIT` (radians at the joints, decided by ``scenarios.table_units``), Cartesian in m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The M-16iB's defaults (models/m16ib/robot.json names them "thesis"; testbed/model/defaults.py reads them).
SERVO_PERIOD = 1e-3  # s, Sec. 1.3: the 1 kHz servo
# Eq. (2.25) / Sec. 4.3: decentralized PD gains, motor side.
K_P = (4.4717, 4.0786, 0.8297, 1.4449, 0.0399, 0.1415)  # Nm/rad
K_V = (0.4255, 0.3910, 0.0810, 0.0622, 0.0025, 0.0069)  # Nm s/rad
# Bryson torques V (Nm) of the LQ weights R = diag(1 / V^2): ATV Sec. 4.3, PWA Sec. 5.5.3.
V_ATV = (5.06, 4.63, 0.93, 1.55, 0.06, 0.21)
V_PWA = (4.51, 4.22, 0.86, 1.51, 0.05, 0.15)
QDD_MAX = (60.0, 60.0, 60.0, 30.0, 30.0, 30.0)  # rad/s^2, Sec. 3.1.2
TAU_MAX = (1782.4, 1789.7, 1647.2, 97.2, 108.5, 79.1)  # Nm, link side, Sec. 2.5: the thesis's robot's limits
U_MAX = (10.21, 10.21, 8.60, 4.30, 1.58, 1.58)  # Nm, motor side, Sec. 2.5 (u = G^-1 tau)


def is_thesis_robot(G: np.ndarray) -> bool:
    """Whether a robot with gear ratios ``G`` (n,) is the thesis's M-16iB: its six ratios ``tau_max / u_max`` of
    Sec. 2.5 within 1 % (the printed limits' rounding). The mechanism, not its limits: a model of the M-16iB with
    a motor cut is still the thesis's robot; the only robot the thesis's numbers ("thesis" in a robot.json)
    belong to."""
    g = np.asarray(G, float)
    return g.shape == (len(TAU_MAX),) and bool(np.allclose(g, np.array(TAU_MAX) / np.array(U_MAX), rtol=1e-2,
                                                           atol=0.0))


def bryson(V: tuple[float, ...]) -> tuple[float, ...]:
    """The LQ torque weights ``R_i = 1 / V_i^2`` of Bryson torques ``V`` (Nm), 1/Nm^2."""
    return tuple(1.0 / v**2 for v in V)


DEFAULTS: dict[str, object] = {"servo_period": SERVO_PERIOD, "K_P": K_P, "K_V": K_V, "R_atv": bryson(V_ATV),
                               "R_pwa": bryson(V_PWA), "qdd_max": QDD_MAX}

JOINT_UNITS = ("joint rad", "motor rad")  # the two readings of a table's joint entries (scenarios.table_units)
# The reading the evidence supports (scenarios.table_units, README block table_units): the joint entries of
# Tables 4.1 and 5.1 are radians at the joints (motor angle / G). Read as motor radians, their errors through the
# TCP Jacobian give 0.02-0.05 of the same tables' CompuGauge rows; read at the joints, 0.6-1.5 of them.
JOINT_UNIT = "joint rad"


@dataclass(frozen=True)
class PublishedTable:
    """A table of RMS tracking errors as printed: rows of six joint entries then x, y, z, with their units.

    Attributes
    ----------
    source : str
        Where it is printed (``"Table 5.1"``).
    joint_unit : str
        The unit of the six joint entries, one of :data:`JOINT_UNITS`; required (a table without one is
        refused: the unit is what the last rounds got wrong).
    tcp_unit : str
        The unit of the Cartesian entries (``"m"``).
    rows : dict of str to tuple of float
        Per controller, (n + 3,) entries.
    """

    source: str
    joint_unit: str
    tcp_unit: str
    rows: dict[str, tuple[float, ...]]

    def __post_init__(self) -> None:
        if self.joint_unit not in JOINT_UNITS:
            raise ValueError(f"{self.source}: joint_unit must be one of {JOINT_UNITS}, got {self.joint_unit!r}")
        if self.tcp_unit != "m":
            raise ValueError(f"{self.source}: tcp_unit must be 'm', got {self.tcp_unit!r}")
        for name, row in self.rows.items():
            if len(row) < 4 or not all(np.isfinite(row)) or min(row) <= 0:
                raise ValueError(f"{self.source}: row {name!r} must hold positive finite joint entries and x, y, z, "
                                 f"got {row!r}")

    def __getitem__(self, name: str) -> list[float]:
        """Row ``name`` as printed (joint entries in :attr:`joint_unit`, then x, y, z in m)."""
        return list(self.rows[name])

    def motor_side(self, name: str, G: np.ndarray, reading: str | None = None) -> np.ndarray:
        """Row ``name`` with its joint entries in motor-side rad under ``reading`` (default: the table's own
        unit), x, y, z in m, (n + 3,)."""
        reading = self.joint_unit if reading is None else reading
        if reading not in JOINT_UNITS:
            raise ValueError(f"reading must be one of {JOINT_UNITS}, got {reading!r}")
        v = np.array(self.rows[name], float)
        n = len(v) - 3
        if reading == "joint rad":
            v[:n] = v[:n] * np.asarray(G, float)
        return v


# Tables 4.1 / 5.1: RMS tracking errors on the robot (theta_1..6, x y z), one experiment (lambda = 0.02, 4.238 s).
TABLE_4_1 = PublishedTable("Table 4.1", JOINT_UNIT, "m", {
    "pid": (.0024, .0008, .0012, .0054, .0089, .0050, .0022, .0038, .0019),
    "atv": (.0020, .0008, .0007, .0036, .0042, .0036, .0014, .0027, .0013),
})
TABLE_5_1 = PublishedTable("Table 5.1", JOINT_UNIT, "m", {
    "pid": (.0024, .0008, .0012, .0054, .0089, .0050, .0022, .0038, .0019),
    "atv": (.0020, .0008, .0007, .0036, .0042, .0036, .0014, .0027, .0013),
    "pwa": (.0020, .0006, .0009, .0016, .0016, .0016, .0007, .0021, .0011),
})

# Sec. 4.3.2: ATV K1(0), K2(0) with the Ch. 4 weights. The first pair was synthesized
# with eta = 25 (Fig. 4.4), the second with eta = 5 (Fig. 4.5), which the experiments of
# Table 4.1 used.
ATV_K0: dict[float, tuple[np.ndarray, np.ndarray]] = {
    25.0: (
        np.array([
            [4.4724, 0.0026, 0.0032, 0.1320, -0.0079, 0.3676],
            [0.0120, 4.0712, -1.0495, -0.0016, 0.1784, 0.0026],
            [-0.0014, 0.2924, 0.8258, 0.0050, -0.0548, -0.0002],
            [-0.0057, -0.0009, -0.0032, 1.4448, -0.0070, -0.1121],
            [-0.0001, -0.0040, 0.0042, -0.0002, 0.0415, 0.0001],
            [-0.0371, 0.0001, -0.0003, 0.0172, 0.0002, 0.1491],
        ]),
        np.array([
            [0.4254, 0.0007, 0.0001, -0.0014, -0.0003, 0.0757],
            [0.0017, 0.4044, -0.1043, 0.0001, 0.0576, 0.0002],
            [-0.0002, 0.0355, 0.0769, 0.0007, -0.0077, 0.0000],
            [-0.0062, 0.0001, -0.0003, 0.0838, 0.0000, -0.0140],
            [0.0000, -0.0005, 0.0008, -0.0000, 0.0016, 0.0000],
            [-0.0046, 0.0000, -0.0000, 0.0041, 0.0000, 0.0064],
        ]),
    ),
    5.0: (
        np.array([
            [4.2582, 0.0031, 0.0018, 0.4185, -0.0002, 1.3887],
            [0.0106, 3.9774, -1.1555, -0.0030, 0.8215, 0.0024],
            [-0.0017, 0.3436, 0.7884, 0.0020, -0.1721, 0.0011],
            [0.0030, 0.0015, -0.0007, 1.3923, -0.0059, -0.3530],
            [-0.0001, -0.0099, 0.0142, -0.0005, 0.0506, 0.0003],
            [-0.0768, -0.0000, -0.0007, 0.0378, 0.0002, 0.1758],
        ]),
        np.array([
            [0.4008, 0.0007, 0.0001, 0.0260, 0.0000, 0.1268],
            [0.0014, 0.3851, -0.1045, -0.0001, 0.0780, 0.0004],
            [-0.0002, 0.0379, 0.0765, 0.0005, -0.0142, 0.0001],
            [-0.0065, 0.0005, -0.0003, 0.1293, -0.0003, -0.0272],
            [0.0000, -0.0011, 0.0023, -0.0000, 0.0040, 0.0000],
            [-0.0087, -0.0000, -0.0001, 0.0067, 0.0000, 0.0118],
        ]),
    ),
}

# Sec. 5.5.3: PWA gains of region 1 (continuous LQR at the first operating point,
# Ch. 5 weights, eta = 5).
PWA_K1: tuple[np.ndarray, np.ndarray] = (
    np.array([
        [4.4864, -0.0038, 0.0065, 0.0841, -0.0014, 0.4528],
        [0.0051, 4.0832, -1.1545, -0.0013, 0.1286, -0.0001],
        [-0.0011, 0.2394, 0.8253, 0.0034, -0.0698, -0.0000],
        [-0.0091, -0.0012, -0.0058, 1.4467, 0.0008, -0.2011],
        [0.0000, -0.0027, 0.0021, -0.0000, 0.0436, 0.0000],
        [-0.0153, 0.0000, -0.0001, 0.0028, 0.0000, 0.1481],
    ]),
    np.array([
        [0.3780, 0.0001, 0.0006, -0.0060, -0.0003, 0.0728],
        [0.0009, 0.3654, -0.1022, 0.0002, 0.0502, -0.0001],
        [-0.0001, 0.0280, 0.0688, 0.0006, -0.0069, 0.0000],
        [-0.0056, 0.0001, -0.0004, 0.0733, 0.0001, -0.0150],
        [0.0000, -0.0003, 0.0006, -0.0000, 0.0012, 0.0000],
        [-0.0022, -0.0000, -0.0000, 0.0023, 0.0000, 0.0038],
    ]),
)

ATV_ETA_EXPERIMENT = 5.0  # eta of the ATV gains used in the experiments (Sec. 4.3.2)

# Travel times of the thesis's plans on its robot, s: the pure time-optimal plan (Sec. 2.5), and the jerk
# variant per lambda (Table 3.1; lambda = 0 is the acceleration-limited plan of Sec. 3.1, and lambda = 0.02
# the experiment of Tables 4.1 and 5.1, Sec. 4.3).
T_F: dict[str, dict[float, float]] = {
    "time-optimal": {0.0: 3.447},
    "accel": {0.0: 3.987},
    "jerk": {0.0: 3.987, 0.004: 4.034, 0.008: 4.085, 0.01: 4.110, 0.02: 4.238, 0.06: 4.887, 0.1: 5.633,
             0.4: 8.478, 0.8: 10.545, 1.0: 11.331},
}


def travel_time(variant: str, lam: float) -> float | None:
    """The thesis's travel time of ``variant`` (at ``lam`` for the jerk variant), s; None where it has none."""
    row = T_F.get(variant)
    if row is None:
        return None
    return row.get(float(lam) if variant == "jerk" else 0.0)


# The study's Cartesian path about the home pose (Sec. 2.5; testbed.path.cartesian.default_cartesian_path): per
# axis of the TCP's position (x, y, z, m) and of its ZYX Euler angles about the home tool frame (yaw, pitch, roll,
# rad), ``a env(s) + b sin(k pi s) w(s)`` with ``env = sin(pi s)^2`` and the window ``w = sin(pi s)`` where
# ``windowed``: a 3-D loop of about 0.5 m in front of the robot (joint 1 swings, joints 2 and 3 reach and lift),
# the wrist turning up to 0.6 rad while joint 5 stays about 1 rad from its singularity q5 = 0.
PATH_POSITION = ((-0.35, 0.20, 6, True), (0.0, 0.80, 2, False), (-0.45, 0.30, 4, True))
PATH_EULER = ((0.0, 0.90, 2, False), (0.35, 0.25, 6, True), (0.0, 0.50, 4, True))
