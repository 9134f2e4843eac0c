"""An experiment as one frozen, hashable value: what a study plans, synthesizes and runs.

:class:`Experiment` holds the robot (its model file), the path (a waypoint file, or the robot's default), the
planner and its options or a saved plan, the reference kind, the travel time, the plant's fields and seed, and
the controllers with their options. Two equal values are the same experiment; :meth:`Experiment.key` is its
identity by content (files by their bytes), what the caches and campaign rows are keyed by.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

from testbed.config import COUNT, require
from testbed.errors import ConfigError
from testbed.study_defaults import (
    DEFAULT_CONTROLLERS,
    DEFAULT_DURATION,
    DEFAULT_LAM,
    DEFAULT_N,
    DEFAULT_SEED,
    DEFAULT_VARIANT,
    REFERENCES,
)

Pairs = tuple[tuple[str, Any], ...]


def _frozen(v: Any) -> Any:
    """``v`` with lists as tuples (a value from JSON, hashable)."""
    if isinstance(v, list | tuple):
        return tuple(_frozen(x) for x in v)
    return v


def pairs(d: dict[str, Any] | Pairs | None) -> Pairs:
    """A mapping as sorted ``(field, value)`` pairs, values frozen (the hashable form of an experiment's dicts)."""
    items = dict(d or {}).items()
    return tuple(sorted((str(k), _frozen(v)) for k, v in items))


@dataclass(frozen=True)
class Experiment:
    """One experiment: a plan, its reference, a plant and the controllers run on it.

    Attributes
    ----------
    robot : str or None
        The robot's model file (a robot folder's MJCF, or a bare MJCF); None: the shipped M-16iB.
    path : str or None
        A waypoint file (joint or TCP waypoints, :mod:`testbed.path.files`); None: the robot's default path.
    plan : str or None
        A plan file saved by ``testbed plan --out`` (its path and timing as saved); None: plan ``path``.
    variant, lam, N
        The planner (a built-in variant, a registered one or ``module:Class``), its jerk weight lambda (s) and
        its grid size.
    planner_options : tuple of (field, value)
        Further planner config fields (``testbed.defaults.setup``'s ``planner_options``).
    reference : {"rigid", "flexible"}
        The 1 kHz reference's kind.
    duration : float or str
        The travel time the plan runs at, s, or ``"planned"`` / ``"thesis"`` (:func:`testbed.defaults.duration_of`).
    plant : tuple of (field, value)
        :class:`~testbed.model.plant.PlantConfig` fields over the robot's default plant.
    seed : int
        The plant's seed (0: the identified model error; k >= 1 a draw from its intervals).
    controllers : tuple of str
        Registry names or ``module:Class``, in the tables' order.
    options : tuple of (controller, ((field, value), ...))
        Config fields per controller (``-o CTL.FIELD=VALUE``).
    """

    robot: str | None = None
    path: str | None = None
    plan: str | None = None
    variant: str = DEFAULT_VARIANT
    lam: float = DEFAULT_LAM
    N: int = DEFAULT_N
    planner_options: Pairs = ()
    reference: str = "rigid"
    duration: float | str = DEFAULT_DURATION
    plant: Pairs = ()
    seed: int = DEFAULT_SEED
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    options: tuple[tuple[str, Pairs], ...] = ()

    def __post_init__(self) -> None:
        if self.reference not in REFERENCES:
            raise ConfigError(f"experiment field 'reference' must be one of {REFERENCES}, got {self.reference!r}")
        if self.plan is not None and self.path is not None:
            raise ConfigError(f"experiment: a saved plan ({self.plan}) runs on its own path; 'path' "
                              f"({self.path}) is not used with it")
        for name in ("robot", "path", "plan"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, str) or not v):
                raise ConfigError(f"experiment field {name!r} must name a file, got {v!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise ConfigError(f"experiment field 'seed' must be a non-negative integer, got {self.seed!r}")
        require(self.seed, "experiment field 'seed'", COUNT)
        if not self.controllers or len(set(self.controllers)) != len(self.controllers):
            raise ConfigError(f"experiment field 'controllers' must name each controller once, got "
                              f"{self.controllers!r}")
        unknown = sorted({c for c, _ in self.options} - set(self.controllers))
        if unknown:
            raise ConfigError(f"experiment field 'options' names controller(s) {', '.join(unknown)} that "
                              f"'controllers' ({', '.join(self.controllers)}) does not run")

    # ---- construction ------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str = "experiment") -> Experiment:
        """The experiment of a JSON object (``to_dict``'s form); an unknown field is refused, naming it."""
        if not isinstance(data, dict):
            raise ConfigError(f"{where}: an experiment is a JSON object of its fields, got {type(data).__name__}")
        known = {f.name for f in fields(cls)}
        bad = sorted(set(data) - known)
        if bad:
            raise ConfigError(f"{where}: unknown field(s) {', '.join(map(repr, bad))}; an experiment has "
                              f"{', '.join(sorted(known))}")
        kw: dict[str, Any] = dict(data)
        for k in ("planner_options", "plant"):
            if k in kw:
                kw[k] = pairs(kw[k])
        if "options" in kw:
            opts = kw["options"]
            if not isinstance(opts, dict | list | tuple):
                raise ConfigError(f"{where}: field 'options' must map controllers to their fields, got {opts!r}")
            kw["options"] = tuple(sorted((c, pairs(o)) for c, o in dict(opts).items()))
        if "controllers" in kw:
            c = kw["controllers"]
            kw["controllers"] = tuple(c.split(",")) if isinstance(c, str) else tuple(c)
        return cls(**kw)

    @classmethod
    def load(cls, file: str | Path) -> Experiment:
        """The experiment of a JSON file (:meth:`to_dict`'s form); its relative file fields (``robot``, ``path``,
        ``plan``) name files beside it. Refused in one line naming the file: missing, not JSON, bad fields."""
        import json

        p = Path(file)
        if not p.is_file():
            raise ConfigError(f"experiment file not found: {p}")
        try:
            data = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ConfigError(f"experiment file {p} is not JSON: {exc}") from None
        if isinstance(data, dict):
            for k in ("robot", "path", "plan"):
                v = data.get(k)
                if isinstance(v, str) and v and not Path(v).is_absolute():
                    data[k] = str(p.resolve().parent / v)
        return cls.from_dict(data, f"experiment file {p}")

    def check(self) -> None:
        """Refuse, before any work, what the fields name but cannot be: a controller that does not resolve or
        an option it does not have, a plant field out of range."""
        import controllers
        from testbed.model.plant import PlantConfig

        for name in self.controllers:
            controllers.check_options(name, self.options_of(name))
        try:
            PlantConfig(**self.plant_fields)
        except TypeError as exc:
            raise ConfigError(f"experiment field 'plant': {exc}") from None

    @classmethod
    def of(cls, options: dict[str, dict[str, Any]] | None = None, plant: dict[str, Any] | None = None,
           **fields_: Any) -> Experiment:
        """The experiment of plain dicts (``options`` per controller, ``plant`` fields) and the other fields."""
        return cls(options=tuple(sorted((c, pairs(o)) for c, o in (options or {}).items() if o)),
                   plant=pairs(plant), **fields_)

    def with_(self, **changes: Any) -> Experiment:
        """A copy with ``changes`` (field values)."""
        return replace(self, **changes)

    # ---- reading -----------------------------------------------------------------------------
    def options_of(self, name: str) -> dict[str, Any]:
        """Controller ``name``'s config fields (empty: its defaults)."""
        return dict(dict(self.options).get(name, ()))

    @property
    def options_dict(self) -> dict[str, dict[str, Any]]:
        """Every controller's config fields, as ``-o`` gives them."""
        return {c: dict(o) for c, o in self.options}

    @property
    def plant_fields(self) -> dict[str, Any]:
        """The plant's fields over the robot's default plant."""
        return dict(self.plant)

    def to_dict(self) -> dict[str, Any]:
        """The experiment as a JSON-ready object (:meth:`from_dict` reads it back)."""
        d = asdict(self)
        d["planner_options"] = dict(self.planner_options)
        d["plant"] = dict(self.plant)
        d["options"] = self.options_dict
        d["controllers"] = list(self.controllers)
        return d

    def key(self) -> str:
        """The experiment's identity by content: every field, and each file it names by its bytes' SHA-256
        (an edited file under the same name is another experiment)."""
        from testbed.cache import digest
        from testbed.model.overlay import sha256

        files = {k: sha256(v) for k in ("robot", "path", "plan") if (v := getattr(self, k)) is not None
                 and Path(v).is_file()}
        return digest("experiment", self.to_dict(), files)
