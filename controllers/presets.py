"""The built-in controllers, one entry each: the strategy class, the thesis table row it is compared with, and
the preset options of the thesis's literal variants. Plain data: importing it loads no strategy.

A built-in controller is its module (a module of ``controllers/``) and one line of :data:`ENTRIES`; the registry
(:data:`controllers.BUILTIN`), the presets, the thesis rows, the step rule's list and the CLI's help text are
read from here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

# ATV as the thesis ran it (Sec. 4.3-4.4): forward Euler, alpha_1 dropped, full coupling
THESIS_VARIANT: dict[str, Any] = {"discretization": "euler", "alpha": "on", "drop_alpha": (1,), "coupling": "full"}


@dataclass(frozen=True)
class Entry:
    """One built-in controller.

    Attributes
    ----------
    target : str
        Its strategy class, ``module:Class``.
    row : str or None
        The thesis table row (``models/<robot>/comparison.json``) it is compared with; None: none.
    presets : dict
        Config fields it starts from (the thesis's literal variants); empty: the class's defaults.
    """

    target: str
    row: str | None
    presets: dict[str, Any] = field(default_factory=dict)


ENTRIES: dict[str, Entry] = {
    "pid": Entry("controllers.pid:PID", "pid"),
    "atv": Entry("controllers.atv:ATV", "atv"),
    "atv-thesis": Entry("controllers.atv:ATV", "atv", dict(THESIS_VARIANT)),
    "pwa": Entry("controllers.pwa:PWA", "pwa"),
    "pwa-thesis": Entry("controllers.pwa:PWA", "pwa", {"coupling": "full"}),
    "tvlqr": Entry("controllers.tvlqr:TVLQR", "atv"),  # the thesis has no TV-LQR row: ATV's (the same LQ tracker)
}
