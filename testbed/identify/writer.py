"""The one writer of an identification's results (:func:`write_identified`): the overlay of identified values
beside the model file (:mod:`testbed.model.overlay`), the posterior and the provenance table of the folder's
README, shared by ``testbed identify --write`` and ``python -m benchmarks.identify_run --write``; and the check,
before any work, that they can be written (:func:`check_writable`)."""

from __future__ import annotations

from pathlib import Path

from testbed.errors import TestbedError
from testbed.identify.posterior import posterior_path
from testbed.identify.report import PROVENANCE_BEGIN, PROVENANCE_END, provenance_table


def check_writable(path: Path) -> None:
    """Raise before any work unless the results of identifying model file ``path`` can be written: its overlay,
    its posterior and its folder's README (each a regular file where it exists, in a folder that can be
    written)."""
    from testbed.artifacts import check_writable as check
    from testbed.model.overlay import overlay_path

    if not Path(path).is_file() or Path(path).is_symlink():
        raise TestbedError(f"cannot identify {path}: not a regular file")
    for target, what, suffixes in ((overlay_path(path), "identified values", (".json",)),
                                   (posterior_path(path), "posterior file", (".json",)),
                                   (Path(path).parent / "README.md", "model README", (".md",))):
        if target.exists() and (not target.is_file() or target.is_symlink()):
            raise TestbedError(f"cannot write {target}: not a regular file")
        check(target, what, suffixes)


def write_identified(path: Path, result: dict, command: str) -> list[Path]:
    """Write the results of :func:`testbed.identify.identify` on model file ``path``: the overlay of identified
    values (with its provenance: ``command``, today's UTC date, the prior's and the model's SHA-256), the
    posterior and the provenance table of the folder's README. The model file itself is not touched. Returns the
    files written."""
    import datetime

    from testbed.artifacts import write_text
    from testbed.model.overlay import overlay_path, write

    today = datetime.datetime.now(datetime.UTC).date().isoformat()
    text = write(path, result["xml"], result["prior"], command, today)  # checked before anything is written
    readme = Path(path).parent / "README.md"
    files = [overlay_path(path), posterior_path(path), readme]
    write_text(files[0], text)
    write_text(files[1], result["posterior"])
    write_text(readme, update_readme(readme, provenance_table(result)))
    return files




def update_readme(readme: Path, table: str) -> str:
    """``readme``'s text with the provenance block replaced (or appended)."""
    text = readme.read_text() if readme.exists() else ""
    if PROVENANCE_BEGIN in text and PROVENANCE_END in text:
        head, rest = text.split(PROVENANCE_BEGIN, 1)
        tail = rest.split(PROVENANCE_END, 1)[1]
        return head + table + tail
    return text.rstrip() + "\n\n## Identified parameters\n\n" + table + "\n"
