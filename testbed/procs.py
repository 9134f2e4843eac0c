"""Worker processes that never outlive their parent.

Every process pool of the testbed (campaigns, the comparison's controllers, identification's stage 2, the
step rule) starts its workers with :func:`die_with_parent`: on Linux the kernel sends the worker SIGKILL
when the process that started it dies (``prctl(PR_SET_PDEATHSIG)``), so a ``kill -9`` of ``testbed
campaign``, ``compare`` or ``identify`` leaves no worker behind; elsewhere a watchdog thread polls the
parent and exits the worker when it is gone.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

PR_SET_PDEATHSIG = 1
POLL_S = 1.0  # the watchdog's period where prctl is not available


def die_with_parent(parent: int | None = None) -> None:
    """Make this (worker) process die when its parent does (see the module doc), and leave Ctrl-C to the parent:
    the terminal sends SIGINT to the whole process group, and a worker that took it would print its own
    KeyboardInterrupt traceback before the parent's one line ("testbed: interrupted"); the parent ends the pool."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid() if parent is None else parent
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died before the call
                    os._exit(1)
                return
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog below
            pass

    def watch() -> None:  # pragma: no cover - non-Linux
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(POLL_S)

    threading.Thread(target=watch, daemon=True).start()


def pool(max_workers: int, **kwargs: Any) -> ProcessPoolExecutor:
    """A process pool whose workers die with this process (:func:`die_with_parent`)."""
    return ProcessPoolExecutor(max_workers=max_workers, initializer=die_with_parent, initargs=(os.getpid(),),
                               **kwargs)


def _import(name: str) -> None:
    importlib.import_module(name)


def warm(workers: ProcessPoolExecutor, n: int, module: str) -> None:
    """Start ``n`` workers of ``workers`` now, each importing ``module`` (so that their first task does not
    pay the import, and they exist, dying with this process, from the command's start)."""
    for _ in range(n):
        workers.submit(_import, module)
