"""How far a rerun of ``testbed identify`` may move each number of the model it wrote (:func:`tolerances`), and
which numbers of a rerun moved further (:func:`moved`, :func:`moved_parameters`): the reproduction on another
machine (issue 39).

A fitted number may move with the floating-point rounding by :data:`SHARE` of its own 90 % interval's half-width:
stage 2's (the springs, ``Delta``'s factors, K_I's scale and their interval ends) and stage 1b's parameters alike,
since stage 1b's objective does not fix its answer to a millionth either (measured under one and two OpenBLAS
threads: up to 2.7e-5 relative, 2e-5 of a standard deviation; ``docs/identification.md``, Rounding). A number the
file derives from fitted ones (a body's inertia from its second moments, a spring's damping from its stiffness and
the link's inertia) may move by what those moves make of it to first order, summed over the parameters: the
writer's own finite differences (:func:`~testbed.identify.model_io.write_model_xml`). A number no fit touches must
come back to :data:`EXACT` relative (ten significant digits are written).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from testbed.identify.home import Z_SIGMA
from testbed.identify.model_io import write_model_xml
from testbed.identify.params import YAW_NUMERIC, ModelParams
from testbed.identify.posterior import load
from testbed.identify.prior import load_prior
from testbed.model.overlay import element_keys, model_text
from testbed.model.robot import Robot

SHARE = 0.1  # of a fitted number's 90 % interval half-width: the move rounding may make (issue 39)
EXACT = 1e-6  # relative: a number no fit touches
# the model file's interval numerics (each with ``_lo`` and ``_hi``): stage 2's fitted ones (with the value) and the
# stiffness's (the springs' values are elements' attributes)
INTERVAL_NUMERICS = ("delta_payload", "delta_links", "delta_friction", "ki_scale", "stiffness")

Key = tuple[str, str]  # (element key of testbed.model.overlay, attribute) of a number in a model file


def numbers(text: str) -> dict[Key, np.ndarray]:
    """Every number of model text ``text`` by its element's key (:func:`testbed.model.overlay.element_keys`:
    ``joint:theta1``, ``body:link3/inertial[0]``) and attribute, names left out."""
    out: dict[Key, np.ndarray] = {}
    for key, el in element_keys(ET.fromstring(text)).items():
        for attr, value in el.attrib.items():
            if attr == "name":
                continue
            try:
                nums = np.array([float(x) for x in value.split()])
            except ValueError:
                continue
            if nums.size:
                out[(key, attr)] = nums
    return out


def _numeric(base: dict[Key, np.ndarray], name: str) -> np.ndarray:
    return base[(f"numeric:{name}", "data")]


def parameter_steps(post: dict[str, Any], stiffness_lo: np.ndarray, stiffness_hi: np.ndarray,
                    share: float = SHARE) -> tuple[np.ndarray, np.ndarray]:
    """The move each prior parameter of posterior ``post`` may make: ``(step, log)``, (P,) each, in the fit's
    coordinate (``log`` of the value where ``log``): ``share`` of the 90 % interval's half-width, stage 1b's from
    its covariance (clipped to its bounds), a spring's from the model's stiffness interval (Nm/rad, (n,) each)."""
    names = post["parameters"]
    s1 = post["stage1"]
    step, log = np.zeros(len(names)), np.zeros(len(names), bool)
    z = np.asarray(s1["z"])
    half = Z_SIGMA * np.sqrt(np.maximum(np.diag(np.asarray(s1["cov"])), 0.0))
    lo, hi = np.maximum(z - half, s1["z_lo"]), np.minimum(z + half, s1["z_hi"])
    for k, name in enumerate(s1["names"]):
        i = names.index(name)
        step[i], log[i] = share * (hi[k] - lo[k]) / 2, bool(s1["log"][k])
    for j, (a, b) in enumerate(zip(stiffness_lo, stiffness_hi)):
        step[names.index(f"spring{j + 1}.K")] = share * (b - a) / 2
    return step, log


def tolerances(model: str | Path, share: float = SHARE) -> dict[Key, np.ndarray]:
    """How far a rerun of the identification may move each number of model file ``model`` (with its identified
    values and posterior), by the rules of the module doc."""
    return _tolerances(Path(model), share)[1]


def _tolerances(model: Path, share: float) -> tuple[dict[Key, np.ndarray], dict[Key, np.ndarray]]:
    """The numbers of ``model`` and their :func:`tolerances`."""
    post = load(model)
    base = numbers(model_text(model))
    step, log = parameter_steps(post, _numeric(base, "stiffness_lo"), _numeric(base, "stiffness_hi"), share)
    mp = ModelParams(Robot.load(model), load_prior(model.parent / post["prior"]))
    v0 = np.asarray(post["values"], float)
    yaw = post["parameters"].index("payload.yaw")

    def written(v: np.ndarray) -> dict[Key, np.ndarray]:
        return numbers(write_model_xml(model, mp, v, {YAW_NUMERIC: v[yaw]}))

    at0 = written(v0)
    tol = {key: np.zeros_like(a) for key, a in at0.items()}
    for i in np.flatnonzero(step > 0):
        v = v0.copy()
        x = np.log(v[i]) if log[i] else v[i]
        v[i] = np.exp(x + step[i]) if log[i] else x + step[i]
        for key, a in written(v).items():
            tol[key] += np.abs(a - at0[key])
    for name in INTERVAL_NUMERICS:
        half = share * (_numeric(base, f"{name}_hi") - _numeric(base, f"{name}_lo")) / 2
        for key in [(f"numeric:{name}{e}", "data") for e in ("", "_lo", "_hi")]:
            if key in tol:
                tol[key] = tol[key] + half
    return base, {key: t + EXACT * np.abs(base[key]) for key, t in tol.items()}


def moved(model: str | Path, text: str, share: float = SHARE) -> list[str]:
    """The numbers of model text ``text`` (a rerun of the identification of model file ``model``) further from
    ``model``'s than :func:`tolerances` allows, each as ``key/attribute: how far, in its tolerances``; numbers
    one file has and the other lacks are named too."""
    a, tol = _tolerances(Path(model), share)
    b = numbers(text)
    out = [f"{'/'.join(k)}: only in {'the rerun' if k in b else 'the model'}" for k in sorted(set(a) ^ set(b))]
    for key in sorted(set(a) & set(b)):
        if a[key].shape != b[key].shape:
            out.append(f"{'/'.join(key)}: {a[key].size} numbers against {b[key].size}")
            continue
        over = np.abs(b[key] - a[key]) / np.maximum(tol.get(key, EXACT * np.abs(a[key])), 1e-300)
        if np.any(over > 1.0):
            out.append(f"{'/'.join(key)}: {over.max():.3g}x its tolerance")
    return out


def moved_parameters(model: str | Path, post_b: dict[str, Any], share: float = SHARE) -> list[str]:
    """The prior parameters and stage-1 coordinates of posterior ``post_b`` (a rerun's) further from model file
    ``model``'s posterior than ``share`` of their 90 % half-widths; its covariance is held to ``share`` of each
    entry's scale ``sigma_i sigma_j`` (the ensemble's draws scale with it), its names, logs and bounds exactly."""
    post_a = load(Path(model))
    base = numbers(model_text(Path(model)))
    step, log = parameter_steps(post_a, _numeric(base, "stiffness_lo"), _numeric(base, "stiffness_hi"), share)
    a, b = post_a["stage1"], post_b["stage1"]
    out = [f"posterior {k} differs" for k in ("names", "log", "z_lo", "z_hi") if a[k] != b[k]]
    if post_a["parameters"] != post_b["parameters"]:
        return [*out, "posterior parameters differ"]
    va, vb = np.asarray(post_a["values"], float), np.asarray(post_b["values"], float)
    f = lambda v: np.where(log, np.log(np.abs(v) + 1e-300), v)  # noqa: E731
    tol = np.where(step > 0, step, EXACT * np.abs(f(va)))
    out += [f"{n}: {d / t:.3g}x its tolerance" for n, d, t in zip(post_a["parameters"], np.abs(f(vb) - f(va)), tol)
            if d > t]
    ca, cb = np.asarray(a["cov"]), np.asarray(b["cov"])
    sig = np.sqrt(np.maximum(np.diag(ca), 0.0))
    worst = float(np.max(np.abs(cb - ca) / np.maximum(share * np.outer(sig, sig), 1e-300)))
    if worst > 1.0:
        out.append(f"stage-1 covariance: {worst:.3g}x its tolerance")
    return out


__all__ = ["EXACT", "SHARE", "moved", "moved_parameters", "numbers", "parameter_steps", "tolerances"]
