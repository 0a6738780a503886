"""Named presets: a preset sets the options a user left at their defaults.

``preset="paper"`` gives the seeds' behaviour for the options where this toolkit's defaults
depart from them (each optimizer lists those options in its ``PAPER_PRESET``); an option the
user sets explicitly to a non-default value keeps that value. ``preset="default"`` changes
nothing.
"""
from __future__ import annotations

import inspect
from typing import Mapping

PRESETS = ("default", "paper")


def apply_preset(cls, preset: str, given: Mapping, paper: Mapping) -> dict:
    """``given`` (option -> value as passed to ``cls.__init__``) with the preset applied."""
    if preset not in PRESETS:
        raise ValueError(f"preset={preset!r} is not valid; expected one of {list(PRESETS)}")
    chosen = dict(given)
    if preset == "paper":
        defaults = inspect.signature(cls.__init__).parameters
        for name, value in paper.items():
            if chosen[name] == defaults[name].default:
                chosen[name] = value
    return chosen
