"""The committed results the docs render: ``docs/results/<name>.json``, one per study block.

Each file is an envelope: the command that made it (``command``, as a list of arguments), the study's own JSON
(``data``: what the command printed with ``--json``), its wall time and the machine. Paths in ``data`` are
written as the docs show them on any machine: the repository's as relative paths, the home folder as ``~`` and a
study's temporary output folder as ``<out>``.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
FOLDER = ROOT / "docs" / "results"
OUT = "<out>"  # a study's temporary output folder, as a result file and its block write it


def machine() -> dict[str, Any]:
    """What made a result: CPU count and model, OS, Python, the BLAS thread setting, and the date."""
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                   if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu_count": os.cpu_count(), "cpu": cpu, "system": f"{platform.system()} {platform.release()}",
            "python": platform.python_version(), "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS", "unset"),
            "date": time.strftime("%Y-%m-%d", time.gmtime())}


def machine_line(m: dict[str, Any]) -> str:
    """The machine a result came from, in words (older results name fewer facts)."""
    what = m.get("cpu") or m.get("processor", "unknown CPU")
    parts = [f"{what}, {m.get('cpu_count', '?')} cores"]
    if "system" in m:
        parts.append(m["system"])
    parts.append(f"Python {m.get('python', '?')}")
    if "date" in m:
        parts.append(m["date"])
    return "Measured on " + "; ".join(parts) + " (shared and noisy: compare ratios within one table)."


def portable(text: str, out: str | None = None) -> str:
    """``text`` (a study's JSON) with its machine's paths as the docs show them on any machine: the
    repository's relative, the home folder ``~``, the temporary folder ``out`` as :data:`OUT`."""
    if out:
        text = text.replace(str(Path(out).resolve()), OUT).replace(out, OUT)
    text = text.replace(str(ROOT) + "/", "").replace(str(ROOT), ".")
    return text.replace(str(Path.home()) + "/", "~/")


def path_of(name: str) -> Path:
    """The result file of block ``name``."""
    return FOLDER / f"{name}.json"


def save(name: str, command: list[str], stdout: str, wall_s: float, out: str | None = None) -> Path:
    """Write block ``name``'s result: the study's JSON ``stdout`` (made portable) in its envelope, whole (a
    temporary file renamed over the old one: a failed study leaves the committed result as it was)."""
    data = json.loads(portable(stdout, out))
    FOLDER.mkdir(parents=True, exist_ok=True)
    p = path_of(name)
    tmp = p.with_name(p.name + ".part")
    tmp.write_text(json.dumps({"command": command, "wall_s": wall_s, "machine": machine(), "data": data},
                              indent=1) + "\n")
    tmp.replace(p)
    return p


def load(path: Path) -> dict[str, Any]:
    """A committed result file, read; a missing one is named."""
    if not path.exists():
        raise FileNotFoundError(f"{path}: no committed result (python -m testbed.docs --results "
                                f"{path.stem} makes it)")
    return json.loads(path.read_text())
