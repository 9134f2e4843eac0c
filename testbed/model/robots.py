"""Robots as folders: ``models/<name>/`` holds ``<name>.xml`` (the MJCF plant), ``robot.json`` (its defaults,
:mod:`testbed.model.robot_defaults`), a README with a source for every number and, where it is identified, its
prior and posterior. A folder elsewhere works the same way: name its path.

``load("puma560")`` or ``testbed <command> --robot puma560``; ``--model FILE`` stays for a bare MJCF, whose
defaults come from the written rules. Names resolve through the one :class:`testbed.plugins.Registry`
(:data:`REGISTRY`), as controllers and planners do: the shipped folders, folders added with :func:`register`,
an installed package's entry point in group :data:`ENTRY_POINT_GROUP` (its object: the folder's path), and
``module:NAME`` (a module attribute holding the folder's path).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from testbed.errors import ConfigError, ModelError
from testbed.model.robot import DEFAULT_ROBOT, MODELS_DIR, Robot
from testbed.model.robot_defaults import DEFAULTS_FILE, read_defaults
from testbed.plugins import Registry

__all__ = ["DEFAULT_ROBOT", "ENTRY_POINT_GROUP", "MODELS_DIR", "REGISTRY", "folder_of", "load", "model_of", "names",
           "register"]

ENTRY_POINT_GROUP = "testbed.robots"


def _shipped() -> dict[str, str]:
    return {p.name: p.name for p in sorted(MODELS_DIR.iterdir()) if (p / DEFAULTS_FILE).is_file()}


def _check_folder(obj: Any, name: str) -> None:
    """Raise unless ``obj`` is a robot folder (a path holding a ``robot.json``)."""
    if not isinstance(obj, str | Path) or not (Path(obj) / DEFAULTS_FILE).is_file():
        raise ConfigError(f"robot {name!r}: {obj!r} is not a robot folder (a folder with a {DEFAULTS_FILE})")


REGISTRY = Registry("robot", _shipped(), ENTRY_POINT_GROUP, _check_folder, load_builtin=lambda n: MODELS_DIR / n,
                    form=f"a folder with a {DEFAULTS_FILE}")


def register(name: str, folder: str | Path, replace: bool = False) -> None:
    """Add the robot folder ``folder`` as ``name`` (then ``--robot NAME`` in this process)."""
    REGISTRY.register(name, Path(folder).resolve(), replace=replace)  # type: ignore[arg-type]


def names() -> list[str]:
    """Every robot name: the shipped ones (``models/``, sorted), the registered ones, the entry points'."""
    return REGISTRY.names()


def folder_of(name: str) -> Path:
    """The folder of robot ``name``: ``name`` itself where it is a folder with a ``robot.json``, else the
    registry's (:data:`REGISTRY`)."""
    p = Path(name)
    if (p / DEFAULTS_FILE).is_file():
        return p.resolve()
    try:
        folder, _ = REGISTRY.resolve(name)
    except ConfigError as exc:
        raise ModelError(str(exc)) from None
    return Path(folder)


def model_of(name: str) -> Path:
    """The MJCF of robot ``name``: ``robot.json``'s ``model`` field (default ``<folder name>.xml``)."""
    f = folder_of(name)
    model = read_defaults(f / DEFAULTS_FILE).get("model", f"{f.name}.xml")
    if not isinstance(model, str) or not (f / model).is_file():
        raise ModelError(f"{f / DEFAULTS_FILE}: model {model!r} not found in {f}")
    if (f / model).resolve().parent != f.resolve():  # its defaults would be the other folder's robot.json
        raise ModelError(f"{f / DEFAULTS_FILE}: model {model!r} lies outside the folder {f}: a robot folder holds "
                         "its own MJCF (copy the file in), so that its robot.json is the one its robot uses")
    return f / model


def load(name: str = DEFAULT_ROBOT) -> Robot:
    """Load robot ``name`` (a shipped robot's name or a robot folder's path)."""
    return Robot.load(model_of(name))
