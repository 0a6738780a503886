"""The built-in optimizers: ``qarl``, ``cmaes``, ``hybrid`` (with its screened region phase) and
``random``; importing this package registers them."""

from hybrid.optimizers import cma_qarl, cmaes, qarl, random_search  # noqa: F401
