"""hybrid: success-failure learning (QARL), CMA-ES, their hybrid, and the optimizer plugin API."""
from .base import Optimizer, Outcome
from .registry import available, make, options, register, restore
from .scores import rank_score
from .optimizers import cma_qarl, cmaes, qarl, random_search  # noqa: F401  (@register adds the built-ins)
from . import peers  # noqa: F401  (registers the peers lazily: hybrid.peers)
from . import landscapes

__all__ = ["Optimizer", "Outcome", "available", "landscapes", "make", "options", "rank_score",
           "register", "restore"]
