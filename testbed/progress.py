"""Progress on stderr: one-line progress indicators and messages that never share a line.

A progress indicator redraws its line with ``\\r``; a message (a log line, a warning, an error) first ends an
open progress line, so that the two never run together (stdout stays machine-readable).
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
from collections.abc import Iterator

_open = False  # a progress line is drawn and not ended


def progress(text: str) -> None:
    """Redraw the progress line with ``text`` (no newline)."""
    global _open
    print(f"\r{text}", end="", file=sys.stderr, flush=True)
    _open = True


def end_line(text: str | None = None) -> None:
    """End an open progress line (with ``text`` drawn last, if given)."""
    global _open
    if text is not None:
        print(f"\r{text}", file=sys.stderr, flush=True)
    elif _open:
        print("", file=sys.stderr, flush=True)
    _open = False


def log(msg: str) -> None:
    """A message on its own line of stderr."""
    end_line()
    print(msg, file=sys.stderr, flush=True)


PHASES_ENV = "TESTBED_PHASES"  # a file: each phase() appends its wall time there (benchmarks.compare_phases)


@contextlib.contextmanager
def phase(name: str) -> Iterator[None]:
    """Time the block as phase ``name`` where ``$TESTBED_PHASES`` names a file: one JSON line appended per phase
    (``phase``, ``s``, ``pid``; workers append their own). Otherwise nothing: a phase costs one lookup."""
    path = os.environ.get(PHASES_ENV)
    if not path:
        yield
        return
    t0 = time.perf_counter()
    try:
        yield
    finally:
        line = json.dumps({"phase": name, "s": time.perf_counter() - t0, "pid": os.getpid()})
        with open(path, "a") as f:  # one short line, appended whole: the processes' lines do not interleave
            f.write(line + "\n")
