"""Table 5.1 as the sessions it was measured in: H0 (one plant), H1 (the PWA session's friction) and H2 (the
Chapter 4 PID's effective gains) fitted to all 27 entries on the identified M-16iB, and the ATV row predicted from
the PID and PWA rows alone (issue 52).

Run: python -m scenarios.table_sessions [--json] [--save]   (--save: benchmarks/results/sessions.json, which
docs/identification.md's block renders)
"""

from __future__ import annotations

from pathlib import Path

RESULT = Path(__file__).resolve().parent.parent / "benchmarks" / "results" / "sessions.json"


def main() -> None:
    from scenarios._common import result_main
    from testbed.identify.sessions import render, sessions
    from testbed.model.robot import Robot
    from testbed.progress import log

    result_main(__doc__, RESULT, lambda a: sessions(Robot.load(), a.jobs, progress=log), render,
                lambda ap: ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)"))


if __name__ == "__main__":
    main()
