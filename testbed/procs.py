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


def _start(parent: int, initializer: Any, initargs: tuple) -> None:
    """A pool worker's start: bound to ``parent``'s life, then the pool's own ``initializer(*initargs)``."""
    die_with_parent(parent)
    if initializer is not None:
        initializer(*initargs)


def pool(max_workers: int, initializer: Any = None, initargs: tuple = (), **kwargs: Any) -> ProcessPoolExecutor:
    """A process pool whose workers die with this process (:func:`die_with_parent`), each started by
    ``initializer(*initargs)`` where one is given."""
    return ProcessPoolExecutor(max_workers=max_workers, initializer=_start,
                               initargs=(os.getpid(), initializer, initargs), **kwargs)


def _import(name: str) -> None:
    importlib.import_module(name)


def warm(workers: ProcessPoolExecutor, n: int, module: str) -> None:
    """Start ``n`` workers of ``workers`` now, each importing ``module`` (so that their first task does not
    pay the import, and they exist, dying with this process, from the command's start)."""
    for _ in range(n):
        workers.submit(_import, module)


# The reaper: a separate process that outlives this one just long enough to kill what this one started and did
# not start itself (a local Ray cluster's raylet, GCS and agents are their own process trees, which no prctl of
# ours reaches). It snapshots this process's descendants every REAP_POLL_S and, once this process is gone,
# SIGKILLs every one of them still alive (matched by start time, so a reused pid is left alone).
REAP_POLL_S = 0.25
_REAPER = r"""
import os, signal, sys, time
parent, poll = int(sys.argv[1]), float(sys.argv[2])
def stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            s = f.read()
    except OSError:
        return None
    rest = s[s.rindex(")") + 2:].split()
    return int(rest[1]), int(rest[19]), rest[0], int(rest[2])  # ppid, start time, state (Z: dead), pgid
def table():
    out = {}
    for d in os.listdir("/proc"):
        if d.isdigit() and int(d) != os.getpid():
            st = stat(int(d))
            if st is not None and st[2] not in "ZX":
                out[int(d)] = st
    return out
def descendants(procs):
    kids = {}
    for pid, st in procs.items():
        kids.setdefault(st[0], []).append(pid)
    out, todo = set(), [parent]
    while todo:
        for pid in kids.get(todo.pop(), []):
            out.add(pid)
            todo.append(pid)
    return out
signal.signal(signal.SIGINT, signal.SIG_IGN)
me = stat(parent)
if me is None:
    sys.exit(0)
_, p_start, _, p_group = me
seen = {}
while True:
    st = stat(parent)
    if st is None or st[2] in "ZX":
        break
    procs = table()
    seen.update({pid: procs[pid][1] for pid in descendants(procs)})
    time.sleep(poll)
# the parent is gone: freeze what it had started (SIGSTOP: no more forks), then whatever those had started since
# the last look (their children, and orphans of the parent's process group started after it), until nothing new
# turns up; then kill every frozen process
frozen = set()
for _ in range(50):
    procs = table()
    live = {pid for pid, start in seen.items() if pid in procs and procs[pid][1] == start}
    live |= {pid for pid in frozen if pid in procs}
    kids = {}
    for pid, st in procs.items():
        kids.setdefault(st[0], []).append(pid)
    tree, todo = set(live), list(live)
    while todo:
        for pid in kids.get(todo.pop(), []):
            if pid not in tree:
                tree.add(pid)
                todo.append(pid)
    tree |= {pid for pid, st in procs.items() if st[3] == p_group and st[1] >= p_start
             and (st[0] == 1 or st[0] in seen or st[0] not in procs)}
    new = tree - frozen
    if not new:
        break
    for pid in new:
        try:
            os.kill(pid, signal.SIGSTOP)
        except OSError:
            pass
        frozen.add(pid)
    time.sleep(0.05)
for pid in frozen:
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass
"""


class Reaper:
    """Kills, when this process dies, every process it had started (see :data:`_REAPER`); Linux only (a no-op
    elsewhere). Use as a context manager around work that starts process trees of its own (a local Ray
    cluster); leaving the context normally stops the reaper without killing anything."""

    def __init__(self) -> None:
        self.proc: Any = None

    def __enter__(self) -> Reaper:
        import subprocess

        if sys.platform.startswith("linux") and os.path.isdir("/proc"):
            self.proc = subprocess.Popen([sys.executable, "-c", _REAPER, str(os.getpid()), str(REAP_POLL_S)],
                                         stdin=subprocess.DEVNULL, start_new_session=True)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.proc is not None:
            self.proc.kill()  # the work ended here: its own shutdown has run, nothing is left to reap
            self.proc.wait()
