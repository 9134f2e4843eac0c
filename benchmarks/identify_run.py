"""Identification timing and results (``testbed identify``), one full run from the prior.

Run: python -m benchmarks.identify_run [--write]
With ``--write`` the identified values go beside ``models/m16ib/m16ib.xml`` (its overlay), with its posterior file
and the folder README's table, by the writer ``testbed identify --write`` uses
(:func:`testbed.identify.write_identified`). Results: ``benchmarks/results/identify.json``; the README section
``identify`` is rendered from it by ``python -m testbed.docs identify``.
"""

from __future__ import annotations

from benchmarks._util import save
from testbed import identify
from testbed.defaults import log
from testbed.identify.report import human, jsonable_result
from testbed.model.robot import DEFAULT_MODEL
from testbed.util import jsonable


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    args = ap.parse_args()
    if args.write:
        identify.check_writable(DEFAULT_MODEL)
    result = identify.identify(DEFAULT_MODEL, progress=log)
    if args.write:
        identify.write_identified(DEFAULT_MODEL, result, "python -m benchmarks.identify_run --write")
    print(human(result))
    print(save("identify", jsonable(jsonable_result(result))))


if __name__ == "__main__":
    main()
