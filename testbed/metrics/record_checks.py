"""What a recording needs, checked before the work: a writable ``.rrd`` path, and a display for ``--spawn``.

Apart from :mod:`testbed.metrics.record` so that a command checks them without importing rerun (0.3 s), which
the recording itself imports when it is written.
"""

from __future__ import annotations

from pathlib import Path


def check_writable(path: str | Path) -> Path:
    """Raise before the work unless the recording ``path`` can be written (:mod:`testbed.artifacts`)."""
    from testbed.artifacts import check_writable as check

    return check(path, "recording", (".rrd",))


DISPLAY_VARIABLES = ("DISPLAY", "WAYLAND_DISPLAY")  # where a Linux viewer window can open


def check_spawn() -> None:
    """Raise before the work where ``--spawn`` cannot open the viewer: on Linux without a display (rerun's
    window then fails with its own ``winit EventLoopError`` after the work, and the command still exited 0)."""
    import os
    import sys

    from testbed.errors import ConfigError

    if sys.platform.startswith("linux") and not any(os.environ.get(v) for v in DISPLAY_VARIABLES):
        raise ConfigError("--spawn opens the rerun viewer, which needs a display, and neither DISPLAY nor "
                          "WAYLAND_DISPLAY is set: drop --spawn and replay the recording where there is one "
                          "(rerun FILE)")
