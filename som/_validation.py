"""Input checks shared by the map and the reward: clear errors naming the bad value."""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

import checks

# Vectors a hair outside the unit box (rounding in a physical -> [0, 1] mapping) are accepted
# and clipped onto the box; anything further out is an error.
OMEGA_TOLERANCE = 1e-9


def check_choice(name: str, value: object, valid: Iterable[str]) -> str:
    return checks.choice(name, value, sorted(valid))


def check_finite(
    name: str,
    value: object,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
) -> float:
    """``checks.number``, a 0-d array taken as its scalar."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    return checks.number(name, value, low, high, low_open=low_open)


def check_positive_int(name: str, value: object) -> int:
    return checks.integer(name, value, 1)


def check_unit_box(name: str, array: np.ndarray) -> np.ndarray:
    """Raise unless every entry is finite and inside [0, 1] (up to OMEGA_TOLERANCE); clip."""
    if array.size == 0:
        return array
    if not np.all(np.isfinite(array)):
        bad = float(array[~np.isfinite(array)].ravel()[0])
        raise ValueError(f"{name} contains a non-finite value ({bad!r}); expected finite numbers")
    low, high = float(array.min()), float(array.max())
    if low < -OMEGA_TOLERANCE or high > 1.0 + OMEGA_TOLERANCE:
        worst = low if low < -OMEGA_TOLERANCE else high
        raise ValueError(
            f"{name} has a value {worst!r} outside the unit box [0, 1]; normalise inputs first"
        )
    if low < 0.0 or high > 1.0:
        return np.clip(array, 0.0, 1.0)
    return array


def as_vectors(name: str, v: object, dim: int) -> tuple[np.ndarray, bool]:
    """Return (M, dim) float64 vectors inside [0, 1] and whether the input was a single vector."""
    try:
        array = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric with shape ({dim},) or (M, {dim})") from exc
    single = array.ndim == 1
    if single:
        array = array[np.newaxis, :]
    if array.ndim != 2 or array.shape[1] != dim:
        raise ValueError(f"{name} has shape {np.shape(v)}; expected ({dim},) or (M, {dim})")
    return check_unit_box(name, array), single
