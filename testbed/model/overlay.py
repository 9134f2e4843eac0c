"""Identified values as an overlay beside the model file: ``<name>.identified.json`` next to ``<name>.xml``.

The MJCF is the model: geometry, the drive, the prior's values. Identification (``testbed identify --write``)
does not rewrite it; it writes the attributes it estimated, and its ``<custom>`` numbers, into the overlay,
with its provenance (the overlay's version, the date, the command, the SHA-256 of the prior and of the model
file it was computed against). :func:`model_root` applies the overlay when a robot loads; a model file edited
after its identification (its hash no longer the overlay's) is refused in one line.

Elements are named in the overlay by a key: ``tag:name`` for a named element (``joint:theta1``), and for an
unnamed one its parent's key, its tag and its index among its siblings of that tag (``body:link1/inertial[0]``;
``/custom[0]`` at the top).
"""

from __future__ import annotations

import hashlib
import json
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from testbed.errors import ModelError

SUFFIX = ".identified.json"
VERSION = 1  # the overlay's layout; a reader takes every version up to its own
FIELDS = ("version", "written", "command", "prior", "model", "set", "drop", "add")


def overlay_path(model: str | Path) -> Path:
    """The overlay of model file ``model``: ``m16ib.xml`` -> ``m16ib.identified.json``."""
    p = Path(model)
    return p.with_name(p.stem + SUFFIX)


def sha256(path: str | Path) -> str:
    """The SHA-256 of a file, hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _walk(root: ET.Element) -> list[tuple[str, ET.Element, str]]:
    """(key, element, its parent's key) of every element below ``root`` (comments skipped), in document order."""
    out: list[tuple[str, ET.Element, str]] = []

    def walk(el: ET.Element, parent: str) -> None:
        counts: dict[str, int] = {}
        for c in el:
            if not isinstance(c.tag, str):  # a comment
                continue
            name = c.get("name")
            if name:
                key = f"{c.tag}:{name}"
            else:
                i = counts.get(c.tag, 0)
                counts[c.tag] = i + 1
                key = f"{parent}/{c.tag}[{i}]"
            out.append((key, c, parent))
            walk(c, key)

    walk(root, "")
    return out


def model_hash(model: str | Path) -> str:
    """First 12 hex digits of the SHA-256 of a model file and its overlay (where it has one): the model's identity
    in campaign rows."""
    h = hashlib.sha256(Path(model).read_bytes())
    ov = overlay_path(model)
    if ov.is_file():
        h.update(ov.read_bytes())
    return h.hexdigest()[:12]


def element_keys(root: ET.Element) -> dict[str, ET.Element]:
    """Every element of ``root`` by its key (module doc)."""
    return {k: el for k, el, _ in _walk(root)}


def difference(base: ET.Element, new: ET.Element) -> dict[str, Any]:
    """What turns model ``base`` into ``new``: ``set`` (key -> attributes), ``drop`` (key -> attribute names)
    and ``add`` (elements ``new`` has and ``base`` lacks: parent key, the sibling it goes before, tag,
    attributes; the order of ``new`` kept, so the compiled models agree to the bit). An element of ``base``
    missing from ``new`` is refused (an overlay adds and changes; it removes nothing)."""
    kb, kn = element_keys(base), element_keys(new)
    gone = sorted(set(kb) - set(kn))
    if gone:
        raise ModelError(f"an overlay cannot remove elements; the new model lacks {', '.join(gone[:5])}")
    walk = _walk(new)
    parents = {k: parent for k, _, parent in walk}
    key_of = {id(el): k for k, el, _ in walk}
    out: dict[str, Any] = {"set": {}, "drop": {}, "add": []}
    for key, el in kn.items():
        if key not in kb:
            if parents[key] in kn and parents[key] not in kb:
                continue  # inside an added element: added with it
            holder = kn[parents[key]] if parents[key] else new
            siblings = [c for c in holder if isinstance(c.tag, str)]
            later = siblings[siblings.index(el) + 1:]
            # the next sibling the base has: the element goes before it, so the order of the new model is kept
            before = next((key_of[id(c)] for c in later if key_of[id(c)] in kb), None)
            out["add"].append({"parent": parents[key], "before": before, "tag": el.tag, "attrib": dict(el.attrib),
                               "children": [{"tag": c.tag, "attrib": dict(c.attrib)} for c in el
                                            if isinstance(c.tag, str)]})
            continue
        old = kb[key].attrib
        changed = {a: v for a, v in el.attrib.items() if old.get(a) != v}
        if changed:
            out["set"][key] = changed
        dropped = sorted(a for a in old if a not in el.attrib)
        if dropped:
            out["drop"][key] = dropped
    return out


def apply(root: ET.Element, overlay: dict[str, Any], where: str) -> None:
    """Apply ``overlay`` (:func:`difference`'s form) to ``root`` in place; one line naming ``where`` and the
    element for a key the model lacks."""
    keys = element_keys(root)

    def find(key: str) -> ET.Element:
        if key == "":
            return root
        if key not in keys:
            raise ModelError(f"{where}: the model has no element {key!r} to take the identified values")
        return keys[key]

    for key, attrib in overlay["set"].items():
        find(key).attrib.update(attrib)
    for key, names in overlay["drop"].items():
        for a in names:
            find(key).attrib.pop(a, None)
    for e in overlay["add"]:
        key = f"{e['tag']}:{e['attrib']['name']}" if e["attrib"].get("name") else None
        if key is not None and key in keys:  # already in the model (added to it by hand): take the values
            keys[key].attrib.update(e["attrib"])
            continue
        holder = find(e["parent"])
        el = ET.Element(e["tag"], e["attrib"])
        anchor = keys.get(e.get("before") or "")
        if anchor is not None and anchor in list(holder):
            holder.insert(list(holder).index(anchor), el)
        else:
            holder.append(el)
        for c in e.get("children", []):
            ET.SubElement(el, c["tag"], c["attrib"])


def write(model: str | Path, new_text: str, prior: str | Path, command: str, written: str) -> str:
    """The overlay's JSON text for model file ``model`` becoming ``new_text`` (an MJCF), with its provenance:
    ``prior`` (the prior file), ``command`` (how it was made) and ``written`` (a UTC date)."""
    p = Path(model)
    base = ET.parse(p).getroot()
    diff = difference(base, ET.fromstring(new_text))
    data = {"version": VERSION, "written": written, "command": command,
            "prior": {"file": Path(prior).name, "sha256": sha256(prior)},
            "model": {"file": p.name, "sha256": sha256(p)}, **diff}
    return json.dumps(data, indent=1) + "\n"


def read(model: str | Path) -> dict[str, Any] | None:
    """The overlay of model file ``model``, checked (version, fields, the model's hash), or None without one."""
    p = Path(model)
    ov = overlay_path(p)
    if not ov.is_file():
        return None
    try:
        data = json.loads(ov.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ModelError(f"cannot read the identified values {ov}: {exc}") from None
    if not isinstance(data, dict):
        raise ModelError(f"{ov} must hold an object with the fields {', '.join(FIELDS)}")
    missing = [f for f in FIELDS if f not in data]
    if missing:
        raise ModelError(f"{ov} lacks the field(s) {', '.join(missing)}")
    v = data["version"]
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= VERSION:
        raise ModelError(f"{ov} has version {v!r}; this testbed reads identified values of versions 1 to {VERSION}")
    want, have = str(data["model"].get("sha256", "")), sha256(p)
    if want != have:
        raise ModelError(f"{ov} was computed for a model file with SHA-256 {want[:12]}, but {p.name} now has "
                         f"{have[:12]}: the model was edited after its identification; identify it again "
                         f"(testbed identify --write rewrites {ov.name})")
    return data


def model_root(model: str | Path, parse: Any, for_text: bool = True) -> tuple[ET.Element, bool]:
    """The model's element tree with its overlay applied (``parse(path)`` reads the file), and whether it had one.

    ``for_text``: the tree is compiled from text, away from its folder, so its relative asset paths are made
    absolute; off, they stay as the file has them (a tree written back beside it).
    """
    root = parse(Path(model))
    data = read(model)
    if data is None:
        return root, False
    apply(root, data, str(overlay_path(model)))
    if not for_text:
        return root, True
    folder = Path(model).resolve().parent
    compiler = root.find("compiler")
    dirs = ("meshdir", "texturedir", "assetdir")
    if compiler is not None and any(compiler.get(d) for d in dirs):
        for d in dirs:  # compiled from text: the model's relative asset folders made absolute
            if compiler.get(d) and not Path(compiler.get(d)).is_absolute():
                compiler.set(d, str(folder / compiler.get(d)))
    else:
        for el in root.iter():
            f = el.get("file")
            if f and not Path(f).is_absolute():
                el.set("file", str(folder / f))
    return root, True


def model_text(model: str | Path) -> str:
    """The MJCF text of model file ``model`` with its identified values applied (the file's own text without an
    overlay): the model a robot loads, as one file."""
    from testbed.model.checks import parse

    root, _ = model_root(model, parse)
    return ET.tostring(root, encoding="unicode") + "\n"
