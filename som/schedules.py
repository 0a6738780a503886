"""Decays of the learning rate and radius, and neighbourhood kernels, chosen by name."""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_choice
from .config import DECAYS, NEIGHBOURHOODS


def decay_factor(decay: str, x: float) -> float:
    """f(x) for x = k / T: 1 at x = 0, decreasing towards 0."""
    check_choice("decay", decay, DECAYS)
    if decay == "inverse":
        return 1.0 / (1.0 + x)
    if decay == "exponential":
        return math.exp(-x)
    return max(0.0, 1.0 - x)


def decayed(initial: float, final: float, decay: str, step: int, decay_steps: float) -> float:
    return final + (initial - final) * decay_factor(decay, step / decay_steps)


def neighbourhood(kind: str, grid_sq_dist: np.ndarray, radius: float) -> np.ndarray:
    """h_ci of eq. (4) from squared grid distances to the winner; 1 at the winner."""
    check_choice("neighbourhood", kind, NEIGHBOURHOODS)
    if kind == "gaussian":
        return np.exp(-grid_sq_dist / (2.0 * radius * radius))
    return (grid_sq_dist <= radius * radius).astype(np.float64)
