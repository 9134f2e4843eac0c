"""The grid of a campaign: one :class:`RunSpec` per run, built from seeds, plant fields, controllers,
controller options and the reference kind; the parsers of ``--seeds``, ``--grid`` and ``-o``."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

from testbed import config
from testbed.errors import ConfigError
from testbed.experiment import Experiment
from testbed.model.plant import PlantConfig
from testbed.study_defaults import DEFAULT_LAM, DEFAULT_VARIANT, REFERENCES

GRID_FIELDS = tuple(f.name for f in fields(PlantConfig) if f.name != "seed")
# the study fields a campaign run may set beside the plant and the controller: the experiment's, with its defaults
# (the robot's default path, planned with the default planner, run as planned)
STUDY_FIELDS = ("path", "plan", "duration", "variant", "lam", "N")
STUDY_DEFAULTS: dict[str, Any] = {f.name: f.default for f in fields(Experiment) if f.name in STUDY_FIELDS}
FILE_FIELDS = ("path", "plan")  # study fields that name a file: keyed by its content too


@dataclass(frozen=True)
class RunSpec:
    """One run of a campaign: all its inputs.

    Attributes
    ----------
    seed : int
        Plant mismatch seed.
    controller : str
        Registry name or ``module:Class``.
    plant, options : tuple of (field, value)
        PlantConfig fields and controller config fields set by the campaign.
    reference : {"rigid", "flexible"}
    model : str or None
        Model file (None: the shipped model).
    study : tuple of (field, value)
        The study fields the campaign sets (:data:`STUDY_FIELDS`: ``path``, a waypoint file; ``plan``, a plan
        file saved by ``testbed plan --out``; ``duration``, the travel time the plan runs at; the planner's
        ``variant``, ``lam`` and grid ``N``); unset: the robot's default path, planned as the default study
        plans it, run as planned.
    """

    seed: int
    controller: str
    plant: tuple[tuple[str, Any], ...] = ()
    options: tuple[tuple[str, Any], ...] = ()
    reference: str = "rigid"
    model: str | None = None
    study: tuple[tuple[str, Any], ...] = ()

    def experiment(self) -> Experiment:
        """The run as an :class:`~testbed.experiment.Experiment` of one controller (its plant, seed, study)."""
        study = self.study_of()
        return Experiment.of(options={self.controller: dict(self.options)}, plant=dict(self.plant), robot=self.model,
                             path=study["path"], plan=study["plan"], variant=study["variant"], lam=study["lam"],
                             N=study["N"], reference=self.reference, duration=study["duration"], seed=self.seed,
                             controllers=(self.controller,))

    def study_of(self) -> dict[str, Any]:
        """The run's study fields (:data:`STUDY_FIELDS`: a path file, a saved plan file, a travel time), with the
        defaults for those it does not set."""
        return {**STUDY_DEFAULTS, **dict(self.study)}

    def _study_key(self) -> dict[str, Any]:
        """The study fields as the row's identity: each file by its content's SHA-256 beside its name (an edited
        file with the same name is another run); empty for the default study, so that its keys stay as they
        were."""
        from testbed.model.overlay import sha256

        out: dict[str, Any] = {}
        for k, v in sorted(dict(self.study).items()):
            out[k] = v
            if k in FILE_FIELDS and v is not None:
                out[f"{k}_sha256"] = sha256(v)
        return out

    def inputs(self, model_hash: str, pkg: str) -> dict[str, Any]:
        """The row's input columns: ``plant`` and ``options`` as JSON (authoritative), and one
        ``plant_<field>`` column per PlantConfig field for filtering (``None``: not set by the grid,
        the default plant's value; tuples as JSON text)."""
        plant = dict(self.plant)
        cols = {f"plant_{k}": (json.dumps(plant[k]) if isinstance(plant.get(k), (list, tuple)) else plant.get(k))
                for k in GRID_FIELDS}
        return {"seed": self.seed, "controller": self.controller, "reference": self.reference,
                "plant": json.dumps(plant, sort_keys=True), "options": json.dumps(dict(self.options), sort_keys=True),
                "study": json.dumps(self._study_key(), sort_keys=True), "model_hash": model_hash, "version": pkg,
                **cols}

    def key(self, model_hash: str, pkg: str) -> str:
        """Identity of the run: its inputs, the model file's hash and the package version (and the study fields
        with their files' hashes, where the campaign sets any)."""
        study = self._study_key()
        return json.dumps({"seed": self.seed, "controller": self.controller, "reference": self.reference,
                           "plant": dict(self.plant), "options": dict(self.options), "model_hash": model_hash,
                           "version": pkg, **({"study": study} if study else {})}, sort_keys=True)


MAX_SEEDS = 1_000_000  # more seeds than this is refused while parsing (before the list is built)


def parse_seeds(text: str) -> list[int]:
    """``"A-B"`` (inclusive), ``"A"`` or a comma list of those; raises :class:`ConfigError` otherwise (and for
    more than :data:`MAX_SEEDS` seeds, before building the list)."""
    out: list[int] = []
    count = 0
    bad = ConfigError(f"seeds must be A-B, A or a comma list of non-negative integers, got {text!r}")
    for part in str(text).split(","):
        part = part.strip()
        if part.startswith("-"):
            raise ConfigError(f"seeds {text!r}: a seed is a non-negative integer, and {part!r} starts with a minus")
        a, sep, b = part.partition("-")
        if not (a.isdigit() and (not sep or b.isdigit())):
            raise bad
        lo, hi = int(a), int(b) if sep else int(a)
        if lo > hi:
            raise ConfigError(f"seed range {part!r} is empty (start {lo} > end {hi})")
        if any(lo <= s <= hi for s in out):
            raise ConfigError(f"seeds {text!r}: seed {max(lo, min(s for s in out if lo <= s <= hi))} is given twice "
                              "(each seed once)")
        count += hi - lo + 1
        if count > MAX_SEEDS:
            raise ConfigError(f"seeds {text!r}: {count if sep else 'over'} seeds, more than {MAX_SEEDS} (a campaign of "
                              "that size cannot finish; split it)")
        out.extend(range(lo, hi + 1))
    return sorted(set(out))


def parse_plant(items: Sequence[str], flag: str = "--grid", single: bool = False) -> dict[str, list[Any]]:
    """``["payload_rel=0.01,0.05", ...]`` into ``{field: values}``, each value checked by PlantConfig.

    A vector field's values are bracketed: ``joint_stiffness=[1e6,1e6,1e6,1e5,1e5,1e5]``; with
    ``single`` (``--plant``) one value per field, and a bare ``1,2,3`` is that field's vector.
    """
    grid: dict[str, list[Any]] = {}
    for item in items:
        name, sep, vals = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ConfigError(f"{flag} takes FIELD={'V' if single else 'V1,V2,...'}, got {item!r}")
        if name not in GRID_FIELDS:
            extra = f" (or, in --grid, a study field: {', '.join(STUDY_FIELDS)})" if flag == "--grid" else ""
            raise ConfigError(f"unknown plant field {name!r} in {flag}; choose from {', '.join(GRID_FIELDS)}{extra}")
        if name in grid:
            raise ConfigError(f"plant field {name} given twice in {flag}")
        kind, _ = config.field_kind(PlantConfig, name)
        vector = getattr(kind, "__origin__", None) is tuple
        texts = [vals.strip()] if single or (vector and not vals.strip().startswith("[")) else config.split_values(vals)
        if not texts or not texts[0]:
            raise ConfigError(f"{flag} {name} has no value")
        values = []
        for t in texts:
            v = config.parse(PlantConfig, name, t, f"{flag} {name}")
            PlantConfig(**{name: v})  # ranges and kinds
            values.append(v)
        grid[name] = values
    return grid


def parse_study_value(name: str, text: str, flag: str = "--grid") -> Any:
    """One value of study field ``name`` written as ``text``, checked as the planner and the set-up check it
    (``lam`` and ``N`` by the jerk planner's config, ``variant`` against the registry, ``duration`` a travel
    time or 'planned' / 'thesis')."""
    import planners
    from planners.options import JerkConfig

    t = str(text).strip()
    if name in ("lam", "N"):
        v = config.parse(JerkConfig, name, t, f"{flag} {name}")
        planners.make("jerk", **{name: v})  # its range (and N's machine limits)
        return v
    if name == "variant":
        if t not in planners.names() and ":" not in t:
            raise ConfigError(f"{flag} variant: {t!r} is no planner; choose from {', '.join(planners.names())} or "
                              "give module:Class")
        return t
    if name == "duration":
        from testbed.defaults import duration_of

        if t in ("planned", "thesis"):
            return t
        try:
            return duration_of(t, DEFAULT_VARIANT, DEFAULT_LAM, None)  # the set-up's own reading and range
        except ConfigError as exc:
            raise ConfigError(f"{flag} {exc}") from None
    return t  # path, plan: a file, checked with the set-up


def parse_grid(items: Sequence[str]) -> tuple[dict[str, list[Any]], dict[str, list[Any]]]:
    """``--grid`` items into the plant fields' values (:func:`parse_plant`) and the study fields' values
    (:data:`STUDY_FIELDS`, :func:`parse_study_value`): a campaign can vary the planner and the path too."""
    plant_items, study = [], {}
    for item in items:
        name, sep, vals = item.partition("=")
        name = name.strip()
        if name not in STUDY_FIELDS:
            plant_items.append(item)
            continue
        if not sep or not vals.strip():
            raise ConfigError(f"--grid takes FIELD=V1,V2,..., got {item!r}")
        if name in study:
            raise ConfigError(f"study field {name} given twice in --grid")
        study[name] = [parse_study_value(name, v) for v in config.split_values(vals)]
    return parse_plant(plant_items), study


def parse_options(items: Sequence[str], controllers: Sequence[str],
                  n_joints: int | None = None) -> dict[str, dict[str, Any]]:
    """``["pwa.gamma=8", ...]`` into ``{controller: {field: value}}``, checked against the configs (and
    with ``n_joints``, the per-joint vectors' lengths)."""
    import controllers as registry

    out: dict[str, dict[str, Any]] = {}
    for item in items:
        lhs, sep, val = item.partition("=")
        ctl, _, fld = lhs.strip().rpartition(".")
        if not sep or not ctl or not fld:
            raise ConfigError(f"-o takes CTL.FIELD=VALUE, got {item!r}")
        if ctl not in controllers:
            if ctl not in registry.names() and ":" not in ctl:
                raise ConfigError(f"-o {item!r}: unknown controller {ctl!r}; choose from {', '.join(registry.names())}")
            raise ConfigError(f"-o {item!r}: controller {ctl!r} is not in this run ({', '.join(controllers)})")
        cfg_cls = registry.config_class(ctl)
        if fld not in config.field_names(cfg_cls):
            raise ConfigError(f"-o {item!r}: controller {ctl!r} has no option {fld!r}; it has "
                              f"{', '.join(config.field_names(cfg_cls)) or 'none'}")
        value = config.parse(cfg_cls, fld, val, f"-o {ctl}.{fld}")
        merged = {**out.get(ctl, {}), fld: value}
        registry.check_options(ctl, merged, n_joints)
        out[ctl] = merged
    return out


def check_study(study: dict[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    """``study`` (:data:`STUDY_FIELDS`) as a RunSpec's field: the fields set to other than their defaults, files
    as absolute paths; an unknown field is refused, naming it."""
    from pathlib import Path

    study = dict(study or {})
    bad = sorted(set(study) - set(STUDY_FIELDS))
    if bad:
        raise ConfigError(f"unknown study field(s) {', '.join(map(repr, bad))}; choose from {', '.join(STUDY_FIELDS)}")
    out = {}
    for k, v in study.items():
        if v == STUDY_DEFAULTS[k]:
            continue
        out[k] = str(Path(v).resolve()) if k in FILE_FIELDS else v
    replan = sorted(k for k in ("path", "variant", "lam", "N") if k in out)
    if "plan" in out and replan:  # a saved plan runs as saved: these would label runs that are all the same
        raise ConfigError(f"study field(s) {', '.join(replan)} would plan anew, but a saved plan (plan "
                          f"{study['plan']}) runs as saved: give one or the other")
    return tuple(sorted(out.items()))


def expand(seeds: Sequence[int], controllers: Sequence[str], grid: dict[str, list[Any]] | None = None,
           options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid",
           model: str | None = None, study: dict[str, Any] | None = None,
           study_grid: dict[str, list[Any]] | None = None) -> list[RunSpec]:
    """All runs of the grid, in a deterministic order; ``study``: the study fields every run takes
    (:func:`check_study`), ``study_grid``: study fields whose values the grid runs through (:func:`parse_grid`).

    A plant field ``velocity`` in the grid sets every controller's ``velocity`` option to the same
    value (a controller compares its speed reference with the speed the plant measures); a
    controller option that contradicts it is refused.
    """
    if reference not in REFERENCES:
        raise ConfigError(f"reference must be one of {REFERENCES}, got {reference!r}")
    if len(set(controllers)) != len(controllers):
        raise ConfigError(f"controller listed twice: {','.join(controllers)}")
    grid = grid or {}
    options = options or {}
    fixed = dict(check_study(study))
    both = set(fixed) & set(study_grid or {})
    if both:
        raise ConfigError(f"study field(s) {', '.join(sorted(both))} given both fixed and in --grid: give one")
    studies: list[tuple[tuple[str, Any], ...]] = [()]
    for name, values in (study_grid or {}).items():
        studies = [c + ((name, v),) for c in studies for v in values]
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for name, values in grid.items():
        combos = [c + ((name, v),) for c in combos for v in values]
    specs = []
    for combo, st in ((c, sg) for sg in studies for c in combos):
        own = check_study({**fixed, **dict(st)})
        plant = dict(combo)
        for c in controllers:
            opt = dict(options.get(c, {}))
            if "velocity" in plant:
                if "velocity" in opt and opt["velocity"] != plant["velocity"]:
                    raise ConfigError(f"-o {c}.velocity={opt['velocity']} contradicts the plant's velocity="
                                      f"{plant['velocity']}: a controller must compare the speed the plant measures")
                opt["velocity"] = plant["velocity"]
            for s in seeds:
                specs.append(RunSpec(int(s), c, combo, tuple(sorted(opt.items())), reference, model, own))
    if not specs:
        raise ConfigError("the campaign grid is empty")
    return specs
