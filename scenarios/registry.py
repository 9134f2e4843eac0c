"""The registered experiments: every runnable scenario script of this package (a module with a ``__main__``
block), with its name and the first sentence of its docstring, read from the sources (nothing is imported, so
``testbed run --list`` stays light). ``testbed run NAME`` runs one as ``python -m scenarios.NAME`` would;
docs/scenarios.md's list is generated from here."""

from __future__ import annotations

import ast
import re
from pathlib import Path

FOLDER = Path(__file__).resolve().parent


def _first_sentence(doc: str) -> str:
    """The first sentence of a docstring's first paragraph, on one line."""
    para = " ".join(doc.strip().split("\n\n", 1)[0].split())
    m = re.search(r"(?<=[a-z0-9)\]`'])\. (?=[A-Z])", para)  # not after Sec. 2.5 or Fig. 3.5
    return para[: m.start() + 1] if m else para


def registry() -> dict[str, str]:
    """Name -> one-line description of every runnable scenario, in name order."""
    out = {}
    for f in sorted(FOLDER.glob("*.py")):
        if f.name.startswith("_") or f.stem == "registry":
            continue
        text = f.read_text()
        if "if __name__ == \"__main__\":" not in text:
            continue  # a library of the scripts (toys, pid_study), not one to run
        out[f.stem] = _first_sentence(ast.get_docstring(ast.parse(text)) or "")
    return out


def listing() -> str:
    """``testbed run --list``: one line per registered experiment."""
    reg = registry()
    width = max(map(len, reg)) if reg else 0
    return "\n".join(f"{name:{width}s}  {doc}" for name, doc in reg.items())
