"""The optimizer registry: a plain dict that refuses a duplicate name.

Built-ins register with ``@register("name")``; third-party packages add theirs through the
``importlib.metadata`` entry-point group ``hybrid.optimizers`` (``name = "package.module:Class"``).
Adapters that need an optional library register lazily with ``register_lazy``: they are listed
once the library is importable and their module is imported on first use (``hybrid.peers``).
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Mapping

from . import declaration
from .base import Optimizer

ENTRY_POINT_GROUP = "hybrid.optimizers"

_REGISTRY: dict[str, type[Optimizer]] = {}
_entry_points_loaded = False


@dataclass(frozen=True)
class LazyEntry:
    """An optimizer whose module is imported on first use, listed when ``requires`` import."""

    module: str
    requires: tuple[str, ...]
    install: str  # how to get the requirements, for the error message

    def missing(self) -> list[str]:
        return [m for m in self.requires if importlib.util.find_spec(m) is None]


_LAZY: dict[str, LazyEntry] = {}


def register_lazy(name: str, module: str, requires: tuple[str, ...], install: str) -> None:
    """Declare optimizer ``name``, registered by importing ``module``, which needs the
    importable modules ``requires`` (``install`` says how to get them)."""
    if name in _REGISTRY or name in _LAZY:
        raise ValueError(f"optimizer {name!r} is already registered")
    _LAZY[name] = LazyEntry(module, tuple(requires), install)


def installed_lazy() -> list[str]:
    """Sorted names of the lazily registered optimizers whose requirements are installed."""
    return sorted(n for n, e in _LAZY.items() if n in _REGISTRY or not e.missing())


def _load_lazy(name: str) -> None:
    entry = _LAZY[name]
    missing = entry.missing()
    if missing:
        raise ValueError(
            f"optimizer {name!r} needs {', '.join(missing)}, which is not "
            f"installed: {entry.install}"
        )
    try:
        importlib.import_module(entry.module)
    except ImportError as exc:
        raise ValueError(
            f"optimizer {name!r}: importing {entry.module} failed ({exc}); {entry.install}"
        ) from None
    if name not in _REGISTRY:
        raise RuntimeError(f"{entry.module} did not register optimizer {name!r}")


def register(name: str):
    """Class decorator adding an Optimizer subclass to the registry under ``name``."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"optimizer name must be a non-empty str, got {name!r}")

    def decorate(cls):
        if not (isinstance(cls, type) and issubclass(cls, Optimizer)):
            raise TypeError(f"@register({name!r}) needs an Optimizer subclass, got {cls!r}")
        if name in _REGISTRY:
            raise ValueError(
                f"optimizer {name!r} is already registered "
                f"(by {_REGISTRY[name].__module__}.{_REGISTRY[name].__qualname__})"
            )
        cls.name = name
        if declaration.defaults_of(cls) is not None:
            cls.__signature__ = declaration.signature(cls)
        _REGISTRY[name] = cls
        return cls

    return decorate


def _load_entry_points() -> None:
    global _entry_points_loaded
    if _entry_points_loaded:
        return
    _entry_points_loaded = True
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in _REGISTRY:
            continue  # the plugin module registered itself on import, or it shadows a built-in
        cls = ep.load()
        if ep.name not in _REGISTRY:
            register(ep.name)(cls)


def available() -> list[str]:
    """Sorted names of every registered optimizer, built-in and plugin."""
    _load_entry_points()
    return sorted(set(_REGISTRY) | set(installed_lazy()))


def get(name: str) -> type[Optimizer]:
    _load_entry_points()
    if name not in _REGISTRY and name in _LAZY:
        _load_lazy(name)
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown optimizer {name!r}; valid: {', '.join(available())}") from None


def accepted_options(cls: type[Optimizer]) -> list[str]:
    """The option names of an optimizer class (``hybrid.options``: its config's fields)."""
    return declaration.names(cls)


def options(name: str) -> list[declaration.OptionInfo]:
    """Every option of optimizer ``name``: its name, default, doc and type."""
    return declaration.describe(get(name))


def make(name: str, bounds, seed: int = 0, **options) -> Optimizer:
    """Build a registered optimizer; unknown options are refused with the valid ones listed."""
    cls = get(name)
    declaration.check_names(cls, options)
    return cls(bounds, seed=seed, **options)


def restore(state: Mapping) -> Optimizer:
    """Rebuild an optimizer from ``state_dict()`` output; the next ``ask`` is identical."""
    try:
        name, bounds, seed, options = (
            state["name"],
            state["bounds"],
            state["seed"],
            state["options"],
        )
    except (KeyError, TypeError):
        raise ValueError("restore: expected the dict returned by Optimizer.state_dict()") from None
    if not isinstance(options, Mapping):
        raise ValueError(f"restore: state options={options!r}: expected a dict of options")
    # an option added after the state was saved takes the value it had, in effect, before
    try:
        cls = get(name)
    except ValueError:
        cls = None  # make() names the valid optimizers
    if cls is not None:
        options = declaration.with_previous(cls, options, options)
    opt = make(name, bounds, seed=seed, **options)
    opt.load_state_dict(state)
    return opt
