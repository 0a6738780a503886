"""Named presets: a preset sets the options a user left at their defaults.

``preset="paper"`` gives the seeds' behaviour for the options where this toolkit's defaults
depart from them (each optimizer lists those options in its ``PAPER_PRESET``, its
``presets["paper"]``); an option the user sets explicitly to a non-default value keeps that
value. ``preset="default"`` changes nothing.
"""

from __future__ import annotations

from typing import Any, Mapping

PRESETS = ("default", "paper")


def check_preset(preset) -> None:
    if preset not in PRESETS:
        raise ValueError(f"preset={preset!r} is not valid; expected one of {list(PRESETS)}")


def apply_preset(defaults, given: Mapping[str, Any], presets: Mapping[str, Mapping]) -> dict:
    """``given`` (option -> value) with the chosen preset's values for the options left at
    their value in ``defaults`` (a config instance; no ``preset`` field: ``given`` unchanged)."""
    chosen = dict(given)
    if not hasattr(defaults, "preset"):
        return chosen
    preset = chosen.get("preset", defaults.preset)
    check_preset(preset)
    for name, value in presets.get(preset, {}).items():
        if chosen.get(name, getattr(defaults, name)) == getattr(defaults, name):
            chosen[name] = value
    return chosen
