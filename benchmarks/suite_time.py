"""The README's test command, timed as a user runs it: in a fresh process, from the checkout, with a TMPDIR of
:data:`TMPDIR_CHARS` characters (issue 55: Ray's Unix sockets failed under a long one). One run: the suite is
minutes long, and its time is a claim about a machine, not a ratio.

Run: python -m benchmarks.suite_time
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._util import save

ROOT = Path(__file__).resolve().parent.parent
TMPDIR_CHARS = 60  # the temp folder's path length the suite runs under


def readme_test_command() -> str:
    """The README's second quickstart command (the one .ci/run runs)."""
    block = re.search(r"## Install and quickstart\s+```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    return block.group(1).strip().splitlines()[1]


def long_tmpdir() -> Path:
    """A fresh folder whose path is TMPDIR_CHARS characters long (under /tmp)."""
    base = Path(tempfile.mkdtemp(prefix="suite-", dir="/tmp"))
    d = base / ("t" * (TMPDIR_CHARS - len(str(base)) - 1))
    d.mkdir()
    assert len(str(d)) == TMPDIR_CHARS, d
    return d


def main() -> None:
    import os
    import shutil

    command = readme_test_command()
    argv = shlex.split(command)
    argv[0] = sys.executable if argv[0] == "python" else argv[0]
    tmp = long_tmpdir()
    try:
        t0 = time.perf_counter()
        r = subprocess.run(argv, cwd=ROOT, env={**os.environ, "TMPDIR": str(tmp)}, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(tmp.parent, ignore_errors=True)
    last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
    counts = {k: int(v) for v, k in re.findall(r"(\d+) (passed|failed|xfailed|skipped|errors?)", last)}
    print(last, f"({wall:.0f} s)", flush=True)
    if not counts.get("passed"):  # the suite did not run (no environment, a collection error): nothing measured
        print(f"the suite did not run (exit {r.returncode}): {r.stderr.strip()[-300:] or last}", file=sys.stderr)
        raise SystemExit(1)
    print("wrote", save("suite", {"command": command, "wall_s": wall, "returncode": r.returncode, "counts": counts,
                                  "tmpdir_chars": TMPDIR_CHARS}))


if __name__ == "__main__":
    main()
