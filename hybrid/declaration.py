"""Options declared once: an optimizer's options are the fields of one frozen config dataclass.

In the manner of evosax's ``Params`` and Nevergrad's configured optimizers, an optimizer class
names its config dataclass in ``Options`` and, when its defaults differ from the dataclass's, the
instance holding them in ``defaults`` (``dataclasses.replace(Options(), ...)``). Each field is
declared with ``option(default, doc)``: its name, type, default and documentation live there
and nowhere else. From that declaration

* ``hybrid.options(name)`` lists every option with its default and doc (``OptionInfo``);
* ``inspect.signature(cls)`` shows them as keyword-only arguments with their defaults;
* ``hybrid.make`` refuses an undeclared option, naming the declared ones, and the config's
  ``__post_init__`` refuses a bad value;
* a preset (``preset="paper"``, ``hybrid.presets``) replaces the values a user left at their
  defaults;
* ``Optimizer.options()`` returns the options an optimizer was made with, as JSON data;
* an option added after run folders were written declares ``previous``, the value that gives
  the behaviour from before it: folders written without it resume with that value.

A plugin that declares no ``Options`` may still take keyword-only ``__init__`` arguments; the
registry then reads those.
"""

from __future__ import annotations

import dataclasses
import inspect
from dataclasses import dataclass
from typing import Any, Mapping

_UNSET = object()
PREVIOUS = "previous"  # field metadata key: the value an option added later had, in effect, before


def option(default: Any, doc: str, *, previous: Any = _UNSET):
    """A config field with its default and its one-line documentation.

    ``previous``: for an option added after run folders were written, the value that gives the
    behaviour it had before it existed. A run's identity leaves such an option out while it
    holds that value (``hybrid.runner``), and a study resuming a folder whose identity lacks it
    makes the optimizer with it (``previous_values``): the folder goes on as it was written."""
    metadata = {"doc": doc}
    if previous is not _UNSET:
        metadata[PREVIOUS] = previous
    return dataclasses.field(default=default, metadata=metadata)


def with_previous(cls, stored: Mapping[str, Any], options: Mapping[str, Any]) -> dict[str, Any]:
    """``options`` plus, for each option of ``cls`` declared with ``previous`` that neither
    ``stored`` (what a saved state or run folder recorded) nor ``options`` names, that value."""
    added = {k: v for k, v in previous_values(cls).items() if k not in stored}
    return {**added, **options}


def previous_values(cls) -> dict[str, Any]:
    """The options of ``cls`` declared with ``previous``, each with that value."""
    defaults = defaults_of(cls)
    if defaults is None:
        return {}
    return {
        f.name: f.metadata[PREVIOUS] for f in dataclasses.fields(defaults) if PREVIOUS in f.metadata
    }


@dataclass(frozen=True)
class OptionInfo:
    """One declared option: name, default, documentation and type annotation (as written)."""

    name: str
    default: Any
    doc: str
    annotation: str


def defaults_of(cls) -> Any | None:
    """The config instance holding ``cls``'s default options, or None if it declares none."""
    defaults = getattr(cls, "defaults", None)
    if defaults is not None:
        return defaults
    options_cls = getattr(cls, "Options", None)
    return None if options_cls is None else options_cls()


def describe(cls) -> list[OptionInfo]:
    """Every option of ``cls`` in declaration order: its config's fields, else (a plugin without
    a config) its keyword-only ``__init__`` arguments, undocumented."""
    defaults = defaults_of(cls)
    if defaults is None:
        params = inspect.signature(cls.__init__).parameters.values()
        return [
            OptionInfo(p.name, p.default, "", _annotation(p.annotation))
            for p in params
            if p.kind is inspect.Parameter.KEYWORD_ONLY
        ]
    return [
        OptionInfo(
            f.name, getattr(defaults, f.name), f.metadata.get("doc", ""), _annotation(f.type)
        )
        for f in dataclasses.fields(defaults)
    ]


def _annotation(annotation) -> str:
    if annotation is inspect.Parameter.empty:
        return ""
    return (
        annotation
        if isinstance(annotation, str)
        else getattr(annotation, "__name__", str(annotation))
    )


def names(cls) -> list[str]:
    """The option names of ``cls``."""
    return [info.name for info in describe(cls)]


def check_names(cls, given: Mapping[str, Any]) -> None:
    """Refuse options ``cls`` does not declare, naming the ones it does."""
    refuse_unknown(given, names(cls), f"optimizer {getattr(cls, 'name', '') or cls.__name__!r}")


def refuse_unknown(given: Mapping[str, Any], valid: list[str], owner: str) -> None:
    """ValueError for options in ``given`` not in ``valid``, naming ``owner`` and the valid ones
    (an optimizer's options, a landscape's)."""
    unknown = sorted(set(given) - set(valid))
    if unknown:
        raise ValueError(
            f"unknown option(s) {unknown} for {owner}; valid: {', '.join(valid) or '(none)'}"
        )


def signature(cls) -> inspect.Signature:
    """``(bounds, seed=0, *, <option>=<default>, ...)`` for an optimizer class with a config."""
    head = [
        inspect.Parameter("bounds", inspect.Parameter.POSITIONAL_OR_KEYWORD),
        inspect.Parameter("seed", inspect.Parameter.POSITIONAL_OR_KEYWORD, default=0),
    ]
    tail = [
        inspect.Parameter(
            info.name,
            inspect.Parameter.KEYWORD_ONLY,
            default=info.default,
            annotation=info.annotation,
        )
        for info in describe(cls)
    ]
    return inspect.Signature(head + tail)


def build(cls, given: Mapping[str, Any]):
    """The config of an optimizer made with options ``given`` (the rest at their defaults), the
    class's preset applied; an undeclared option or a bad value raises ValueError."""
    from .presets import apply_preset

    check_names(cls, given)
    defaults = defaults_of(cls)
    if defaults is None:
        return None
    chosen = apply_preset(defaults, given, getattr(cls, "presets", {}))
    return dataclasses.replace(defaults, **chosen)


def as_json(config) -> dict:
    """A config's options as JSON data (tuples become lists)."""
    if config is None:
        return {}
    return {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


def _plain(value):
    return list(value) if isinstance(value, tuple) else value
