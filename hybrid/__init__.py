"""hybrid: success-failure learning (QARL), CMA-ES, their hybrid, and the optimizer plugin API."""

from . import (
    landscapes,
    peers,  # noqa: F401  (registers the peers lazily: hybrid.peers)
)
from .base import Optimizer, Outcome
from .optimizers import cma_qarl, cmaes, qarl, random_search  # noqa: F401  (@register adds the built-ins)
from .optimizers.cmaes import X0_CHOICES
from .registry import available, make, options, register, restore
from .scores import rank_score

__all__ = [
    "Optimizer",
    "Outcome",
    "X0_CHOICES",
    "available",
    "landscapes",
    "make",
    "options",
    "rank_score",
    "register",
    "restore",
]
