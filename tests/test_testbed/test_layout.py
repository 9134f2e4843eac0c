"""The package layout follows the data flow, and the CLI documents every option.

The import graph between layers is read from the source (ast), so a module that reaches
back up the flow (a model module importing a controller, a controller importing a study)
fails here.
"""

from __future__ import annotations

import argparse
import ast
import re
from pathlib import Path

import pytest

from conftest import ROOT
from testbed.cli import build_parser

# layer of each package, in data-flow order: a module may import its own layer's and lower layers' modules
LAYERS = {"testbed.model": 1, "testbed.path": 2, "testbed.reference": 3, "planners": 4, "controllers": 5,
          "testbed.sim": 6, "testbed.metrics": 7, "testbed.defaults": 8, "testbed.experiment": 9,
          "testbed.campaign": 10, "testbed.identify": 11, "testbed.studies": 12, "scenarios": 12, "testbed.cli": 13,
          "testbed.docs": 14}
# modules every layer may use (they import no layer module, test below)
SHARED = {"testbed", "testbed.errors", "testbed.util", "testbed.artifacts", "testbed.config", "testbed.plugins",
          "testbed.progress", "testbed.procs", "testbed.cache", "testbed.time_budget", "testbed.study_defaults",
          "testbed.aot_kernels"}


def layer_of(module: str) -> int | None:
    for name in sorted(LAYERS, key=len, reverse=True):
        if module == name or module.startswith(name + "."):
            return LAYERS[name]
    return None


def imports(path: Path) -> set[str]:
    """Every module a file imports (at module level or inside functions), as dotted names."""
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


def graph(files: list[tuple[str, Path]]) -> dict[str, set[str]]:
    """Import edges between the project's own modules: ``from a import b`` is an edge to ``a.b`` when that
    is a module (then not to the package ``a``), else to ``a``."""
    mods = {m for m, _ in files}
    g: dict[str, set[str]] = {}
    for mod, path in files:
        out = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                subs = {f"{node.module}.{a.name}" for a in node.names} & mods
                out |= subs if len(subs) == len(node.names) else subs | ({node.module} & mods)
            elif isinstance(node, ast.Import):
                out |= {a.name for a in node.names} & mods
        g[mod] = out - {mod}
    return g


def find_cycle(g: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``g`` (a list of modules), or None (depth-first search)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(g.get(u, ())):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if state.get(v) is None:
                c = visit(v)
                if c:
                    return c
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(g):
        if state.get(u) is None:
            c = visit(u)
            if c:
                return c
    return None


def back_edges(files: list[tuple[str, Path]]) -> list[str]:
    bad = []
    for mod, path in files:
        src = layer_of(mod)
        names = imports(path)
        for name in sorted(n for n in names if not any(n.startswith(m + ".") for m in names)):
            dst = layer_of(name)
            if mod in SHARED and dst is not None:
                bad.append(f"shared module {mod} imports {name} (layer {dst})")
            elif src is not None and dst is not None and dst > src:
                bad.append(f"{mod} (layer {src}) imports {name} (layer {dst})")
    return bad


def test_every_module_sits_in_a_layer_or_is_shared():
    loose = [m for m, _ in sources() if layer_of(m) is None and m not in SHARED]
    assert not loose, f"modules outside the layer packages: {loose}"
    for name in LAYERS:  # the layer packages exist as folders
        assert (ROOT / name.replace(".", "/") / "__init__.py").is_file(), name


def test_imports_follow_the_data_flow():
    bad = back_edges(sources())
    assert not bad, "\n".join(bad)


def test_there_is_no_import_cycle():
    cycle = find_cycle(graph(sources()))
    assert cycle is None, " -> ".join(cycle)


def test_the_checkers_see_a_back_edge_and_a_cycle(tmp_path):
    # the graph tests must be able to fail: a model module importing a controller, two modules importing each other
    (tmp_path / "testbed" / "model").mkdir(parents=True)
    a = tmp_path / "testbed" / "model" / "a.py"
    a.write_text("from controllers.pid import PID\nimport testbed.model.b\n")
    b = tmp_path / "testbed" / "model" / "b.py"
    b.write_text("def f():\n    from testbed.model import a\n")
    files = [("testbed.model.a", a), ("testbed.model.b", b)]
    assert back_edges(files) == ["testbed.model.a (layer 1) imports controllers.pid (layer 5)"]
    assert find_cycle(graph(files)) in (["testbed.model.a", "testbed.model.b", "testbed.model.a"],
                                        ["testbed.model.b", "testbed.model.a", "testbed.model.b"])
    assert find_cycle(graph(files[:1])) is None


# the big files of issue 23 were split by responsibility; a module past this size mixes them again
MAX_MODULE_LINES = 650


def test_no_module_grows_past_the_split():
    sizes = {m: len(p.read_text().splitlines()) for m, p in sources()}
    big = {m: n for m, n in sizes.items() if n > MAX_MODULE_LINES}
    assert not big, big
    for gone in ("testbed/studies/identify.py", "testbed/studies/campaign.py", "testbed/cli.py"):
        assert not (ROOT / gone).exists()
    assert sizes["planners.convex"] < 500  # the driver only: constraints, grid, servo and configs live beside it


def test_help_defaults_are_the_study_defaults():
    # one definition (testbed.study_defaults) that the CLI, the set-up and the planners read
    import controllers
    from testbed import defaults
    from testbed.cli import common

    assert (common.DEFAULT_VARIANT, common.DEFAULT_LAM, common.DEFAULT_N, common.DEFAULT_SEED) == (
        defaults.DEFAULT_VARIANT, defaults.DEFAULT_LAM, defaults.DEFAULT_N, defaults.DEFAULT_SEED)
    from planners.convex import TimeOptimalConfig

    assert defaults.DEFAULT_N == TimeOptimalConfig.N
    assert set(common.DEFAULT_CONTROLLERS) <= set(controllers.BUILTIN)
    from testbed.campaign import RUNS_FILE

    assert common.RUNS_FILE == RUNS_FILE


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
        if isinstance(a, argparse._HelpAction) or a.help == argparse.SUPPRESS:  # help's own; a hidden alias
            continue
        h = (a.help or "") % {"default": a.default} if a.help else ""
        # an option without a default says when it is required
        assert "default" in h or "required" in h, f"testbed {name} {a.option_strings}: help gives no default: {h!r}"


def test_every_name_the_readme_api_section_shows_exists():
    """The README's Python API block: its imports run, and every dotted name it calls on an imported
    name (``planners.make``, ``controllers.pwa.certify``, ``Robot.load``, ...) resolves."""
    import importlib
    import re

    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Python API\s+```python\n(.*?)```", text, re.S).group(1)
    ns: dict = {}
    imports = [ln for ln in block.splitlines() if ln.startswith(("import ", "from "))]
    exec("\n".join(imports), ns)  # noqa: S102 - the README's own import lines
    imported = {k for k in ns if not k.startswith("__")}
    assert {"planners", "controllers", "Robot", "sim", "default_path"} <= imported
    used = set(re.findall(r"\b([A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+)\(", block))
    checked = 0
    for dotted in used:
        head, *rest = dotted.split(".")
        if head not in imported:
            continue  # an attribute of a value the block made (plan.sample): checked by the runs' tests
        obj = ns[head]
        for part in rest:
            if not hasattr(obj, part):
                obj = importlib.import_module(f"{obj.__name__}.{part}")  # a submodule (controllers.pwa)
            else:
                obj = getattr(obj, part)
        assert callable(obj), dotted
        checked += 1
    assert checked >= 5, used


PLAIN_BASES = {"ABC", "Protocol", "Generic", "object", "Exception", "RuntimeError", "ValueError", "Warning",
               "UserWarning", "NamedTuple", "TypedDict", "Enum"}


def _documented_bases(cls: ast.ClassDef, classes: dict[str, ast.ClassDef]) -> set[str]:
    """Methods with a docstring in the (same-module) bases of ``cls``, or every name for an outside base."""
    out: set[str] = set()
    for b in cls.bases:
        name = b.id if isinstance(b, ast.Name) else b.attr if isinstance(b, ast.Attribute) else ""
        if name in classes:
            out |= {m.name for m in classes[name].body if isinstance(m, ast.FunctionDef) and ast.get_docstring(m)}
            out |= _documented_bases(classes[name], classes)
        elif name and name not in PLAIN_BASES:
            out.add("*")  # a base from another module (an ABC of the package): its methods say what they do
    return out


def test_every_public_function_class_and_method_has_a_docstring():
    """The Python API (every package but the CLI's argparse builders) documents each public name; a method
    may rely on the docstring of the base method it overrides."""
    missing = []
    for mod, path in sources():
        if mod.startswith(("testbed.cli", "scenarios")):
            continue
        tree = ast.parse(path.read_text())
        if not ast.get_docstring(tree):
            missing.append(mod)
        classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
                if not ast.get_docstring(node):
                    missing.append(f"{mod}.{node.name}")
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                inherited = _documented_bases(node, classes)
                for m in node.body:
                    if (isinstance(m, ast.FunctionDef) and not m.name.startswith("_") and not ast.get_docstring(m)
                            and m.name not in inherited and "*" not in inherited):
                        missing.append(f"{mod}.{node.name}.{m.name}")
    assert not missing, missing


TEST_FILE = re.compile(r"tests/[\w/]+\.py")


def test_every_test_file_the_docs_and_docstrings_name_exists():
    """The tests are grouped by package (tests/test_<package>/); a README or a docstring that cites a test
    file by its path names one that is there (a moved or deleted file leaves no stale reference)."""
    texts = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "models").rglob("README.md"))]
    for pkg in ("testbed", "planners", "controllers", "scenarios", "benchmarks", "tests"):
        texts += sorted((ROOT / pkg).rglob("*.py"))
    cited = {(m.group(0), f.relative_to(ROOT)) for f in texts for m in TEST_FILE.finditer(f.read_text())}
    assert len(cited) >= 10  # the search finds the citations it is for
    missing = sorted(f"{name} (cited in {where})" for name, where in cited if not (ROOT / name).is_file())
    assert not missing, missing
    flat = sorted(p.name for p in (ROOT / "tests").glob("test_*.py"))
    assert not flat, f"test files outside a package folder: {flat}"


ROLE = re.compile(r":(func|class|data|mod|meth|attr|exc|obj):`~?([\w.]+)`")
FILE_REF = re.compile(r"\b((?:testbed|planners|controllers|scenarios|benchmarks|models|docs|tests)/[\w/.-]*\w"
                      r"\.(?:py|md|json|xml|csv))\b")


def _resolves(name: str, module: str, text: str) -> bool:
    """Whether docstring reference ``name`` in ``module`` (whose source is ``text``) names something: a name
    defined in the same file (a bare method, attribute or constant), a builtin, or an importable dotted path,
    absolute or relative to the module's packages."""
    import builtins
    import importlib

    if "." not in name and (hasattr(builtins, name) or re.search(
            rf"(?:def |class |^\s*|self\.){re.escape(name)}\b\s*[(:=]", text, re.M)):
        return True
    parts = module.split(".")
    for cand in [name] + [".".join(parts[:i] + [name]) for i in range(len(parts), 0, -1)]:
        bits = cand.split(".")
        for k in range(len(bits), 0, -1):
            try:
                obj = importlib.import_module(".".join(bits[:k]))
            except ImportError:
                continue
            for b in bits[k:]:
                fields = getattr(obj, "__dataclass_fields__", {})
                obj = getattr(obj, b, None) if b not in fields else fields[b]
                if obj is None:
                    break
            if obj is not None:
                return True
    return False


def unresolved_references(files: list[Path], root: Path = ROOT) -> list[str]:
    """The ``:role:`name``` references of ``files``' docstrings (modules named from their path under ``root``)
    that name nothing, and the repository paths they cite (``testbed/model/robot_defaults.py``) that do not exist."""
    bad = []
    for p in files:
        text = p.read_text()
        rel = p.relative_to(root)
        module = ".".join(rel.with_suffix("").parts).removesuffix(".__init__")
        for m in ROLE.finditer(text):
            if p.suffix == ".py" and not _resolves(m.group(2), module, text):
                bad.append(f"{rel}:{text[:m.start()].count(chr(10)) + 1}: {m.group(0)}")
        for m in FILE_REF.finditer(text):
            if "*" not in m.group(1) and not (ROOT / m.group(1)).exists() and "<" not in m.group(1):
                bad.append(f"{rel}:{text[:m.start()].count(chr(10)) + 1}: {m.group(1)} (no such file)")
    return bad


def _documented_files() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "models").rglob("*.md"))]
    for pkg in ("testbed", "planners", "controllers", "scenarios", "benchmarks"):
        files += sorted((ROOT / pkg).rglob("*.py"))
    return files


def test_every_docstring_reference_resolves():
    """Every ``:func:``/``:class:``/``:data:``/``:meth:``/``:mod:`` reference of the source resolves, and every
    repository path that a docstring or a doc cites exists (a moved module or a renamed constant leaves none
    dangling)."""
    bad = unresolved_references(_documented_files())
    assert not bad, "\n".join(bad)


def test_a_dangling_reference_is_caught(tmp_path):
    f = ROOT / "testbed" / "errors.py"
    text = f.read_text()
    assert not unresolved_references([f])
    planted = tmp_path / "testbed" / "errors.py"
    planted.parent.mkdir()
    planted.write_text(text + '\n"""See :func:`testbed.model.robot_defaults.no_such_rule` and testbed/nowhere.py."""\n')
    found = unresolved_references([planted], root=tmp_path)
    assert len(found) == 2 and "no_such_rule" in found[0] and "testbed/nowhere.py" in found[1], found


def test_no_module_name_is_used_twice():
    """Issue 40: one name per module across the packages (a package counts by its folder's name)."""
    names: dict[str, list[str]] = {}
    for pkg in ("testbed", "controllers", "planners", "scenarios", "benchmarks"):
        for p in sorted((ROOT / pkg).rglob("*.py")):
            if p.name == "__main__.py":
                continue
            name = p.parent.name if p.name == "__init__.py" else p.stem
            names.setdefault(name, []).append(str(p.relative_to(ROOT)))
    assert {k: v for k, v in names.items() if len(v) > 1} == {}


RUNNER = "testbed/experiment/runner.py"  # the one place a controller is synthesized and a closed loop run


def _calls(path: Path, module: str, attr: str) -> list[int]:
    """Lines of ``path`` that call ``module.attr(...)`` (an attribute call on the imported module's name)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == attr
                and isinstance(node.func.value, ast.Name) and node.func.value.id == module):
            out.append(node.lineno)
    return out


def test_only_the_runner_synthesizes_and_runs():
    """Issue 53: in the product code, ``sim.run`` and ``controllers.make`` are called only by the experiment's
    runner (testbed.experiment.runner.simulate_on / synthesize_on); every study, the campaign's workers and the
    scenarios go through it. A planted call elsewhere is found."""
    found = {f"{p.relative_to(ROOT)}:{ln}" for _, p in sources() for m, a in (("sim", "run"), ("controllers", "make"))
             for ln in _calls(p, m, a)}
    assert {f.rsplit(":", 1)[0] for f in found} == {RUNNER}, sorted(found)
    planted = ROOT / "scenarios" / "toys.py"
    tree = planted.read_text() + "\n\ndef _planted(p, c, r):\n    return sim.run(p, c, r)\n"
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "toys.py"
        f.write_text(tree)
        assert _calls(f, "sim", "run")
