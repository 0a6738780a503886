"""``optuna_tpe`` and ``optuna_cmaes``: Optuna's TPE and CMA-ES samplers through ask/tell.

One in-memory study (direction "maximize") with one ``FloatDistribution(0, 1)`` per coordinate;
``study.ask`` hands out a trial, ``study.tell(trial.number, rank_score(outcome))`` reports it. The
sampler is seeded with ``library_seed(seed)``. Optuna's logger is set to WARNING on import (it
would log every told trial). Asked-but-not-told trials are RUNNING trials of the study: the
samplers treat them as Optuna does in parallel runs (TPE ignores them unless ``constant_liar``).
"""
from __future__ import annotations

import math
import warnings

import optuna

from ..adapters import HandleOptimizer
from ..registry import register

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _check_bool(name: str, value) -> None:
    if not isinstance(value, bool):
        raise ValueError(f"{name}={value!r}: expected true or false")


def _check_int(name: str, value, low: int, *, none: bool = False) -> None:
    if value is None and none:
        return
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        expected = f"an int >= {low}" + (" or None" if none else "")
        raise ValueError(f"{name}={value!r}: expected {expected}")


class OptunaOptimizer(HandleOptimizer):
    """A study over [0, 1]^dim driven by ``self._sampler()``."""

    def _sampler(self) -> optuna.samplers.BaseSampler:
        raise NotImplementedError

    def _new_library(self) -> optuna.Study:
        self._distributions = {f"x{i}": optuna.distributions.FloatDistribution(0.0, 1.0)
                               for i in range(self.dim)}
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


@register("optuna_tpe")
class OptunaTPE(OptunaOptimizer):
    """Optuna's ``TPESampler``. Options (Optuna's defaults): ``n_startup_trials`` (random trials
    before TPE, 10), ``multivariate`` (a joint Parzen estimator, False), ``constant_liar`` (pending
    trials count as bad ones, spreading a batch; False)."""

    def __init__(self, bounds, seed: int = 0, *, n_startup_trials: int = 10,
                 multivariate: bool = False, constant_liar: bool = False):
        super().__init__(bounds, seed)
        _check_int("n_startup_trials", n_startup_trials, 0)
        _check_bool("multivariate", multivariate)
        _check_bool("constant_liar", constant_liar)
        self.n_startup_trials, self.multivariate = n_startup_trials, multivariate
        self.constant_liar = constant_liar

    def options(self) -> dict:
        return {"n_startup_trials": self.n_startup_trials, "multivariate": self.multivariate,
                "constant_liar": self.constant_liar}

    def _sampler(self):
        return optuna.samplers.TPESampler(seed=self.library_seed,
                                          n_startup_trials=self.n_startup_trials,
                                          multivariate=self.multivariate,
                                          constant_liar=self.constant_liar)


@register("optuna_cmaes")
class OptunaCMAES(OptunaOptimizer):
    """Optuna's ``CmaEsSampler`` (needs the ``cmaes`` package). Options: ``sigma0`` (initial step
    in unit-box units; None = Optuna's 1/6 of the box), ``popsize`` (None = 4 + 3 ln dim),
    ``n_startup_trials`` (random trials first, 0). Optuna starts the mean at the box centre."""

    def __init__(self, bounds, seed: int = 0, *, sigma0: float | None = None,
                 popsize: int | None = None, n_startup_trials: int = 0):
        super().__init__(bounds, seed)
        if sigma0 is not None and (isinstance(sigma0, bool) or not isinstance(sigma0, (int, float))
                                   or not math.isfinite(sigma0) or not 0.0 < sigma0 <= 1.0):
            raise ValueError(f"sigma0={sigma0!r}: expected None or a number in (0, 1]")
        _check_int("popsize", popsize, 2, none=True)
        _check_int("n_startup_trials", n_startup_trials, 0)
        self.sigma0, self.popsize, self.n_startup_trials = sigma0, popsize, n_startup_trials

    def options(self) -> dict:
        return {"sigma0": self.sigma0, "popsize": self.popsize,
                "n_startup_trials": self.n_startup_trials}

    def _sampler(self):
        return optuna.samplers.CmaEsSampler(seed=self.library_seed, sigma0=self.sigma0,
                                            popsize=self.popsize,
                                            n_startup_trials=self.n_startup_trials,
                                            warn_independent_sampling=False)
