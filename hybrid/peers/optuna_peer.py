"""``optuna_tpe`` and ``optuna_cmaes``: Optuna's TPE and CMA-ES samplers through ask/tell.

One in-memory study (direction "maximize") with one ``FloatDistribution(0, 1)`` per coordinate;
``study.ask`` hands out a trial, ``study.tell(trial.number, rank_score(outcome))`` reports it. The
sampler is seeded with ``library_seed(seed)``. Optuna's logger is set to WARNING on import (it
would log every told trial). Asked-but-not-told trials are RUNNING trials of the study: the
samplers treat them as Optuna does in parallel runs (TPE ignores them unless ``constant_liar``).
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass

import optuna

import checks

from ..adapters import HandleOptimizer
from ..declaration import option
from ..registry import register

optuna.logging.set_verbosity(optuna.logging.WARNING)


class OptunaOptimizer(HandleOptimizer):
    """A study over [0, 1]^dim driven by ``self._sampler()``: a ``Sampler`` seeded with
    ``library_seed``, given every option of ``Options`` by its name and ``sampler_extras``."""

    Sampler: type[optuna.samplers.BaseSampler]
    sampler_extras: dict = {}

    def _sampler(self) -> optuna.samplers.BaseSampler:
        return self.Sampler(seed=self.library_seed, **asdict(self.config), **self.sampler_extras)

    def _new_library(self) -> optuna.Study:
        self._distributions = {
            f"x{i}": optuna.distributions.FloatDistribution(0.0, 1.0) for i in range(self.dim)
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return optuna.create_study(direction="maximize", sampler=self._sampler())

    def _library_ask(self, study: optuna.Study):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            trial = study.ask(self._distributions)
        return trial.number, [trial.params[k] for k in self._distributions]

    def _library_tell(self, study: optuna.Study, handle: int, score: float) -> None:
        study.tell(handle, score)


@dataclass(frozen=True)
class TPEConfig:
    """The options of ``optuna_tpe`` (Optuna's defaults)."""

    n_startup_trials: int = option(10, "random trials before TPE")
    multivariate: bool = option(False, "a joint Parzen estimator")
    constant_liar: bool = option(False, "pending trials count as bad ones, spreading a batch")

    def __post_init__(self):
        checks.integer("n_startup_trials", self.n_startup_trials, 0)
        checks.flag("multivariate", self.multivariate)
        checks.flag("constant_liar", self.constant_liar)


@register("optuna_tpe")
class OptunaTPE(OptunaOptimizer):
    """Optuna's ``TPESampler``. Options: ``TPEConfig``."""

    Options = TPEConfig
    Sampler = optuna.samplers.TPESampler


@dataclass(frozen=True)
class OptunaCMAConfig:
    """The options of ``optuna_cmaes``. Optuna starts the mean at the box centre."""

    sigma0: float | None = option(
        None, "initial step in unit-box units, in (0, 1]; None: Optuna's 1/6 of the box"
    )
    popsize: int | None = option(None, "population size; None: 4 + 3 ln dim")
    n_startup_trials: int = option(0, "random trials first")

    def __post_init__(self):
        checks.positive("sigma0", self.sigma0, 1.0, none=True)
        checks.integer("popsize", self.popsize, 2, none=True)
        checks.integer("n_startup_trials", self.n_startup_trials, 0)


@register("optuna_cmaes")
class OptunaCMAES(OptunaOptimizer):
    """Optuna's ``CmaEsSampler`` (needs the ``cmaes`` package). Options: ``OptunaCMAConfig``."""

    Options = OptunaCMAConfig
    Sampler = optuna.samplers.CmaEsSampler
    sampler_extras = {"warn_independent_sampling": False}
