"""``python -m testbed.docs``: render every generated block from its committed result, or check them.

    python -m testbed.docs                     render every block into its file
    python -m testbed.docs NAME ...            render these blocks
    python -m testbed.docs --check             list the stale blocks (exit 1 where any is): nothing written
    python -m testbed.docs --results NAME ...  rerun these blocks' studies (their commands, in fresh processes),
                                               write their results, then render them
    python -m testbed.docs --list              every block: its file, kind, result and command

``--results`` with no names reruns every ``study`` block (the benchmark and identification results are rewritten
by their own commands, listed by ``--list``).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from testbed.docs.blocks import BLOCKS, BY_NAME, EXAMPLES, Block
from testbed.docs.result_files import ROOT, save


def block(text: str, name: str) -> str | None:
    """The body of block ``name`` of ``text`` (between its BEGIN and END lines), None where it has none."""
    m = re.search(rf"<!-- BEGIN {name} -->\n(.*?)<!-- END {name} -->", text, re.S)
    return None if m is None else m.group(1)


def replace(text: str, name: str, body: str, where: str) -> str:
    """``text`` with block ``name``'s body replaced; a file without the block is named."""
    pat = re.compile(rf"(<!-- BEGIN {name} -->\n).*?(<!-- END {name} -->)", re.S)
    if not pat.search(text):
        raise SystemExit(f"{where} has no block {name}")
    return pat.sub(lambda m: m.group(1) + body.rstrip() + "\n" + m.group(2), text)


def texts(changed: dict[str, str] | None = None) -> dict[str, str]:
    """The text of every file that holds a block, relative path -> text, ``changed``'s in place of the
    committed ones."""
    out = {f: (ROOT / f).read_text() for f in sorted({b.file for b in BLOCKS} | set(EXAMPLES.values()))}
    return {**out, **(changed or {})}


def committed(name: str) -> str:
    """The committed body of block ``name`` (generated or example), from the file that holds it."""
    path = BY_NAME[name].file if name in BY_NAME else EXAMPLES[name]
    body = block((ROOT / path).read_text(), name)
    if body is None:
        raise SystemExit(f"{path} has no block {name}")
    return body


def stale(changed: dict[str, str] | None = None, bodies: dict[str, str] | None = None) -> list[str]:
    """The blocks whose committed text differs from their rendered results (``changed``: file texts in place of
    the committed files; ``bodies``: rendered bodies in place of the rendering, for a test's planted result)."""
    docs = texts(changed)
    out = []
    for b in BLOCKS:
        now = (bodies or {}).get(b.name)
        now = b.body() if now is None else now
        if (block(docs[b.file], b.name) or "").rstrip() != now.rstrip():
            out.append(b.name)
    return out


def write_text_atomic(path: Path, text: str) -> None:
    """Replace ``path``'s text whole (a temporary file renamed over it)."""
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text)
    tmp.replace(path)


def render(names: list[str]) -> None:
    """Render blocks ``names`` into their files (each file rewritten whole after each block)."""
    for name in names:
        b = BY_NAME[name]
        body = b.body()  # rendered before the file is read: an edit meanwhile is kept
        path = ROOT / b.file
        write_text_atomic(path, replace(path.read_text(), name, body, b.file))
        print(f"rendered {name} ({b.file})", flush=True)


def rerun(b: Block) -> None:
    """Run block ``b``'s command in a fresh process from the repository root and write its result (a ``study``
    block: its JSON, in its envelope; a ``file`` block's command writes its own file, or prints it where the
    command ends in ``--json``)."""
    if not b.command:
        raise SystemExit(f"block {b.name} has no command of its own: it renders {b.result or 'the code'}")
    env = {k: v for k, v in os.environ.items() if k not in b.env_drop}
    with tempfile.TemporaryDirectory(prefix="testbed-docs-") as out:
        argv = [a.replace("{out}", out) for a in b.command]
        print(f"running {b.name}: python {' '.join(b.command)} ...", flush=True)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, *argv], cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"{b.name}: python {' '.join(argv)} failed (exit {r.returncode}):\n{r.stderr[-2000:]}")
        if b.kind == "study":
            print(f"  {shown(save(b.name, list(b.command), r.stdout, wall, out))} ({wall:.0f} s)")
        elif b.command[-1] == "--json":
            write_text_atomic(ROOT / str(b.result), r.stdout)


def shown(p: Path) -> str:
    """A file as the build's lines name it: relative to the repository where it lies in it."""
    return str(p.relative_to(ROOT)) if p.is_relative_to(ROOT) else str(p)


def listing() -> str:
    """``--list``: one line per block."""
    lines = []
    for b in BLOCKS:
        src = {"code": "the code", "study": f"docs/results/{b.result or b.name}.json"}.get(b.kind, str(b.result))
        cmd = f"python {' '.join(b.command)}" if b.command else "-"
        lines.append(f"{b.name:20s} {b.file:24s} {b.kind:6s} {src:40s} {cmd}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """The command (module doc)."""
    ap = argparse.ArgumentParser(prog="python -m testbed.docs", description="Render every generated block of "
                                 "README.md and docs/*.md from its committed result file, or check them.")
    ap.add_argument("names", nargs="*", help="blocks to render (default: every block)")
    ap.add_argument("--check", action="store_true", help="list the stale blocks, write nothing")
    ap.add_argument("--results", action="store_true", help="rerun the named blocks' studies first")
    ap.add_argument("--list", action="store_true", help="every block, its result and its command")
    args = ap.parse_args(argv)
    unknown = [n for n in args.names if n not in BY_NAME]
    if unknown:
        ap.error(f"unknown block(s) {', '.join(unknown)}; the blocks: {', '.join(BY_NAME)}")
    if args.list:
        print(listing())
        return 0
    if args.check:
        bad = stale()
        print("stale: " + ", ".join(bad) if bad else "every block equals its rendered result")
        return 1 if bad else 0
    names = args.names or ([b.name for b in BLOCKS if b.kind == "study" and b.command] if args.results
                           else list(BY_NAME))
    if args.results:
        for name in names:
            rerun(BY_NAME[name])
        names = names + [b.name for b in BLOCKS if b.result in names and b.name not in names]
    render(names)
    return 0
