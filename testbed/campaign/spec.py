"""The grid of a campaign: one :class:`RunSpec` per run, built from seeds, plant fields, controllers,
controller options and the reference kind; the parsers of ``--seeds``, ``--grid`` and ``-o``."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

from testbed import config
from testbed.errors import ConfigError
from testbed.model.plant import PlantConfig

REFERENCES = ("rigid", "flexible")
GRID_FIELDS = tuple(f.name for f in fields(PlantConfig) if f.name != "seed")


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
    """

    seed: int
    controller: str
    plant: tuple[tuple[str, Any], ...] = ()
    options: tuple[tuple[str, Any], ...] = ()
    reference: str = "rigid"
    model: str | None = None

    def inputs(self, model_hash: str, pkg: str) -> dict[str, Any]:
        """The row's input columns: ``plant`` and ``options`` as JSON (authoritative), and one
        ``plant_<field>`` column per PlantConfig field for filtering (``None``: not set by the grid,
        the default plant's value; tuples as JSON text)."""
        plant = dict(self.plant)
        cols = {f"plant_{k}": (json.dumps(plant[k]) if isinstance(plant.get(k), (list, tuple)) else plant.get(k))
                for k in GRID_FIELDS}
        return {"seed": self.seed, "controller": self.controller, "reference": self.reference,
                "plant": json.dumps(plant, sort_keys=True), "options": json.dumps(dict(self.options), sort_keys=True),
                "model_hash": model_hash, "version": pkg, **cols}

    def key(self, model_hash: str, pkg: str) -> str:
        """Identity of the run: its inputs, the model file's hash and the package version."""
        return json.dumps({"seed": self.seed, "controller": self.controller, "reference": self.reference,
                           "plant": dict(self.plant), "options": dict(self.options), "model_hash": model_hash,
                           "version": pkg}, sort_keys=True)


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
            raise ConfigError(f"unknown plant field {name!r} in {flag}; choose from {', '.join(GRID_FIELDS)}")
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


def expand(seeds: Sequence[int], controllers: Sequence[str], grid: dict[str, list[Any]] | None = None,
           options: dict[str, dict[str, Any]] | None = None, reference: str = "rigid",
           model: str | None = None) -> list[RunSpec]:
    """All runs of the grid, in a deterministic order.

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
    combos: list[tuple[tuple[str, Any], ...]] = [()]
    for name, values in grid.items():
        combos = [c + ((name, v),) for c in combos for v in values]
    specs = []
    for combo in combos:
        plant = dict(combo)
        for c in controllers:
            opt = dict(options.get(c, {}))
            if "velocity" in plant:
                if "velocity" in opt and opt["velocity"] != plant["velocity"]:
                    raise ConfigError(f"-o {c}.velocity={opt['velocity']} contradicts the plant's velocity="
                                      f"{plant['velocity']}: a controller must compare the speed the plant measures")
                opt["velocity"] = plant["velocity"]
            for s in seeds:
                specs.append(RunSpec(int(s), c, combo, tuple(sorted(opt.items())), reference, model))
    if not specs:
        raise ConfigError("the campaign grid is empty")
    return specs
