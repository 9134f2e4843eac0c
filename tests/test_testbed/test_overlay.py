"""The identified values beside the model file (issue 40, item 5): ``<name>.identified.json``.

The model file holds no results: it is the prior's model, and the overlay turns it into the identified one, to
the bit of the compiled model. Checked against the model as one MJCF text (the overlay applied by hand here
through ``ElementTree``), on the shipped M-16iB and on an overlay written here for a toy arm; and the refusals
(an edited model, a newer overlay, an overlay naming an element the model lacks).
"""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from conftest import M16IB, ROOT, cli
from testbed.errors import ModelError
from testbed.model import overlay
from testbed.model.robot import Robot


def _bits(m: mujoco.MjModel) -> np.ndarray:
    buf = np.empty(mujoco.mj_sizeModel(m), dtype=np.uint8)
    mujoco.mj_saveModel(m, None, buf)
    return buf


def test_the_shipped_model_file_holds_the_prior_and_the_overlay_the_identified_values():
    """``m16ib.xml`` has none of identification's numerics; its overlay has them with their provenance, and the
    two compile to one model, the same as the overlay applied by hand to the file's elements."""
    root = ET.parse(M16IB).getroot()
    names = {e.get("name") for e in root.iter("numeric")}
    assert names == {"max_speed", "payload_base"}  # a datasheet fact and the payload's structure, no results
    data = json.loads(overlay.overlay_path(M16IB).read_text())
    assert data["version"] == overlay.VERSION and data["model"]["sha256"] == overlay.sha256(M16IB)
    assert data["prior"]["sha256"] == overlay.sha256(M16IB.parent / "prior.json")
    added = {e["attrib"]["name"] for e in data["add"]}
    assert {"delta_payload", "delta_links", "delta_friction", "stiffness_lo", "stiffness_hi"} <= added
    # by hand: every "set" attribute written into the element its key names
    keys = overlay.element_keys(root)
    for key, attrib in data["set"].items():
        keys[key].attrib.update(attrib)
    custom = root.find("custom")
    for e in data["add"]:
        ET.SubElement(custom, e["tag"], e["attrib"])
    by_hand = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    loaded = Robot.load(M16IB).mj_model
    for name in ("body_mass", "body_inertia", "body_ipos", "dof_armature", "dof_damping", "dof_frictionloss",
                 "tendon_stiffness", "tendon_damping", "geom_pos", "geom_quat"):
        assert np.array_equal(getattr(by_hand, name), getattr(loaded, name)), name
    for e in data["add"]:
        assert np.array_equal(loaded.numeric(e["attrib"]["name"]).data,
                              np.array(e["attrib"]["data"].split(), float)), e["attrib"]["name"]
    base = mujoco.MjModel.from_xml_path(str(M16IB))  # the file alone: the prior's model, another model
    assert not np.array_equal(base.body_mass, loaded.body_mass)
    assert np.array_equal(_bits(mujoco.MjModel.from_xml_string(overlay.model_text(M16IB))), _bits(loaded))


def test_an_overlay_written_for_a_toy_arm_reproduces_its_edited_model_to_the_bit(tmp_path):
    """:func:`overlay.write` of a changed model (attributes set and dropped, a numeric added between two of the
    file's elements) applied by :func:`Robot.load` gives the changed model's compiled bits."""
    folder = tmp_path / "toy"
    shutil.copytree(ROOT / "models" / "toy_2dof", folder)
    model = folder / "toy_2dof.xml"
    root = ET.parse(model).getroot()
    j = next(e for e in root.iter("joint") if e.get("name") == "q1")
    j.set("damping", "0.123456789")
    inertial = next(b for b in root.iter("body") if b.get("name") == "link2").find("inertial")
    inertial.set("mass", "1.75")
    custom = root.find("custom")
    if custom is None:
        custom = ET.Element("custom")
        root.insert(0, custom)
    ET.SubElement(custom, "numeric", {"name": "delta_payload", "data": "0.05"})
    new_text = ET.tostring(root, encoding="unicode")
    text = overlay.write(model, new_text, ROOT / "models" / "m16ib" / "prior.json", "a test", "2026-12-24")
    overlay.overlay_path(model).write_text(text)
    assert np.array_equal(_bits(Robot.load(model).mj_model), _bits(mujoco.MjModel.from_xml_string(new_text)))
    assert Robot.load(model).plant_defaults["payload_rel"] == 0.05


def _copy_m16ib(tmp_path):
    d = tmp_path / "m16ib"
    shutil.copytree(M16IB.parent, d)
    return d / "m16ib.xml"


def test_a_model_edited_after_its_identification_is_refused_in_one_line(tmp_path):
    model = _copy_m16ib(tmp_path)
    model.write_text(model.read_text().replace('mass="18.37"', 'mass="18.4"'))
    with pytest.raises(ModelError, match=r"m16ib.identified.json was computed for a model file with SHA-256 "
                                         r"[0-9a-f]{12}, but m16ib.xml now has [0-9a-f]{12}: the model was edited"):
        Robot.load(model)
    r = cli("info", "--model", str(model))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "identify it again" in r.stderr, r.stderr


@pytest.mark.parametrize("edit, needle", [
    (lambda d: d.update(version=9), "has version 9; this testbed reads identified values of versions 1 to 1"),
    (lambda d: d.pop("command"), "lacks the field(s) command"),
    (lambda d: d["set"].update({"joint:nowhere": {"damping": "1"}}), "the model has no element 'joint:nowhere'"),
])
def test_a_bad_overlay_is_refused_in_one_line_naming_it(tmp_path, edit, needle):
    model = _copy_m16ib(tmp_path)
    ov = overlay.overlay_path(model)
    data = json.loads(ov.read_text())
    edit(data)
    ov.write_text(json.dumps(data))
    r = cli("info", "--model", str(model))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr and ov.name in r.stderr, r.stderr


def test_the_identify_writer_leaves_the_model_file_alone(tmp_path, monkeypatch):
    """:func:`testbed.identify.write_identified` on a result whose model differs from the file: the overlay,
    the posterior and the README's table are written; the model file's bytes are not; the robot then loads the
    new value. (The README's table of a real result: the slow identification test.)"""
    from testbed.identify import writer

    table = "<!-- BEGIN identified -->\nT\n<!-- END identified -->"
    monkeypatch.setattr(writer, "provenance_table", lambda result: table)
    model = _copy_m16ib(tmp_path)
    before = model.read_bytes()
    root = ET.fromstring(overlay.model_text(model))
    next(e for e in root.iter("joint") if e.get("name") == "theta1").set("armature", "0.0008")
    result = {"xml": ET.tostring(root, encoding="unicode"), "prior": str(model.parent / "prior.json"),
              "posterior": "{}\n"}
    files = writer.write_identified(model, result, "a test")
    assert files == [overlay.overlay_path(model), model.with_name("m16ib.posterior.json"), model.parent / "README.md"]
    assert model.read_bytes() == before
    assert json.loads(files[0].read_text())["command"] == "a test" and files[1].read_text() == "{}\n"
    assert "\nT\n" in files[2].read_text()
    assert Robot.load(model).mj_model.dof_armature[Robot.load(model).theta_dof[0]] == 0.0008
