"""Identification timing and results (``testbed identify``), one full run.

Run: python -m benchmarks.identify [--write]
With ``--write`` the identified values replace ``models/m16ib.xml`` (as ``testbed identify
--write`` does). Results: ``benchmarks/results/identify.json``; the README section
``identify`` is generated from it by ``python -m benchmarks.readme``.
"""

from __future__ import annotations

import sys

from benchmarks._util import save
from testbed import identify
from testbed.cli import _jsonable
from testbed.robot import DEFAULT_MODEL
from testbed.scenario import log


def main() -> None:
    write = "--write" in sys.argv[1:]
    if write:
        identify.check_writable(DEFAULT_MODEL)
    result = identify.identify(DEFAULT_MODEL, progress=log)
    if write:
        readme = DEFAULT_MODEL.parent / "README.md"
        identify.replace_atomically(DEFAULT_MODEL, result["xml"])
        identify.replace_atomically(readme, identify.update_readme(readme, identify.provenance_table(result)))
    print(identify.human(result))
    data = _jsonable({k: v for k, v in result.items() if k != "xml"})
    print(save("identify", data))


if __name__ == "__main__":
    main()
