"""``nevergrad``: any parallel Nevergrad optimizer through ask/tell (option ``optimizer``).

The parametrization is ``ng.p.Array(shape=(dim,), lower=0, upper=1)`` whose ``random_state`` is a
``RandomState(MT19937(library_seed(seed)))``: the run is a function of the seed. The library is
built at the first ask with ``budget`` = the planned budget (``configure``; None = not known) and
``num_workers`` = the batch size (the planned one, else the size of the first ask), so a batch is
asked from an optimizer that expects that many pending points. Nevergrad minimises: it is told
``-rank_score(outcome)``.

The default, ``CMA`` (Nevergrad's pycma wrapper, drawing from the parametrization's
random_state, never numpy's global RNG), works under numpy 2.x and never blocks. ``NGOpt``
(Nevergrad's portfolio; on these problems it picks a MetaModel over CMA) fails inside Nevergrad
1.0.12 with numpy >= 2.3 (the MetaModel raises "only 0-dimensional arrays can be converted to
Python scalars"). ``TwoPointsDE``, ``DE`` and ``PSO`` work too; on the learning suite (dims 3
and 5, 5 seeds, budget 300) CMA failed least (share 0.39-0.46 against 0.90-0.99) and found
its first success first (median 33-40 trials against 42-149). Sequential optimizers (``no_parallelization``, e.g. Cobyla, SQP: they run in a
background thread and block when asked a second point before the first is told) are refused.
"""

from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass

import nevergrad as ng
import numpy as np

from ..adapters import HandleOptimizer
from ..declaration import option
from ..registry import register

DEFAULT_OPTIMIZER = "CMA"

try:  # pycma warns "orphanated injected solution" on every tell Nevergrad's CMA makes
    from cma.evolution_strategy import InjectionWarning
except ImportError:  # another Nevergrad optimizer, without pycma
    InjectionWarning = None


@contextlib.contextmanager
def _quiet():
    """Around a call into Nevergrad: pycma's InjectionWarning silenced, every other warning kept."""
    with warnings.catch_warnings():
        if InjectionWarning is not None:
            warnings.simplefilter("ignore", InjectionWarning)
        yield


@dataclass(frozen=True)
class NevergradConfig:
    """The options of ``nevergrad``."""

    optimizer: str = option(
        DEFAULT_OPTIMIZER,
        "a parallel optimizer of nevergrad.optimizers.registry, e.g. CMA, TwoPointsDE, DE, PSO",
    )

    def __post_init__(self):
        if not isinstance(self.optimizer, str) or self.optimizer not in ng.optimizers.registry:
            raise ValueError(
                f"optimizer={self.optimizer!r} is not a Nevergrad optimizer; "
                "expected a name of nevergrad.optimizers.registry, e.g. CMA, "
                "TwoPointsDE, DE, PSO"
            )
        if getattr(ng.optimizers.registry[self.optimizer], "no_parallelization", False):
            raise ValueError(_sequential_refusal(self.optimizer))  # refused before any trial


def _sequential_refusal(name: str) -> str:
    return (
        f"nevergrad optimizer {name!r} runs sequentially (it blocks when asked for a point "
        "before the last one is told); choose a parallel one such as CMA, TwoPointsDE, DE or PSO"
    )


def _sequential(opt) -> bool:
    """True if ``opt`` (or the optimizer a portfolio such as NGOpt chose) runs sequentially."""
    seen = 0
    while opt is not None and seen < 10:
        if getattr(opt, "no_parallelization", False):
            return True
        opt, seen = getattr(opt, "optim", None), seen + 1
    return False


@register("nevergrad")
class Nevergrad(HandleOptimizer):
    """A Nevergrad optimizer. Option: ``optimizer`` (``NevergradConfig``)."""

    Options = NevergradConfig

    @property
    def optimizer(self) -> str:
        return self.config.optimizer

    def status(self) -> dict:
        return {**super().status(), "optimizer": self.optimizer}

    def _new_library(self):
        param = ng.p.Array(shape=(self.dim,), lower=0.0, upper=1.0)
        param.random_state = np.random.RandomState(np.random.MT19937(self.library_seed))
        refusal = _sequential_refusal(self.optimizer)  # a portfolio may choose one
        try:
            with _quiet():
                opt = ng.optimizers.registry[self.optimizer](
                    parametrization=param, budget=self.planned_budget, num_workers=self.batch_size
                )
        except ValueError as exc:
            if "does not support parallelization" in str(exc):
                raise ValueError(refusal) from None
            raise
        if _sequential(opt):
            raise ValueError(refusal)
        return opt

    def _library_ask(self, opt):
        with _quiet():
            candidate = opt.ask()
        return candidate, candidate.value

    def _library_tell(self, opt, candidate, score: float) -> None:
        with _quiet():
            opt.tell(candidate, -score)
