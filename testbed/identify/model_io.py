"""The identified model's text (:func:`write_model_xml`: the model file with the estimates in its elements, as the
stage-2 runs, the ensemble's members and the report load it) and the check that a model file states them.
The results are written by :mod:`testbed.identify.writer`."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from testbed.errors import ModelError
from testbed.identify.params import BASE_NUMERIC, ModelParams


def fmt(v: float) -> str:
    """A number as written into the model file (10 significant digits)."""
    return f"{float(v):.10g}"


def check_estimates(path: Path, n: int) -> None:
    """Raise :class:`ModelError` naming every element the model file lacks to take the identified values.

    Each ``link_i`` needs an ``<inertial>``, each rotor joint ``armature``, ``damping`` and
    ``frictionloss``, each link joint ``damping`` and ``frictionloss``, each ``spring_i``
    ``stiffness`` and ``damping``, and the payload an ``<inertial>``.
    """
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise ModelError(f"cannot parse {path}: {exc}") from None
    bodies = {b.get("name"): b for b in root.iter("body")}
    joints = {j.get("name"): j for j in root.iter("joint") if j.get("name")}
    tendons = {t.get("name"): t for t in root.iter("fixed")}
    missing = []
    for i in range(1, n + 1):
        b = bodies.get(f"link{i}")
        if b is None or b.find("inertial") is None:
            missing.append(f"link{i} <inertial>")
        rotor, link = ("armature", "damping", "frictionloss"), ("damping", "frictionloss")
        for jn, attrs in ((f"theta{i}", rotor), (f"q{i}", link)):
            missing += [f"{jn} {a}" for a in attrs if jn not in joints or joints[jn].get(a) is None]
        missing += [f"spring{i} {a}" for a in ("stiffness", "damping")
                    if f"spring{i}" not in tendons or tendons[f"spring{i}"].get(a) is None]
    if "payload" not in bodies or bodies["payload"].find("inertial") is None:
        missing.append("payload <inertial>")
    if missing:
        raise ModelError(f"model {path} does not state the estimated parameters to identify: {', '.join(missing)}")


def write_model_xml(path: Path, mp: ModelParams, values: np.ndarray, numerics: dict[str, np.ndarray | float],
                    zeta: float | None = None) -> str:
    """The MJCF text of ``path`` (with its identified values, :mod:`testbed.model.overlay`: the numerics a caller
    does not give are the overlay's) with ``values`` written into its elements and ``numerics`` into its
    ``<custom>`` block (comments kept)."""
    from testbed.model.overlay import model_root

    def parse(p: Path) -> ET.Element:
        try:
            return ET.parse(p, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))).getroot()
        except (ET.ParseError, OSError) as exc:
            raise ModelError(f"cannot parse {p}: {exc}") from None

    root, _ = model_root(path, parse, for_text=False)
    m = mp.apply(values, zeta)
    r = mp.robot
    bodies = {b.get("name"): b for b in root.iter("body")}
    joints = {j.get("name"): j for j in root.iter("joint") if j.get("name")}
    for i, b in enumerate(mp.bodies):
        inertial = bodies[f"link{i + 1}"].find("inertial")
        if inertial is None:
            raise ModelError(f"body link{i + 1} in {path} has no <inertial> to write")
        for attr in ("fullinertia", "quat"):
            inertial.attrib.pop(attr, None)
        inertial.set("pos", " ".join(fmt(c) for c in m.body_ipos[b]))
        inertial.set("mass", fmt(m.body_mass[b]))
        inertial.set("diaginertia", " ".join(fmt(c) for c in m.body_inertia[b]))
        for jn, dof in ((f"theta{i + 1}", r.theta_dof[i]), (f"q{i + 1}", r.q_dof[i])):
            joints[jn].set("damping", fmt(m.dof_damping[dof]))
            joints[jn].set("frictionloss", fmt(m.dof_frictionloss[dof]))
        joints[f"theta{i + 1}"].set("armature", fmt(m.dof_armature[r.theta_dof[i]]))
    if mp.payload is not None:
        pb = mp.payload
        inertial = bodies["payload"].find("inertial")
        for attr in ("fullinertia", "quat", "diaginertia"):
            inertial.attrib.pop(attr, None)
        inertial.set("pos", " ".join(fmt(c) for c in m.body_ipos[pb]))
        inertial.set("quat", " ".join(fmt(c) for c in m.body_iquat[pb]))
        inertial.set("diaginertia", " ".join(fmt(c) for c in m.body_inertia[pb]))
        for el, g in zip(bodies["payload"].findall("geom"), np.flatnonzero(m.geom_bodyid == pb)):
            el.set("pos", " ".join(fmt(c) for c in m.geom_pos[g]))
            el.set("quat", " ".join(fmt(c) for c in m.geom_quat[g]))
    tendons = {t.get("name"): t for t in root.iter("fixed")}
    for i in range(mp.n):
        tendons[f"spring{i + 1}"].set("stiffness", fmt(m.tendon_stiffness[i]))
        tendons[f"spring{i + 1}"].set("damping", fmt(m.tendon_damping[i]))
    custom = root.find("custom")
    if custom is None:
        custom = ET.Element("custom")
        root.insert(0, custom)
    have = {e.get("name"): e for e in custom.iter("numeric")}
    if mp.payload_base is not None:
        numerics = {**numerics, BASE_NUMERIC: mp.payload_base}
    for name, v in numerics.items():
        e = have.get(name)
        if e is None:
            e = ET.SubElement(custom, "numeric", {"name": name})
        exact = name == BASE_NUMERIC  # the structure round-trips to the last bit
        e.set("data", " ".join(repr(float(x)) if exact else fmt(x) for x in np.atleast_1d(v)))
    text = ET.tostring(root, encoding="unicode") + "\n"
    try:  # what is written must compile
        mujoco.MjModel.from_xml_string(text)
    except Exception as exc:  # pragma: no cover - mujoco's message is multi-line
        raise ModelError(f"identified model does not compile: {str(exc).splitlines()[0]}") from None
    return text
