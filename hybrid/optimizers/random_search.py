"""``random``: uniform sampling of the box, the floor every benchmark compares against."""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..base import Optimizer, Outcome, rng_from_state, rng_state
from ..registry import register


@register("random")
class RandomSearch(Optimizer):
    """Independent uniform draws in [0, 1]^dim from the optimizer's own Generator."""

    def __init__(self, bounds, seed: int = 0):
        super().__init__(bounds, seed)
        self._rng = np.random.default_rng(self.seed)

    def _ask_unit(self, n: int) -> np.ndarray:
        return self._rng.random((n, self.dim))

    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        pass  # uniform sampling learns nothing; the base class keeps the best success

    def _state(self) -> dict:
        return {"rng": rng_state(self._rng)}

    def _load_state(self, state: Mapping) -> None:
        self._rng = rng_from_state(state["rng"])
