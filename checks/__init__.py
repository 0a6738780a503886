"""The input checks every layer shares: one wording for a bad value, one rule for what a number is.

Each check returns the value (as float / int / bool / str) or raises ValueError with one line
naming the value and what was expected: ``name=value: expected <what>``. A bool is never a
number (``True`` is refused where a number is expected); numpy scalars are numbers. Pure Python:
every package (som, cpg, hybrid, robots, studies) may import it.
"""

from __future__ import annotations

import math
import numbers
from typing import Iterable

INF = math.inf


def is_number(value) -> bool:
    """A real number that is not a bool (numpy scalars included)."""
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and type(value).__name__ != "bool_"
    )


def _span(low: float, high: float, low_open: bool, high_open: bool) -> str:
    if low > -INF and high < INF:
        return f" in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low > -INF:
        return f" {'>' if low_open else '>='} {low:g}"
    if high < INF:
        return f" {'<' if high_open else '<='} {high:g}"
    return ""


def _fail(name: str, value, what: str, none: bool):
    raise ValueError(f"{name}={value!r}: expected {'None or ' if none else ''}{what}")


def number(
    name: str,
    value,
    low: float = -INF,
    high: float = INF,
    *,
    low_open: bool = False,
    high_open: bool = False,
    none: bool = False,
) -> float | None:
    """A finite number in the span [low, high] (``low_open`` / ``high_open``: the bound itself
    excluded); ``none=True`` accepts None too."""
    if value is None and none:
        return None
    ok = (
        is_number(value)
        and math.isfinite(value)
        and low <= value <= high
        and not (low_open and value == low)
        and not (high_open and value == high)
    )
    if not ok:
        _fail(name, value, "a finite number" + _span(low, high, low_open, high_open), none)
    return float(value)


def positive(name: str, value, high: float = INF, *, none: bool = False) -> float | None:
    """A finite number > 0 (and <= ``high``)."""
    return number(name, value, 0.0, high, low_open=True, none=none)


def numbers_tuple(name: str, value, low: float = -INF, high: float = INF, **span) -> tuple:
    """A tuple (or list) of finite numbers each in [low, high] (``number``'s span options), as a
    tuple of floats; a string, a single number or None is refused, naming the value."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
        bounds = _span(low, high, span.get("low_open", False), span.get("high_open", False))
        _fail(name, value, "a tuple of numbers" + bounds, False)
    return tuple(number(f"{name}[{i}]", v, low, high, **span) for i, v in enumerate(value))


def integer(
    name: str, value, low: float = -INF, high: float = INF, *, none: bool = False
) -> int | None:
    """An int in [low, high] (numpy integers accepted, bools and floats refused)."""
    if value is None and none:
        return None
    ok = (
        isinstance(value, numbers.Integral)
        and not isinstance(value, bool)
        and type(value).__name__ != "bool_"
        and low <= value <= high
    )
    if not ok:
        _fail(name, value, "an int" + _span(low, high, False, False), none)
    return int(value)


def flag(name: str, value) -> bool:
    """True or False (not 0 / 1)."""
    if not isinstance(value, bool):
        _fail(name, value, "True or False", False)
    return value


def choice(name: str, value, valid: Iterable[str]) -> str:
    """One of the strings ``valid``."""
    valid = list(valid)
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"{name}={value!r} is not valid; expected one of {valid}")
    return value
