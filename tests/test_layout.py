"""The package layout follows the data flow, and the CLI documents every option.

The import graph between layers is read from the source (ast), so a module that reaches
back up the flow (a model module importing a controller, a controller importing a study)
fails here.
"""

from __future__ import annotations

import argparse
import ast
from pathlib import Path

import pytest

from testbed.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
# layer of each package, in data-flow order
LAYERS = {"testbed.model": 1, "testbed.path": 2, "planners": 3, "testbed.reference": 4, "controllers": 5,
          "testbed.sim": 6, "testbed.metrics": 7, "testbed.studies": 8, "scenarios": 8, "testbed.cli": 9}
# what each layer may import besides itself and the shared modules (errors, util, artifacts)
ALLOWED = {1: set(), 2: {1}, 3: {1, 2, 4}, 4: {1, 2}, 5: {1, 4}, 6: {1, 4}, 7: {1, 6},
           8: {1, 2, 3, 4, 5, 6, 7}, 9: {1, 2, 3, 4, 5, 6, 7, 8}}
SHARED = {"testbed", "testbed.errors", "testbed.util", "testbed.artifacts"}


def layer_of(module: str) -> int | None:
    for name in sorted(LAYERS, key=len, reverse=True):
        if module == name or module.startswith(name + "."):
            return LAYERS[name]
    return None


def imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out |= {node.module} | {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return out


def sources() -> list[tuple[str, Path]]:
    out = []
    for pkg in ("testbed", "planners", "controllers", "scenarios"):
        for p in sorted((ROOT / pkg).rglob("*.py")):
            out.append((".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"), p))
    return out


def test_every_module_sits_in_a_layer_or_is_shared():
    loose = [m for m, _ in sources() if layer_of(m) is None and m not in SHARED]
    assert not loose, f"modules outside the layer packages: {loose}"
    # the layer packages exist as folders
    for name in LAYERS:
        if name != "testbed.cli":
            assert (ROOT / name.replace(".", "/") / "__init__.py").is_file(), name


def test_imports_follow_the_data_flow():
    bad = []
    for mod, path in sources():
        src = layer_of(mod)
        if src is None:
            continue
        for name in imports(path):
            dst = layer_of(name)
            if dst is not None and dst != src and dst not in ALLOWED[src]:
                bad.append(f"{mod} (layer {src}) imports {name} (layer {dst})")
    assert not bad, "\n".join(bad)


def test_the_checker_sees_a_violation(tmp_path):
    # the graph test must be able to fail: a model module importing a controller is caught
    f = tmp_path / "m.py"
    f.write_text("from controllers.pid import PID\nimport testbed.studies.compare\n")
    found = {layer_of(n) for n in imports(f)} - {None}
    assert found == {5, 8} and not found <= ALLOWED[1]


def test_public_api_of_the_design_still_holds():
    import controllers
    import planners
    import testbed
    from testbed import JointPath, Plant, Robot, metrics, record, sim
    from testbed.path import thesis_path

    assert callable(sim.run) and callable(metrics.rms) and callable(record.record) and callable(thesis_path)
    assert testbed.path.JointPath is JointPath and callable(planners.make) and callable(controllers.make)
    assert Robot.load().n == 6 and Plant is testbed.Plant


def _leaf_parsers() -> list[tuple[str, argparse.ArgumentParser]]:
    out = []

    def walk(name: str, p: argparse.ArgumentParser) -> None:
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out.append((name, p))
        for a in subs:
            for child, cp in a.choices.items():
                walk(f"{name} {child}".strip(), cp)

    walk("", build_parser())
    return out


@pytest.mark.parametrize("name,parser", _leaf_parsers(), ids=lambda v: v if isinstance(v, str) else "")
def test_help_gives_every_default_and_what_is_printed_and_written(name, parser):
    desc = (parser.description or "").lower()
    assert "print" in desc and "write" in desc, f"testbed {name}: the description must say what it prints and writes"
    for a in parser._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        h = (a.help or "") % {"default": a.default} if a.help else ""
        # an option without a default says when it is required
        assert "default" in h or "required" in h, f"testbed {name} {a.option_strings}: help gives no default: {h!r}"
