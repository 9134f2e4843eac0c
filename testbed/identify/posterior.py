"""The synthesis model's uncertainty after stage 1, kept beside the model file, and draws from it.

``testbed identify --write`` writes ``<model>.posterior.json`` next to the model file: the identified value
of every prior parameter, and stage 1b's fit in its optimizer coordinates (``log`` of positive quantities):
mean, covariance and bounds. An ensemble member is a robot drawn from it (a Gaussian in those
coordinates, truncated to the prior's bounds; the correlations keep the combinations the printed gains fix),
written as a model file of its own so that every controller is synthesized on that member's rigid model.

A draw is kept only where the thesis's own experiment could have run: its PID (printed ``K_V``, 1 kHz, with the
plant's computation delay) was stable on the robot, with the velocity loop's gain margin of
:func:`testbed.model.servo_loop.rotor_floor` (stage 1 fits inside the same floor). Measured before this rule,
without a delay (32 members): the 12 with ``J_m,1`` at or under 2.1e-4 kg m^2 (the bare bound ``K_V Ts / 2``:
2.13e-4) saturated PID on 2361-3205 of 4739 ticks with joint-1 errors of 0.14-1.2 rad, the 19 above it tracked
like member 0. The stage-1 covariance does not know the floor (its intervals reach below it).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from testbed.config import require_array
from testbed.errors import ConfigError

SUFFIX = ".posterior.json"
MAX_TRIES = 1000  # draws tried per member before the rotor rule is declared unsatisfiable


def posterior_path(model: Path) -> Path:
    """The posterior file of model file ``model``: ``m16ib.xml`` -> ``m16ib.posterior.json``."""
    return model.with_name(model.stem + SUFFIX)


def posterior_json(model: Path, prior: Path, s1: Any, values: np.ndarray, names: list[str],
                   gains: Any | None = None) -> str:
    """The posterior file's text of ``model``: stage 1's fit ``s1`` (a ``Stage1Result``: stage 1b's, or its update
    by the travel times, stage 1c), the identified ``values`` of every prior parameter ``names`` and the prior
    file (relative to the model's folder); ``gains``: stage 1b's own fit where ``s1`` is stage 1c's (kept as
    ``stage1_gains``: the prior the path fit moves the inertias from, :mod:`testbed.identify.travel`)."""
    import os

    rel = os.path.relpath(Path(prior).resolve(), Path(model).resolve().parent)
    data = {"description": "stage 1b of testbed identify: the synthesis model's uncertainty (written with the model)",
            "prior": rel, "parameters": list(names), "values": [float(v) for v in values],
            "stage1": _entry(s1)}
    if gains is not None:
        data["stage1_gains"] = _entry(gains)
    return json.dumps(data, indent=1) + "\n"


def _entry(s1: Any) -> dict[str, Any]:
    """A posterior file's stage-1 entry of a ``Stage1Result``: its optimizer coordinates' mean, covariance, log
    flags and bounds."""
    return {"names": list(s1.names), "z": s1.z.tolist(), "cov": s1.cov.tolist(), "log": s1.log.tolist(),
            "z_lo": s1.z_lo.tolist(), "z_hi": s1.z_hi.tolist()}


def load(model: Path) -> dict[str, Any]:
    """Read the posterior of ``model``; :class:`ConfigError` naming the file when it is missing or malformed."""
    p = posterior_path(model)
    try:
        d = json.loads(p.read_text())
        s1 = d["stage1"]
        z = require_array(s1["z"], "stage1.z", shape=(None,), error=ValueError)
        require_array(s1["cov"], "stage1.cov (square, the size of stage1.z)", shape=(len(z), len(z)),
                      error=ValueError)
        if len(d["values"]) != len(d["parameters"]):
            raise ValueError("values and parameters differ in length")
    except FileNotFoundError:
        raise ConfigError(f"model {model} has no posterior file {p}: run testbed identify --write on it first (the "
                          "ensemble draws its robots from the identification's uncertainty)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"posterior file {p} is malformed: {exc}") from None
    return d


def rotor_floor(robot: Any) -> np.ndarray:
    """The lightest rotor per joint (kg m^2) the robot's default PID is stable on with its default plant's delay,
    at the velocity loop's gain margin (:func:`testbed.model.servo_loop.rotor_floor`)."""
    from testbed.model import servo_loop

    d = robot.defaults
    return servo_loop.rotor_floor(d.K_V, d.servo_period, int(d.plant.get("delay", 0)))


def draw(post: dict[str, Any], rng: np.random.Generator, floor: np.ndarray) -> np.ndarray:
    """One robot: the values of every prior parameter with the stage-1 ones drawn (see the module doc), redrawn
    until every rotor is above ``floor`` (n,) kg m^2 (:func:`rotor_floor`)."""
    s1 = post["stage1"]
    z, cov = np.asarray(s1["z"]), np.asarray(s1["cov"])
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    pos = [post["parameters"].index(nm) for nm in s1["names"]]
    rotors = [post["parameters"].index(f"theta{i + 1}.J_m") for i in range(len(floor))]
    for _ in range(MAX_TRIES):
        zk = z + V @ (np.sqrt(np.maximum(w, 0.0)) * rng.standard_normal(len(z)))
        zk = np.clip(zk, s1["z_lo"], s1["z_hi"])
        values = np.asarray(post["values"], float).copy()
        values[pos] = np.where(np.asarray(s1["log"], bool), np.exp(zk), zk)
        if np.all(values[rotors] > floor):
            return values
    raise ConfigError(f"no robot drawn from the posterior in {MAX_TRIES} tries has every rotor inertia above the "
                      f"thesis's PID stability floor (testbed.model.servo_loop) {floor}")


def write_member(model: Path, post: dict[str, Any], values: np.ndarray, target: Path) -> Path:
    """Write the model file of one member (``values`` into ``model``'s structure, its numerics kept)."""
    from testbed.artifacts import write_text
    from testbed.identify.model_io import write_model_xml
    from testbed.identify.params import ModelParams
    from testbed.identify.prior import load_prior
    from testbed.model.robot import Robot
    from testbed.model.robot_defaults import copy_defaults

    mp = ModelParams(Robot.load(model), load_prior(Path(model).resolve().parent / post["prior"]))
    copy_defaults(model, Path(target).parent)
    write_text(target, write_model_xml(model, mp, values, {}))
    return target
