"""Figure output shared by the CLI and the scenarios: headless backend, atomic PNG writes."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig: Any, path: str | Path, dpi: int = 100) -> Path:
    """Save ``fig`` to ``path`` atomically (:mod:`testbed.artifacts`): no partial PNG is left behind."""
    from testbed.artifacts import atomic_path, resolve_target

    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
    finally:
        pyplot().close(fig)
    return resolve_target(path)
